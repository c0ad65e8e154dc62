#include "replanbench/report/stats.h"

#include <gtest/gtest.h>

namespace replanbench::report {
namespace {

// Reference values: Newcombe (1998), "Two-sided confidence intervals for the single proportion",
// Table I (Wilson score method, 95 %), and the closed form for the others.
TEST(WilsonTest, MatchesPublishedValues) {
  struct Case {
    double x, n, lo, hi;
  };
  const Case cases[] = {{0, 10, 0.0, 0.277533},        {5, 10, 0.236593, 0.763407},
                        {9, 10, 0.595850, 0.982124},   {20, 20, 0.838875, 1.0},
                        {94, 100, 0.875232, 0.972214}, {1, 1, 0.206549, 1.0}};
  for (const Case& c : cases) {
    const Interval ci = Wilson(c.x, c.n);
    EXPECT_NEAR(ci.lo, c.lo, 1e-6) << c.x << "/" << c.n;
    EXPECT_NEAR(ci.hi, c.hi, 1e-6) << c.x << "/" << c.n;
  }
  const Interval empty = Wilson(0, 0);
  EXPECT_EQ(empty.lo, 0);
  EXPECT_EQ(empty.hi, 1);
}

TEST(WilsonTest, IntervalContainsTheEstimateAndShrinksWithN) {
  for (int n = 1; n <= 200; n += 7) {
    for (int x = 0; x <= n; x += std::max(1, n / 5)) {
      const Interval ci = Wilson(x, n);
      EXPECT_LE(ci.lo, double(x) / n + 1e-12);
      EXPECT_GE(ci.hi, double(x) / n - 1e-12);
    }
  }
  EXPECT_LT(Wilson(50, 100).hi - Wilson(50, 100).lo, Wilson(5, 10).hi - Wilson(5, 10).lo);
}

TEST(ClusteredWilsonTest, SingletonClustersGivePlainWilson) {
  std::vector<Cluster> clusters;
  for (int i = 0; i < 10; ++i) clusters.push_back({i < 9 ? 1 : 0, 1});
  const ClusteredProportion cp = ClusteredWilson(clusters);
  EXPECT_EQ(cp.successes, 9);
  EXPECT_EQ(cp.n, 10);
  EXPECT_EQ(cp.clusters, 10);
  EXPECT_DOUBLE_EQ(cp.design_effect, 1.0);
  EXPECT_NEAR(cp.ci.lo, 0.595850, 1e-6);
  EXPECT_NEAR(cp.ci.hi, 0.982124, 1e-6);
}

TEST(ClusteredWilsonTest, IccFromTheAnovaEstimator) {
  // (4/4, 0/4, 2/4): MSB = 1, MSW = 1/9, m0 = 4 -> ICC = (1 - 1/9) / (1 + 3/9) = 2/3
  const std::vector<Cluster> clusters = {{4, 4}, {0, 4}, {2, 4}};
  EXPECT_NEAR(IntraClusterCorrelation(clusters), 2.0 / 3.0, 1e-12);
  const ClusteredProportion cp = ClusteredWilson(clusters);
  EXPECT_NEAR(cp.design_effect, 3.0, 1e-12);  // 1 + (4 - 1) * 2/3
  EXPECT_NEAR(cp.n_effective, 4.0, 1e-12);
  const Interval plain = Wilson(2, 4);
  EXPECT_NEAR(cp.ci.lo, plain.lo, 1e-12);
  EXPECT_NEAR(cp.ci.hi, plain.hi, 1e-12);
}

TEST(ClusteredWilsonTest, PerfectlyClusteredAndUnclusteredExtremes) {
  // every trial all-or-nothing: ICC = 1, deff = cluster size
  const ClusteredProportion all = ClusteredWilson({{5, 5}, {0, 5}, {5, 5}, {0, 5}});
  EXPECT_NEAR(all.icc, 1.0, 1e-12);
  EXPECT_NEAR(all.design_effect, 5.0, 1e-12);
  // identical trials: negative ANOVA estimate clipped to 0, deff 1
  const ClusteredProportion same = ClusteredWilson({{2, 4}, {2, 4}, {2, 4}});
  EXPECT_EQ(same.icc, 0.0);
  EXPECT_EQ(same.design_effect, 1.0);
  // all successes: no variance at all
  const ClusteredProportion perfect = ClusteredWilson({{5, 5}, {5, 5}});
  EXPECT_EQ(perfect.p, 1.0);
  EXPECT_EQ(perfect.design_effect, 1.0);
  EXPECT_NEAR(perfect.ci.lo, Wilson(10, 10).lo, 1e-12);
  // clustering widens the interval
  const ClusteredProportion wide = ClusteredWilson({{4, 4}, {0, 4}, {2, 4}});
  EXPECT_GT(wide.ci.hi - wide.ci.lo, Wilson(6, 12).hi - Wilson(6, 12).lo);
  EXPECT_EQ(ClusteredWilson({}).n, 0);
}

TEST(McNemarTest, ExactAndMidPAgainstKnownValues) {
  // exact p = 2 * P(X <= min(b, c)), X ~ Binomial(b + c, 1/2); mid-p subtracts P(X = min)
  struct Case {
    int b, c;
    double exact, mid;
  };
  const Case cases[] = {{1, 5, 0.21875, 0.125},
                        {0, 5, 0.0625, 0.03125},
                        {3, 3, 1.0, 1.0},
                        {2, 10, 0.03857421875, 0.0224609375},
                        {7, 1, 0.0703125, 0.0390625},
                        {0, 0, 1.0, 1.0}};
  for (const Case& c : cases) {
    const McNemarResult r = McNemar(c.b, c.c);
    EXPECT_EQ(r.b, c.b);
    EXPECT_EQ(r.c, c.c);
    EXPECT_NEAR(r.p_exact, c.exact, 1e-12) << c.b << "," << c.c;
    EXPECT_NEAR(r.p_mid, c.mid, 1e-12) << c.b << "," << c.c;
  }
  // symmetric in b and c
  EXPECT_DOUBLE_EQ(McNemar(2, 9).p_exact, McNemar(9, 2).p_exact);
}

TEST(SignFlipTest, ExactByHand) {
  // d = {1, 2, -1}: sum 2; of the 8 sign patterns, sums 4 2 0 -2 2 0 -2 -4: six reach |2|
  const SignFlipResult r = SignFlipTest({1, 2, -1}, 1);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.clusters, 3);
  EXPECT_EQ(r.nonzero, 3);
  EXPECT_EQ(r.statistic, 2);
  EXPECT_DOUBLE_EQ(r.p, 0.75);
  // five trials all one step better: only the two uniform patterns reach |5|: 2 / 32
  EXPECT_DOUBLE_EQ(SignFlipTest({1, 1, 1, 1, 1}, 1).p, 0.0625);
  // zero differences carry no sign: {0, 3, 0} is one pattern pair, p = 1
  const SignFlipResult z = SignFlipTest({0, 3, 0}, 1);
  EXPECT_EQ(z.nonzero, 1);
  EXPECT_DOUBLE_EQ(z.p, 1.0);
  EXPECT_DOUBLE_EQ(SignFlipTest({0, 0}, 1).p, 1.0);
  EXPECT_DOUBLE_EQ(SignFlipTest({}, 1).p, 1.0);
}

TEST(SignFlipTest, MonteCarloIsSeededAndClose) {
  const SignFlipResult a = SignFlipTest({1, 1, 1, 1, 1}, 42, /*max_exact=*/2, 20000);
  const SignFlipResult b = SignFlipTest({1, 1, 1, 1, 1}, 42, 2, 20000);
  EXPECT_FALSE(a.exact);
  EXPECT_EQ(a.draws, 20000);
  EXPECT_EQ(a.p, b.p);  // same seed, same p
  EXPECT_NEAR(a.p, 0.0625, 0.01);
  EXPECT_GT(a.p, 0.0);  // (1 + hits) / (1 + draws) is never 0
}

TEST(HolmTest, ByHand) {
  // sorted 0.005 0.01 0.03 0.04 times 4 3 2 1: 0.02 0.03 0.06 0.04, then monotone: 0.06
  const std::vector<double> adj = HolmAdjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_NEAR(adj[0], 0.03, 1e-12);
  EXPECT_NEAR(adj[1], 0.06, 1e-12);
  EXPECT_NEAR(adj[2], 0.06, 1e-12);
  EXPECT_NEAR(adj[3], 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(HolmAdjust({0.6, 0.9})[1], 1.0);  // capped at 1
  EXPECT_TRUE(HolmAdjust({}).empty());
}

TEST(NewcombeTest, NewcombesOwnExample) {
  // Newcombe (1998), Stat Med 17:873, Table II: 56/70 vs 48/80, method 10: 0.0524 to 0.3339
  const Interval d = NewcombeDifference(56.0 / 70, Wilson(56, 70), 48.0 / 80, Wilson(48, 80));
  EXPECT_NEAR(d.lo, 0.0524, 5e-5);
  EXPECT_NEAR(d.hi, 0.3339, 5e-5);
  // 9/10 vs 3/10, by hand from the two Wilson intervals
  const Interval e = NewcombeDifference(0.9, Wilson(9, 10), 0.3, Wilson(3, 10));
  EXPECT_NEAR(e.lo, 0.170523, 1e-6);
  EXPECT_NEAR(e.hi, 0.809018, 1e-6);
}

}  // namespace
}  // namespace replanbench::report

