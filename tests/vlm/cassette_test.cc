// Record -> replay, none-mode misses, transient responses, serving a cassette over HTTP, and no
// secret in any written file.
#include "replanbench/vlm/cassette.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/rng.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/loopback_server.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kKeyEnv = "RB_VLM_CASSETTE_TEST_KEY";

std::string ChatBody(const std::string& content) {
  return json{{"id", "c"},
              {"object", "chat.completion"},
              {"created", 1},
              {"model", "m-1"},
              {"system_fingerprint", "fp_1"},
              {"choices",
               {{{"index", 0},
                 {"logprobs", nullptr},
                 {"message", {{"role", "assistant"}, {"content", content}, {"refusal", nullptr}}},
                 {"finish_reason", "stop"}}}},
              {"usage", {{"prompt_tokens", 10}, {"completion_tokens", 5}, {"total_tokens", 15}}}}
      .dump();
}

class CassetteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // a fresh secret per run, so a leak cannot hide behind a stale file
    Rng rng(static_cast<std::uint64_t>(
        std::hash<std::string>{}(::testing::UnitTest::GetInstance()->current_test_info()->name())));
    secret_ = "sk-SECRET-" + std::to_string(rng.NextU64());
    setenv(kKeyEnv, secret_.c_str(), 1);
    dir_ = fs::path(RB_BINARY_DIR) / "vlm_cassette_test" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }

  VlmConfig Config(const std::string& base_url) {
    VlmConfig c;
    c.name = "rec";
    c.source = "cassette_test";
    c.provider = Provider::kOpenAi;
    c.base_url = base_url;
    c.model = "m-1";
    c.api_key_env = kKeyEnv;
    c.timeout_s = 0.5;
    c.connect_timeout_s = 0.5;
    c.max_retries = 0;
    return c;
  }

  static Request Fixation(const std::string& instruction) {
    static const PromptSet prompts = PromptSet::Load();
    PromptInputs in = testing::FixationInputs();
    in.instruction = instruction;
    return prompts.Render("selection_fixation", Role::kSelectFixation, in);
  }

  // a server that answers ids (n, n+1, n+2) with n counting up per request
  std::unique_ptr<LoopbackServer> CountingServer() {
    auto n = std::make_shared<std::atomic<int>>(0);
    return std::make_unique<LoopbackServer>([n](const LoopbackServer::HttpRequest&) {
      const int i = (*n)++;
      LoopbackServer::HttpReply r;
      r.body = ChatBody(json{{"new_grasp_1", i},
                             {"new_grasp_2", i + 1},
                             {"new_grasp_3", i + 2},
                             {"reason", "call " + std::to_string(i)}}
                            .dump());
      return r;
    });
  }

  static std::string Slurp(const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  void ExpectNoSecretUnder(const fs::path& root) {
    int files = 0;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      if (!e.is_regular_file()) continue;
      ++files;
      EXPECT_EQ(Slurp(e.path()).find(secret_), std::string::npos) << e.path();
      EXPECT_EQ(Slurp(e.path()).find("Bearer"), std::string::npos) << e.path();
    }
    EXPECT_GT(files, 0);
  }

  std::string secret_;
  fs::path dir_;
};

