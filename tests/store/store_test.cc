#include "replanbench/store/store.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "replanbench/common/image.h"
#include "store_fixture.h"

namespace replanbench::store {
namespace {

namespace fs = std::filesystem;
using testing::Count;
using testing::FreshDir;
using testing::MakeEpisode;
using testing::MakeRun;
using testing::MakeStep;
using testing::PlayEpisode;
using testing::ReadFile;

TEST(RecordsTest, NamesRoundTrip) {
  for (auto m : {CorrectionMode::kNone, CorrectionMode::kInternal, CorrectionMode::kExternal,
                 CorrectionMode::kFull}) {
    EXPECT_EQ(ParseCorrectionMode(CorrectionModeName(m)), m);
  }
  EXPECT_EQ(ParseOutcome("ExecutionFailure"), Outcome::kExecutionFailure);
  EXPECT_FALSE(ParseOutcome("execution_failure").has_value());
  EXPECT_STREQ(InternalVerdictName(InternalVerdict::kRejectConsistency), "reject");
  EXPECT_STREQ(ExternalVerdictName(ExternalVerdict::kNo), "no");
  EXPECT_TRUE(
      std::regex_match(NowUtcIso(), std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")));
}

TEST(RecordsTest, KeysAreTextFromNaturalFields) {
  EpisodeRecord e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kExternal, "table3", "trial_07", 2);
  EXPECT_EQ(e.config.Key(), "synthetic:o4-mini|external|table3|7|paper");
  EXPECT_EQ(e.Key(), "synthetic:o4-mini|external|table3|7|paper/table3/trial_07#2");
}

TEST(StoreTest, OpenRejectsMissingAndForeignDatabases) {
  const fs::path dir = FreshDir("none");
  try {
    Store::Open(dir);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.sqlite"), std::string::npos) << e.what();
  }
  // a SQLite file that is not ours
  {
    auto db = Database::Open(dir / kDatabaseFile, Database::Mode::kCreate);
    ASSERT_TRUE(db);
    ASSERT_TRUE(db->Exec("CREATE TABLE t (x INTEGER);"));
  }
  try {
    Store::OpenReadOnly(dir);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("user_version"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("found version 0"), std::string::npos) << e.what();
  }
}

std::string HostName() {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return host;
}

TEST(StoreTest, SecondWriterInAnotherProcessIsRefusedNamingTheHolder) {
  const fs::path dir = FreshDir("locked");
  int ready[2], release[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(release), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // the first writer: creates the run, commits a step, then waits to be released
    Store s = Store::Create(dir, MakeRun());
    const auto e = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0);
    if (!s.BeginEpisode(e) || !s.CommitStep(MakeStep(e, 1, 1, true))) _exit(3);
    char c = 'r';
    if (write(ready[1], &c, 1) != 1) _exit(4);
    if (read(release[0], &c, 1) != 1) _exit(5);
    _exit(0);
  }
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  // a second writer, as Open (resume) and as Create, meets the lock and names the holder
  for (int how = 0; how < 2; ++how) {
    try {
      if (how == 0) {
        Store::Open(dir);
      } else {
        Store::Create(dir, MakeRun());
      }
      ADD_FAILURE() << "expected InputError (" << how << ")";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("being written by another process"), std::string::npos) << what;
      EXPECT_NE(what.find("pid " + std::to_string(child) + " host " + HostName()),
                std::string::npos)
          << what;
      EXPECT_NE(what.find(kLockFile), std::string::npos) << what;
    }
  }
  // a reader is not a writer
  {
    Store r = Store::OpenReadOnly(dir);
    EXPECT_EQ(Count(r, "SELECT count(*) FROM steps"), 1);
  }
  ASSERT_EQ(write(release[1], &c, 1), 1);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  // the holder is gone: the lock is free, nothing was deleted
  Store s = Store::Open(dir);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 1);
  for (int fd : {ready[0], ready[1], release[0], release[1]}) close(fd);
}

TEST(StoreTest, SecondStoreInOneProcessIsRefusedAndAKilledHolderReleases) {
  const fs::path dir = FreshDir("locked_here");
  {
    Store s = Store::Create(dir, MakeRun());
    EXPECT_THROW(Store::Open(dir), InputError);
  }
  // a writer killed with SIGKILL leaves the lock free
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Store s = Store::Open(dir);
    char c = 'r';
    if (write(ready[1], &c, 1) != 1) _exit(4);
    while (true) pause();
  }
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  EXPECT_THROW(WriterLock probe(dir), InputError);  // held by the child
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  close(ready[0]);
  close(ready[1]);
  EXPECT_NO_THROW(Store::Open(dir));
}

