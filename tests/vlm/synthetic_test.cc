// Each synthetic profile's observed rates converge to its parameters over 10 000 seeded calls,
// measured through the same decoder and parser as real answers.
#include "replanbench/vlm/synthetic.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "replanbench/common/error.h"
#include "replanbench/common/rng.h"
#include "replanbench/vlm/answer.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/wire.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

constexpr int kCalls = 10000;

// |observed - p| within 4.5 binomial standard errors (plus a floor for p near 0)
void ExpectRate(int hits, int n, double p, const std::string& what) {
  const double observed = static_cast<double>(hits) / n;
  const double tol = 4.5 * std::sqrt(std::max(p * (1 - p), 1e-4) / n) + 1e-3;
  EXPECT_NEAR(observed, p, tol) << what << ": " << hits << "/" << n;
}

SyntheticProfile WithoutFormatFaults(SyntheticProfile p) {
  p.format = FormatModel{};
  return p;
}

Response Decode(const SyntheticReply& reply, const Request& req) {
  WireResponse w;
  w.status = 200;
  w.body = reply.body;
  return DecodeWireResponse(Api::kChat, w, req);
}

Request TextOnly(Role role) {
  Request r;
  r.role = role;
  r.system_prompt = "system";
  r.user_content.push_back(ContentPart::Text("user text"));
  return r;
}

class SyntheticTest : public ::testing::TestWithParam<std::string> {
 protected:
  SyntheticProfile profile() const { return LoadSyntheticProfiles().at(GetParam()); }
  static std::uint64_t Seed(int i, const char* stream) { return DeriveSeed(99, i, stream); }
};

TEST_P(SyntheticTest, FixationRatesConverge) {
  const SyntheticProfile p = WithoutFormatFaults(profile());
  Request req = TextOnly(Role::kSelectFixation);
  req.oracle = testing::FixationOracle();
  for (const auto& c : req.oracle->candidates) req.allowed_ids.push_back(c.id);
  std::map<std::string, const CandidateTruth*> truth;
  for (const auto& c : req.oracle->candidates) truth[c.id] = &c;
  int opposite = 0, too_small = 0, out_of_set = 0, correct_first = 0, fallback_bad = 0;
  double latency = 0.0;
  for (int i = 0; i < kCalls; ++i) {
    const SyntheticReply reply = SyntheticAnswer(p, req, Seed(i, "fix"));
    latency += reply.latency_s;
    const Response r = Decode(reply, req);
    if (r.outcome == Outcome::kInvalidIds) {
      ++out_of_set;
      continue;
    }
    ASSERT_TRUE(r.ok()) << r.error << " " << r.raw_text;
    const CandidateTruth& first = *truth.at(r.answer.ids[0]);
    if (first.displacement_m < 0) {
      ++opposite;
    } else if (!first.valid) {
      ++too_small;
    } else {
      ++correct_first;
      if (!truth.at(r.answer.ids[1])->valid || !truth.at(r.answer.ids[2])->valid) ++fallback_bad;
    }
  }
  ExpectRate(opposite, kCalls, p.p_opposite, "p_opposite");
  ExpectRate(too_small, kCalls, p.p_too_small, "p_too_small");
  ExpectRate(out_of_set, kCalls, p.p_out_of_set, "p_out_of_set");
  ExpectRate(fallback_bad, correct_first, p.p_fallback_invalid, "p_fallback_invalid");
  const double mean = p.latency.at(Role::kSelectFixation).mean_s;
  EXPECT_NEAR(latency / kCalls, mean, 0.02 * mean);
}

TEST_P(SyntheticTest, ToolRatesConverge) {
  const SyntheticProfile p = WithoutFormatFaults(profile());
  Request req = TextOnly(Role::kSelectTools);
  req.allowed_ids = {"hex_2mm", "hex_2.5mm", "hex_3mm", "hex_4mm", "hex_5mm", "hex_6mm"};
  req.oracle = Oracle{};
  req.oracle->expected_tool = "hex_5mm";
  int wrong = 0, invented = 0;
  for (int i = 0; i < kCalls; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, Seed(i, "tool")), req);
    if (r.outcome == Outcome::kInvalidIds) {
      ++invented;
    } else {
      ASSERT_TRUE(r.ok()) << r.error;
      if (r.answer.tool != "hex_5mm") ++wrong;
    }
  }
  ExpectRate(wrong, kCalls, p.p_wrong_tool, "p_wrong_tool");
  ExpectRate(invented, kCalls, p.p_tool_out_of_set, "p_tool_out_of_set");
}