TEST_F(CassetteTest, RecordThenReplayGivesIdenticalAnswers) {
  const fs::path cassette = dir_ / "fixation.jsonl";
  std::vector<Response> recorded;
  {
    auto server = CountingServer();
    ClientOptions o;
    o.cassette = cassette;
    o.record_mode = RecordMode::kOnce;
    o.dump_requests_dir = dir_ / "dumps";
    auto client = MakeClient(Config(server->base_url()), o);
    // two identical requests get different answers; they must replay in that order
    for (const char* text : {"Move to the left", "Move to the left", "Raise it a bit"}) {
      recorded.push_back(client->Call(Fixation(text)));
      ASSERT_TRUE(recorded.back().ok()) << recorded.back().error;
    }
    EXPECT_EQ(server->received()[0].headers.at("authorization"), "Bearer " + secret_);
  }
  EXPECT_NE(recorded[0].answer.ids, recorded[1].answer.ids);
  // replay: no server at all, no key needed
  unsetenv(kKeyEnv);
  ClientOptions o;
  o.cassette = cassette;
  o.record_mode = RecordMode::kNone;
  auto replay = MakeClient(Config("http://127.0.0.1:9/v1"), o);
  int i = 0;
  for (const char* text : {"Move to the left", "Move to the left", "Raise it a bit"}) {
    const Response r = replay->Call(Fixation(text));
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_TRUE(r.replayed);
    EXPECT_EQ(r.answer.ids, recorded[i].answer.ids);
    EXPECT_EQ(r.answer.reason, recorded[i].answer.reason);
    EXPECT_EQ(r.raw_text, recorded[i].raw_text);
    EXPECT_EQ(r.model, "m-1");
    EXPECT_EQ(r.system_fingerprint, "fp_1");
    EXPECT_EQ(r.cassette_key, recorded[i].cassette_key);
    ++i;
  }
  // a fourth identical request has no recording left
  EXPECT_THROW(replay->Call(Fixation("Move to the left")), InputError);
  ExpectNoSecretUnder(dir_);
  // the cassette records the template hash with every call
  const Cassette c = Cassette::Load(cassette);
  ASSERT_EQ(c.entries().size(), 3u);
  EXPECT_EQ(c.entries()[0].template_name, "selection_fixation");
  EXPECT_EQ(c.entries()[0].template_hash.size(), 64u);
}

TEST_F(CassetteTest, NoneModeMissNamesTheNearestRequestAndDiff) {
  const fs::path cassette = dir_ / "c.jsonl";
  {
    auto server = CountingServer();
    ClientOptions o;
    o.cassette = cassette;
    o.record_mode = RecordMode::kOnce;
    MakeClient(Config(server->base_url()), o)->Call(Fixation("Move to the left"));
    MakeClient(Config(server->base_url()), o);  // once + existing file = replay only
  }
  ClientOptions o;
  o.cassette = cassette;
  o.record_mode = RecordMode::kNone;
  auto replay = MakeClient(Config("http://127.0.0.1:9/v1"), o);
  try {
    replay->Call(Fixation("Move to the right"));
    FAIL() << "expected a cassette miss";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("c.jsonl"), std::string::npos) << m;
    EXPECT_NE(m.find("nearest recorded request"), std::string::npos) << m;
    EXPECT_NE(m.find("- $.body.messages[1].content[0].text"), std::string::npos) << m;
    EXPECT_NE(m.find("Move to the left"), std::string::npos) << m;
    EXPECT_NE(m.find("Move to the right"), std::string::npos) << m;
  }
  // none mode with no cassette file at all is an error at creation
  ClientOptions missing = o;
  missing.cassette = dir_ / "absent.jsonl";
  EXPECT_THROW(MakeClient(Config("http://127.0.0.1:9/v1"), missing), InputError);
}

TEST_F(CassetteTest, TransientFailuresAreNeverRecorded) {
  const fs::path cassette = dir_ / "t.jsonl";
  auto n = std::make_shared<std::atomic<int>>(0);
  LoopbackServer server([n](const LoopbackServer::HttpRequest&) {
    LoopbackServer::HttpReply r;
    const int i = (*n)++;
    r.status = i == 0 ? 429 : (i == 1 ? 503 : 200);
    r.body = i < 2 ? R"({"error": {"message": "slow down", "type": "requests"}})"
                   : ChatBody(R"({"new_grasp_1": 9, "new_grasp_2": 10, "new_grasp_3": 11,
                                  "reason": "ok"})");
    return r;
  });
  ClientOptions o;
  o.cassette = cassette;
  o.record_mode = RecordMode::kNewEpisodes;
  auto client = MakeClient(Config(server.base_url()), o);  // max_retries 0
  EXPECT_EQ(client->Call(Fixation("left")).outcome, Outcome::kHttpError);
  EXPECT_EQ(client->Call(Fixation("left")).outcome, Outcome::kHttpError);
  EXPECT_TRUE(client->Call(Fixation("left")).ok());
  const Cassette c = Cassette::Load(cassette);
  ASSERT_EQ(c.entries().size(), 1u);
  EXPECT_EQ(c.entries()[0].response.status, 200);
}

