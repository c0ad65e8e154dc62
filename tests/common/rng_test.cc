#include "replanbench/common/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace replanbench {
namespace {

TEST(RngTest, SameSeedSameStream) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
}

TEST(RngTest, TheProjectsStreamsArePinned) {
  // golden values of the project's own seeding and distributions: a change to Mix64,
  // HashString, DeriveSeed or a distribution changes every result, and fails here first
  EXPECT_EQ(Mix64(1), 10451216379200822465ULL);
  EXPECT_EQ(HashString("grasp"), 3666649355390414084ULL);
  EXPECT_EQ(DeriveSeed(0, 0, "grasp"), 5248922500103499429ULL);
  EXPECT_EQ(DeriveSeed(7, 3, "planner"), 5771342917730585653ULL);
  Rng r(DeriveSeed(0, 0, "grasp"));
  EXPECT_EQ(r.NextU64(), 18001774029004533833ULL);
  EXPECT_EQ(r.Uniform(), 0.27447401987047992);  // 53 bits of the engine, exact
  EXPECT_EQ(r.UniformInt(6), 4u);
  // through libm's log and cos: equal to within rounding on any toolchain
  EXPECT_NEAR(r.Normal(), 0.3843827689738773, 1e-12);
  EXPECT_NEAR(r.LogNormal(2.0, 0.5), 0.80377185261093664, 1e-12);
  EXPECT_TRUE(r.Bernoulli(0.5));
  std::vector<int> v{0, 1, 2, 3, 4, 5};
  r.Shuffle(v);
  EXPECT_EQ(v, (std::vector<int>{4, 5, 0, 1, 3, 2}));
}

TEST(RngTest, DerivedSeedsAreIndependentOfOtherStreams) {
  const auto s1 = DeriveSeed(1, 0, "grasp");
  EXPECT_EQ(s1, DeriveSeed(1, 0, "grasp"));
  EXPECT_NE(s1, DeriveSeed(1, 0, "planner"));
  EXPECT_NE(s1, DeriveSeed(1, 1, "grasp"));
  EXPECT_NE(s1, DeriveSeed(2, 0, "grasp"));
}

TEST(RngTest, UniformAndNormalMoments) {
  Rng rng(7);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = rng.Normal();
    sn += z;
    sn2 += z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.02);
}

TEST(RngTest, UniformIntCoversRange) {
  Rng rng(3);
  int counts[6] = {0};
  for (int i = 0; i < 60000; ++i) counts[rng.UniformInt(6)]++;
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

}  // namespace
}  // namespace replanbench
