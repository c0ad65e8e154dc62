#include "replanbench/report/stats.h"

#include <algorithm>
#include <cmath>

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

}  // namespace replanbench::report