// an answer is a 2xx body in the provider's response shape: a 200 with an HTML page or a JSON
// object that is no response, and a non-transient 4xx, are not recorded either, so a later run
// asks the server again instead of replaying the failure
TEST_F(CassetteTest, OnlyAnswersAreRecorded) {
  const fs::path cassette = dir_ / "a.jsonl";
  auto n = std::make_shared<std::atomic<int>>(0);
  LoopbackServer server([n](const LoopbackServer::HttpRequest&) {
    LoopbackServer::HttpReply r;
    const int i = (*n)++;
    r.status = i == 2 ? 400 : 200;
    r.body = i == 0   ? "<html>502 Bad Gateway</html>"
             : i == 1 ? R"({"unexpected": true})"
             : i == 2 ? R"({"error": {"message": "bad request", "type": "invalid_request_error"}})"
                      : ChatBody(R"({"new_grasp_1": 9, "new_grasp_2": 10, "new_grasp_3": 11,
                                    "reason": "ok"})");
    return r;
  });
  for (RecordMode mode : {RecordMode::kOnce, RecordMode::kNewEpisodes}) {
    fs::remove(cassette);
    *n = 0;
    ClientOptions o;
    o.cassette = cassette;
    o.record_mode = mode;
    for (int i = 0; i < 3; ++i) {
      // each call a fresh client, as a resumed run makes
      EXPECT_EQ(MakeClient(Config(server.base_url()), o)->Call(Fixation("left")).outcome,
                Outcome::kHttpError)
          << i;
      EXPECT_FALSE(fs::exists(cassette)) << i;
    }
    const Response ok = MakeClient(Config(server.base_url()), o)->Call(Fixation("left"));
    EXPECT_TRUE(ok.ok());
    EXPECT_FALSE(ok.replayed);
    ASSERT_EQ(Cassette::Load(cassette).entries().size(), 1u);
  }
}

// the key is the hash of the recorded request: an entry edited so that they differ is refused
// when it is replayed, naming its line and both hashes; unknown keys are refused on loading
TEST_F(CassetteTest, EntriesAreCheckedAgainstTheirRequest) {
  const fs::path cassette = dir_ / "h.jsonl";
  auto server = CountingServer();
  ClientOptions o;
  o.cassette = cassette;
  o.record_mode = RecordMode::kOnce;
  MakeClient(Config(server->base_url()), o)->Call(Fixation("left"));
  std::vector<std::string> lines;
  {
    std::ifstream in(cassette);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 2u);
  const json entry = json::parse(lines[1]);
  const std::string key = entry["key"];
  auto write = [&](const json& e) {
    std::ofstream(cassette) << lines[0] << "\n" << e.dump() << "\n";
  };
  json tampered = entry;
  tampered["request"]["body"]["model"] = "another-model";
  write(tampered);
  Cassette c = Cassette::Load(cassette);
  try {
    c.Next(key);
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("h.jsonl:2: the entry for key " + key), std::string::npos) << what;
    EXPECT_NE(what.find("whose hash is " + Sha256Hex(tampered["request"].dump())),
              std::string::npos)
        << what;
  }
  for (const char* where : {"", "response"}) {
    json extra = entry;
    (*where ? extra[where] : extra)["note"] = "hand-edited";
    write(extra);
    try {
      Cassette::Load(cassette);
      FAIL() << where;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("h.jsonl:2: expected only the keys"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("found \"note\""), std::string::npos) << e.what();
    }
  }
  write(entry);
  Cassette good = Cassette::Load(cassette);
  ASSERT_NE(good.Next(key), nullptr);
  EXPECT_EQ(good.entries()[0].line, 2u);
}

TEST_F(CassetteTest, NewEpisodesReplaysKnownAndRecordsNew) {
  const fs::path cassette = dir_ / "n.jsonl";
  auto server = CountingServer();
  ClientOptions o;
  o.cassette = cassette;
  o.record_mode = RecordMode::kNewEpisodes;
  const Response a = MakeClient(Config(server->base_url()), o)->Call(Fixation("left"));
  auto second = MakeClient(Config(server->base_url()), o);
  const Response a2 = second->Call(Fixation("left"));
  EXPECT_TRUE(a2.replayed);
  EXPECT_EQ(a2.answer.ids, a.answer.ids);
  const Response b = second->Call(Fixation("up"));
  EXPECT_FALSE(b.replayed);
  EXPECT_EQ(server->received().size(), 2u);
  EXPECT_EQ(Cassette::Load(cassette).entries().size(), 2u);
  // all: re-records even known requests
  o.record_mode = RecordMode::kAll;
  const Response a3 = MakeClient(Config(server->base_url()), o)->Call(Fixation("left"));
  EXPECT_FALSE(a3.replayed);
  EXPECT_EQ(server->received().size(), 3u);
}