namespace replanbench::report {
namespace {

TEST(ClusterSetTest, EpisodesOfOneScenarioFormOneCluster) {
  ClusterSet set;
  set.Add("table3/trial_01", {4, 5});  // seed 0
  set.Add("table3/trial_02", {5, 5});
  set.Add("table3/trial_01", {3, 5});  // seed 1 replays trial_01
  const std::vector<Cluster> c = set.Clusters();
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].successes, 7);
  EXPECT_EQ(c[0].size, 10);
  EXPECT_EQ(c[1].size, 5);
}

// Hand-made proportions against a published one of n = 100 (no design effect on its side).
TEST(CompareWithPublishedTest, ConsistentAndEquivalentAreToldApart) {
  auto plain = [](int x, int n) {
    std::vector<Cluster> c;
    for (int i = 0; i < n; ++i) c.push_back({i < x ? 1 : 0, 1});
    return ClusteredWilson(c);
  };
  // 500 steps at 90 % against 90 % of 100: consistent and equivalent (the paper's side
  // alone spans about +-6 pp at 90 %)
  const ProportionComparison same = CompareWithPublished(plain(450, 500), 0.90, 100);
  EXPECT_TRUE(same.consistent);
  EXPECT_TRUE(same.equivalent);
  EXPECT_GT(same.ci90.lo, -0.10);
  EXPECT_LT(same.ci90.hi, 0.10);
  EXPECT_LT(same.ci95.lo, same.ci90.lo);  // the 95 % interval is the wider
  // 72 % against 61 % of 100: the 95 % interval covers 0 (consistent) but a difference of
  // 10 pp or more is not rejected (not equivalent)
  const ProportionComparison wide = CompareWithPublished(plain(36, 50), 0.61, 100);
  EXPECT_NEAR(wide.difference, 0.11, 1e-12);
  EXPECT_TRUE(wide.consistent);
  EXPECT_FALSE(wide.equivalent);
  // 82 % of 500 against 94 % of 100: neither
  const ProportionComparison far = CompareWithPublished(plain(410, 500), 0.94, 100);
  EXPECT_FALSE(far.consistent);
  EXPECT_FALSE(far.equivalent);
  // clustering widens this run's side: the same counts in 20 all-or-nothing clusters of 25
  // are no longer equivalent to 90 % of 100
  std::vector<Cluster> lumpy;
  for (int i = 0; i < 20; ++i) lumpy.push_back({i < 18 ? 25 : 0, 25});
  const ClusteredProportion cp = ClusteredWilson(lumpy);
  EXPECT_NEAR(cp.p, 0.9, 1e-12);
  EXPECT_GT(cp.design_effect, 20.0);
  const ProportionComparison clustered = CompareWithPublished(cp, 0.90, 100);
  EXPECT_TRUE(clustered.consistent);
  EXPECT_FALSE(clustered.equivalent);
  // the published side uses its own n: a smaller n widens the interval
  const ProportionComparison small_n = CompareWithPublished(plain(450, 500), 0.90, 20);
  EXPECT_LT(small_n.ci95.lo, same.ci95.lo);
}

}  // namespace
}  // namespace replanbench::report