TEST_P(SyntheticTest, InternalCheckerRatesConvergePerErrorKind) {
  const SyntheticProfile p = WithoutFormatFaults(profile());
  const Oracle truth = testing::FixationOracle();  // opposite 0-6, too small 7-8, valid 9-14
  const struct {
    std::vector<std::string> ids;
    ProposalError kind;
  } cases[] = {{{"9", "10", "11"}, ProposalError::kNone},
               {{"2", "10", "11"}, ProposalError::kOpposite},
               {{"8", "10", "11"}, ProposalError::kTooSmall},
               {{"9", "10", "3"}, ProposalError::kFallback}};
  int k = 0;
  for (const auto& c : cases) {
    ASSERT_EQ(ConsistentProposal(truth.candidates, c.ids), c.kind) << ProposalErrorName(c.kind);
    Request req = TextOnly(Role::kInternal);
    req.oracle = truth;
    req.shown.proposal_ids = c.ids;
    int no = 0;
    double latency = 0.0;
    for (int i = 0; i < kCalls; ++i) {
      const SyntheticReply reply = SyntheticAnswer(p, req, Seed(i, "int") + k);
      latency += reply.latency_s;
      const Response r = Decode(reply, req);
      ASSERT_TRUE(r.ok()) << r.error;
      if (r.answer.verdict == Verdict::kNo) {
        ++no;
        // the reason names the proposal, as the selector's memory reads it
        EXPECT_NE(r.answer.reason.find("[" + c.ids[0] + ", "), std::string::npos);
      }
    }
    ++k;
    ExpectRate(no, kCalls, p.InternalNo(c.kind), ProposalErrorName(c.kind));
    const double mean = p.latency.at(Role::kInternal).mean_s;
    EXPECT_NEAR(latency / kCalls, mean, 0.02 * mean);
  }
  // the tool checker: the harness's judge is its truth
  Request req = TextOnly(Role::kInternal);
  req.oracle = Oracle{};
  req.oracle->proposal_consistent = false;
  req.shown.proposal_tool = "driver_3";
  int no = 0;
  for (int i = 0; i < kCalls; ++i) {
    no += Decode(SyntheticAnswer(p, req, Seed(i, "int-tool")), req).answer.verdict == Verdict::kNo;
  }
  ExpectRate(no, kCalls, p.internal_detection_wrong_tool, "wrong_tool");
}

TEST_P(SyntheticTest, ExternalCheckerRatesConverge) {
  const SyntheticProfile p = WithoutFormatFaults(profile());
  struct Point {
    bool succeeded;
    double before, after, light;
  } points[] = {
      {true, 1.0, 1.0, 1.0}, {true, 0.9, 0.5, 1.0}, {true, 0.8, 1.0, 0.6}, {false, 0.4, 0.4, 1.0}};
  int k = 0;
  for (const Point& pt : points) {
    Request req = TextOnly(Role::kExternal);
    req.oracle = Oracle{};
    req.oracle->execution_succeeded = pt.succeeded;
    req.oracle->visible_fraction_before = pt.before;
    req.oracle->visible_fraction_after = pt.after;
    req.oracle->lighting_scale = pt.light;
    int no = 0, yes = 0;
    for (int i = 0; i < kCalls; ++i) {
      const Response r = Decode(SyntheticAnswer(p, req, Seed(i, "ext") + k), req);
      ASSERT_TRUE(r.ok()) << r.error;
      no += r.answer.verdict == Verdict::kNo;
      yes += r.answer.verdict == Verdict::kYes;
    }
    ++k;
    if (pt.succeeded) {
      ExpectRate(no, kCalls, p.ExternalFalseNegative(*req.oracle), "external false negative");
    } else {
      ExpectRate(yes, kCalls, p.ExternalFalsePositive(*req.oracle), "external_false_positive");
    }
  }
}