TEST(StoreTest, ReadOnlyDirectoryOpensReadOnly) {
  const fs::path dir = FreshDir("read_only");
  {
    Store s = Store::Create(dir, MakeRun());
    PlayEpisode(s, MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0));
  }
  ASSERT_FALSE(fs::exists(dir / (std::string(kDatabaseFile) + "-wal")));
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                           fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  // root writes anywhere: read as an unprivileged user in a child process then
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (geteuid() == 0 && setuid(65534) != 0) _exit(10);
    if (access(dir.c_str(), W_OK) == 0) _exit(11);
    try {
      Store r = Store::OpenReadOnly(dir);
      auto n = r.db().QueryInt("SELECT count(*) FROM steps");
      auto dump = CanonicalDump(r.db(), true);
      if (!n || *n != 5 || !dump) _exit(12);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      _exit(13);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_FALSE(fs::exists(dir / (std::string(kDatabaseFile) + "-shm")));
}

// an infrastructure error is not a result: the episode stays incomplete and reopens at the
// failed step, keeping the finished ones
TEST(StoreTest, CommitStepWritesTheWholeStep) {
  Store s = Store::Create(FreshDir("run"), MakeRun());
  const EpisodeRecord e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0);
  ASSERT_TRUE(s.BeginEpisode(e));
  ASSERT_TRUE(s.CommitStep(MakeStep(e, 1, 3, true)));
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 1);
  EXPECT_EQ(Count(s, "SELECT n_attempts FROM steps"), 3);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM attempts"), 3);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM model_calls"), 2 + 2 + 3);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM images"), 2);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM attempts WHERE internal_verdict = 'reject'"), 2);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM attempts WHERE truth_execution_succeeded IS NULL"), 2);
  EXPECT_EQ(*s.db().QueryText("SELECT final_selection_json FROM steps"), R"(["12","40","7"])");
  // the 64-bit episode seed survives the signed column
  EXPECT_EQ(static_cast<std::uint64_t>(Count(s, "SELECT seed FROM episodes")),
            0xfedcba9876543210ull);
  EXPECT_EQ(*s.db().QueryText("SELECT status FROM episodes"), "running");
  ASSERT_TRUE(s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 3.5));
  EXPECT_EQ(*s.db().QueryText("SELECT status || ' ' || outcome FROM episodes"), "complete Success");
  // a finished episode takes no more steps, and is not finished twice
  auto late = s.CommitStep(MakeStep(e, 2, 1, true));
  ASSERT_FALSE(late);
  EXPECT_EQ(late.error().code, ErrorCode::kInvalid);
  EXPECT_NE(late.error().message.find("status complete"), std::string::npos);
  EXPECT_FALSE(s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 1.0));
}

TEST(StoreTest, FailedStepLeavesNoRows) {
  Store s = Store::Create(FreshDir("run"), MakeRun());
  const EpisodeRecord e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0);
  ASSERT_TRUE(s.BeginEpisode(e));
  StepRecord bad = MakeStep(e, 1, 3, true);
  bad.attempts[2].attempt_index = 1;  // duplicate attempt key: the third insert fails
  auto r = s.CommitStep(bad);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalid);
  EXPECT_NE(r.error().message.find("step 1 attempt 1"), std::string::npos) << r.error().message;
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM attempts"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM model_calls"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM images"), 0);
  // the same step, well formed, then commits
  EXPECT_TRUE(s.CommitStep(MakeStep(e, 1, 3, true)));
  // a step of an unknown episode
  StepRecord orphan = MakeStep(e, 2, 1, true);
  orphan.episode_key = "nope";
  auto o = s.CommitStep(orphan);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("found none"), std::string::npos) << o.error().message;
  // a duplicate episode
  EXPECT_FALSE(s.BeginEpisode(e));
}

