#include "replanbench/common/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace replanbench {
namespace {

TEST(RngTest, SameSeedSameStream) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
}

TEST(RngTest, Mt19937_64IsTheStandardEngine) {
  // the standard fixes the 10000th output of a default-seeded mt19937_64
  std::mt19937_64 e;
  e.discard(9999);
  EXPECT_EQ(e(), 9981545732273789042ULL);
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
