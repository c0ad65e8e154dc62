// client.cc: the record-mode names, MakeClient's refusals, and ScriptedClient (canned answers
// through the same decoder and parser, for other modules' tests).
#include "replanbench/vlm/client.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>

#include "replanbench/common/error.h"
#include "replanbench/vlm/config.h"

namespace replanbench::vlm {
namespace {

Request Make(Role role, std::vector<std::string> allowed = {}) {
  Request r;
  r.role = role;
  r.allowed_ids = std::move(allowed);
  return r;
}

TEST(ScriptedClientTest, DrivesEveryBranch) {
  ScriptedClient c;
  c.PushFixation({"3", "4", "5"}, "left");
  c.PushFixation({"3", "4", "99"});  // out of the candidate set
  c.PushVerdict(false, "moves right");
  c.PushTool("hex_5mm");
  ScriptedClient::Item refusal;
  refusal.refusal = "I can't help with that.";
  c.Push(refusal);
  ScriptedClient::Item broken;
  broken.raw_text = "New grasp 1: 3\nNew grasp 2: 4\nNew grasp 3: 5\nReason: plain";
  c.Push(broken);
  ScriptedClient::Item truncated;
  truncated.raw_text = "{\"verdict\": \"N";
  truncated.finish_reason = "length";
  c.Push(truncated);
  ScriptedClient::Item down;
  down.transport_failure = true;
  c.Push(down);
  ScriptedClient::Item limited;
  limited.http_status = 429;
  c.Push(limited);
  EXPECT_EQ(c.remaining(), 9u);

  const std::vector<std::string> ids = {"1", "2", "3", "4", "5"};
  Response r = c.Call(Make(Role::kSelectFixation, ids));
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.answer.ids, (std::vector<std::string>{"3", "4", "5"}));
  EXPECT_EQ(r.answer.reason, "left");
  EXPECT_EQ(c.Call(Make(Role::kSelectFixation, ids)).outcome, Outcome::kInvalidIds);
  r = c.Call(Make(Role::kInternal));
  EXPECT_EQ(r.answer.verdict, Verdict::kNo);
  EXPECT_EQ(r.answer.reason, "moves right");
  EXPECT_EQ(c.Call(Make(Role::kSelectTools, {"hex_4mm", "hex_5mm"})).answer.tool, "hex_5mm");
  EXPECT_EQ(c.Call(Make(Role::kSelectFixation, ids)).outcome, Outcome::kRefusal);
  r = c.Call(Make(Role::kSelectFixation, ids));
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.extraction.back(), "plain_text_fallback");
  EXPECT_EQ(c.Call(Make(Role::kExternal)).outcome, Outcome::kTruncated);
  EXPECT_EQ(c.Call(Make(Role::kExternal)).outcome, Outcome::kTransport);
  EXPECT_EQ(c.Call(Make(Role::kExternal)).outcome, Outcome::kHttpError);
  r = c.Call(Make(Role::kExternal));
  EXPECT_EQ(r.outcome, Outcome::kTransport);
  EXPECT_NE(r.error.find("no answer left"), std::string::npos);
  EXPECT_EQ(c.requests().size(), 10u);
  EXPECT_EQ(c.requests()[2].role, Role::kInternal);
}

TEST(ClientTest, RecordModeNamesParseBack) {
  for (RecordMode m :
       {RecordMode::kNone, RecordMode::kOnce, RecordMode::kNewEpisodes, RecordMode::kAll}) {
    EXPECT_EQ(ParseRecordMode(RecordModeName(m)), m) << RecordModeName(m);
  }
  EXPECT_EQ(ParseRecordMode("sometimes"), std::nullopt);
}

TEST(ClientTest, MakeClientGivesTheConfiguredModel) {
  const auto synthetic = MakeClient(ParseVlmSpec("synthetic:o4-mini"));
  EXPECT_EQ(synthetic->config().provider, Provider::kSynthetic);
  const auto oracle = MakeClient(ParseVlmSpec("oracle"));
  EXPECT_EQ(oracle->config().provider, Provider::kOracle);
}

TEST(ClientTest, AMissingKeyIsNamedNeverItsValue) {
  VlmConfig c;
  c.name = "remote";
  c.provider = Provider::kOpenAi;
  c.base_url = "http://127.0.0.1:9/v1";
  c.model = "m";
  c.api_key_env = "RB_CLIENT_TEST_UNSET_KEY";
  ::unsetenv("RB_CLIENT_TEST_UNSET_KEY");
  try {
    MakeClient(c);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("RB_CLIENT_TEST_UNSET_KEY"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace replanbench::vlm
