#include "replanbench/plan/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace replanbench::plan {
namespace {

TEST(TimeParameterizeTest, RespectsVelocityAndAccelerationLimits) {
  std::vector<VecX> wps = {VecX::Zero(3), (VecX(3) << 1.0, -0.5, 0.2).finished(),
                           (VecX(3) << 1.1, -0.4, 0.2).finished(),
                           (VecX(3) << -0.5, 0.5, 1.0).finished()};
  const TimedTrajectory tr = TimeParameterize(wps, 1.0, 1.5);
  EXPECT_EQ(tr.Position(0.0), wps.front());
  EXPECT_EQ(tr.Position(tr.Duration()), wps.back());
  for (std::size_t k = 0; k < wps.size(); ++k) {
    EXPECT_NEAR((tr.Position(tr.times[k]) - wps[k]).norm(), 0.0, 1e-9);
  }
  const double dt = 1e-3;
  VecX v_prev = tr.Velocity(0.0);
  for (double t = dt; t <= tr.Duration(); t += dt) {
    const VecX v = tr.Velocity(t);
    const VecX fd = (tr.Position(t) - tr.Position(t - dt)) / dt;
    EXPECT_LE(v.cwiseAbs().maxCoeff(), 1.0 + 1e-9);
    EXPECT_LE(fd.cwiseAbs().maxCoeff(), 1.0 + 1e-6);
    EXPECT_LE(((v - v_prev) / dt).cwiseAbs().maxCoeff(), 1.5 + 1e-6);
    v_prev = v;
  }
}

// up, across, down: the shape of a regrasp (retreat, transfer, approach)
std::vector<VecX> RegraspShape() {
  return {VecX::Zero(3), (VecX(3) << 0.0, 0.42, 0.0).finished(),
          (VecX(3) << 0.6, 0.42, 0.3).finished(), (VecX(3) << 0.6, 0.0, 0.3).finished()};
}

TEST(BlendThroughTest, WithinLimitsFromRestToRest) {
  const std::vector<VecX> wps = RegraspShape();
  const VecX vmax = (VecX(3) << 1.0, 0.8, 1.0).finished();
  const VecX amax = VecX::Constant(3, 1.5);
  const BlendedTrajectory tr = BlendThrough(wps, vmax, amax);
  EXPECT_EQ(tr.Position(0.0), wps.front());
  EXPECT_NEAR((tr.Position(tr.Duration()) - wps.back()).norm(), 0.0, 1e-12);
  EXPECT_EQ(tr.Velocity(0.0).norm(), 0.0);
  EXPECT_EQ(tr.Velocity(tr.Duration()).norm(), 0.0);
  const double dt = 1e-4;
  VecX v_prev = tr.Velocity(0.0);
  for (double t = dt; t <= tr.Duration(); t += dt) {
    const VecX v = tr.Velocity(t);
    const VecX fd = (tr.Position(t) - tr.Position(t - dt)) / dt;
    for (int j = 0; j < 3; ++j) {
      EXPECT_LE(std::abs(v[j]), vmax[j] + 1e-9) << "t " << t;
      EXPECT_LE(std::abs(fd[j]), vmax[j] + 1e-6) << "t " << t;
      EXPECT_LE(std::abs(v[j] - v_prev[j]) / dt, amax[j] + 1e-6) << "t " << t;  // continuous
    }
    EXPECT_NEAR((fd - v).cwiseAbs().maxCoeff(), 0.0, 2e-3) << "t " << t;
    v_prev = v;
  }
}

TEST(BlendThroughTest, FasterThanStoppingAndKeepsTheEndsStraight) {
  const std::vector<VecX> wps = RegraspShape();
  const BlendedTrajectory tr = BlendThrough(wps, VecX::Constant(3, 1.0), VecX::Constant(3, 1.5));
  const TimedTrajectory stop = TimeParameterize(wps, 1.0, 1.5);
  EXPECT_LT(tr.Duration(), 0.85 * stop.Duration());
  // the first and the last half-segment lie on their segment's line
  const VecX up = wps[1] - wps[0], down = wps[3] - wps[2];
  for (double t = 0; t <= tr.Duration(); t += 1e-3) {
    const VecX q = tr.Position(t);
    const double s_up = (q - wps[0]).dot(up) / up.squaredNorm();
    if ((q - wps[0]).norm() < 0.5 * up.norm() && s_up <= 0.5) {
      EXPECT_NEAR((q - wps[0] - s_up * up).norm(), 0.0, 1e-9) << "t " << t;
    }
    const double s_down = (wps[3] - q).dot(-down) / down.squaredNorm();
    if ((wps[3] - q).norm() < 0.5 * down.norm() && s_down <= 0.5) {
      EXPECT_NEAR((wps[3] - q + s_down * down).norm(), 0.0, 1e-9) << "t " << t;
    }
  }
  // and the corners are cut by at most |dv| t_b / 8
  for (std::size_t k = 1; k + 1 < wps.size(); ++k) {
    double nearest = 1e9;
    for (double t = 0; t <= tr.Duration(); t += 1e-4) {
      nearest = std::min(nearest, (tr.Position(t) - wps[k]).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(nearest, tr.CornerCut(k) + 1e-3) << "waypoint " << k;
    EXPECT_GT(tr.blend[k], 0.0);
  }
}

TEST(BlendThroughTest, TwoWaypointsIsARestToRestLine) {
  const std::vector<VecX> wps = {VecX::Zero(2), (VecX(2) << 0.3, -0.1).finished()};
  const BlendedTrajectory tr = BlendThrough(wps, VecX::Constant(2, 1.0), VecX::Constant(2, 1.5));
  for (double t = 0; t <= tr.Duration(); t += 1e-3) {
    const VecX q = tr.Position(t);
    EXPECT_NEAR(q[0] * -0.1 - q[1] * 0.3, 0.0, 1e-12);  // on the line
  }
  EXPECT_NEAR((tr.Position(tr.Duration()) - wps[1]).norm(), 0.0, 1e-12);
  // triangular profile: 2 sqrt(d / a)
  EXPECT_NEAR(tr.Duration(), 2.0 * std::sqrt(0.3 / 1.5), 0.02);
}

}  // namespace
}  // namespace replanbench::plan
