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
using testing::FreshDir;
using testing::MakeEpisode;
using testing::MakeRun;
using testing::MakeStep;
using testing::PlayEpisode;

std::int64_t Count(Store& s, const std::string& sql) {
  auto n = s.db().QueryInt(sql);
  EXPECT_TRUE(n) << sql;
  return n ? *n : -1;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(RecordsTest, NamesRoundTrip) {
  for (auto m : {CorrectionMode::kNone, CorrectionMode::kInternal, CorrectionMode::kExternal,
                 CorrectionMode::kFull}) {
    CorrectionMode back;
    ASSERT_TRUE(ParseCorrectionMode(CorrectionModeName(m), &back));
    EXPECT_EQ(back, m);
  }
  Outcome o;
  EXPECT_TRUE(ParseOutcome("ExecutionFailure", &o));
  EXPECT_EQ(o, Outcome::kExecutionFailure);
  EXPECT_FALSE(ParseOutcome("execution_failure", &o));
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

TEST(StoreTest, CreateWritesSchemaVersionAndWal) {
  const fs::path dir = FreshDir("run");
  Store s = Store::Create(dir, MakeRun());
  EXPECT_EQ(Count(s, "PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(*s.db().QueryText("PRAGMA journal_mode"), "wal");
  EXPECT_TRUE(fs::is_directory(dir / "images"));
  auto tables = s.db().Tables();
  ASSERT_TRUE(tables);
  EXPECT_EQ(*tables, (std::vector<std::string>{"runs", "configs", "episodes", "steps", "images",
                                               "attempts", "model_calls"}));
  ASSERT_EQ(s.Runs().size(), 1u);
  EXPECT_EQ(s.Runs()[0].run_id, "test-run");
  // a second Create on the same directory is refused
  EXPECT_THROW(Store::Create(dir, MakeRun()), InputError);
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

TEST(StoreTest, InvalidJsonIsRefusedByTheSchema) {
  Store s = Store::Create(FreshDir("run"), MakeRun());
  const EpisodeRecord e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0);
  ASSERT_TRUE(s.BeginEpisode(e));
  StepRecord bad = MakeStep(e, 1, 1, true);
  bad.expectation_json = "{axis: x}";
  EXPECT_FALSE(s.CommitStep(bad));
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 0);
}

TEST(StoreTest, ResumeDiscardsPartialEpisodesAndEqualsAnUninterruptedRun) {
  const auto a = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0);
  const auto b = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t2", 0);
  const auto c = MakeEpisode("synthetic:o4-mini", CorrectionMode::kNone, "table3", "t1", 0);
  const fs::path interrupted = FreshDir("interrupted");
  {
    Store s = Store::Create(interrupted, MakeRun());
    PlayEpisode(s, a);
    PlayEpisode(s, b);
    // c is cut off after two steps
    ASSERT_TRUE(s.BeginEpisode(c));
    ASSERT_TRUE(s.CommitStep(MakeStep(c, 1, 2, true)));
    ASSERT_TRUE(s.CommitStep(MakeStep(c, 2, 1, true)));
  }
  {
    Store s = Store::Open(interrupted);
    auto discarded = s.DiscardIncompleteEpisodes();
    ASSERT_TRUE(discarded);
    EXPECT_EQ(*discarded, 1);
    EXPECT_EQ(Count(s, "SELECT count(*) FROM steps WHERE episode_key LIKE '%|none|%'"), 0);
    EXPECT_EQ(Count(s, "SELECT count(*) FROM configs"), 1);  // c's config went with it
    auto done = s.CompletedEpisodeKeys();
    ASSERT_TRUE(done);
    EXPECT_EQ(*done, (std::set<std::string>{a.Key(), b.Key()}));
    for (const auto& e : {a, b, c}) {
      if (!done->count(e.Key())) PlayEpisode(s, e);
    }
  }
  const fs::path straight = FreshDir("straight");
  {
    Store s = Store::Create(straight, MakeRun());
    PlayEpisode(s, a);
    PlayEpisode(s, b);
    PlayEpisode(s, c);
  }
  Store r1 = Store::OpenReadOnly(interrupted);
  Store r2 = Store::OpenReadOnly(straight);
  auto d1 = CanonicalDump(r1.db(), true);
  auto d2 = CanonicalDump(r2.db(), true);
  ASSERT_TRUE(d1 && d2);
  EXPECT_EQ(*d1, *d2);
  EXPECT_NE(d1->find("## model_calls"), std::string::npos);
  // without ignoring volatile columns the step times differ
  EXPECT_NE(*CanonicalDump(r1.db(), false), *CanonicalDump(r2.db(), false));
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

TEST(StoreTest, ExportsCsvAndJsonLines) {
  const fs::path dir = FreshDir("run");
  Store s = Store::Create(dir, MakeRun());
  PlayEpisode(s, MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0));
  auto csv = ExportTables(s.db(), dir / "csv", ExportFormat::kCsv);
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->size(), 7u);
  const std::string calls = ReadFile(dir / "csv" / "model_calls.csv");
  EXPECT_EQ(calls.rfind("episode_key,step_index,attempt_index,call_index,role,", 0), 0u);
  // the raw answer holds a newline, a comma and quotes: RFC 4180 quoting
  EXPECT_NE(calls.find("\"{\"\"ids\"\": [12, 40, 7],\n \"\"reason\"\": \"\"left, then up\"\"}\""),
            std::string::npos);
  int lines = 0;
  std::istringstream steps(ReadFile(dir / "csv" / "steps.csv"));
  for (std::string line; std::getline(steps, line);) ++lines;
  EXPECT_EQ(lines, 1 + 5);

  auto jsonl = ExportTables(s.db(), dir / "jsonl", ExportFormat::kJsonl);
  ASSERT_TRUE(jsonl);
  std::istringstream in(ReadFile(dir / "jsonl" / "attempts.jsonl"));
  int rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_TRUE(j.at("selection_json").is_array()) << line;  // JSON columns stay JSON
    EXPECT_TRUE(j.at("execution_ok").is_null() || j.at("execution_ok").is_number_integer());
  }
  EXPECT_EQ(rows, Count(s, "SELECT count(*) FROM attempts"));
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
    MergeRuns({s1, bad}, FreshDir("merged2") / "out");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grid_hash"), std::string::npos) << e.what();
  }
  try {
    MergeRuns({s1, s1}, FreshDir("merged3") / "out");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
}

TEST(StoreTest, EveryColumnIsDocumented) {
  const std::string doc = ReadFile(fs::path(RB_SOURCE_DIR) / "docs" / "results-schema.md");
  ASSERT_FALSE(doc.empty()) << "docs/results-schema.md is missing";
  Store s = Store::Create(FreshDir("run"), MakeRun());
  auto tables = s.db().Tables();
  ASSERT_TRUE(tables);
  for (const std::string& table : *tables) {
    const auto at = doc.find("### `" + table + "`");
    ASSERT_NE(at, std::string::npos) << "table " << table << " has no section";
    const auto end = doc.find("### ", at + 4);
    const std::string section = doc.substr(at, end == std::string::npos ? end : end - at);
    auto st = s.db().Prepare("SELECT name FROM pragma_table_info(?)");
    ASSERT_TRUE(st);
    st->Bind(1, table);
    while (*st->Step()) {
      EXPECT_NE(section.find("| `" + st->Text(0) + "` |"), std::string::npos)
          << table << "." << st->Text(0) << " is not documented";
    }
  }
}

}  // namespace
}  // namespace replanbench::store
