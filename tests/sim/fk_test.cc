// Forward kinematics of models/nextage.xml against the reference sheet's FK table
// (../shared/reference/nextage-cell.md, section 5): the ARM_JOINT5_Link origin in WAIST.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sim_test_util.h"

namespace replanbench::sim {
namespace {

using testing::Cell;

constexpr double kTol = 1e-4;
constexpr double kDeg = M_PI / 180.0;

struct FkRow {
  const char* what;
  const char* arm;
  double q[6];  // rad
  double p[3];  // expected ARM_JOINT5_Link origin in WAIST, m
};

class FkTest : public testing::NoWarningsTest {};

void SetArm(const World& w, mjData* d, const std::string& arm, const double* q) {
  for (int i = 0; i < 6; ++i) {
    d->qpos[w.JointQposAddress(arm + "_JOINT" + std::to_string(i))] = q[i];
  }
}

TEST_F(FkTest, MatchesEveryRowOfTheReferenceTable) {
  const FkRow rows[] = {
      {"all zeros", "LARM", {0, 0, 0, 0, 0, 0}, {-0.077000, 0.087942, -0.209699}},
      {"all zeros (mirror)", "RARM", {0, 0, 0, 0, 0, 0}, {-0.077000, -0.087942, -0.209699}},
      {"initial pose L",
       "LARM",
       {0.6 * kDeg, 0, -100 * kDeg, -15.2 * kDeg, 9.4 * kDeg, -3.2 * kDeg},
       {0.325575, 0.182363, 0.067625}},
      {"initial pose R",
       "RARM",
       {-0.6 * kDeg, 0, -100 * kDeg, 15.2 * kDeg, 9.4 * kDeg, 3.2 * kDeg},
       {0.325575, -0.182363, 0.067625}},
      {"Gazebo start L", "LARM", {0, 0, -1.6, 0, 0, 0}, {0.327110, 0.154594, 0.039049}},
      {"Gazebo start R", "RARM", {0, 0, -1.6, 0, 0, 0}, {0.327110, -0.154594, 0.039049}},
  };
  auto world = Cell();
  for (const FkRow& row : rows) {
    Sim& sim = MakeSim(world);
    SetArm(*world, sim.data(), row.arm, row.q);
    sim.Forward();
    const int body = world->BodyId(std::string(row.arm) + "_JOINT5_Link");
    const double* p = sim.data()->xpos + 3 * body;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p[k], row.p[k], kTol) << row.what << " axis " << k;
    }
    // the flange site sits at the link origin
    const double* s = sim.data()->site_xpos + 3 * world->SiteId(std::string(row.arm) + "_flange");
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s[k], p[k], 1e-12);
  }
}

TEST_F(FkTest, InitialPoseOrientationMatchesTheReference) {
  auto world = Cell();
  Sim& sim = MakeSim(world);
  const double q[6] = {0.6 * kDeg, 0, -100 * kDeg, -15.2 * kDeg, 9.4 * kDeg, -3.2 * kDeg};
  SetArm(*world, sim.data(), "LARM", q);
  sim.Forward();
  const double* wxyz = sim.data()->xquat + 4 * world->BodyId("LARM_JOINT5_Link");
  // reference (x y z w) = (-0.00011, -0.70773, -0.00002, 0.70648), 5 significant digits
  const double ref[4] = {0.70648, -0.00011, -0.70773, -0.00002};
  const double dot =
      std::abs(wxyz[0] * ref[0] + wxyz[1] * ref[1] + wxyz[2] * ref[2] + wxyz[3] * ref[3]);
  EXPECT_NEAR(dot, 1.0, 1e-4);
}

TEST_F(FkTest, IntermediateFramesAtZeroPosture) {
  auto world = Cell();
  Sim& sim = MakeSim(world);
  sim.Forward();
  const struct {
    const char* body;
    double p[3];
  } frames[] = {{"LARM_JOINT0_Link", {0, 0.145, 0.370296}},
                {"LARM_JOINT2_Link", {0, 0.172058, 0.104227}},
                {"LARM_JOINT3_Link", {-0.03, 0.172058, 0.104227}},
                {"LARM_JOINT4_Link", {-0.03, 0.111236, -0.122766}}};
  for (const auto& f : frames) {
    const double* p = sim.data()->xpos + 3 * world->BodyId(f.body);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k], f.p[k], kTol) << f.body << " axis " << k;
  }
}

TEST_F(FkTest, TcpIsOnTheApproachAxisBetweenThePads) {
  auto world = Cell();
  Sim& sim = MakeSim(world);
  sim.Forward();
  const mjData* d = sim.data();
  for (const std::string arm : {"LARM", "RARM"}) {
    const double* f = d->site_xpos + 3 * world->SiteId(arm + "_flange");
    const double* R = d->site_xmat + 9 * world->SiteId(arm + "_flange");
    const double* t = d->site_xpos + 3 * world->SiteId(arm + "_tcp");
    const double* Rt = d->site_xmat + 9 * world->SiteId(arm + "_tcp");
    // tcp = flange + 0.1945 * (-x_flange); tcp z (column 2) = flange -x (column 0)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(t[k], f[k] - 0.1945 * R[3 * k + 0], 1e-9);
      EXPECT_NEAR(Rt[3 * k + 2], -R[3 * k + 0], 1e-9);
    }
    // pads are symmetric about the tcp along its x axis
    const double* pa = d->geom_xpos + 3 * world->GeomId(arm + "_gripper_pad_a");
    const double* pb = d->geom_xpos + 3 * world->GeomId(arm + "_gripper_pad_b");
    double along_x = 0;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(0.5 * (pa[k] + pb[k]), t[k], 1e-9);
      along_x += (pa[k] - t[k]) * Rt[3 * k + 0];
    }
    EXPECT_NEAR(along_x, 0.07 + 0.00375, 1e-9) << "open pads: 140 mm between the faces";
  }
}

}  // namespace
}  // namespace replanbench::sim
