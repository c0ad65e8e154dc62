#include "replanbench/common/profile_label.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "replanbench/common/error.h"

namespace replanbench {
namespace {

std::string ErrorOf(const std::string& name) {
  try {
    ParseProfileLabel(name, "--vlm " + name);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ProfileLabelTest, SplitVlmSpecNamesTheKindAndProfile) {
  const VlmSpecName oracle = SplitVlmSpec("oracle");
  EXPECT_EQ(oracle.kind, VlmSpecKind::kOracle);
  EXPECT_EQ(oracle.profile, "oracle");
  const VlmSpecName plain = SplitVlmSpec("synthetic:o4-mini");
  EXPECT_EQ(plain.kind, VlmSpecKind::kSynthetic);
  EXPECT_EQ(plain.profile, "o4-mini");
  EXPECT_EQ(plain.base, "o4-mini");
  const VlmSpecName sweep = SplitVlmSpec("synthetic:o4-mini{fn_logit_base=-1.5}");
  EXPECT_EQ(sweep.kind, VlmSpecKind::kSynthetic);
  EXPECT_EQ(sweep.profile, "o4-mini{fn_logit_base=-1.5}");
  EXPECT_EQ(sweep.base, "o4-mini");
  const VlmSpecName configured = SplitVlmSpec("gpt-5.4-mini{x}");
  EXPECT_EQ(configured.kind, VlmSpecKind::kConfigured);
  EXPECT_EQ(configured.profile, "gpt-5.4-mini{x}");
  EXPECT_EQ(configured.base, "gpt-5.4-mini{x}");
  EXPECT_EQ(SplitVlmSpec("synthetic:").profile, "");
}

TEST(ProfileLabelTest, NumbersReadBackExactly) {
  EXPECT_EQ(FormatNumber(-1.5), "-1.5");
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(3), "3");
  EXPECT_EQ(FormatNumber(1e-6), "1e-06");
  for (double v : {0.1 + 0.2, 1.0 / 3.0, -2.718281828459045, 12345.678}) {
    EXPECT_EQ(std::strtod(FormatNumber(v).c_str(), nullptr), v) << FormatNumber(v);
  }
}

TEST(ProfileLabelTest, RoundTrip) {
  const ProfileLabel label{"synthetic:o4-mini", {{"fn_logit_base", -1.5}, {"p_repair", 0.2}}};
  const std::string name = FormatProfileLabel(label);
  EXPECT_EQ(name, "synthetic:o4-mini{fn_logit_base=-1.5,p_repair=0.2}");
  const auto back = ParseProfileLabel(name, "here");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->base, label.base);
  EXPECT_EQ(back->overrides, label.overrides);
  EXPECT_EQ(FormatProfileLabel({"synthetic:o4-mini", {}}), "synthetic:o4-mini");
  EXPECT_FALSE(ParseProfileLabel("synthetic:o4-mini", "here").has_value());
}

TEST(ProfileLabelTest, MalformedLabelsSayWhatWasExpected) {
  EXPECT_NE(ErrorOf("synthetic:o4-mini{fn_logit_base=-1.5").find("no closing brace"),
            std::string::npos);
  EXPECT_NE(ErrorOf("synthetic:o4-mini{fn_logit_base}").find("is not PARAMETER=NUMBER"),
            std::string::npos);
  EXPECT_NE(ErrorOf("synthetic:o4-mini{}").find("is not PARAMETER=NUMBER"), std::string::npos);
  EXPECT_NE(ErrorOf("synthetic:o4-mini{p=1,p=2}").find("p given twice"), std::string::npos);
  const std::string e = ErrorOf("synthetic:o4-mini{p=nan}");
  EXPECT_NE(e.find("--vlm synthetic:o4-mini{p=nan}: expected BASE{PARAMETER=NUMBER,...}"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("the value of p is not a number"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("{p=1}").find("no configuration name"), std::string::npos);
}

}  // namespace
}  // namespace replanbench
