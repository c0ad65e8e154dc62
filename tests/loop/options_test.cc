#include "replanbench/loop/options.h"

#include <gtest/gtest.h>

#include <string>

namespace replanbench::loop {
namespace {

TEST(OptionsTest, EveryNameParsesBackToItsValue) {
  for (Corrections c :
       {Corrections::kNone, Corrections::kInternal, Corrections::kExternal, Corrections::kFull}) {
    EXPECT_EQ(ParseCorrections(CorrectionsName(c)), c) << CorrectionsName(c);
  }
  for (AfterFailure a : {AfterFailure::kEndEpisode, AfterFailure::kContinue}) {
    EXPECT_EQ(ParseAfterFailure(AfterFailureName(a)), a) << AfterFailureName(a);
  }
  for (Unexecutable u : {Unexecutable::kNoOp, Unexecutable::kFailStep}) {
    EXPECT_EQ(ParseUnexecutable(UnexecutableName(u)), u) << UnexecutableName(u);
  }
  for (BeforeImage b :
       {BeforeImage::kReplace, BeforeImage::kKeepInitial, BeforeImage::kInitialOnly}) {
    EXPECT_EQ(ParseBeforeImage(BeforeImageName(b)), b) << BeforeImageName(b);
  }
}

TEST(OptionsTest, UnknownNamesParseToNothing) {
  EXPECT_EQ(ParseCorrections("Full"), std::nullopt);  // exact, case-sensitive
  EXPECT_EQ(ParseCorrections(""), std::nullopt);
  EXPECT_EQ(ParseBeforeImage("initial"), std::nullopt);
  EXPECT_EQ(ParseAfterFailure("end"), std::nullopt);
  EXPECT_EQ(ParseUnexecutable("noop"), std::nullopt);
}

TEST(OptionsTest, CorrectionSwitches) {
  EXPECT_FALSE(InternalOn(Corrections::kNone));
  EXPECT_FALSE(ExternalOn(Corrections::kNone));
  EXPECT_TRUE(InternalOn(Corrections::kInternal));
  EXPECT_FALSE(ExternalOn(Corrections::kInternal));
  EXPECT_FALSE(InternalOn(Corrections::kExternal));
  EXPECT_TRUE(ExternalOn(Corrections::kExternal));
  EXPECT_TRUE(InternalOn(Corrections::kFull));
  EXPECT_TRUE(ExternalOn(Corrections::kFull));
}

TEST(OptionsTest, DefaultsAreThePapersAndEveryOptionIsEchoed) {
  const LoopOptions o;
  const nlohmann::json j = ToJson(o);
  EXPECT_EQ(j.at("corrections"), "full");
  EXPECT_EQ(j.at("max_internal_rejections"), 3);  // Section 3.2
  EXPECT_EQ(j.at("max_external_failures"), 3);    // Section 3.3
  EXPECT_EQ(j.at("after_failure"), "end_episode");
  EXPECT_EQ(j.at("unexecutable"), "no_op");
  EXPECT_EQ(j.at("before_image"), "replace");
  EXPECT_EQ(j.at("external_sees_history"), false);
  EXPECT_EQ(j.at("annotate_images"), false);
  EXPECT_EQ(j.at("shuffle_candidates"), false);
  EXPECT_EQ(j.at("occlusion_free_render"), false);
  EXPECT_EQ(j.size(), 10u);
  LoopOptions other;
  other.corrections = Corrections::kExternal;
  other.shuffle_candidates = true;
  const nlohmann::json k = ToJson(other);
  EXPECT_EQ(k.at("corrections"), "external");
  EXPECT_EQ(k.at("shuffle_candidates"), true);
}

}  // namespace
}  // namespace replanbench::loop
