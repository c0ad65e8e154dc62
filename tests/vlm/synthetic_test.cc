// Each synthetic profile's observed rates converge to its parameters over 10 000 seeded calls,
// measured through the same decoder and parser as real answers.
#include "replanbench/vlm/synthetic.h"

#include <cmath>
#include <map>

#include <gtest/gtest.h>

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

TEST_P(SyntheticTest, InternalCheckerRatesConverge) {
  const SyntheticProfile p = WithoutFormatFaults(profile());
  for (bool consistent : {false, true}) {
    Request req = TextOnly(Role::kInternal);
    req.oracle = Oracle{};
    req.oracle->proposal_consistent = consistent;
    int no = 0;
    double latency = 0.0;
    for (int i = 0; i < kCalls; ++i) {
      const SyntheticReply reply = SyntheticAnswer(p, req, Seed(i, consistent ? "ic" : "ii"));
      latency += reply.latency_s;
      const Response r = Decode(reply, req);
      ASSERT_TRUE(r.ok()) << r.error;
      no += r.answer.verdict == Verdict::kNo;
    }
    ExpectRate(no, kCalls, consistent ? p.internal_false_alarm : p.internal_detection,
               consistent ? "internal_false_alarm" : "internal_detection");
    const double mean = p.latency.at(Role::kInternal).mean_s;
    EXPECT_NEAR(latency / kCalls, mean, 0.02 * mean);
  }
}

TEST_P(SyntheticTest, ExternalCheckerRatesConverge) {
  const SyntheticProfile p = WithoutFormatFaults(profile());
  struct Point {
    bool succeeded;
    double before, after, light;
  } points[] = {{true, 1.0, 1.0, 1.0}, {true, 0.9, 0.5, 1.0}, {true, 0.8, 1.0, 0.6},
                {false, 0.4, 0.4, 1.0}};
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
      ExpectRate(yes, kCalls, p.external_false_positive, "external_false_positive");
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
  const Response r = Decode(SyntheticAnswer(p, TextOnly(Role::kExternal), 5),
                            TextOnly(Role::kExternal));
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

}  // namespace
}  // namespace replanbench::vlm