TEST(StoreTest, KilledWriterLeavesOnlyWholeSteps) {
  const fs::path dir = FreshDir("killed");
  const auto e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0, 1000000);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // the writer: commits steps until killed
    Store s = Store::Create(dir, MakeRun());
    if (!s.BeginEpisode(e)) _exit(3);
    for (int i = 1;; ++i) {
      if (!s.CommitStep(MakeStep(e, i, 1 + i % 3, true))) _exit(4);
    }
  }
  // wait for a few committed steps (bounded, so a broken writer cannot hang the test)
  std::int64_t seen = 0;
  for (int poll = 0; poll < 12000 && seen < 25; ++poll) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!fs::exists(dir / kDatabaseFile)) continue;
    auto db = Database::Open(dir / kDatabaseFile, Database::Mode::kReadOnly);
    if (!db) continue;
    auto n = db->QueryInt("SELECT count(*) FROM steps");
    if (n) seen = *n;
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "writer exited early with " << WEXITSTATUS(status);
  ASSERT_GE(seen, 25);

  Store s = Store::Open(dir);
  EXPECT_EQ(*s.db().QueryText("PRAGMA integrity_check"), "ok");
  // every step holds all its attempts, every attempt all its calls
  EXPECT_EQ(Count(s,
                  "SELECT count(*) FROM steps s WHERE n_attempts <> (SELECT count(*) FROM "
                  "attempts a WHERE a.episode_key = s.episode_key AND a.step_index = "
                  "s.step_index)"),
            0);
  EXPECT_EQ(Count(s,
                  "SELECT count(*) FROM attempts a WHERE (SELECT count(*) FROM model_calls "
                  "c WHERE c.episode_key = a.episode_key AND c.step_index = a.step_index AND "
                  "c.attempt_index = a.attempt_index) <> (CASE WHEN a.executed THEN 3 ELSE 2 "
                  "END)"),
            0);
  // steps are contiguous from 1
  EXPECT_EQ(Count(s, "SELECT max(step_index) - count(*) FROM steps"), 0);
  auto discarded = s.DiscardIncompleteEpisodes();
  ASSERT_TRUE(discarded);
  EXPECT_EQ(*discarded, 1);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM model_calls"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM images"), 0);
}

TEST(StoreTest, EpisodeThreadsShareOneStore) {
  const fs::path dir = FreshDir("threads");
  Store s = Store::Create(dir, MakeRun());
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 3; ++k) {
        const auto e = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3",
                                   "t" + std::to_string(t) + "_" + std::to_string(k), 0);
        if (!s.BeginEpisode(e)) ++failures;
        Image img(4, 4, 3);
        img.pixels[0] = static_cast<std::uint8_t>(t * 3 + k);
        if (!s.PutImage(img, "before")) ++failures;
        for (int i = 1; i <= e.num_steps; ++i) {
          if (!s.CommitStep(MakeStep(e, i, 2, true))) ++failures;
        }
        if (!s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 1.0)) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM episodes WHERE status = 'complete'"), 12);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 60);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM attempts"), 120);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "images"), fs::directory_iterator()), 12);
}

TEST(StoreTest, PutImageIsContentAddressedAndWrittenOnce) {
  const fs::path dir = FreshDir("run");
  Store s = Store::Create(dir, MakeRun());
  Image img(8, 6, 3);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::uint8_t(i * 7);
  auto r1 = s.PutImage(img, "before");
  ASSERT_TRUE(r1);
  EXPECT_EQ(r1->sha256.size(), 64u);
  EXPECT_EQ(r1->width, 8);
  const fs::path file = s.ImagePath(r1->sha256);
  ASSERT_TRUE(fs::exists(file));
  const auto mtime = fs::last_write_time(file);
  auto r2 = s.PutImage(img, "after");
  ASSERT_TRUE(r2);
  EXPECT_EQ(r2->sha256, r1->sha256);
  EXPECT_EQ(fs::last_write_time(file), mtime);
  img.pixels[0] ^= 1;
  auto r3 = s.PutImage(img, "after");
  ASSERT_TRUE(r3);
  EXPECT_NE(r3->sha256, r1->sha256);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "images")) {
    EXPECT_EQ(entry.path().extension(), ".png") << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 2);  // no temporary file left behind
  auto back = ReadPng(file);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->width, 8);
}