TEST_P(SyntheticTest, FormatFaultRatesConverge) {
  const SyntheticProfile p = profile();
  Request req = TextOnly(Role::kInternal);
  req.oracle = Oracle{};
  std::map<std::string, int> seen;
  for (int i = 0; i < kCalls; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, Seed(i, "fmt")), req);
    auto has = [&](const char* step) {
      return std::find(r.extraction.begin(), r.extraction.end(), step) != r.extraction.end();
    };
    if (r.outcome == Outcome::kTruncated) seen["truncated"]++;
    if (r.outcome == Outcome::kSchemaError) seen["wrong_keys"]++;
    if (r.ok() && has("strip_code_fence")) seen["fence"]++;
    if (r.ok() && has("first_balanced_object") && !has("strip_code_fence")) seen["prose"]++;
    if (r.ok() && has("plain_text_fallback")) seen["plain"]++;
    // every recoverable fault is recovered, and nothing else fails
    if (!r.ok()) {
      ASSERT_TRUE(r.outcome == Outcome::kTruncated || r.outcome == Outcome::kSchemaError)
          << OutcomeName(r.outcome) << ": " << r.raw_text;
    }
  }
  ExpectRate(seen["fence"], kCalls, p.format.p_code_fence, "p_code_fence");
  ExpectRate(seen["prose"], kCalls, p.format.p_prose_wrap, "p_prose_wrap");
  ExpectRate(seen["plain"], kCalls, p.format.p_plain_text, "p_plain_text");
  ExpectRate(seen["truncated"], kCalls, p.format.p_truncated, "p_truncated");
  ExpectRate(seen["wrong_keys"], kCalls, p.format.p_wrong_keys, "p_wrong_keys");
}

TEST_P(SyntheticTest, LatencyAndTokensAreModelledPerRole) {
  const SyntheticProfile p = profile();
  for (Role role : {Role::kSelectTools, Role::kExternal}) {
    Request req = TextOnly(role);
    req.oracle = Oracle{};
    req.oracle->expected_tool = "hex_4mm";
    req.allowed_ids = role == Role::kSelectTools ? std::vector<std::string>{"hex_4mm", "hex_5mm"}
                                                 : std::vector<std::string>{};
    double sum = 0.0;
    for (int i = 0; i < kCalls; ++i) sum += SyntheticAnswer(p, req, Seed(i, "lat")).latency_s;
    const double mean = p.latency.at(role).mean_s;
    EXPECT_NEAR(sum / kCalls, mean, 0.02 * mean) << RoleName(role);
  }
  const Response r =
      Decode(SyntheticAnswer(p, TextOnly(Role::kExternal), 5), TextOnly(Role::kExternal));
  EXPECT_EQ(r.usage.reasoning_tokens > 0, p.tokens.reasoning_tokens_median > 0);
  EXPECT_EQ(r.usage.total_tokens, r.usage.prompt_tokens + r.usage.completion_tokens);
  EXPECT_EQ(r.model, p.model_id);
}

TEST_P(SyntheticTest, DeterministicAndSeededThroughTheClient) {
  const VlmConfig c = ParseVlmSpec("synthetic:" + GetParam());
  Request req = TextOnly(Role::kSelectFixation);
  req.oracle = testing::FixationOracle();
  for (const auto& cand : req.oracle->candidates) req.allowed_ids.push_back(cand.id);
  req.sample_seed = 1234;
  ClientOptions o;
  o.seed = 1;
  auto a = MakeClient(c, o);
  o.seed = 2;
  auto b = MakeClient(c, o);
  const Response ra = a->Call(req), rb = b->Call(req);
  EXPECT_EQ(ra.raw_text, rb.raw_text);  // sample_seed decides, not the client stream
  EXPECT_TRUE(ra.latency_modelled);
  EXPECT_EQ(ra.http_attempts, 0);
  EXPECT_DOUBLE_EQ(ra.latency_s, rb.latency_s);
  // without sample_seed, the client's stream is reproducible per seed
  req.sample_seed = 0;
  o.seed = 3;
  auto c1 = MakeClient(c, o);
  auto c2 = MakeClient(c, o);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(c1->Call(req).raw_text, c2->Call(req).raw_text);
}

INSTANTIATE_TEST_SUITE_P(Profiles, SyntheticTest,
                         ::testing::Values("o4-mini", "5.4-mini-medium", "5.4-mini-none"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n) {
                             if (ch == '.' || ch == '-') ch = '_';
                           }
                           return n;
                         });

