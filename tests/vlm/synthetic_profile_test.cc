// The profile registry: the shipped profiles load, the loader is strict, the external checker's
// error probabilities follow the image evidence, and the named parameters set their members.
#include "replanbench/vlm/synthetic_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include "replanbench/common/error.h"
#include "replanbench/common/rng.h"
#include "replanbench/vlm/synthetic.h"
#include "replanbench/vlm/wire.h"

namespace replanbench::vlm {
namespace {

constexpr int kCalls = 10000;

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(RB_BINARY_DIR) / "vlm_test_tmp";
  std::filesystem::create_directories(dir);
  const auto file = dir / name;
  std::ofstream(file) << text;
  return file;
}

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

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

TEST(SyntheticProfilesTest, ShippedProfilesLoad) {
  const auto p = LoadSyntheticProfiles();
  ASSERT_EQ(p.size(), 3u);
  EXPECT_GT(p.at("5.4-mini-none").p_opposite, p.at("o4-mini").p_opposite);
  EXPECT_EQ(p.at("5.4-mini-none").p_out_of_set, 0.0);
  EXPECT_GT(p.at("o4-mini").p_out_of_set, 0.0);
  EXPECT_DOUBLE_EQ(p.at("o4-mini").latency.at(Role::kSelectFixation).mean_s, 17.7);
  EXPECT_DOUBLE_EQ(p.at("5.4-mini-medium").latency.at(Role::kSelectFixation).mean_s, 19.5);
  EXPECT_DOUBLE_EQ(p.at("5.4-mini-none").latency.at(Role::kSelectFixation).mean_s, 3.59);
  // o4-mini's external checker: false negatives grow strongly with occlusion
  Oracle clear, occluded;
  occluded.visible_fraction_after = 0.4;
  EXPECT_GT(p.at("o4-mini").ExternalFalseNegative(occluded),
            3 * p.at("o4-mini").ExternalFalseNegative(clear));
  EXPECT_LT(p.at("5.4-mini-medium").ExternalFalseNegative(clear), 0.01);
}

TEST(SyntheticProfilesTest, StrictLoading) {
  const std::string base = std::string(
      R"({"p": {"selection": {"p_opposite": 0.1, "p_too_small": 0.1, "p_out_of_set": 0.1,
        "p_fallback_invalid": 0.1}, "tools": {"p_wrong_tool": 0, "p_out_of_set": 0},
        "internal": {"detection": 1, "false_alarm": 0},
        "external": {"fn_logit_base": -3, "fn_logit_occlusion": 1, "fn_logit_lighting": 1,
                     "false_positive": 0},
        "format": {"p_code_fence": 0, "p_prose_wrap": 0, "p_plain_text": 0, "p_truncated": 0,
                   "p_wrong_keys": 0},
        "latency": {"select_fixation": {"mean_s": 1, "sigma": 0.3},
                    "select_tools": {"mean_s": 1, "sigma": 0.3},
                    "internal": {"mean_s": 1, "sigma": 0.3},
                    "external": {"mean_s": 1, "sigma": 0.3}},
        "tokens": {"reasoning_tokens_median": 0, "reasoning_tokens_sigma": 0.5,
                   "tokens_per_image": 765}}})");
  EXPECT_EQ(LoadSyntheticProfiles(WriteTemp("prof_ok.json", base)).size(), 1u);
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = base;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  std::string e = ErrorOf([&] {
    LoadSyntheticProfiles(
        WriteTemp("prof_a.json", with("\"p_opposite\": 0.1", "\"p_opposite\": 1.5")));
  });
  EXPECT_NE(e.find("$.p.selection.p_opposite"), std::string::npos) << e;
  e = ErrorOf([&] {
    LoadSyntheticProfiles(
        WriteTemp("prof_b.json", with("\"false_alarm\": 0", "\"false_alarm\": 0, \"bias\": 1")));
  });
  EXPECT_NE(e.find("bias"), std::string::npos) << e;
  e = ErrorOf([&] {
    LoadSyntheticProfiles(
        WriteTemp("prof_c.json", with("\"p_too_small\": 0.1", "\"p_too_small\": 0.95")));
  });
  EXPECT_NE(e.find("summing"), std::string::npos) << e;
  e = ErrorOf([&] {
    LoadSyntheticProfiles(
        WriteTemp("prof_d.json", with("\"external\": {\"mean_s\": 1, \"sigma\": 0.3}",
                                      "\"extern\": {\"mean_s\": 1, \"sigma\": 0.3}")));
  });
  EXPECT_NE(e.find("external"), std::string::npos) << e;
}

