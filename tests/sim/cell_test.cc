// The cell model: clean load, the names other modules code against, keyframes at rest,
// grippers that hold, drivers that stay in their slots.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "sim_test_util.h"

namespace replanbench::sim {
namespace {

using testing::Cell;

class CellTest : public testing::NoWarningsTest {};

const char* const kKeyframes[] = {"home", "fixation", "tools"};
const char* const kDrivers[] = {"driver_2", "driver_2_5", "driver_3",
                                "driver_4", "driver_5",   "driver_6"};

TEST_F(CellTest, LoadsWithoutWarnings) {
  auto world = Cell();
  EXPECT_TRUE(world->load_warnings().empty());
  for (const char* key : kKeyframes) {
    Sim& sim = MakeSim();
    sim.ResetToKeyframe(key);
    sim.Step(1);
  }
}

TEST_F(CellTest, HasEveryNameOfTheContract) {
  auto w = Cell();
  for (const char* j : {"CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1"}) {
    EXPECT_NO_THROW(w->JointId(j));
    EXPECT_NO_THROW(w->ActuatorId(j));
  }
  for (const std::string arm : {"LARM", "RARM"}) {
    for (int i = 0; i < 6; ++i) {
      const std::string j = arm + "_JOINT" + std::to_string(i);
      EXPECT_NO_THROW(w->JointId(j));
      EXPECT_NO_THROW(w->ActuatorId(j));
      EXPECT_NO_THROW(w->BodyId(j + "_Link"));
      // each joint at its body's origin
      EXPECT_EQ(w->model()->jnt_bodyid[w->JointId(j)], w->BodyId(j + "_Link"));
      const double* jp = w->model()->jnt_pos + 3 * w->JointId(j);
      EXPECT_EQ(jp[0] * jp[0] + jp[1] * jp[1] + jp[2] * jp[2], 0.0);
    }
    EXPECT_NO_THROW(w->SiteId(arm + "_flange"));
    EXPECT_NO_THROW(w->SiteId(arm + "_tcp"));
    EXPECT_NO_THROW(w->ActuatorId(arm + "_gripper"));
    EXPECT_NO_THROW(w->BodyId(arm + "_gripper_base"));
  }
  for (const char* b : {"WAIST", "CHEST_JOINT0_Link", "HEAD_JOINT0_Link", "HEAD_JOINT1_Link",
                        "extrusion_300", "extrusion_200", "shelf", "tool_stand", "bracket_0"}) {
    EXPECT_NO_THROW(w->BodyId(b)) << b;
  }
  for (int i = 0; i < 6; ++i) EXPECT_NO_THROW(w->SiteId("slot_" + std::to_string(i)));
  for (const char* d : kDrivers) EXPECT_NO_THROW(w->BodyId(d));
  EXPECT_NO_THROW(w->SiteId("handover"));
  for (const char* c : {"webcam", "head_left", "head_right"}) EXPECT_NO_THROW(w->CameraId(c));
  EXPECT_NEAR(w->model()->cam_fovy[w->CameraId("webcam")], 43.3, 1e-9);
  // WAIST is the world frame
  const double* p = w->model()->body_pos + 3 * w->BodyId("WAIST");
  EXPECT_EQ(p[0] * p[0] + p[1] * p[1] + p[2] * p[2], 0.0);
}

// Largest displacement over `seconds` of simulation from the keyframe: robot hinge joints
// (rad), gripper slides (m) and free-body positions (m).
struct Drift {
  double hinge = 0, slide = 0, free = 0;
  std::string worst_hinge, worst_free;
};

Drift RunAtRest(Sim& sim, const char* key, double seconds) {
  sim.ResetToKeyframe(key);
  const mjModel* m = sim.model();
  const std::vector<double> q0(sim.data()->qpos, sim.data()->qpos + m->nq);
  sim.Step(static_cast<int>(std::lround(seconds / m->opt.timestep)));
  Drift drift;
  for (int j = 0; j < m->njnt; ++j) {
    const int a = m->jnt_qposadr[j];
    const double* q = sim.data()->qpos;
    if (m->jnt_type[j] == mjJNT_FREE) {
      const double d = std::sqrt(std::pow(q[a] - q0[a], 2) + std::pow(q[a + 1] - q0[a + 1], 2) +
                                 std::pow(q[a + 2] - q0[a + 2], 2));
      if (d > drift.free) {
        drift.free = d;
        drift.worst_free = sim.world().Name(mjOBJ_JOINT, j);
      }
    } else if (m->jnt_type[j] == mjJNT_HINGE) {
      const double d = std::abs(q[a] - q0[a]);
      if (d > drift.hinge) {
        drift.hinge = d;
        drift.worst_hinge = sim.world().Name(mjOBJ_JOINT, j);
      }
    } else {
      drift.slide = std::max(drift.slide, std::abs(q[a] - q0[a]));
    }
  }
  return drift;
}

TEST_F(CellTest, EveryKeyframeIsAtRest) {
  for (const char* key : kKeyframes) {
    Sim& sim = MakeSim();
    const Drift d = RunAtRest(sim, key, 2.0);
    EXPECT_LT(d.hinge, 1e-3) << key << ": " << d.worst_hinge;
    EXPECT_LT(d.slide, 1e-3) << key << ": gripper finger";
    EXPECT_LT(d.free, 1e-3) << key << ": " << d.worst_free;
  }
}

TEST_F(CellTest, DriversStayInTheirSlots) {
  auto w = Cell();
  Sim& sim = MakeSim();
  sim.ResetToKeyframe("home");
  sim.Step(1000);  // 2 s
  for (int i = 0; i < 6; ++i) {
    const double* slot = sim.data()->site_xpos + 3 * w->SiteId("slot_" + std::to_string(i));
    const double* p = sim.data()->xpos + 3 * w->BodyId(kDrivers[i]);
    const double d = std::sqrt(std::pow(p[0] - slot[0], 2) + std::pow(p[1] - slot[1], 2) +
                               std::pow(p[2] - slot[2], 2));
    EXPECT_LT(d, 1e-3) << kDrivers[i] << " left slot_" << i;
    // upright
    const double* R = sim.data()->xmat + 9 * w->BodyId(kDrivers[i]);
    EXPECT_GT(R[8], std::cos(0.01)) << kDrivers[i];
  }
}

// In `fixation` each pad of each gripper touches the extrusion that arm holds.
TEST_F(CellTest, FixationPadsTouchTheirExtrusions) {
  auto w = Cell();
  Sim& sim = MakeSim();
  sim.ResetToKeyframe("fixation");
  sim.Step(50);
  const std::pair<std::string, std::string> held[] = {{"LARM", "extrusion_300"},
                                                      {"RARM", "extrusion_200"}};
  for (const auto& [arm, piece] : held) {
    for (const char* f : {"a", "b"}) {
      const int pad = w->GeomId(arm + "_gripper_pad_" + f);
      const int geom = w->GeomId(piece);
      bool touching = false;
      for (int c = 0; c < sim.data()->ncon; ++c) {
        const mjContact& con = sim.data()->contact[c];
        touching |=
            (con.geom1 == pad && con.geom2 == geom) || (con.geom2 == pad && con.geom1 == geom);
      }
      EXPECT_TRUE(touching) << arm << " pad " << f << " on " << piece;
    }
  }
}

// Moves the flange site of `arm` to follow p(t) at fixed orientation by differential IK on the
// position-actuator targets, for `seconds`.
void TrackFlange(Sim& sim, const std::string& arm, const Eigen::Vector3d& velocity,
                 double seconds) {
  const World& w = sim.world();
  const mjModel* m = sim.model();
  mjData* d = sim.data();
  const int site = w.SiteId(arm + "_flange");
  std::array<int, 6> dof{}, act{};
  Eigen::Matrix<double, 6, 1> target;
  for (int i = 0; i < 6; ++i) {
    const std::string j = arm + "_JOINT" + std::to_string(i);
    dof[i] = w.JointDofAddress(j);
    act[i] = w.ActuatorId(j);
    target[i] = d->ctrl[act[i]];
  }
  std::vector<double> jacp(3 * m->nv), jacr(3 * m->nv);
  const int steps = static_cast<int>(std::lround(seconds / m->opt.timestep));
  for (int s = 0; s < steps; ++s) {
    // Jacobian at the commanded configuration is close enough at these speeds
    mj_jacSite(m, d, jacp.data(), jacr.data(), site);
    Eigen::Matrix<double, 6, 6> J;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 6; ++c) {
        J(r, c) = jacp[r * m->nv + dof[c]];
        J(r + 3, c) = jacr[r * m->nv + dof[c]];
      }
    }
    Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
    twist.head<3>() = velocity * m->opt.timestep;
    target += J.colPivHouseholderQr().solve(twist);
    for (int i = 0; i < 6; ++i) d->ctrl[act[i]] = target[i];
    sim.Step(1);
  }
}