TEST(SyntheticTest, NoOracleMeansNoPrivilegedKnowledge) {
  const SyntheticProfile p = LoadSyntheticProfiles().at("o4-mini");
  Request req = TextOnly(Role::kSelectFixation);
  for (int i = 0; i < 15; ++i) req.allowed_ids.push_back(std::to_string(i));
  std::map<std::string, int> first;
  for (int i = 0; i < 3000; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, DeriveSeed(5, i, "no-oracle")), req);
    if (r.ok()) first[r.answer.ids[0]]++;
  }
  EXPECT_EQ(first.size(), 15u);  // uniform over the allowed ids
}

TEST(ConsistentProposalTest, JudgesLikeARealCheckerWithFewValidCandidates) {
  // two valid candidates (3, 4): a proposal that ranks both first is consistent
  Oracle o = testing::FixationOracle(5);  // displacements -0.02 .. 0.02
  for (auto& c : o.candidates) c.valid = c.displacement_m > 0.005;
  EXPECT_EQ(ConsistentProposal(o.candidates, {"4", "3", "0"}), ProposalError::kNone);
  EXPECT_EQ(ConsistentProposal(o.candidates, {"3", "4", "2"}), ProposalError::kNone);
  EXPECT_EQ(ConsistentProposal(o.candidates, {"3", "2", "4"}), ProposalError::kFallback);
  EXPECT_EQ(ConsistentProposal(o.candidates, {"0", "3", "4"}), ProposalError::kOpposite);
  EXPECT_EQ(ConsistentProposal(o.candidates, {"2", "3", "4"}), ProposalError::kTooSmall);
  EXPECT_EQ(ConsistentProposal(o.candidates, {"3", "3", "4"}), ProposalError::kFallback);
  // no valid candidate at all: nothing is consistent
  for (auto& c : o.candidates) c.valid = false;
  EXPECT_EQ(ConsistentProposal(o.candidates, {"4", "3", "2"}), ProposalError::kTooSmall);
  // three or more valid: all three must be valid
  const Oracle full = testing::FixationOracle();
  EXPECT_EQ(ConsistentProposal(full.candidates, {"9", "10", "8"}), ProposalError::kFallback);
}

// a profile that answers correctly unless a test sets a rate
SyntheticProfile Clean() {
  SyntheticProfile p = LoadSyntheticProfiles().at("o4-mini");
  p.format = FormatModel{};
  p.p_opposite = p.p_too_small = p.p_out_of_set = p.p_fallback_invalid = 0;
  p.p_repropose = p.p_repair = 0;
  p.p_wrong_tool = p.p_tool_out_of_set = p.p_comparative_reversed = p.p_comparative_overshoot = 0;
  return p;
}

Request FixationRequest() {
  Request req = TextOnly(Role::kSelectFixation);
  req.oracle = testing::FixationOracle();
  for (const auto& c : req.oracle->candidates) req.allowed_ids.push_back(c.id);
  return req;
}

TEST(SyntheticSelectorTest, PrefersTheSmallestAdequateMoveWithSpread) {
  SyntheticProfile p = Clean();
  p.magnitude_scale = 0.1;
  const Request req = FixationRequest();
  std::map<std::string, int> first;
  for (int i = 0; i < 4000; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, DeriveSeed(7, i, "mag")), req);
    ASSERT_TRUE(r.ok());
    first[r.answer.ids[0]]++;
  }
  // valid candidates 9..14 at fractions 0.2..0.7: weights exp(-k) for k = 0..5
  const double z = (1 - std::exp(-6.0)) / (1 - std::exp(-1.0));
  ExpectRate(first["9"], 4000, 1 / z, "smallest adequate");
  ExpectRate(first["10"], 4000, std::exp(-1.0) / z, "next");
  EXPECT_GT(first["14"], 0);              // spread: the largest move is still drawn sometimes
  EXPECT_EQ(first["8"] + first["7"], 0);  // never a too-small one when answering correctly
  // a wider spread approaches uniform
  p.magnitude_scale = 100;
  int smallest = 0;
  for (int i = 0; i < 4000; ++i) {
    smallest += Decode(SyntheticAnswer(p, req, DeriveSeed(8, i, "mag")), req).answer.ids[0] == "9";
  }
  ExpectRate(smallest, 4000, 1.0 / 6, "uniform");
}

