#include "tracking.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "bodies.h"
#include "replanbench/common/check.h"
#include "replanbench/sim/frames.h"

namespace replanbench::skills {

using robot::VecX;

Tracker::Tracker(sim::Sim& sim, const robot::ArmModel& arm, const ExecutorOptions& opt,
                 const HandledParts& parts, ExecutionReport& rep, ExecutorScratch* transit)
    : sim_(sim),
      m_(sim.model()),
      arm_(arm),
      opt_(opt),
      parts_(parts),
      rep_(rep),
      transit_scratch_(transit) {
  const mjModel* m = m_;
  for (int j : arm.joint_ids()) {
    const int id = mj_name2id(m, mjOBJ_ACTUATOR, mj_id2name(m, mjOBJ_JOINT, j));
    RB_CHECK_MSG(id >= 0, "every arm joint needs a position actuator of the same name");
    act_.push_back(id);
  }
  grip_act_ = mj_name2id(m, mjOBJ_ACTUATOR, arm.spec().gripper_actuator.c_str());
  RB_CHECK_MSG(grip_act_ >= 0, "the gripper actuator is missing");
  for (int b : FingerBodies(m, arm)) {
    for (int k = 0; k < m->body_dofnum[b]; ++k) finger_dofs_.push_back(m->body_dofadr[b] + k);
  }
  const mjData* d = sim.data();
  commanded_.resize(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) commanded_[i] = d->ctrl[act_[i]];
  vmax_ = VecX::Constant(arm.dof(), opt.max_velocity);
  amax_ = VecX::Constant(arm.dof(), opt.max_acceleration);
  feedforward_ = VecX::Zero(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) {
    const double damping = m->dof_damping[arm.dof_adr()[i]];
    const double kp = m->actuator_gainprm[act_[i] * mjNGAIN];
    if (damping > 0 && m->actuator_forcelimited[act_[i]]) {
      const double f = std::min(std::abs(m->actuator_forcerange[2 * act_[i]]),
                                std::abs(m->actuator_forcerange[2 * act_[i] + 1]));
      vmax_[i] = std::min(vmax_[i], opt.force_margin * f / damping);
    }
    if (kp > 0) feedforward_[i] = damping / kp;
  }
}

Pose Tracker::Tcp() const { return sim::SitePose(sim_.data(), arm_.tcp_site()); }

void Tracker::CheckContacts() {
  const mjData* d = sim_.data();
  const auto& sub = arm_.subtree_bodies();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.dist > -opt_.contact_tolerance) continue;
    const int b1 = m_->geom_bodyid[c.geom1], b2 = m_->geom_bodyid[c.geom2];
    const bool a1 = Contains(sub, b1), a2 = Contains(sub, b2);
    if (!a1 && !a2) continue;
    const int other = a1 ? b2 : b1;
    const int mine = a1 ? b1 : b2;
    if (Contains(arm_.gripper_bodies(), mine) &&
        (other == parts_.touch_body || other == parts_.attached)) {
      continue;
    }
    contacts_.insert(GeomLabel(m_, a1 ? c.geom1 : c.geom2) + " vs " +
                     GeomLabel(m_, a1 ? c.geom2 : c.geom1));
  }
}

void Tracker::StepOnce() {
  sim_.Step(1);
  ++rep_.physics_steps;
  rep_.sim_time += m_->opt.timestep;
  CheckContacts();
}

void Tracker::Hold(double seconds) {
  const int n = static_cast<int>(std::ceil(seconds / m_->opt.timestep));
  for (int i = 0; i < n; ++i) StepOnce();
}

void Tracker::HoldUntilStill(double seconds, const std::vector<int>& dofs, double speed) {
  const int n = static_cast<int>(std::ceil(seconds / m_->opt.timestep));
  const int needed = std::max(1, static_cast<int>(std::ceil(opt_.still_time / m_->opt.timestep)));
  const mjData* d = sim_.data();
  int still = 0;
  for (int i = 0; i < n && still < needed; ++i) {
    StepOnce();
    bool moving = false;
    for (int k : dofs) moving = moving || std::abs(d->qvel[k]) >= speed;
    still = moving ? 0 : still + 1;
  }
}

void Tracker::Track(const plan::Trajectory& tr, double stop_time, Transit transit) {
  const double T = stop_time >= 0 ? std::min(stop_time, tr.Duration()) : tr.Duration();
  const int n = static_cast<int>(std::ceil(T / m_->opt.timestep));
  mjData* d = sim_.data();
  bool handed_back = false;
  std::optional<KinematicTransit> kinematic;
  if (transit_scratch_ && transit.enabled) {
    robot::Kinematics& kin = transit_scratch_->Kin(transit_scratch_->transit, m_, arm_);
    kinematic.emplace(sim_, arm_, kin, parts_.attached, opt_, transit, tr.Position(T));
  }
  // the servo's velocity feed-forward cancels the joint damping at the desired velocity
  auto set_ctrl = [&](const VecX& q, const VecX& qd) {
    for (int k = 0; k < arm_.dof(); ++k) d->ctrl[act_[k]] = q[k] + feedforward_[k] * qd[k];
  };
  const int stride =
      std::max(1, static_cast<int>(std::lround(opt_.kinematic_stride_time / m_->opt.timestep)));
  for (int i = 1; i <= n; ++i) {
    const double t = std::min(T, i * m_->opt.timestep);
    const VecX setpoint_before = commanded_;
    commanded_ = tr.Position(t);
    const VecX qd = tr.Velocity(t);
    set_ctrl(commanded_, qd);
    if (kinematic && !handed_back) {
      if (kinematic->Clear(Tcp().translation()) &&
          (kinematic->active() || kinematic->Enter(setpoint_before))) {
        // a stride of up to `stride` timesteps, when its end is clear as well (else one)
        int s = std::min(stride, n - i + 1);
        const double t_end = std::min(T, (i + s - 1) * m_->opt.timestep);
        VecX q_s = commanded_, qd_s = qd;
        if (s > 1) {
          q_s = tr.Position(t_end);
          if (kinematic->ClearAt(q_s)) {
            qd_s = tr.Velocity(t_end);
          } else {
            s = 1;
            q_s = commanded_;
          }
        }
        if (kinematic->Stride(q_s, qd_s, s)) {
          const double dt = s * m_->opt.timestep;
          rep_.kinematic_steps += s;
          ++rep_.kinematic_checks;
          rep_.sim_time += dt;
          commanded_ = q_s;
          set_ctrl(commanded_, qd_s);
          i += s - 1;
          continue;
        }
        // a contact: this motion goes on in dynamics from the state before the stride
        handed_back = true;
        ++rep_.transit_handbacks;
      }
    }
    if (kinematic) kinematic->Leave();
    StepOnce();
  }
  HoldUntilStill(opt_.settle_time, arm_.dof_adr(), opt_.arm_still_speed);
}

void Tracker::MoveStraight(const VecX& goal) {
  Track(plan::TimeParameterize({commanded_, goal}, vmax_, amax_));
}

void Tracker::Gripper(double ctrl, double seconds, bool until_still) {
  sim_.data()->ctrl[grip_act_] = ctrl;
  if (until_still) {
    HoldUntilStill(seconds, finger_dofs_, opt_.finger_still_speed);
  } else {
    Hold(seconds);
  }
}

}  // namespace replanbench::skills
