#include "replanbench/report/stats.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include "replanbench/common/rng.h"

namespace replanbench::report {

Interval Wilson(double successes, double n, double z) {
  if (n <= 0) return {0, 1};
  const double p = successes / n;
  const double z2 = z * z;
  const double denom = 1 + z2 / n;
  const double centre = (p + z2 / (2 * n)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double IntraClusterCorrelation(const std::vector<Cluster>& clusters) {
  int k = 0;
  double n = 0, x = 0, sum_m2 = 0;
  for (const Cluster& c : clusters) {
    if (c.size <= 0) continue;
    ++k;
    n += c.size;
    x += c.successes;
    sum_m2 += double(c.size) * c.size;
  }
  if (k < 2 || n <= k) return 0;
  const double p = x / n;
  // between- and within-cluster mean squares of the 0/1 outcomes
  double ssb = 0, ssw = 0;
  for (const Cluster& c : clusters) {
    if (c.size <= 0) continue;
    const double pi = double(c.successes) / c.size;
    ssb += c.size * (pi - p) * (pi - p);
    ssw += c.successes * (1 - pi);  // sum over the cluster of (y - pi)^2
  }
  const double msb = ssb / (k - 1);
  const double msw = ssw / (n - k);
  const double m0 = (n - sum_m2 / n) / (k - 1);
  const double denom = msb + (m0 - 1) * msw;
  if (denom <= 0) return 0;
  return std::clamp((msb - msw) / denom, 0.0, 1.0);
}

ClusteredProportion ClusteredWilson(const std::vector<Cluster>& clusters, double z) {
  ClusteredProportion r;
  double sum_m2 = 0;
  for (const Cluster& c : clusters) {
    if (c.size <= 0) continue;
    r.successes += c.successes;
    r.n += c.size;
    ++r.clusters;
    sum_m2 += double(c.size) * c.size;
  }
  if (r.n == 0) return r;
  r.p = double(r.successes) / r.n;
  r.icc = IntraClusterCorrelation(clusters);
  const double m_tilde = sum_m2 / r.n;
  r.design_effect = std::max(1.0, 1 + (m_tilde - 1) * r.icc);
  r.n_effective = r.n / r.design_effect;
  r.ci = Wilson(r.p * r.n_effective, r.n_effective, z);
  return r;
}

McNemarResult McNemar(int b, int c) {
  McNemarResult r;
  r.b = b;
  r.c = c;
  const int n = b + c;
  if (n == 0) return r;
  const int k = std::min(b, c);
  // binomial(n, 1/2) probabilities in log space (n is small, but keep it exact and stable)
  auto log_pmf = [n](int i) {
    return std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) -
           n * std::log(2.0);
  };
  double tail = 0;
  for (int i = 0; i <= k; ++i) tail += std::exp(log_pmf(i));
  const double at_k = std::exp(log_pmf(k));
  r.p_exact = std::min(1.0, 2 * tail);
  r.p_mid = std::min(1.0, 2 * tail - at_k);
  return r;
}

SignFlipResult SignFlipTest(const std::vector<int>& d, std::uint64_t seed, int max_exact,
                            int draws) {
  SignFlipResult r;
  r.clusters = static_cast<int>(d.size());
  std::vector<int> nz;
  for (int x : d) {
    if (x != 0) nz.push_back(std::abs(x));
    r.statistic += x;
  }
  r.nonzero = static_cast<int>(nz.size());
  const int observed = std::abs(r.statistic);
  if (nz.empty()) return r;  // every pattern gives 0: p = 1
  if (r.nonzero <= max_exact) {
    // every sign pattern once: bit i of the mask negates nz[i]
    const std::uint64_t patterns = std::uint64_t{1} << r.nonzero;
    const int total = std::accumulate(nz.begin(), nz.end(), 0);
    std::uint64_t hits = 0;
    for (std::uint64_t mask = 0; mask < patterns; ++mask) {
      int negated = 0;
      for (int i = 0; i < r.nonzero; ++i) {
        if (mask >> i & 1) negated += nz[i];
      }
      hits += std::abs(total - 2 * negated) >= observed;
    }
    r.p = double(hits) / double(patterns);
    return r;
  }
  r.exact = false;
  r.draws = draws;
  Rng rng(seed);
  int hits = 0;
  for (int k = 0; k < draws; ++k) {
    int sum = 0;
    for (int x : nz) sum += (rng.NextU64() >> 63) ? -x : x;
    hits += std::abs(sum) >= observed;
  }
  r.p = (1.0 + hits) / (1.0 + draws);
  return r;
}

std::vector<double> HolmAdjust(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> adjusted(m);
  double running = 0;
  for (std::size_t i = 0; i < m; ++i) {
    running = std::max(running, std::min(1.0, double(m - i) * p[order[i]]));
    adjusted[order[i]] = running;
  }
  return adjusted;
}

Interval NewcombeDifference(double p1, const Interval& ci1, double p2, const Interval& ci2) {
  const double d = p1 - p2;
  return {d - std::sqrt((p1 - ci1.lo) * (p1 - ci1.lo) + (ci2.hi - p2) * (ci2.hi - p2)),
          d + std::sqrt((ci1.hi - p1) * (ci1.hi - p1) + (p2 - ci2.lo) * (p2 - ci2.lo))};
}

void ClusterSet::Add(const std::string& id, const Cluster& c) {
  Cluster& into = by_id[id];
  into.successes += c.successes;
  into.size += c.size;
}

std::vector<Cluster> ClusterSet::Clusters() const {
  std::vector<Cluster> out;
  for (const auto& [id, c] : by_id) out.push_back(c);
  return out;
}

ProportionComparison CompareWithPublished(const ClusteredProportion& ours, double published_p,
                                          double published_n, double margin) {
  ProportionComparison r;
  r.difference = ours.p - published_p;
  auto at = [&](double z) {
    const Interval mine = Wilson(ours.p * ours.n_effective, ours.n_effective, z);
    const Interval theirs = Wilson(published_p * published_n, published_n, z);
    return NewcombeDifference(ours.p, mine, published_p, theirs);
  };
  r.ci95 = at(kZ95);
  r.ci90 = at(kZ90);
  r.consistent = r.ci95.lo <= 1e-12 && r.ci95.hi >= -1e-12;
  r.equivalent = r.ci90.lo > -margin && r.ci90.hi < margin;
  return r;
}

}  // namespace replanbench::report