TEST(SyntheticExternalTest, FalseNegativesFollowTheImageEvidence) {
  const SyntheticProfile p = LoadSyntheticProfiles().at("o4-mini");
  auto fn = [&](double motion, double visible, double luminance, double contrast) {
    Oracle o;
    ImageEvidence e;
    e.measured = true;
    e.motion = motion;
    e.target_visible_before = e.target_visible_after = visible;
    e.luminance_after = luminance;
    e.target_contrast = contrast;
    o.evidence = e;
    return p.ExternalFalseNegative(o);
  };
  const double clear = fn(0.1, 1.0, 0.5, 0.5);
  EXPECT_GT(fn(0.005, 1.0, 0.5, 0.5), clear);  // a small visible displacement
  EXPECT_GT(fn(0.1, 0.4, 0.5, 0.5), clear);    // occlusion
  EXPECT_GT(fn(0.1, 1.0, 0.05, 0.5), clear);   // a dark frame
  EXPECT_GT(fn(0.1, 1.0, 0.5, 0.01), clear);   // a target that does not stand out
  EXPECT_NEAR(clear, 1 / (1 + std::exp(-p.fn_logit_base)), 1e-12);  // all terms saturated
  // and the calls follow the probability
  Request req = TextOnly(Role::kExternal);
  req.oracle = Oracle{};
  ImageEvidence e;
  e.measured = true;
  e.motion = 0.005;
  e.luminance_after = 0.5;
  e.target_contrast = 0.05;
  req.oracle->evidence = e;
  const SyntheticProfile q = WithoutFormatFaults(p);
  int no = 0;
  for (int i = 0; i < kCalls; ++i) {
    no +=
        Decode(SyntheticAnswer(q, req, DeriveSeed(4, i, "ev")), req).answer.verdict == Verdict::kNo;
  }
  ExpectRate(no, kCalls, q.ExternalFalseNegative(*req.oracle), "evidence false negative");
  // a failed execution that visibly moved is accepted more often than one that did not
  Oracle moved, still;
  moved.execution_succeeded = still.execution_succeeded = false;
  moved.evidence = e;
  moved.evidence->motion = 0.1;
  still.evidence = e;
  still.evidence->motion = 0;
  EXPECT_GT(p.ExternalFalsePositive(moved), p.ExternalFalsePositive(still));
  EXPECT_NEAR(p.ExternalFalsePositive(still), p.external_false_positive, 1e-9);
}

// The parameters a sweep sets: each by its member name, within the loader's ranges and sums.
TEST(ProfileParameterTest, SetsTheNamedMemberWithinItsRange) {
  SyntheticProfile p = LoadSyntheticProfiles().at("o4-mini");
  SetProfileParameter(&p, "fn_logit_base", -1.5, "here");
  EXPECT_DOUBLE_EQ(p.fn_logit_base, -1.5);
  SetProfileParameter(&p, "p_opposite", 0.3, "here");
  EXPECT_DOUBLE_EQ(p.p_opposite, 0.3);
  // every listed parameter names a distinct member that it sets
  for (const ProfileParameter& param : ProfileParameters()) {
    SyntheticProfile q;
    SetProfileParameter(&q, param.name, 0.5, param.name);
    EXPECT_DOUBLE_EQ(q.*(param.member), 0.5) << param.name;
  }
  auto error = [&](const std::string& name, double v) {
    SyntheticProfile q = LoadSyntheticProfiles().at("o4-mini");
    try {
      SetProfileParameter(&q, name, v, "g.json: at $.sweep.values[2]");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("p_opposite", 1.5),
            "g.json: at $.sweep.values[2]: expected a probability in [0, 1] for p_opposite, found "
            "1.5");
  EXPECT_EQ(
      error("magnitude_scale", 0),
      "g.json: at $.sweep.values[2]: expected a positive number for magnitude_scale, found 0");
  EXPECT_NE(error("p_too_small", 0.99).find("summing to at most 1"), std::string::npos);
  EXPECT_NE(error("nonsense", 1).find("expected a synthetic-profile parameter (p_opposite, "),
            std::string::npos);
  EXPECT_EQ(error("fn_logit_base", -40), "");
  // the resolved profile of a sweep point differs from its base by the parameter only
  const SyntheticProfile base = LoadSyntheticProfiles().at("o4-mini");
  const SyntheticProfile point =
      ResolveSyntheticProfile({}, "o4-mini", {{"fn_logit_base", 0.5}}, "--vlm");
  EXPECT_DOUBLE_EQ(point.fn_logit_base, 0.5);
  EXPECT_DOUBLE_EQ(point.p_opposite, base.p_opposite);
  EXPECT_GT(point.ExternalFalseNegative(Oracle{}), base.ExternalFalseNegative(Oracle{}));
}

}  // namespace
}  // namespace replanbench::vlm