TEST(StoreTest, SharedPicturesAreWrittenOffTheCallersThreadUnderTheSameName) {
  const fs::path dir = FreshDir("async");
  Store s = Store::Create(dir, MakeRun());
  auto img = std::make_shared<Image>(16, 9, 3);
  for (std::size_t i = 0; i < img->pixels.size(); ++i) img->pixels[i] = std::uint8_t(i * 13);
  const std::shared_ptr<const Image> shared = img;
  auto async = s.PutImage(shared, "after");
  ASSERT_TRUE(async);
  EXPECT_EQ(async->kind, "after");
  ASSERT_TRUE(s.FlushImages());
  const fs::path file = s.ImagePath(async->sha256);
  ASSERT_TRUE(fs::exists(file));
  auto back = ReadPng(file);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->pixels, img->pixels);
  // the same name as the synchronous path's, and the same picture again is not rewritten
  auto sync = s.PutImage(*img, "before");
  ASSERT_TRUE(sync);
  EXPECT_EQ(sync->sha256, async->sha256);
  auto again = s.PutImage(shared, "before");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->sha256, async->sha256);
  EXPECT_EQ(again->kind, "before");
  // a picture with the same address but other pixels (the first one gone) is not taken for it
  const std::string first = async->sha256;
  img.reset();
  auto other = std::make_shared<const Image>(16, 9, 3);
  auto r = s.PutImage(other, "after");
  ASSERT_TRUE(r);
  EXPECT_NE(r->sha256, first);
  ASSERT_TRUE(s.FlushImages());
  EXPECT_TRUE(fs::exists(s.ImagePath(r->sha256)));
}

TEST(StoreTest, AFailedBackgroundWriteFailsTheEpisodesFinish) {
  const fs::path dir = FreshDir("async_fail");
  Store s = Store::Create(dir, MakeRun());
  const auto e = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0);
  ASSERT_TRUE(s.BeginEpisode(e));
  // images/ cannot be made: a file is in its place
  fs::remove_all(dir / "images");
  { std::ofstream(dir / "images") << "not a folder"; }
  auto ref = s.PutImage(std::make_shared<const Image>(4, 4, 3), "before");
  ASSERT_TRUE(ref);  // queued
  auto flushed = s.FlushImages();
  ASSERT_FALSE(flushed);
  EXPECT_NE(flushed.error().ToString().find("cannot"), std::string::npos)
      << flushed.error().ToString();
  EXPECT_FALSE(s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 1.0));
  EXPECT_EQ(Count(s, "SELECT count(*) FROM episodes WHERE status = 'complete'"), 0);
}

TEST(StoreTest, MergesShardsAndRefusesMismatches) {
  const fs::path s1 = FreshDir("shard1"), s2 = FreshDir("shard2"), bad = FreshDir("bad");
  {
    RunRecord r = MakeRun("shard-0");
    r.shard_count = 2;
    Store s = Store::Create(s1, r);
    PlayEpisode(s, MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0));
    Image img(4, 4, 3);
    ASSERT_TRUE(s.PutImage(img, "before"));
  }
  {
    RunRecord r = MakeRun("shard-1");
    r.shard_index = 1;
    r.shard_count = 2;
    Store s = Store::Create(s2, r);
    PlayEpisode(s, MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t2", 0));
    // an unfinished episode is not merged
    ASSERT_TRUE(
        s.BeginEpisode(MakeEpisode("synthetic:o4-mini", CorrectionMode::kNone, "table3", "t2", 0)));
  }
  {
    Store s = Store::Create(bad, MakeRun("other", "grid-b"));
    PlayEpisode(s, MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t3", 0));
  }
  const fs::path merged = FreshDir("merged") / "out";
  auto n = MergeRuns({s1, s2}, merged);
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, 2);
  Store m = Store::OpenReadOnly(merged);
  EXPECT_EQ(Count(m, "SELECT count(*) FROM steps"), 10);
  EXPECT_EQ(Count(m, "SELECT count(DISTINCT run_id) FROM episodes"), 2);
  EXPECT_EQ(m.Runs().size(), 3u);  // the merged row and both shards
  EXPECT_EQ(std::distance(fs::directory_iterator(merged / "images"), fs::directory_iterator()), 1);
  try {
    (void)MergeRuns({s1, bad}, FreshDir("merged2") / "out");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grid_hash"), std::string::npos) << e.what();
  }
  try {
    (void)MergeRuns({s1, s1}, FreshDir("merged3") / "out");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace replanbench::store
