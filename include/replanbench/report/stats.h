// Interval estimates and paired tests for the report.
//
// Proportions are binomial with clustering: the five steps of one trial (one episode) share a
// scenario, a context and a model's tendencies, so they are not independent. ClusteredWilson
// inflates the Wilson interval by the design effect deff = 1 + (m~ - 1) * ICC (Kish), with the
// intra-trial correlation ICC from the one-way ANOVA estimator on the 0/1 outcomes and
// m~ = sum(m_i^2) / N the size-weighted mean cluster size; the interval is Wilson's at the
// effective sample size N / deff with the observed proportion. ICC is clipped to [0, 1]; with
// one cluster, or one step per cluster, deff = 1 (plain Wilson).
#pragma once

#include <cstdint>
#include <vector>

namespace replanbench::report {

// z for a two-sided 95 % interval.
inline constexpr double kZ95 = 1.959963984540054;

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

}  // namespace replanbench::report
