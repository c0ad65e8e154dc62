// The episode runner end to end: synthetic models, the kinematic environment and a real results
// database; cassette replay; resume after an interruption (in-process and SIGKILL); injected
// simulator and store failures, each ending only its own episode.
#include "replanbench/loop/episode_runner.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "replanbench/env/kinematic_environment.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::loop {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::path(RB_BINARY_DIR) / "tests" / "loop" / "scratch" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path Library(const std::string& rel) { return fs::path(RB_SOURCE_DIR) / "scenarios" / rel; }

// a small scenario set: three Table 3 trials, one tool trial and two adversarial cases
fs::path SmallSet(const std::string& name) {
  const fs::path dir = Scratch(name) / "smallset";
  fs::create_directories(dir);
  for (const char* f :
       {"table3/trial_01.json", "table3/trial_02.json", "table3/trial_11.json",
        "table1/tools_01.json", "adversarial/internal_01.json", "adversarial/external_05.json"}) {
    fs::copy_file(Library(f), dir / fs::path(f).filename());
  }
  return dir;
}

std::unique_ptr<VlmModelFactory> Models(const vlm::ClientOptions& options = {}) {
  return std::make_unique<VlmModelFactory>(
      "synthetic:o4-mini", vlm::MakeClient(vlm::ParseVlmSpec("synthetic:o4-mini"), options),
      vlm::PromptSet::Load());
}

std::string Dump(const fs::path& run) {
  store::Store s = store::Store::OpenReadOnly(run);
  Result<std::string> d = store::CanonicalDump(s.db(), true);
  EXPECT_TRUE(d.has_value());
  return d ? *d : "";
}

std::int64_t Count(store::Store& s, const std::string& sql) {
  Result<std::int64_t> n = s.db().QueryInt(sql);
  EXPECT_TRUE(n.has_value()) << sql;
  return n ? *n : -1;
}

// the names of every picture the run's database references
std::vector<std::string> PictureNames(store::Store& s) {
  Result<std::string> all = s.db().QueryText("SELECT group_concat(sha256, ' ') FROM images");
  EXPECT_TRUE(all.has_value());
  std::vector<std::string> names;
  std::istringstream in(all ? *all : "");
  for (std::string sha; in >> sha;) names.push_back(sha);
  return names;
}

RunConfig Config(const std::string& set) {
  RunConfig c;
  c.scenario_set = set;
  c.seed = 11;
  c.loop.corrections = Corrections::kFull;
  return c;
}

TEST(EpisodeRunnerTest, SyntheticRunEndToEnd) {
  const fs::path set = SmallSet("e2e");
  const fs::path out = Scratch("e2e_run") / "run";
  const std::vector<Scenario> scenarios = LoadScenarios(set);
  env::KinematicEnvironmentFactory env;
  auto models = Models();
  std::vector<AttemptLine> lines;
  const RunSummary summary = RunScenarios(scenarios, Config("smallset"), env, *models, out, false,
                                          [&](const AttemptLine& l) { lines.push_back(l); });
  ASSERT_EQ(summary.episodes.size(), 6u);
  int steps = 0, attempts = 0, calls = 0;
  for (const EpisodeResult& e : summary.episodes) {
    EXPECT_NE(e.outcome, store::Outcome::kInfraError) << e.error;
    steps += e.steps;
    attempts += e.attempts;
    calls += e.model_calls;
  }
  EXPECT_EQ(steps, 3 * 5 + 2 + 1 + 1);
  EXPECT_EQ(attempts, static_cast<int>(lines.size()));

  store::Store s = store::Store::OpenReadOnly(out);
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'complete'"), 6);
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM steps"), steps);
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM attempts"), attempts);
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM model_calls"), calls);
  // full corrections: every attempt calls the selection model (adversarial cases excepted),
  // and every attempt that passed the internal check was verified by the external model
  EXPECT_EQ(Count(s,
                  "SELECT COUNT(*) FROM attempts a WHERE a.episode_key NOT LIKE "
                  "'%adversarial%' AND NOT EXISTS (SELECT 1 FROM model_calls m WHERE "
                  "m.episode_key = a.episode_key AND m.step_index = a.step_index AND "
                  "m.attempt_index = a.attempt_index AND m.role = 'selection')"),
            0);
  EXPECT_EQ(Count(s,
                  "SELECT COUNT(*) FROM attempts WHERE internal_verdict = 'accept' AND "
                  "external_verdict NOT IN ('yes', 'no')"),
            0);
  // every image row has its file
  Result<store::Statement> st = s.db().Prepare("SELECT sha256 FROM images");
  ASSERT_TRUE(st.has_value());
  int images = 0;
  while (st->Step().value_or(false)) {
    ++images;
    EXPECT_TRUE(fs::exists(s.ImagePath(st->Text(0))));
  }
  EXPECT_GT(images, 0);
  // the configuration is labelled synthetic, the provenance holds every loop option
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM configs WHERE synthetic = 1"), 1);
  const std::vector<store::RunRecord> runs = s.Runs();
  ASSERT_EQ(runs.size(), 1u);
  const nlohmann::json prov = nlohmann::json::parse(runs[0].provenance_json);
  EXPECT_EQ(prov.at("loop_options").at("before_image"), "replace");
  EXPECT_EQ(prov.at("environment"), "kinematic");
  EXPECT_TRUE(prov.at("prompt_template_hashes").contains("selection_fixation"));
  // steps are 1-based and the reasoning context of each step is stored
  EXPECT_EQ(Count(s, "SELECT MIN(step_index) FROM steps"), 1);
  EXPECT_EQ(Count(s,
                  "SELECT COUNT(*) FROM steps WHERE outcome != 'NotReached' AND "
                  "context_json NOT LIKE '[{\"kind\":\"instruction\"%'"),
            0);
}