TEST_F(CassetteTest, ServedOverHttpThroughLibcurl) {
  const fs::path cassette = dir_ / "s.jsonl";
  std::vector<Response> recorded;
  {
    auto server = CountingServer();
    ClientOptions o;
    o.cassette = cassette;
    o.record_mode = RecordMode::kOnce;
    auto client = MakeClient(Config(server->base_url()), o);
    for (const char* t : {"left", "left", "down"}) recorded.push_back(client->Call(Fixation(t)));
  }
  auto loaded = std::make_shared<Cassette>(Cassette::Load(cassette));
  LoopbackServer replay_server(LoopbackServer::ServeCassette(loaded));
  auto client = MakeClient(Config(replay_server.base_url()), ClientOptions{});
  int i = 0;
  for (const char* t : {"left", "left", "down"}) {
    const Response r = client->Call(Fixation(t));
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_FALSE(r.replayed);  // it came over HTTP
    EXPECT_EQ(r.answer.ids, recorded[i++].answer.ids);
  }
  const Response miss = client->Call(Fixation("front"));
  EXPECT_EQ(miss.outcome, Outcome::kHttpError);
  EXPECT_NE(miss.error.find("cassette_miss"), std::string::npos) << miss.error;
}

TEST_F(CassetteTest, SyntheticRecordReplayIsIdentical) {
  const fs::path cassette = dir_ / "synthetic.jsonl";
  const VlmConfig c = ParseVlmSpec("synthetic:5.4-mini-none");
  std::vector<Response> first;
  {
    ClientOptions o;
    o.cassette = cassette;
    o.record_mode = RecordMode::kOnce;
    o.seed = 11;
    auto client = MakeClient(c, o);
    for (int i = 0; i < 20; ++i) {
      Request r = Fixation("left");
      r.oracle = testing::FixationOracle();
      first.push_back(client->Call(r));
    }
  }
  ClientOptions o;
  o.cassette = cassette;
  o.record_mode = RecordMode::kNone;
  auto client = MakeClient(c, o);
  for (int i = 0; i < 20; ++i) {
    const Response r = client->Call(Fixation("left"));
    EXPECT_TRUE(r.replayed);
    EXPECT_EQ(r.outcome, first[i].outcome);
    EXPECT_EQ(r.answer.ids, first[i].answer.ids);
    EXPECT_EQ(r.raw_text, first[i].raw_text);
    EXPECT_DOUBLE_EQ(r.latency_s, first[i].latency_s);
  }
}

TEST_F(CassetteTest, BadFilesAreClearErrors) {
  const fs::path bad = dir_ / "bad.jsonl";
  std::ofstream(bad) << "{\"format\": \"something-else\"}\n";
  try {
    Cassette::Load(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.jsonl:1"), std::string::npos) << e.what();
  }
  std::ofstream(bad)
      << "{\"format\": \"replanbench-vlm-cassette\", \"version\": 1}\n{\"key\": 3}\n";
  try {
    Cassette::Load(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.jsonl:2: expected a string at $.key, found 3"),
              std::string::npos)
        << e.what();
  }
  // a type error inside the response names its JSON path
  std::ofstream(bad) << "{\"format\": \"replanbench-vlm-cassette\", \"version\": 1}\n"
                     << "{\"key\": \"k\", \"request\": {}, \"response\": {\"status\": \"200\", "
                        "\"body\": \"{}\"}}\n";
  try {
    Cassette::Load(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "bad.jsonl:2: expected an integer at $.response.status, found \"200\""),
              std::string::npos)
        << e.what();
  }
  std::ofstream(bad) << "{\"format\": \"replanbench-vlm-cassette\", \"version\": 1}\n"
                     << "{\"key\": \"k\", \"request\": {}}\n";
  try {
    Cassette::Load(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected a member \"response\" at $"), std::string::npos)
        << e.what();
  }
  std::ofstream(bad) << "{\"format\": \"replanbench-vlm-cassette\", \"version\": 2}\n";
  EXPECT_THROW(Cassette::Load(bad), InputError);
}

}  // namespace
}  // namespace replanbench::vlm
