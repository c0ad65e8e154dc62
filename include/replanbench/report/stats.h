// Interval estimates, paired tests and equivalence tests for the report.
//
// Proportions are binomial with clustering: the steps of one scenario share its geometry and
// instructions, and every seed replays the same scenarios, so the unit is the scenario (its
// steps under every seed: ClusterSet), not the episode. ClusteredWilson
// inflates the Wilson interval by the design effect deff = 1 + (m~ - 1) * ICC (Kish), with the
// intra-trial correlation ICC from the one-way ANOVA estimator on the 0/1 outcomes and
// m~ = sum(m_i^2) / N the size-weighted mean cluster size; the interval is Wilson's at the
// effective sample size N / deff with the observed proportion. ICC is clipped to [0, 1]; with
// one cluster, or one step per cluster, deff = 1 (plain Wilson).
//
// Pure functions: thread-safe; seeded draws (SignFlipTest) take their seed explicitly. Units:
// proportions in [0, 1]. Errors: none (an empty sample gives the interval [0, 1]).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace replanbench::report {

// z for a two-sided 95 % interval.
inline constexpr double kZ95 = 1.959963984540054;
// z for a two-sided 90 % interval: the one TOST at alpha 0.05 reads.
inline constexpr double kZ90 = 1.6448536269514722;

struct Interval {
  double lo = 0;
  double hi = 1;
};

// Wilson score interval for `successes` out of `n` (n may be fractional: an effective size).
// n == 0 gives [0, 1].
Interval Wilson(double successes, double n, double z = kZ95);

// One cluster (trial): its successes and its size.
struct Cluster {
  int successes = 0;
  int size = 0;
};

// Clusters keyed by an identity (the scenario id): Add merges a cluster into the one with the
// same id, so the episodes of one scenario under several seeds form one cluster. Clusters()
// gives them in id order.
struct ClusterSet {
  std::map<std::string, Cluster> by_id;
  void Add(const std::string& id, const Cluster& c);
  std::vector<Cluster> Clusters() const;
};

struct ClusteredProportion {
  int successes = 0;
  int n = 0;         // observations (steps)
  int clusters = 0;  // trials
  double p = 0;      // successes / n (0 when n == 0)
  double icc = 0;    // intra-cluster correlation, clipped to [0, 1]
  double design_effect = 1;
  double n_effective = 0;  // n / design_effect
  Interval ci;             // Wilson at n_effective
};

// Intra-cluster correlation of 0/1 outcomes, one-way ANOVA estimator, clipped to [0, 1].
double IntraClusterCorrelation(const std::vector<Cluster>& clusters);
ClusteredProportion ClusteredWilson(const std::vector<Cluster>& clusters, double z = kZ95);

// McNemar's test on paired binary outcomes: b = pairs where A succeeded and B failed, c = the
// reverse. Exact: two-sided binomial test of min(b, c) under Binomial(b + c, 1/2), capped at 1.
// Mid-p: the exact p minus the probability of the observed count (Fagerland et al. 2013).
struct McNemarResult {
  int b = 0;
  int c = 0;
  double p_exact = 1;
  double p_mid = 1;
};
McNemarResult McNemar(int b, int c);

// Paired sign-flip permutation test on cluster-level differences: d[i] is, for the i-th pair of
// clusters (the same trial under configurations A and B), A's successes minus B's over the
// steps both count. Under H0 (A and B exchangeable within a trial) each d[i] is as likely
// negated; the statistic is |sum d|, two-sided. With at most `max_exact` nonzero differences
// the p-value is exact (all 2^m sign patterns of the m nonzero ones); above, it is estimated
// from `draws` patterns of Rng(seed) as (1 + hits) / (1 + draws), so the same inputs and seed
// give the same p. Steps of a trial are never permuted apart, which respects the clustering.
struct SignFlipResult {
  int clusters = 0;   // pairs of trials
  int nonzero = 0;    // pairs whose difference is not 0
  int statistic = 0;  // sum of d (A - B, in steps)
  double p = 1;       // two-sided
  bool exact = true;  // false: Monte Carlo
  int draws = 0;      // Monte Carlo patterns drawn (0 when exact)
};
SignFlipResult SignFlipTest(const std::vector<int>& d, std::uint64_t seed, int max_exact = 20,
                            int draws = 100000);

// Holm's step-down adjustment of a family of p-values, returned in the input order:
// p_(i) * (m - i + 1) for the i-th smallest, made monotone and capped at 1.
std::vector<double> HolmAdjust(const std::vector<double>& p);

// Newcombe's hybrid score interval (his method 10) for p1 - p2 of two independent proportions,
// from each one's own interval (Wilson's, possibly at an effective sample size):
// [d - sqrt((p1 - l1)^2 + (u2 - p2)^2), d + sqrt((u1 - p1)^2 + (p2 - l2)^2)], d = p1 - p2.
Interval NewcombeDifference(double p1, const Interval& ci1, double p2, const Interval& ci2);

// The comparison of a clustered proportion with a published one of `n` independent trials
// (no design effect borrowed): the 95 % Newcombe interval of the difference (consistent: it
// covers 0) and the equivalence test TOST at +-margin, alpha 0.05 (equivalent: the 90 %
// Newcombe interval lies inside (-margin, +margin)). The clustered side uses Wilson at its
// effective size at each z; the published side Wilson at n.
struct ProportionComparison {
  double difference = 0;  // p1 - p2
  Interval ci95, ci90;
  bool consistent = false;
  bool equivalent = false;
};
inline constexpr double kEquivalenceMargin = 0.10;
ProportionComparison CompareWithPublished(const ClusteredProportion& ours, double published_p,
                                          double published_n, double margin = kEquivalenceMargin);

}  // namespace replanbench::report