TEST(EpisodeRunnerTest, CassetteReplayReproducesTheRows) {
  const fs::path set = SmallSet("cassette");
  const fs::path root = Scratch("cassette_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set);
  env::KinematicEnvironmentFactory env;
  vlm::ClientOptions record;
  record.cassette = root / "calls.cassette.jsonl";
  record.record_mode = vlm::RecordMode::kAll;
  {
    auto models = Models(record);
    RunScenarios(scenarios, Config("smallset"), env, *models, root / "recorded", false);
  }
  vlm::ClientOptions replay = record;
  replay.record_mode = vlm::RecordMode::kNone;
  {
    auto models = Models(replay);
    RunScenarios(scenarios, Config("smallset"), env, *models, root / "replayed", false);
  }
  const std::string a = Dump(root / "recorded");
  const std::string b = Dump(root / "replayed");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

// a model factory whose selection model dies after `budget` calls, like a killed process
class DyingFactory : public ModelFactory {
 public:
  DyingFactory(ModelFactory& inner, int budget) : inner_(inner), budget_(budget) {}
  EpisodeModels Make(const EpisodeModelContext& c) override {
    EpisodeModels m = inner_.Make(c);
    m.selector = std::make_unique<Dying>(std::move(m.selector), &budget_);
    return m;
  }
  std::string Name() const override { return inner_.Name(); }
  bool Synthetic() const override { return inner_.Synthetic(); }
  std::map<std::string, std::string> PromptHashes() const override { return inner_.PromptHashes(); }
  nlohmann::json Describe() const override { return inner_.Describe(); }

 private:
  struct Dying : Selector {
    Dying(std::unique_ptr<Selector> s, int* budget) : inner(std::move(s)), left(budget) {}
    Result<Selection> Select(const SelectionRequest& r) override {
      if ((*left)-- <= 0) throw std::runtime_error("killed");
      return inner->Select(r);
    }
    std::unique_ptr<Selector> inner;
    int* left;
  };
  ModelFactory& inner_;
  int budget_;
};

TEST(EpisodeRunnerTest, ResumeAfterAnInterruptionEqualsAnUninterruptedRun) {
  const fs::path set = SmallSet("resume");
  const fs::path root = Scratch("resume_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set);
  env::KinematicEnvironmentFactory env;
  {
    auto models = Models();
    RunScenarios(scenarios, Config("smallset"), env, *models, root / "whole", false);
  }
  {
    auto models = Models();
    DyingFactory dying(*models, 9);  // dies inside the second episode
    EXPECT_THROW(RunScenarios(scenarios, Config("smallset"), env, dying, root / "cut", false),
                 std::runtime_error);
  }
  {
    store::Store s = store::Store::OpenReadOnly(root / "cut");
    EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'running'"), 1);
  }
  auto models = Models();
  const RunSummary resumed =
      RunScenarios(scenarios, Config("smallset"), env, *models, root / "cut", true);
  EXPECT_EQ(resumed.discarded + resumed.continued, 1);
  EXPECT_GE(resumed.skipped, 1);
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
  // resuming a complete run plays nothing and changes nothing
  const RunSummary again =
      RunScenarios(scenarios, Config("smallset"), env, *models, root / "cut", true);
  EXPECT_EQ(again.skipped, 6);
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
}

TEST(EpisodeRunnerTest, CreatingOverAnExistingRunIsRefused) {
  const fs::path set = SmallSet("exists");
  const fs::path out = Scratch("exists_run") / "run";
  const std::vector<Scenario> scenarios = LoadScenarios(set / "tools_01.json");
  env::KinematicEnvironmentFactory env;
  auto models = Models();
  RunScenarios(scenarios, Config("smallset"), env, *models, out, false);
  EXPECT_THROW(RunScenarios(scenarios, Config("smallset"), env, *models, out, false), InputError);
  // resuming under another configuration is refused too
  RunConfig other = Config("smallset");
  other.loop.corrections = Corrections::kNone;
  EXPECT_THROW(RunScenarios(scenarios, other, env, *models, out, true), InputError);
}

// the CLI killed with SIGKILL in the middle of an episode, then resumed
int Shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(EpisodeRunnerTest, SigkillMidEpisodeThenResumeEqualsAnUninterruptedRun) {
  const fs::path set = SmallSet("sigkill");
  const fs::path root = Scratch("sigkill_runs");
  const std::string bin = std::string(RB_BINARY_DIR) + "/replanbench";
  const std::string args =
      " run --scenario " + set.string() +
      " --vlm synthetic:o4-mini --env kinematic --corrections full --seed 5 --out ";
  ASSERT_EQ(Shell(bin + args + (root / "whole").string() + " --quiet > /dev/null"), 0);

  // start the same run and kill it in the middle of an episode
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    dup2(pipe_fds[1], STDOUT_FILENO);
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    const std::string out = (root / "cut").string();
    execl(bin.c_str(), bin.c_str(), "run", "--scenario", set.c_str(), "--vlm", "synthetic:o4-mini",
          "--env", "kinematic", "--corrections", "full", "--seed", "5", "--out", out.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(pipe_fds[1]);
  FILE* in = fdopen(pipe_fds[0], "r");
  char line[4096];
  bool killed = false;
  while (std::fgets(line, sizeof line, in)) {
    // the first Table 3 trial is under way once its second step starts (or the next trial
    // begins, when the first ended early)
    const std::string text(line);
    if (text.find("table3_trial_01 s2") != std::string::npos ||
        text.find("table3_trial_02 s") != std::string::npos) {
      kill(pid, SIGKILL);
      killed = true;
      break;
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  std::fclose(in);
  ASSERT_TRUE(killed);
  ASSERT_TRUE(WIFSIGNALED(status));
  {
    store::Store s = store::Store::OpenReadOnly(root / "cut");
    EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'running'"), 1);
    EXPECT_GE(Count(s, "SELECT COUNT(*) FROM steps"), 1 + 1 + 2 + 1);
  }
  ASSERT_EQ(Shell(bin + args + (root / "cut").string() + " --resume --quiet > /dev/null"), 0);
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
  {
    store::Store s = store::Store::OpenReadOnly(root / "cut");
    EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'complete'"), 6);
  }
}

// counts the model calls of the episodes it makes; optionally dies ("killed") when step
// `die_at` (0-based) asks for its first selection, or fails that step's selection with a
// transport error (a server that is down)
class CountingFactory : public ModelFactory {
 public:
  enum class Fault { kNone, kDie, kTransport };
  CountingFactory(ModelFactory& inner, Fault fault = Fault::kNone, int at = -1)
      : inner_(inner), fault_(fault), at_(at) {}
  EpisodeModels Make(const EpisodeModelContext& c) override {
    EpisodeModels m = inner_.Make(c);
    m.selector = std::make_unique<CountSelect>(std::move(m.selector), this);
    m.internal = std::make_unique<CountInternal>(std::move(m.internal), &calls);
    m.external = std::make_unique<CountExternal>(std::move(m.external), &calls);
    return m;
  }
  std::string Name() const override { return inner_.Name(); }
  bool Synthetic() const override { return inner_.Synthetic(); }
  std::map<std::string, std::string> PromptHashes() const override { return inner_.PromptHashes(); }
  nlohmann::json Describe() const override { return inner_.Describe(); }
  int calls = 0;

 private:
  struct CountSelect : Selector {
    CountSelect(std::unique_ptr<Selector> s, CountingFactory* f) : inner(std::move(s)), f(f) {}
    Result<Selection> Select(const SelectionRequest& r) override {
      if (r.step == f->at_ && f->fault_ == Fault::kDie) throw std::runtime_error("killed");
      if (r.step == f->at_ && f->fault_ == Fault::kTransport) {
        return MakeError(ErrorCode::kTransport,
                         "selection model call failed (transport): "
                         "connection refused");
      }
      ++f->calls;
      return inner->Select(r);
    }
    std::unique_ptr<Selector> inner;
    CountingFactory* f;
  };
  struct CountInternal : InternalChecker {
    CountInternal(std::unique_ptr<InternalChecker> c, int* n) : inner(std::move(c)), n(n) {}
    Result<Verdict> Check(const InternalRequest& r) override {
      ++*n;
      return inner->Check(r);
    }
    std::unique_ptr<InternalChecker> inner;
    int* n;
  };
  struct CountExternal : ExternalChecker {
    CountExternal(std::unique_ptr<ExternalChecker> c, int* n) : inner(std::move(c)), n(n) {}
    Result<Verdict> Check(const ExternalRequest& r) override {
      ++*n;
      return inner->Check(r);
    }
    std::unique_ptr<ExternalChecker> inner;
    int* n;
  };
  ModelFactory& inner_;
  Fault fault_;
  int at_;
};

// every step is played (no early end), so a cut after step 3 leaves steps 4 and 5 to play
RunConfig FiveSteps() {
  RunConfig c = Config("smallset");
  c.loop.after_failure = AfterFailure::kContinue;
  return c;
}

// the acceptance check of step-level resume: killed after step 3 of 5, the resumed run makes
// exactly the model calls of steps 4 and 5 and ends with the uninterrupted run's rows
TEST(EpisodeRunnerTest, KilledAfterStep3ResumesWithOnlyTheCallsOfSteps4And5) {
  const fs::path set = SmallSet("step_resume");
  const fs::path root = Scratch("step_resume_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set / "trial_01.json");
  ASSERT_EQ(scenarios[0].JudgedSteps(), 5);
  env::KinematicEnvironmentFactory env;
  {
    auto models = Models();
    RunScenarios(scenarios, FiveSteps(), env, *models, root / "whole", false);
  }
  {
    auto models = Models();
    CountingFactory dying(*models, CountingFactory::Fault::kDie, 3);
    EXPECT_THROW(RunScenarios(scenarios, FiveSteps(), env, dying, root / "cut", false),
                 std::runtime_error);
  }
  {
    store::Store s = store::Store::OpenReadOnly(root / "cut");
    EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM steps"), 3);
  }
  std::int64_t calls_4_5 = 0;
  {
    store::Store s = store::Store::OpenReadOnly(root / "whole");
    calls_4_5 = Count(s, "SELECT COUNT(*) FROM model_calls WHERE step_index >= 4");
  }
  auto models = Models();
  CountingFactory counting(*models);
  const RunSummary resumed =
      RunScenarios(scenarios, FiveSteps(), env, counting, root / "cut", true);
  EXPECT_EQ(resumed.continued, 1);
  EXPECT_EQ(resumed.discarded, 0);
  EXPECT_GT(calls_4_5, 0);
  EXPECT_EQ(counting.calls, calls_4_5);
  ASSERT_EQ(resumed.episodes.size(), 1u);
  EXPECT_EQ(resumed.episodes[0].model_calls, calls_4_5);
  EXPECT_EQ(resumed.episodes[0].resumed_steps, 3);
  std::printf(
      "step-level resume: killed after step 3 of 5; the resumed run made %d model "
      "call(s), the uninterrupted run's steps 4-5 hold %lld\n",
      counting.calls, static_cast<long long>(calls_4_5));
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
}

// a model server that is down, then comes back: the episode is not a result until it is played
// again, and the resume continues at the failed step
TEST(EpisodeRunnerTest, InfraErrorIsRetriedOnResumeFromTheFailedStep) {
  const fs::path set = SmallSet("infra_resume");
  const fs::path root = Scratch("infra_resume_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set / "trial_01.json");
  env::KinematicEnvironmentFactory env;
  {
    auto models = Models();
    RunScenarios(scenarios, FiveSteps(), env, *models, root / "whole", false);
  }
  {
    auto models = Models();
    CountingFactory down(*models, CountingFactory::Fault::kTransport, 1);
    const RunSummary s = RunScenarios(scenarios, FiveSteps(), env, down, root / "cut", false);
    ASSERT_EQ(s.episodes.size(), 1u);
    EXPECT_EQ(s.episodes[0].outcome, store::Outcome::kInfraError);
    EXPECT_NE(s.episodes[0].error.find("connection refused"), std::string::npos);
  }
  {
    store::Store s = store::Store::OpenReadOnly(root / "cut");
    EXPECT_EQ(*s.db().QueryText("SELECT status FROM episodes"), "failed");
    EXPECT_TRUE(s.CompletedEpisodeKeys()->empty());
  }
  std::int64_t calls_2_5 = 0;
  {
    store::Store s = store::Store::OpenReadOnly(root / "whole");
    calls_2_5 = Count(s, "SELECT COUNT(*) FROM model_calls WHERE step_index >= 2");
  }
  auto models = Models();
  CountingFactory back(*models);
  const RunSummary resumed = RunScenarios(scenarios, FiveSteps(), env, back, root / "cut", true);
  EXPECT_EQ(resumed.retried, 1);
  EXPECT_EQ(resumed.continued, 1);
  EXPECT_EQ(back.calls, calls_2_5);
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
}

// an unwritable images/ folder is a store failure: the episode ends as InfraError naming the
// folder and is not a result (status 'failed'); after the folder is fixed a resume plays it
// again and equals an uninterrupted run
TEST(EpisodeRunnerTest, UnwritableImagesEndTheEpisodeAsInfraErrorAndResumeReplaysIt) {
  const fs::path set = SmallSet("noimg");
  const fs::path root = Scratch("noimg_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set / "trial_01.json");
  env::KinematicEnvironmentFactory env;
  {
    auto models = Models();
    RunScenarios(scenarios, FiveSteps(), env, *models, root / "whole", false);
  }
  fs::create_directories(root / "cut");
  fs::create_directory_symlink("/proc/1", root / "cut" / "images");  // a folder nobody writes
  {
    auto models = Models();
    const RunSummary s = RunScenarios(scenarios, FiveSteps(), env, *models, root / "cut", false);
    ASSERT_EQ(s.episodes.size(), 1u);
    EXPECT_EQ(s.episodes[0].outcome, store::Outcome::kInfraError);
    EXPECT_EQ(s.episodes[0].error.rfind("results database: ", 0), 0u) << s.episodes[0].error;
    EXPECT_NE(s.episodes[0].error.find("images"), std::string::npos) << s.episodes[0].error;
  }
  {
    store::Store s = store::Store::OpenReadOnly(root / "cut");
    EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'complete'"), 0);
  }
  fs::remove(root / "cut" / "images");
  fs::create_directory(root / "cut" / "images");
  auto models = Models();
  RunScenarios(scenarios, FiveSteps(), env, *models, root / "cut", true);
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
  // every picture the database names is on disk: the steps kept from the failed session named
  // pictures whose writes had failed, and their replay put them again
  store::Store s = store::Store::OpenReadOnly(root / "cut");
  const std::vector<std::string> names = PictureNames(s);
  for (const std::string& sha : names) EXPECT_TRUE(fs::exists(s.ImagePath(sha))) << sha;
  EXPECT_GE(names.size(), 5u);
}

// the store writes pictures off the loop's thread: a run killed after a step's commit may lack
// that step's files; the resume replays the kept steps, and their pictures come back
TEST(EpisodeRunnerTest, PicturesAnInterruptedRunHadNotWrittenComeBackOnResume) {
  const fs::path set = SmallSet("heal");
  const fs::path root = Scratch("heal_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set / "trial_01.json");
  env::KinematicEnvironmentFactory env;
  {
    auto models = Models();
    RunScenarios(scenarios, FiveSteps(), env, *models, root / "whole", false);
    RunScenarios(scenarios, FiveSteps(), env, *models, root / "cut", false);
  }
  // as if killed before the episode's finish, with no picture written yet
  std::vector<std::string> names;
  {
    store::Store s = store::Store::Open(root / "cut");
    ASSERT_TRUE(
        s.db().Exec("UPDATE episodes SET status = 'running', outcome = NULL, "
                    "finished_utc = NULL, wall_s = NULL"));
    names = PictureNames(s);
  }
  ASSERT_GE(names.size(), 5u);
  fs::remove_all(root / "cut" / "images");
  auto models = Models();
  const RunSummary resumed = RunScenarios(scenarios, FiveSteps(), env, *models, root / "cut", true);
  EXPECT_EQ(resumed.discarded + resumed.continued, 1);
  EXPECT_EQ(Dump(root / "whole"), Dump(root / "cut"));
  store::Store s = store::Store::OpenReadOnly(root / "cut");
  for (const std::string& sha : names) EXPECT_TRUE(fs::exists(s.ImagePath(sha))) << sha;
}

// a scenario edited after it was played: the resume refuses naming the file; with
// --replay-changed exactly that episode is played again
TEST(EpisodeRunnerTest, EditedScenarioIsNoticedOnResume) {
  const fs::path set = SmallSet("edited");
  const fs::path out = Scratch("edited_run") / "run";
  env::KinematicEnvironmentFactory env;
  auto models = Models();
  const fs::path two[] = {set / "trial_01.json", set / "tools_01.json"};
  auto load = [&] {
    std::vector<Scenario> v;
    for (const fs::path& f : two) v.push_back(LoadScenario(f));
    return v;
  };
  RunScenarios(load(), Config("smallset"), env, *models, out, false);
  {
    std::ifstream in(two[0]);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const auto at = text.find("\"seed\": ");
    ASSERT_NE(at, std::string::npos);
    text.insert(at + 8, "9");  // another seed
    std::ofstream(two[0]) << text;
  }
  try {
    RunScenarios(load(), Config("smallset"), env, *models, out, true);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scenario:"), std::string::npos) << what;
    EXPECT_NE(what.find("trial_01.json (1 episode)"), std::string::npos) << what;
    EXPECT_EQ(what.find("tools_01"), std::string::npos) << what;
  }
  const RunSummary r = RunScenarios(load(), Config("smallset"), env, *models, out, true, {},
                                    /*replay_changed=*/true);
  EXPECT_EQ(r.replayed_changed, 1);
  EXPECT_EQ(r.skipped, 1);
}

// --- injected simulator and store failures: each ends its own episode as InfraError ---

// Where a FaultyEnvironment throws SimError.
enum class SimFault { kNone, kMake, kExecute, kCapture, kJudge, kForgeExecution };

// the kinematic environment, throwing SimError at one place (after `after` calls there); it
// passes the prompt and oracle facts through and forges through the inner forger
class FaultyEnvironment : public Environment, public Forger {
 public:
  FaultyEnvironment(std::unique_ptr<Environment> inner, SimFault fault, int after)
      : inner_(std::move(inner)), fault_(fault), left_(after) {}

  const PromptFacts* prompt_facts() const override { return inner_->prompt_facts(); }
  const OracleFacts* oracle_facts() const override { return inner_->oracle_facts(); }
  Forger* forger() override { return this; }

  const std::vector<Candidate>& Candidates() const override { return inner_->Candidates(); }
  Funnel CandidateFunnel() const override { return inner_->CandidateFunnel(); }
  void BeginStep(int step, const ScenarioStep& e) override { inner_->BeginStep(step, e); }
  JudgeResult JudgeSelection(const Selection& s) const override {
    return inner_->JudgeSelection(s);
  }
  TransitionJudgement JudgeTransition(int from, int to) const override {
    Hit(SimFault::kJudge);
    return inner_->JudgeTransition(from, to);
  }
  int StepStartFrame() const override { return inner_->StepStartFrame(); }
  int LastFrame() const override { return inner_->LastFrame(); }
  Selection ForgeSelection(ForgedInput inject) override {
    return inner_->forger()->ForgeSelection(inject);
  }
  ExecutionResult ForgeExecution(ForgedInput inject) override {
    Hit(SimFault::kForgeExecution);
    return inner_->forger()->ForgeExecution(inject);
  }
  ExecutionResult Execute(const ExecuteRequest& request) override {
    Hit(SimFault::kExecute);
    return inner_->Execute(request);
  }
  Frame Capture(int index, const std::string& label) override {
    Hit(SimFault::kCapture);
    return inner_->Capture(index, label);
  }

 private:
  void Hit(SimFault where) const {
    if (where == fault_ && left_-- <= 0) {
      throw SimError(std::string("injected simulator failure (") + Name(where) + ")");
    }
  }
  static const char* Name(SimFault f) {
    switch (f) {
      case SimFault::kMake:
        return "make";
      case SimFault::kExecute:
        return "execute";
      case SimFault::kCapture:
        return "capture";
      case SimFault::kJudge:
        return "judge";
      case SimFault::kForgeExecution:
        return "forge execution";
      case SimFault::kNone:
        break;
    }
    return "none";
  }
  std::unique_ptr<Environment> inner_;
  SimFault fault_;
  mutable int left_;
};

// the kinematic factory, with a fault per scenario id
class FaultyEnvironmentFactory : public EnvironmentFactory {
 public:
  void Inject(const std::string& scenario_id, SimFault fault, int after = 0) {
    faults_[scenario_id] = {fault, after};
  }
  std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                    const ImageOptions& images) const override {
    auto it = faults_.find(scenario.id);
    const auto [fault, after] = it == faults_.end() ? std::pair{SimFault::kNone, 0} : it->second;
    if (fault == SimFault::kMake) {
      throw SimError("grasp funnel: the planner hit its wall-clock safety net (injected)");
    }
    return std::make_unique<FaultyEnvironment>(inner_.Make(scenario, seed, images), fault, after);
  }
  std::string Backend() const override { return inner_.Backend(); }

 private:
  env::KinematicEnvironmentFactory inner_;
  std::map<std::string, std::pair<SimFault, int>> faults_;
};

const EpisodeResult& ResultOf(const RunSummary& s, const std::string& scenario_id) {
  for (const EpisodeResult& e : s.episodes) {
    if (e.scenario_id == scenario_id) return e;
  }
  throw std::runtime_error("no episode of " + scenario_id);
}

TEST(EpisodeRunnerTest, InjectedSimulatorFailuresEndOnlyTheirOwnEpisode) {
  const fs::path set = SmallSet("simfault");
  const fs::path root = Scratch("simfault_runs");
  const std::vector<Scenario> scenarios = LoadScenarios(set);
  env::KinematicEnvironmentFactory clean_env;
  FaultyEnvironmentFactory env;
  env.Inject("table3_trial_02", SimFault::kMake);
  env.Inject("table3_trial_11", SimFault::kExecute, 1);  // the second execution
  env.Inject("table1_tools_01", SimFault::kJudge);
  env.Inject("adversarial_external_05", SimFault::kForgeExecution);
  env.Inject("adversarial_internal_01", SimFault::kCapture);
  RunSummary clean, faulty;
  {
    auto models = Models();
    clean = RunScenarios(scenarios, Config("smallset"), clean_env, *models, root / "clean", false);
  }
  {
    auto models = Models();
    faulty = RunScenarios(scenarios, Config("smallset"), env, *models, root / "faulty", false);
  }
  ASSERT_EQ(faulty.episodes.size(), 6u);
  const std::map<std::string, std::string> expected = {
      {"table3_trial_02", "simulator: grasp funnel: the planner hit its wall-clock safety net"},
      {"table3_trial_11", "simulator: injected simulator failure (execute)"},
      {"table1_tools_01", "simulator: injected simulator failure (judge)"},
      {"adversarial_external_05", "simulator: injected simulator failure (forge execution)"},
      {"adversarial_internal_01", "simulator: injected simulator failure (capture)"}};
  for (const auto& [id, text] : expected) {
    const EpisodeResult& r = ResultOf(faulty, id);
    EXPECT_EQ(r.outcome, store::Outcome::kInfraError) << id;
    EXPECT_EQ(r.error.rfind(text, 0), 0u) << id << ": " << r.error;
  }
  // the episode without a fault played as in the clean run
  const EpisodeResult& ok = ResultOf(faulty, "table3_trial_01");
  EXPECT_EQ(ok.outcome, ResultOf(clean, "table3_trial_01").outcome);
  EXPECT_EQ(ok.steps_success, ResultOf(clean, "table3_trial_01").steps_success);
  EXPECT_NE(ok.outcome, store::Outcome::kInfraError);

  // every episode is finished in the database, the failed ones with their error (status
  // 'failed': not a result, a resume plays them again)
  store::Store s = store::Store::OpenReadOnly(root / "faulty");
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'complete'"), 1);
  EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM episodes WHERE status = 'failed'"), 5);
  EXPECT_EQ(Count(s,
                  "SELECT COUNT(*) FROM episodes WHERE outcome = 'InfraError' AND error LIKE "
                  "'simulator: %'"),
            5);
  // the world that could not be made: every step recorded as InfraError with the error
  EXPECT_EQ(Count(s,
                  "SELECT COUNT(*) FROM steps WHERE episode_key LIKE '%table3_trial_02%' AND "
                  "outcome = 'InfraError' AND error LIKE 'simulator: grasp funnel%'"),
            5);
  // the interrupted episode kept only the steps it finished before the failure
  EXPECT_LT(Count(s, "SELECT COUNT(*) FROM steps WHERE episode_key LIKE '%table3_trial_11%'"), 5);
}

TEST(EpisodeRunnerTest, InjectedStoreFailuresEndOnlyTheirOwnEpisode) {
  const fs::path set = SmallSet("storefault");
  const fs::path out = Scratch("storefault_run") / "run";
  const std::vector<Scenario> scenarios = LoadScenarios(set);
  env::KinematicEnvironmentFactory env;
  auto models = Models();
  const RunConfig config = Config("smallset");
  store::Store db = store::Store::Create(out, MakeRunRecord(config, *models, env));
  // injected through the database itself: a step write of trial_02 and the finishing write of
  // tools_01 fail as a full disk would (a test-only write through db())
  ASSERT_TRUE(db.db().Exec(
      "CREATE TRIGGER fail_steps BEFORE INSERT ON steps WHEN NEW.episode_key LIKE "
      "'%table3_trial_02%' AND NEW.step_index = 2 BEGIN SELECT RAISE(ABORT, 'injected write "
      "failure'); END;"));
  ASSERT_TRUE(db.db().Exec(
      "CREATE TRIGGER fail_finish BEFORE UPDATE ON episodes WHEN NEW.episode_key LIKE "
      "'%table1_tools_01%' BEGIN SELECT RAISE(ABORT, 'injected finish failure'); END;"));
  EpisodeRunner runner(config, env, *models, &db);
  std::map<std::string, EpisodeResult> results;
  for (const Scenario& sc : scenarios) results[sc.id] = runner.Run(sc);
  // a second episode under an existing key: the store refuses it, the first stays as it was
  const EpisodeResult again = runner.Run(scenarios.front());

  const EpisodeResult& step_failed = results.at("table3_trial_02");
  EXPECT_EQ(step_failed.outcome, store::Outcome::kInfraError);
  EXPECT_NE(step_failed.error.find("results database: "), std::string::npos) << step_failed.error;
  EXPECT_NE(step_failed.error.find("injected write failure"), std::string::npos);
  const EpisodeResult& finish_failed = results.at("table1_tools_01");
  EXPECT_EQ(finish_failed.outcome, store::Outcome::kInfraError);
  EXPECT_NE(finish_failed.error.find("injected finish failure"), std::string::npos);
  EXPECT_EQ(again.outcome, store::Outcome::kInfraError);
  EXPECT_EQ(again.error.rfind("results database: ", 0), 0u) << again.error;
  for (const char* id : {"table3_trial_01", "table3_trial_11", "adversarial_internal_01",
                         "adversarial_external_05"}) {
    EXPECT_NE(results.at(id).outcome, store::Outcome::kInfraError) << id;
  }

  // trial_02 failed with its first step only; tools_01 was left running (resume replays it);
  // the refused duplicate changed nothing
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM episodes WHERE status = 'complete'"), 4);
  EXPECT_EQ(Count(db,
                  "SELECT COUNT(*) FROM episodes WHERE episode_key LIKE '%table3_trial_02%' AND "
                  "status = 'failed'"),
            1);
  EXPECT_EQ(Count(db,
                  "SELECT COUNT(*) FROM episodes WHERE episode_key LIKE '%table1_tools_01%' AND "
                  "status = 'running'"),
            1);
  EXPECT_EQ(Count(db,
                  "SELECT COUNT(*) FROM episodes WHERE episode_key LIKE '%table3_trial_02%' AND "
                  "outcome = 'InfraError' AND error LIKE 'results database: %'"),
            1);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM steps WHERE episode_key LIKE '%table3_trial_02%'"), 1);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM episodes WHERE scenario_id = '" + scenarios.front().id +
                          "' AND outcome != 'InfraError'"),
            1);
}

// --- a world with only what Algorithm 1 needs, and models that need nothing more ---

// the kinematic environment without prompt facts, oracle facts or forged inputs
class CoreOnlyEnvironment : public FaultyEnvironment {
 public:
  explicit CoreOnlyEnvironment(std::unique_ptr<Environment> inner)
      : FaultyEnvironment(std::move(inner), SimFault::kNone, 0) {}
  const PromptFacts* prompt_facts() const override { return nullptr; }
  const OracleFacts* oracle_facts() const override { return nullptr; }
  Forger* forger() override { return nullptr; }
};

class CoreOnlyFactory : public EnvironmentFactory {
 public:
  std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                    const ImageOptions& images) const override {
    return std::make_unique<CoreOnlyEnvironment>(inner_.Make(scenario, seed, images));
  }
  std::string Backend() const override { return "core-only"; }

 private:
  env::KinematicEnvironmentFactory inner_;
};

// models that read no fact of the environment: the first candidates of O, every check YES
class BlindModels : public ModelFactory {
 public:
  EpisodeModels Make(const EpisodeModelContext&) override {
    EpisodeModels m;
    m.selector = std::make_unique<First>();
    m.internal = std::make_unique<Yes>();
    m.external = std::make_unique<Yes>();
    return m;
  }
  std::string Name() const override { return "blind"; }
  bool Synthetic() const override { return true; }
  std::map<std::string, std::string> PromptHashes() const override { return {}; }
  nlohmann::json Describe() const override { return nlohmann::json::object(); }

 private:
  struct First : Selector {
    Result<Selection> Select(const SelectionRequest& r) override {
      Selection s;
      const std::size_t n = r.task == TaskKind::kFixation ? 3 : 1;
      for (std::size_t i = 0; i < n && i < r.candidates->size(); ++i) {
        s.ids.push_back((*r.candidates)[i].id);
      }
      return s;
    }
  };
  struct Yes : InternalChecker, ExternalChecker {
    Result<Verdict> Check(const InternalRequest&) override {
      return Verdict{true, "", "YES", true};
    }
    Result<Verdict> Check(const ExternalRequest&) override {
      return Verdict{true, "", "YES", true};
    }
  };
};

TEST(EpisodeRunnerTest, AWorldWithOnlyTheCoreCapabilitiesPlaysWithModelsThatNeedNoMore) {
  const fs::path set = SmallSet("core_only");
  const fs::path root = Scratch("core_only_runs");
  CoreOnlyFactory env;
  BlindModels blind;
  const std::vector<Scenario> fixation = LoadScenarios(set / "trial_01.json");
  const RunSummary played =
      RunScenarios(fixation, Config("smallset"), env, blind, root / "blind", false);
  ASSERT_EQ(played.episodes.size(), 1u);
  EXPECT_NE(played.episodes[0].outcome, store::Outcome::kInfraError) << played.episodes[0].error;
  EXPECT_EQ(played.episodes[0].steps, 5);
  // the VLM models need the prompt facts; an adversarial check needs forged inputs
  auto models = Models();
  EXPECT_THROW(RunScenarios(fixation, Config("smallset"), env, *models, root / "vlm", false),
               InputError);
  EXPECT_THROW(RunScenarios(LoadScenarios(set / "internal_01.json"), Config("smallset"), env, blind,
                            root / "adversarial", false),
               InputError);
}

}  // namespace
}  // namespace replanbench::loop