TEST(SyntheticSelectorTest, OppositeErrorsKeepTheMagnitude) {
  SyntheticProfile p = Clean();
  p.p_opposite = 1;
  p.magnitude_scale = 0.05;
  const Request req = FixationRequest();
  int nearest = 0;
  for (int i = 0; i < 2000; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, DeriveSeed(9, i, "opp")), req);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(std::stoi(r.answer.ids[0]), 7);  // the wrong way
    nearest += r.answer.ids[0] == "6";         // by the smallest amount
  }
  EXPECT_GT(nearest, 1600);  // 0.86 expected at this spread
}

TEST(SyntheticSelectorTest, RepairsOrReproposesAfterFeedback) {
  Request req = FixationRequest();
  req.shown.feedback = {
      "Internal correction feedback: The proposal [2, 3, 4] moves the grasp "
      "the opposite way to the instruction."};
  SyntheticProfile p = Clean();
  p.p_opposite = 1;  // without memory every answer would be wrong
  p.p_repropose = 1;
  const Response again = Decode(SyntheticAnswer(p, req, 11), req);
  EXPECT_EQ(again.answer.ids, (std::vector<std::string>{"2", "3", "4"}));
  p.p_repropose = 0;
  p.p_repair = 1;
  for (int i = 0; i < 200; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, DeriveSeed(10, i, "rep")), req);
    EXPECT_EQ(ConsistentProposal(req.oracle->candidates, r.answer.ids), ProposalError::kNone);
  }
  // an external rejection: the target before it is what was rejected, and repair avoids it
  req.shown.feedback = {"Selected Action Target: 9, 10, 11",
                        "External correction feedback: The images do not show the change."};
  for (int i = 0; i < 200; ++i) {
    const Response r = Decode(SyntheticAnswer(p, req, DeriveSeed(12, i, "rep")), req);
    EXPECT_EQ(ConsistentProposal(req.oracle->candidates, r.answer.ids), ProposalError::kNone);
    for (const auto& id : r.answer.ids) EXPECT_TRUE(id != "9" && id != "10" && id != "11") << id;
  }
  p.p_repair = 0;
  p.p_repropose = 1;
  EXPECT_EQ(Decode(SyntheticAnswer(p, req, 13), req).answer.ids,
            (std::vector<std::string>{"9", "10", "11"}));
  // without feedback memory plays no part
  req.shown.feedback.clear();
  p.p_opposite = 1;
  EXPECT_LT(std::stoi(Decode(SyntheticAnswer(p, req, 14), req).answer.ids[0]), 7);
}

Request ToolRequest(const std::string& instruction, const std::string& held,
                    const std::string& expected) {
  Request req = TextOnly(Role::kSelectTools);
  for (const char* size : {"2", "2.5", "3", "4", "5", "6"}) {
    std::string name = std::string("driver_") + size;
    std::replace(name.begin(), name.end(), '.', '_');
    req.allowed_ids.push_back(name);
    req.shown.tools.emplace_back(
        name, std::string("electric screwdriver with a ") + size + " mm hex bit");
  }
  req.shown.instruction = instruction;
  req.shown.current_tool = held;
  req.oracle = Oracle{};
  req.oracle->expected_tool = expected;
  return req;
}

TEST(SyntheticSelectorTest, ToolComparativesFromTheHeldTool) {
  SyntheticProfile p = Clean();
  const Request bigger = ToolRequest("Take a bigger one", "driver_3", "driver_4");
  EXPECT_EQ(Decode(SyntheticAnswer(p, bigger, 1), bigger).answer.tool, "driver_4");
  p.p_comparative_reversed = 1;
  EXPECT_EQ(Decode(SyntheticAnswer(p, bigger, 2), bigger).answer.tool, "driver_2_5");
  p.p_comparative_reversed = 0;
  p.p_comparative_overshoot = 1;
  EXPECT_EQ(Decode(SyntheticAnswer(p, bigger, 3), bigger).answer.tool, "driver_5");
  // a named tool: the wrong answer is a neighbouring size
  p.p_comparative_overshoot = 0;
  p.p_wrong_tool = 1;
  const Request named = ToolRequest("Take the 4 mm hex driver", "", "driver_4");
  for (int i = 0; i < 50; ++i) {
    const std::string t =
        Decode(SyntheticAnswer(p, named, DeriveSeed(3, i, "t")), named).answer.tool;
    EXPECT_TRUE(t == "driver_3" || t == "driver_5") << t;
  }
}

}  // namespace
}  // namespace replanbench::vlm
