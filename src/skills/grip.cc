#include "replanbench/skills/grip.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "bodies.h"
#include "replanbench/common/error.h"
#include "replanbench/skills/executor.h"

namespace replanbench::skills {
namespace {

// the gripper's drive: its actuator, the closure tendon, the fingers and their pads
struct Gripper {
  int actuator = -1;
  int tendon = -1;
  std::array<int, 2> fingers{-1, -1};  // bodies
  std::array<int, 2> joints{-1, -1};
  std::array<int, 2> pads{-1, -1};  // geoms
};

Gripper FindGripper(const mjModel* m, const robot::ArmModel& arm) {
  Gripper g;
  g.actuator = mj_name2id(m, mjOBJ_ACTUATOR, arm.spec().gripper_actuator.c_str());
  if (g.actuator < 0 || m->actuator_trntype[g.actuator] != mjTRN_TENDON) {
    throw InputError("model: no tendon actuator named '" + arm.spec().gripper_actuator + "'");
  }
  g.tendon = m->actuator_trnid[2 * g.actuator];
  const std::vector<int> fingers = FingerBodies(m, arm);
  if (fingers.size() != 2) throw InputError("model: the gripper has no two fingers");
  for (int k = 0; k < 2; ++k) {
    g.fingers[k] = fingers[k];
    g.joints[k] = m->body_jntadr[fingers[k]];
    // the pad: the finger's colliding geom
    for (int i = 0; i < m->body_geomnum[fingers[k]]; ++i) {
      const int geom = m->body_geomadr[fingers[k]] + i;
      if (m->geom_contype[geom] != 0 || m->geom_conaffinity[geom] != 0) g.pads[k] = geom;
    }
    if (g.pads[k] < 0) throw InputError("model: a gripper finger has no pad");
  }
  return g;
}

// the closure tendon's length (m): its joints' coordinates times their coefficients
double Closure(const mjModel* m, const mjData* d, int tendon) {
  double length = 0;
  for (int w = m->tendon_adr[tendon]; w < m->tendon_adr[tendon] + m->tendon_num[tendon]; ++w) {
    length += m->wrap_prm[w] * d->qpos[m->jnt_qposadr[m->wrap_objid[w]]];
  }
  return length;
}

// the tendon force (N) the drive applies now: the actuator's own force and the fingers' share
double DriveForce(const mjModel* m, const mjData* d, const Gripper& g) {
  const int a = g.actuator;
  const double kp = m->actuator_gainprm[a * mjNGAIN];
  const double own = std::clamp(kp * (d->ctrl[a] - Closure(m, d, g.tendon)),
                                m->actuator_forcerange[2 * a], m->actuator_forcerange[2 * a + 1]);
  const mjtNum* axis = d->xaxis + 3 * g.joints[0];
  const mjtNum* f = d->xfrc_applied + 6 * g.fingers[0];
  return own + f[0] * axis[0] + f[1] * axis[1] + f[2] * axis[2];
}

// commands the grasp force: the actuator closed, the rest of force_n on the fingers
void Drive(const mjModel* m, mjData* d, const Gripper& g, double force_n) {
  const int a = g.actuator;
  const double ctrl = m->actuator_ctrlrange[2 * a + 1];
  d->ctrl[a] = ctrl;
  const double kp = m->actuator_gainprm[a * mjNGAIN];
  const double own = std::clamp(kp * (ctrl - Closure(m, d, g.tendon)),
                                m->actuator_forcerange[2 * a], m->actuator_forcerange[2 * a + 1]);
  for (int k = 0; k < 2; ++k) {
    const mjtNum* axis = d->xaxis + 3 * g.joints[k];
    for (int i = 0; i < 3; ++i) d->xfrc_applied[6 * g.fingers[k] + i] = (force_n - own) * axis[i];
  }
}

// the normal force (N) each pad exerts on the piece now
std::array<double, 2> PadForces(const mjModel* m, const mjData* d, const Gripper& g, int piece) {
  std::array<double, 2> f{0, 0};
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    for (int k = 0; k < 2; ++k) {
      const int other = c.geom1 == g.pads[k] ? c.geom2 : c.geom2 == g.pads[k] ? c.geom1 : -1;
      if (other < 0 || m->geom_bodyid[other] != piece) continue;
      mjtNum wrench[6];
      mj_contactForce(m, d, i, wrench);
      f[k] += std::max<double>(wrench[0], 0.0);
    }
  }
  return f;
}

// the long axis of the piece (world): the axis of its first geom's largest half-size
Vec3 LongAxis(const mjModel* m, const mjData* d, int piece) {
  const int geom = m->body_geomadr[piece];
  const mjtNum* size = m->geom_size + 3 * geom;
  const int j = static_cast<int>(std::max_element(size, size + 3) - size);
  const mjtNum* R = d->geom_xmat + 9 * geom;  // row-major
  return Vec3(R[j], R[3 + j], R[6 + j]);
}

Vec3 InBody(const mjData* d, int body, const Vec3& p_W) {
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * body);
  return R.transpose() * (p_W - Vec3(d->xpos + 3 * body));
}