// Pose of body `b` in the frame of site `s`: position (m).
Eigen::Vector3d InSiteFrame(const mjData* d, int site, int body) {
  Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->site_xmat + 9 * site);
  Eigen::Map<const Eigen::Vector3d> ps(d->site_xpos + 3 * site), pb(d->xpos + 3 * body);
  return R.transpose() * (pb - ps);
}

TEST_F(CellTest, FixationGrippersHoldWhileLifting) {
  auto w = Cell();
  const std::pair<std::string, std::string> held[] = {{"LARM", "extrusion_300"},
                                                      {"RARM", "extrusion_200"}};
  for (const auto& [arm, piece] : held) {
    Sim& sim = MakeSim();
    sim.ResetToKeyframe("fixation");
    sim.Step(100);
    const int tcp = w->SiteId(arm + "_tcp");
    const int body = w->BodyId(piece);
    const Eigen::Vector3d rel0 = InSiteFrame(sim.data(), tcp, body);
    const double z0 = sim.data()->xpos[3 * body + 2];
    const double flange_z0 = sim.data()->site_xpos[3 * w->SiteId(arm + "_flange") + 2];
    // lift the flange 5 cm over 1 s, then hold 0.25 s
    TrackFlange(sim, arm, Eigen::Vector3d(0, 0, 0.05), 1.0);
    TrackFlange(sim, arm, Eigen::Vector3d::Zero(), 0.25);
    const double flange_lift =
        sim.data()->site_xpos[3 * w->SiteId(arm + "_flange") + 2] - flange_z0;
    const double lift = sim.data()->xpos[3 * body + 2] - z0;
    const double slip = (InSiteFrame(sim.data(), tcp, body) - rel0).norm();
    EXPECT_NEAR(flange_lift, 0.05, 0.005) << arm;
    EXPECT_GT(lift, 0.045) << arm << " did not carry " << piece;
    EXPECT_LT(slip, 2e-3) << arm << " let " << piece << " slip";
  }
}

}  // namespace
}  // namespace replanbench::sim
