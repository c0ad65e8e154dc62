// Joint trajectories to track: a stop-at-every-waypoint trapezoidal parameterisation and linear
// segments with parabolic blends (LSPB) through the waypoints. Units: rad, rad/s, rad/s^2, s.
// Pure values: thread-safe once made. Errors: RB_CHECK on bad inputs (no waypoint, a blend
// fraction outside (0, 1]).
#pragma once

#include <cstddef>
#include <vector>

#include "replanbench/robot/arm.h"

namespace replanbench::plan {

using robot::VecX;

// A joint trajectory over [0, Duration()]: position and velocity at time t (clamped).
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double Duration() const = 0;
  virtual VecX Position(double t) const = 0;
  virtual VecX Velocity(double t) const = 0;
};

// A time-parameterised joint trajectory. Each path segment gets a synchronised trapezoidal
// profile in its path parameter that starts and ends at rest, within every joint's velocity and
// acceleration limit (a simple, conservative parameterisation: the arm stops at each waypoint).
struct TimedTrajectory : Trajectory {
  std::vector<VecX> waypoints;
  std::vector<double> times;    // arrival time of each waypoint, s; times[0] = 0
  std::vector<double> sd_max;   // per segment: peak ds/dt of the path parameter s in [0, 1]
  std::vector<double> sdd_max;  // per segment: ds/dt^2 limit
  double Duration() const override { return times.empty() ? 0.0 : times.back(); }
  VecX Position(double t) const override;
  VecX Velocity(double t) const override;
};

// Linear segments with parabolic blends through the interior waypoints (LSPB): each segment is
// crossed at constant velocity within every joint's limit, and at each interior waypoint the
// velocity changes over a blend at the acceleration limit, so the arm does not stop there; it
// starts and ends at rest on the first and last waypoint. A blend cuts its waypoint's corner
// (the curve stays within the triangle of the two half-segments, at most |dv| t_b / 8 from the
// waypoint) and spans at most `max_blend_fraction` of each adjacent segment, so the end segments'
// first and last parts are followed exactly (a grasp's retreat and approach stay straight there).
// Segments are slowed where blends would overlap. The caller checks the curve for collisions.
struct BlendedTrajectory : Trajectory {
  std::vector<VecX> waypoints;  // q_0 .. q_n
  std::vector<double> tau;      // when the segment lines meet at each waypoint, s
  std::vector<VecX> velocity;   // n + 2: rest, each segment's velocity, rest
  std::vector<double> blend;    // n + 1: blend duration at each waypoint, s
  double Duration() const override { return tau.empty() ? 0.0 : tau.back() + 0.5 * blend.back(); }
  VecX Position(double t) const override;
  VecX Velocity(double t) const override;
  // Bound on how far the curve passes from interior waypoint k (per joint, rad): |dv| t_b / 8.
  double CornerCut(std::size_t k) const {
    return (velocity[k + 1] - velocity[k]).cwiseAbs().maxCoeff() * blend[k] / 8.0;
  }
};

BlendedTrajectory BlendThrough(const std::vector<VecX>& waypoints, const VecX& max_velocity,
                               const VecX& max_acceleration, double max_blend_fraction = 0.5);

// Scalar limits for every joint (rad/s, rad/s^2).
TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, double max_velocity = 1.0,
                                 double max_acceleration = 1.5);
// Per-joint limits.
TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, const VecX& max_velocity,
                                 const VecX& max_acceleration);

}  // namespace replanbench::plan
