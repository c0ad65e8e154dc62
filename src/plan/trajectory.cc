#include "replanbench/plan/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "replanbench/common/check.h"

namespace replanbench::plan {

namespace {

// trapezoid in s from 0 to 1: duration for peak rate v and acceleration a
double ProfileDuration(double v, double a) {
  if (v * v / a <= 1.0) return 1.0 / v + v / a;
  return 2.0 * std::sqrt(1.0 / a);
}

// s and ds/dt at time t of a trapezoid of duration T
void Profile(double t, double T, double v, double a, double* s, double* sd) {
  double vp = v, ta = v / a;
  if (v * v / a > 1.0) {
    ta = T / 2.0;
    vp = a * ta;
  }
  double x, xd;
  if (t < ta) {
    x = 0.5 * a * t * t;
    xd = a * t;
  } else if (t < T - ta) {
    x = 0.5 * a * ta * ta + vp * (t - ta);
    xd = vp;
  } else {
    const double r = T - t;
    x = 1.0 - 0.5 * a * r * r;
    xd = a * r;
  }
  *s = std::clamp(x, 0.0, 1.0);
  *sd = xd;
}

std::size_t SegmentAt(const TimedTrajectory& tr, double t) {
  std::size_t k = 1;
  while (k + 1 < tr.times.size() && t > tr.times[k]) ++k;
  return k;
}

}  // namespace

TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, double v, double a) {
  RB_CHECK(!waypoints.empty());
  const int n = static_cast<int>(waypoints.front().size());
  return TimeParameterize(waypoints, VecX::Constant(n, v), VecX::Constant(n, a));
}

TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, const VecX& vmax,
                                 const VecX& amax) {
  TimedTrajectory traj;
  traj.waypoints = waypoints;
  traj.times.push_back(0.0);
  for (std::size_t k = 1; k < waypoints.size(); ++k) {
    const VecX d = (waypoints[k] - waypoints[k - 1]).cwiseAbs();
    double v = std::numeric_limits<double>::infinity(), a = v;
    for (int j = 0; j < d.size(); ++j) {
      if (d[j] <= 1e-12) continue;
      v = std::min(v, vmax[j] / d[j]);
      a = std::min(a, amax[j] / d[j]);
    }
    double T = 0.0;
    if (std::isinf(v)) {
      v = a = 1.0;
    } else {
      T = ProfileDuration(v, a);
    }
    traj.sd_max.push_back(v);
    traj.sdd_max.push_back(a);
    traj.times.push_back(traj.times.back() + T);
  }
  return traj;
}

VecX TimedTrajectory::Position(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0) return waypoints.front();
  if (t >= Duration()) return waypoints.back();
  const std::size_t k = SegmentAt(*this, t);
  const double T = times[k] - times[k - 1];
  if (T <= 0.0) return waypoints[k];
  double s, sd;
  Profile(t - times[k - 1], T, sd_max[k - 1], sdd_max[k - 1], &s, &sd);
  return waypoints[k - 1] + s * (waypoints[k] - waypoints[k - 1]);
}

VecX TimedTrajectory::Velocity(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0 || t >= Duration()) {
    return VecX::Zero(waypoints.front().size());
  }
  const std::size_t k = SegmentAt(*this, t);
  const double T = times[k] - times[k - 1];
  if (T <= 0.0) return VecX::Zero(waypoints.front().size());
  double s, sd;
  Profile(t - times[k - 1], T, sd_max[k - 1], sdd_max[k - 1], &s, &sd);
  return sd * (waypoints[k] - waypoints[k - 1]);
}