Vec3 InWorld(const mjData* d, int body, const Vec3& p_B) {
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * body);
  return Vec3(d->xpos + 3 * body) + R * p_B;
}

// the tangential displacement (m) of the material point `p_P` of the piece from pad `pad`'s
// centre, the pad's normal (its geom's x axis) removed
double PadSlip(const mjData* d, int piece, const Vec3& p_P, int pad) {
  const Vec3 c(d->geom_xpos + 3 * pad);
  const mjtNum* R = d->geom_xmat + 9 * pad;
  const Vec3 n(R[0], R[3], R[6]);
  const Vec3 delta = InWorld(d, piece, p_P) - c;
  return (delta - delta.dot(n) * n).norm();
}

void SetAction(mjData* d, int piece, const Vec3& axis, const WorkerAction& action, bool on) {
  for (int i = 0; i < 3; ++i) {
    d->xfrc_applied[6 * piece + i] = on ? action.push_n * axis[i] : 0.0;
    d->xfrc_applied[6 * piece + 3 + i] = on ? action.twist_nm * axis[i] : 0.0;
  }
}

}  // namespace

GripReport PlayGrip(sim::Sim& sim, const robot::ArmModel& arm, int piece,
                    const GripCommand& command, const WorkerAction& action,
                    const GripOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const mjModel* m = sim.model();
  mjData* d = sim.data();
  const Gripper g = FindGripper(m, arm);
  GripReport rep;
  const double force = std::clamp(command.force_n, 0.0, options.max_force);
  const double dt = m->opt.timestep;
  // the force moves from what the drive applies now to the setting along a smooth ramp (a step
  // would ring the pads' contact up to about twice the setting)
  sim.Forward();
  const double start_force = DriveForce(m, d, g);
  const int ramp_steps = static_cast<int>(std::ceil(options.ramp_time / dt - 1e-9));
  const int settle_steps = static_cast<int>(std::ceil(options.settle_time / dt - 1e-9));
  const int action_steps = static_cast<int>(std::ceil(action.duration_s / dt - 1e-9));
  std::array<Vec3, 2> material{};  // the points under the pad centres, piece frame
  Vec3 axis = Vec3::Zero();
  for (int step = 0; step < settle_steps + action_steps; ++step) {
    if (step == settle_steps) {
      // the setting has settled: the worker's action starts on a held piece, slip counts from here
      sim.Forward();
      rep.held_before = PadsHold(m, d, arm, piece);
      if (!rep.held_before) break;
      for (int k = 0; k < 2; ++k) {
        material[k] = InBody(d, piece, Vec3(d->geom_xpos + 3 * g.pads[k]));
      }
      axis = LongAxis(m, d, piece);
      SetAction(d, piece, axis, action, true);
    }
    const double u = step < ramp_steps ? (step + 1.0) / ramp_steps : 1.0;
    Drive(m, d, g, start_force + (force - start_force) * u * u * (3 - 2 * u));
    sim.Step(1);
    ++rep.physics_steps;
    const std::array<double, 2> f = PadForces(m, d, g, piece);
    if (step + 1 == settle_steps) rep.settled_force_n = 0.5 * (f[0] + f[1]);
    if (step >= settle_steps) {
      rep.peak_force_n = std::max({rep.peak_force_n, f[0], f[1]});
      for (int k = 0; k < 2; ++k) {
        rep.slip_m = std::max(rep.slip_m, PadSlip(d, piece, material[k], g.pads[k]));
      }
    }
  }
  SetAction(d, piece, axis, action, false);
  Drive(m, d, g, force);
  sim.Forward();
  if (action_steps == 0) rep.held_before = PadsHold(m, d, arm, piece);
  if (!rep.held_before) rep.failure = "the arm holds no piece";
  rep.held = rep.held_before && PadsHold(m, d, arm, piece) && rep.slip_m <= options.drop_slip;
  rep.sim_time = rep.physics_steps * dt;
  rep.physics_warnings = sim.TakeWarnings();
  rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace replanbench::skills