BlendedTrajectory BlendThrough(const std::vector<VecX>& waypoints, const VecX& vmax,
                               const VecX& amax, double max_blend_fraction) {
  RB_CHECK(!waypoints.empty());
  RB_CHECK(max_blend_fraction > 0.0 && max_blend_fraction <= 1.0);
  BlendedTrajectory tr;
  // drop repeated waypoints (a zero-length segment has no direction)
  for (const VecX& q : waypoints) {
    if (tr.waypoints.empty() || (q - tr.waypoints.back()).cwiseAbs().maxCoeff() > 1e-12) {
      tr.waypoints.push_back(q);
    }
  }
  const std::size_t n = tr.waypoints.size() - 1;  // segments
  const int dof = static_cast<int>(tr.waypoints.front().size());
  const VecX rest = VecX::Zero(dof);
  if (n == 0) {
    tr.tau = {0.0};
    tr.velocity = {rest, rest};
    tr.blend = {0.0};
    return tr;
  }
  // segment durations: the slowest joint at its velocity limit, slowed until the blends fit
  std::vector<double> T(n);
  for (std::size_t i = 0; i < n; ++i) {
    const VecX d = (tr.waypoints[i + 1] - tr.waypoints[i]).cwiseAbs();
    T[i] = 1e-9;
    for (int j = 0; j < dof; ++j) T[i] = std::max(T[i], d[j] / vmax[j]);
  }
  auto blend_time = [&](const VecX& dv) {
    double tb = 0.0;
    for (int j = 0; j < dof; ++j) tb = std::max(tb, std::abs(dv[j]) / amax[j]);
    return tb;
  };
  const double f = max_blend_fraction;
  for (int iteration = 0;; ++iteration) {
    tr.velocity.assign(1, rest);
    for (std::size_t i = 0; i < n; ++i) {
      tr.velocity.push_back((tr.waypoints[i + 1] - tr.waypoints[i]) / T[i]);
    }
    tr.velocity.push_back(rest);
    tr.blend.resize(n + 1);
    for (std::size_t k = 0; k <= n; ++k) {
      tr.blend[k] = blend_time(tr.velocity[k + 1] - tr.velocity[k]);
    }
    bool fits = true;
    for (std::size_t i = 0; i < n; ++i) {
      const double b0 = 0.5 * tr.blend[i], b1 = 0.5 * tr.blend[i + 1];
      const bool overlap = b0 + b1 > T[i] * (1 + 1e-9);
      const bool long_in = i > 0 && b0 > f * T[i] * (1 + 1e-9);       // interior blend i
      const bool long_out = i + 1 < n && b1 > f * T[i] * (1 + 1e-9);  // interior blend i+1
      if (overlap || long_in || long_out) {
        T[i] *= 1.01;
        fits = false;
      }
    }
    if (fits) break;
    RB_CHECK_MSG(iteration < 100000, "BlendThrough: the blends do not converge");
  }
  tr.tau.assign(1, 0.5 * tr.blend[0]);
  for (std::size_t i = 0; i < n; ++i) tr.tau.push_back(tr.tau.back() + T[i]);
  return tr;
}

namespace {

// The phase of a blended trajectory at t: inside the blend of waypoint k (blend = true), or on
// the line of segment k (from waypoint k).
struct BlendPhase {
  bool blend = false;
  std::size_t k = 0;
};

BlendPhase PhaseAt(const BlendedTrajectory& tr, double t) {
  const std::size_t n = tr.waypoints.size() - 1;
  for (std::size_t k = 0; k <= n; ++k) {
    if (tr.blend[k] > 0 && std::abs(t - tr.tau[k]) <= 0.5 * tr.blend[k]) return {true, k};
    if (k < n && t < tr.tau[k + 1] - 0.5 * tr.blend[k + 1]) return {false, k};
  }
  return {true, n};
}

}  // namespace

VecX BlendedTrajectory::Position(double t) const {
  RB_CHECK(!waypoints.empty());
  t = std::clamp(t, 0.0, Duration());
  if (waypoints.size() == 1) return waypoints.front();
  const BlendPhase ph = PhaseAt(*this, t);
  const VecX& q = waypoints[ph.k];
  if (!ph.blend) return q + velocity[ph.k + 1] * (t - tau[ph.k]);
  const VecX& v_in = velocity[ph.k];
  const VecX& v_out = velocity[ph.k + 1];
  const double tb = blend[ph.k];
  const double r = t - tau[ph.k] + 0.5 * tb;  // time into the blend
  return q + v_in * (t - tau[ph.k]) + 0.5 * (v_out - v_in) / tb * r * r;
}

VecX BlendedTrajectory::Velocity(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0 || t >= Duration()) {
    return VecX::Zero(waypoints.front().size());
  }
  const BlendPhase ph = PhaseAt(*this, t);
  if (!ph.blend) return velocity[ph.k + 1];
  const VecX& v_in = velocity[ph.k];
  const VecX& v_out = velocity[ph.k + 1];
  const double tb = blend[ph.k];
  return v_in + (v_out - v_in) / tb * (t - tau[ph.k] + 0.5 * tb);
}

}  // namespace replanbench::plan
