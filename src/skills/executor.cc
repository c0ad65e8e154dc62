#include "replanbench/skills/executor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/plan/collision_world.h"
#include "replanbench/sim/frames.h"
#include "stops.h"

namespace replanbench::skills {

namespace {

using robot::VecX;

Pose Translate(const Vec3& t) {
  Pose X = Pose::Identity();
  X.translation() = t;
  return X;
}

std::string BodyName(const mjModel* m, int b) {
  const char* n = mj_id2name(m, mjOBJ_BODY, b);
  return n ? n : "body" + std::to_string(b);
}

std::string GeomLabel(const mjModel* m, int g) {
  const char* n = mj_id2name(m, mjOBJ_GEOM, g);
  return n ? n : BodyName(m, m->geom_bodyid[g]);
}

Pose BodyPose(const mjData* d, int b) {
  return MakePose(Vec3(d->xpos + 3 * b), QuatFromWxyz(d->xquat + 4 * b));
}

bool Contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// The finger bodies of a gripper: gripper bodies that carry a joint.
std::vector<int> FingerBodies(const mjModel* m, const robot::ArmModel& arm) {
  std::vector<int> out;
  for (int b : arm.gripper_bodies()) {
    if (m->body_jntnum[b] > 0) out.push_back(b);
  }
  return out;
}

constexpr double kPadContactDistance = 0.001;  // m: a pad within this distance touches

// Which part of a tracked motion may play kinematically (kHybrid): all of it, except within
// ExecutorOptions::dynamic_distance (at the TCP) of its start where it leaves a part it released
// and of its end where it meets the part it grasps.
struct Transit {
  bool enabled = false;
  bool part_at_start = false;  // a regrasp's retreat from the released piece
  bool part_at_end = false;    // the approach of a regrasp or a pick
};

int GripperBase(const mjModel* m, const robot::ArmModel& arm) {
  for (int b : arm.gripper_bodies()) {
    if (m->body_jntnum[b] == 0) return b;
  }
  return arm.flange_body();
}

}  // namespace

constexpr auto kFaultKindNames =
    std::to_array<EnumName<FaultKind>>({{FaultKind::kNone, "none"},
                                        {FaultKind::kGraspSlip, "grasp_slip"},
                                        {FaultKind::kMissedPick, "missed_pick"},
                                        {FaultKind::kBlockedMotion, "blocked_motion"},
                                        {FaultKind::kWrongCandidate, "wrong_candidate"}});
static_assert(CoversEnum(kFaultKindNames));
constexpr auto kPhysicsModeNames = std::to_array<EnumName<PhysicsMode>>(
    {{PhysicsMode::kFull, "full"}, {PhysicsMode::kHybrid, "hybrid"}});
static_assert(CoversEnum(kPhysicsModeNames));

const char* FaultKindName(FaultKind k) { return NameOf(kFaultKindNames, k, "none"); }

const char* PhysicsModeName(PhysicsMode mode) { return NameOf(kPhysicsModeNames, mode); }

bool ParsePhysicsMode(const std::string& s, PhysicsMode* out) {
  return ParseNameInto(kPhysicsModeNames, s, out);
}

bool ParseFaultKind(const std::string& s, FaultKind* out) {
  return ParseNameInto(kFaultKindNames, s, out);
}

std::optional<grasp::GraspCandidate> PickWrongCandidate(const grasp::CandidateSet& set,
                                                        int selected_id, Rng& rng) {
  std::vector<const grasp::GraspCandidate*> others;
  for (const auto* c : set.Feasible()) {
    if (c->id != selected_id) others.push_back(c);
  }
  if (others.empty()) return std::nullopt;
  return *others[rng.UniformInt(others.size())];
}

bool PadsHold(const mjModel* m, const mjData* d, const robot::ArmModel& arm, int body) {
  const std::vector<int> fingers = FingerBodies(m, arm);
  std::set<int> touching;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.dist > kPadContactDistance) continue;
    const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
    if (b1 == body && Contains(fingers, b2)) touching.insert(b2);
    if (b2 == body && Contains(fingers, b1)) touching.insert(b1);
  }
  return !fingers.empty() && touching.size() == fingers.size();
}

struct Executor::Scratch {
  using KinematicsByArm = std::map<int, std::unique_ptr<robot::Kinematics>>;  // by TCP site
  KinematicsByArm ik, transit;
  std::map<double, std::unique_ptr<plan::CollisionWorld>> worlds;  // by padding
  robot::Kinematics& Kin(KinematicsByArm& k, const mjModel* m, const robot::ArmModel& arm) {
    auto& slot = k[arm.tcp_site()];
    if (!slot) slot = std::make_unique<robot::Kinematics>(m, arm);
    return *slot;
  }
  plan::CollisionWorld& World(const mjModel* m, double padding) {
    auto& w = worlds[padding];
    if (!w) w = std::make_unique<plan::CollisionWorld>(m, padding);
    w->DetachAll();
    return *w;
  }
};

// One skill execution: tracking, gripper phases, contact monitoring, planning.
struct Executor::Run {
  const mjModel* m;
  sim::Sim& sim;
  const ExecutorOptions& opt;
  const robot::ArmModel& arm;
  Scratch& scratch;
  ExecutionReport rep;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  std::vector<int> act;  // arm actuators, by joint order
  int grip_act = -1;
  int touch_body = -1;  // the part the gripper may touch
  int attached = -1;    // the part carried (moves with the gripper in planning)
  std::set<std::string> contacts;
  std::vector<Vec3> start_pos;  // every body's position at the start
  VecX commanded;               // last arm setpoint

  Run(const mjModel* model, sim::Sim& s, const ExecutorOptions& o, const robot::ArmModel& a,
      Scratch& scratch_data, const char* skill, const FaultSpec& fault)
      : m(model), sim(s), opt(o), arm(a), scratch(scratch_data) {
    rep.skill = skill;
    rep.fault_injected = FaultKindName(fault.kind);
    // a blocked motion or a missed pick is a fault of the motion itself: all of it in dynamics
    hybrid = opt.physics == PhysicsMode::kHybrid && fault.kind != FaultKind::kBlockedMotion &&
             fault.kind != FaultKind::kMissedPick;
    for (int j : arm.joint_ids()) {
      const int id = mj_name2id(m, mjOBJ_ACTUATOR, mj_id2name(m, mjOBJ_JOINT, j));
      RB_CHECK_MSG(id >= 0, "every arm joint needs a position actuator of the same name");
      act.push_back(id);
    }
    grip_act = mj_name2id(m, mjOBJ_ACTUATOR, arm.spec().gripper_actuator.c_str());
    RB_CHECK_MSG(grip_act >= 0, "the gripper actuator is missing");
    for (int b : FingerBodies(m, arm)) {
      for (int k = 0; k < m->body_dofnum[b]; ++k) finger_dofs.push_back(m->body_dofadr[b] + k);
    }
    const mjData* d = sim.data();
    for (int b = 0; b < m->nbody; ++b) start_pos.emplace_back(d->xpos + 3 * b);
    commanded.resize(arm.dof());
    for (int i = 0; i < arm.dof(); ++i) commanded[i] = d->ctrl[act[i]];
    // per-joint limits: the planner's limits, capped where the actuator's force limit cannot
    // overcome the joint damping (v <= force_margin x forcerange / damping)
    vmax = VecX::Constant(arm.dof(), opt.max_velocity);
    amax = VecX::Constant(arm.dof(), opt.max_acceleration);
    feedforward = VecX::Zero(arm.dof());
    for (int i = 0; i < arm.dof(); ++i) {
      const double damping = m->dof_damping[arm.dof_adr()[i]];
      const double kp = m->actuator_gainprm[act[i] * mjNGAIN];
      if (damping > 0 && m->actuator_forcelimited[act[i]]) {
        const double f = std::min(std::abs(m->actuator_forcerange[2 * act[i]]),
                                  std::abs(m->actuator_forcerange[2 * act[i] + 1]));
        vmax[i] = std::min(vmax[i], opt.force_margin * f / damping);
      }
      if (kp > 0) feedforward[i] = damping / kp;
    }
  }
  VecX vmax, amax, feedforward;  // rad/s, rad/s^2, s (velocity feed-forward gain)
  bool hybrid = false;

  // frozen bystanders are the skill's: the Sim leaves it unfrozen, also on an exception
  ~Run() { sim.Wake(); }

  VecX Q() const { return arm.Get(sim.data()->qpos); }
  Pose Tcp() const { return sim::SitePose(sim.data(), arm.tcp_site()); }

  void CheckContacts() {
    const mjData* d = sim.data();
    const auto& sub = arm.subtree_bodies();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (c.dist > -opt.contact_tolerance) continue;
      const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
      const bool a1 = Contains(sub, b1), a2 = Contains(sub, b2);
      if (!a1 && !a2) continue;
      const int other = a1 ? b2 : b1;
      const int mine = a1 ? b1 : b2;
      if (Contains(arm.gripper_bodies(), mine) && (other == touch_body || other == attached)) {
        continue;
      }
      contacts.insert(GeomLabel(m, a1 ? c.geom1 : c.geom2) + " vs " +
                      GeomLabel(m, a1 ? c.geom2 : c.geom1));
    }
  }

  void StepOnce() {
    sim.Step(1);
    ++rep.physics_steps;
    rep.sim_time += m->opt.timestep;
    CheckContacts();
  }

  void Hold(double seconds) {
    const int n = static_cast<int>(std::ceil(seconds / m->opt.timestep));
    for (int i = 0; i < n; ++i) StepOnce();
  }

  // Steps for at most `seconds`, ending once every dof in `dofs` has been slower than `speed`
  // for opt.still_time.
  void HoldUntilStill(double seconds, const std::vector<int>& dofs, double speed) {
    const int n = static_cast<int>(std::ceil(seconds / m->opt.timestep));
    const int needed = std::max(1, static_cast<int>(std::ceil(opt.still_time / m->opt.timestep)));
    const mjData* d = sim.data();
    int still = 0;
    for (int i = 0; i < n && still < needed; ++i) {
      StepOnce();
      bool moving = false;
      for (int k : dofs) moving = moving || std::abs(d->qvel[k]) >= speed;
      still = moving ? 0 : still + 1;
    }
  }

  // Tracks the trajectory; stop_time < 0 runs it to the end. Then settles. Within `transit`
  // the hybrid mode follows it kinematically (see the header).
  void Track(const plan::Trajectory& tr, double stop_time = -1, Transit transit = {}) {
    const double T = stop_time >= 0 ? std::min(stop_time, tr.Duration()) : tr.Duration();
    const int n = static_cast<int>(std::ceil(T / m->opt.timestep));
    mjData* d = sim.data();
    bool handed_back = false;
    Vec3 p_start = Vec3::Zero(), p_end = Vec3::Zero();
    if (hybrid && transit.enabled) {
      transit_kin_ = &scratch.Kin(scratch.transit, m, arm);
      transit_kin_->SetBaseQpos(d->qpos);
      p_start = Tcp().translation();
      p_end = transit_kin_->Fk(tr.Position(T)).translation();
    }
    const double near = opt.dynamic_distance;
    // outside the dynamic zones at the ends where the gripper leaves or meets a part
    auto clear_at = [&](const Vec3& p) {
      return (!transit.part_at_start || (p - p_start).norm() >= near) &&
             (!transit.part_at_end || (p - p_end).norm() >= near);
    };
    // the servo's velocity feed-forward cancels the joint damping at the desired velocity
    auto set_ctrl = [&](const VecX& q, const VecX& qd) {
      for (int k = 0; k < arm.dof(); ++k) d->ctrl[act[k]] = q[k] + feedforward[k] * qd[k];
    };
    const int stride =
        std::max(1, static_cast<int>(std::lround(opt.kinematic_stride_time / m->opt.timestep)));
    for (int i = 1; i <= n; ++i) {
      const double t = std::min(T, i * m->opt.timestep);
      const VecX setpoint_before = commanded;
      commanded = tr.Position(t);
      const VecX qd = tr.Velocity(t);
      set_ctrl(commanded, qd);
      if (hybrid && transit.enabled && !handed_back) {
        if (clear_at(Tcp().translation()) && (kinematic_ || EnterKinematic(setpoint_before))) {
          // a stride of up to `stride` timesteps, when its end is clear as well (else one)
          int s = std::min(stride, n - i + 1);
          const double t_end = std::min(T, (i + s - 1) * m->opt.timestep);
          VecX q_s = commanded, qd_s = qd;
          if (s > 1) {
            q_s = tr.Position(t_end);
            if (clear_at(transit_kin_->Fk(q_s).translation())) {
              qd_s = tr.Velocity(t_end);
            } else {
              s = 1;
              q_s = commanded;
            }
          }
          if (KinematicStep(q_s, qd_s, s)) {
            commanded = q_s;
            set_ctrl(commanded, qd_s);
            i += s - 1;
            continue;
          }
          // a contact: this motion goes on in dynamics from the state before the stride
          handed_back = true;
          ++rep.transit_handbacks;
        }
      }
      kinematic_ = false;
      StepOnce();
    }
    kinematic_ = false;
    HoldUntilStill(opt.settle_time, arm.dof_adr(), opt.arm_still_speed);
  }

  // kHybrid transit state
  bool kinematic_ = false;
  Pose X_TA_;                   // the carried part in the TCP frame, kept while kinematic
  Vec3 p_prev_ = Vec3::Zero();  // the carried part's last pose, for its velocity
  Quat q_prev_ = Quat::Identity();
  robot::Kinematics* transit_kin_ = nullptr;
  // everything but the arm and the carried part held still: their contacts with each other (the
  // resting parts on their supports, the other arm with the part it holds) are not computed
  const mjModel* still_model_ = nullptr;
  std::vector<mjtNum> saved_qpos_, saved_qvel_;
  std::vector<char> moving_;  // per body: the arm's subtree and the carried part

  // A contact of a moving body (the arm, its gripper, the carried part) with anything, except
  // the carried part against its gripper.
  bool MovingContact() const {
    const mjData* d = sim.data();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
      if (!moving_[b1] && !moving_[b2]) continue;
      if (attached >= 0 && ((b1 == attached && Contains(arm.gripper_bodies(), b2)) ||
                            (b2 == attached && Contains(arm.gripper_bodies(), b1)))) {
        continue;
      }
      return true;
    }
    return false;
  }

  // Whether the transit may go kinematic from the current (dynamic) state; if so, holds every
  // other dof still and records the carried part's grip.
  bool EnterKinematic(const VecX& setpoint) {
    mjData* d = sim.data();
    moving_.assign(m->nbody, 0);
    for (int b : arm.subtree_bodies()) moving_[b] = 1;
    if (attached >= 0) moving_[attached] = 1;
    if (MovingContact()) return false;
    if ((Q() - setpoint).cwiseAbs().maxCoeff() > opt.max_kinematic_entry_error) return false;
    std::vector<char> driven(m->nv, 0);
    for (int k : arm.dof_adr()) driven[k] = 1;
    if (attached >= 0) {
      const int j = m->body_jntadr[attached];
      for (int k = 0; k < 6; ++k) driven[m->jnt_dofadr[j] + k] = 1;
    }
    for (int k = 0; k < m->nv; ++k) {
      if (!driven[k] && std::abs(d->qvel[k]) > opt.rest_speed) return false;
    }
    for (int k = 0; k < m->nv; ++k) {
      if (!driven[k]) d->qvel[k] = 0;
    }
    transit_kin_->SetBaseQpos(d->qpos);
    // everything that can move but the arm and its part: the free bodies and the rest of the
    // robot (the other arm, the torso, the head), whose contacts with each other are not computed
    std::vector<int> still;
    for (int b = 1; b < m->nbody; ++b) {
      if (!moving_[b] && m->body_weldid[b] != 0) still.push_back(b);
    }
    still_model_ = sim.world().FrozenVariant(still);
    if (attached >= 0) {
      // the grip from one consistent frame (xpos lags qpos by the last step), the part's last
      // pose from its qpos
      X_TA_ = Tcp().inverse() * BodyPose(d, attached);
      const double* qa = d->qpos + m->jnt_qposadr[m->body_jntadr[attached]];
      p_prev_ = Vec3(qa[0], qa[1], qa[2]);
      q_prev_ = Quat(qa[3], qa[4], qa[5], qa[6]).normalized();
    }
    kinematic_ = true;
    return true;
  }

  // One kinematic stride of `steps` timesteps to (q, qd): false (and the state before it) when
  // a moving body touches anything at its end.
  bool KinematicStep(const VecX& q, const VecX& qd, int steps) {
    mjData* d = sim.data();
    const double dt = steps * m->opt.timestep;
    saved_qpos_.assign(d->qpos, d->qpos + m->nq);
    saved_qvel_.assign(d->qvel, d->qvel + m->nv);
    arm.Set(q, d->qpos);
    for (int k = 0; k < arm.dof(); ++k) d->qvel[arm.dof_adr()[k]] = qd[k];
    Vec3 p_prev = p_prev_;
    Quat q_prev = q_prev_;
    if (attached >= 0) {
      // the carried part moves rigidly with the hand; its velocity from the last step
      const Pose X_WA = transit_kin_->Fk(q) * X_TA_;
      const int j = m->body_jntadr[attached];
      double* qa = d->qpos + m->jnt_qposadr[j];
      double* va = d->qvel + m->jnt_dofadr[j];
      const Quat qn(X_WA.linear());
      const Vec3 p = X_WA.translation();
      for (int k = 0; k < 3; ++k) qa[k] = p[k];
      qa[3] = qn.w();
      qa[4] = qn.x();
      qa[5] = qn.y();
      qa[6] = qn.z();
      const Vec3 v = (p - p_prev) / dt;
      // a free joint's angular velocity is in the body frame
      const Eigen::AngleAxisd turn(q_prev.conjugate() * qn);
      const Vec3 w = turn.axis() * turn.angle() / dt;
      for (int k = 0; k < 3; ++k) {
        va[k] = v[k];
        va[3 + k] = w[k];
      }
      p_prev_ = p;
      q_prev_ = qn;
    }
    const double time_before = d->time;
    sim.AdvanceKinematic(dt, still_model_);
    if (MovingContact()) {
      std::copy(saved_qpos_.begin(), saved_qpos_.end(), d->qpos);
      std::copy(saved_qvel_.begin(), saved_qvel_.end(), d->qvel);
      d->time = time_before;
      p_prev_ = p_prev;
      q_prev_ = q_prev;
      kinematic_ = false;
      return false;
    }
    rep.kinematic_steps += steps;
    ++rep.kinematic_checks;
    rep.sim_time += dt;
    return true;
  }

  // Tracks `tr`; a blocked-motion fault stops it at its share of the duration and fails the
  // execution (false).
  bool TrackUnlessBlocked(const plan::Trajectory& tr, const FaultSpec& fault,
                          Transit transit = {}) {
    if (fault.kind == FaultKind::kBlockedMotion) {
      Track(tr, fault.blocked_fraction * tr.Duration());
      SetStop(stops::kMotionBlocked);
      return false;
    }
    Track(tr, -1, transit);
    return true;
  }

  void MoveStraight(const VecX& goal) {
    Track(plan::TimeParameterize({commanded, goal}, vmax, amax));
  }

  // Commands the gripper for at most `seconds`; until_still ends the phase once the fingers
  // stop (open against the stop, or closed on the part). A fault that must let a part fall
  // holds the whole time.
  void Gripper(double ctrl, double seconds, bool until_still = true) {
    sim.data()->ctrl[grip_act] = ctrl;
    if (until_still) {
      HoldUntilStill(seconds, finger_dofs, opt.finger_still_speed);
    } else {
      Hold(seconds);
    }
  }
  std::vector<int> finger_dofs;

  Result<robot::IkSolution> Ik(const Pose& X, const VecX& seed, Rng& rng) {
    robot::Kinematics& kin = scratch.Kin(scratch.ik, m, arm);  // one scratch mjData per arm
    kin.SetBaseQpos(sim.data()->qpos);
    return robot::SolveIk(kin, X, seed, rng, opt.ik);
  }

  // A planned motion: the path, and the trajectory to track for it (and for the straight
  // segments joined to it): blended through the waypoints (plan::BlendThrough) when every 10 ms
  // sample of each corner blend passes the same collision checks as the plan, else stopping at
  // each waypoint.
  struct Motion {
    plan::JointPath path;
    std::unique_ptr<plan::Trajectory> trajectory;
    bool blended = false;
  };

  // Plans from the last of `before` (else the current setpoint) to the first valid goal, then
  // makes the trajectory through `before` + the path + `after` (`after` starts where the path
  // ends): a retreat before a transfer, an approach after it.
  Result<Motion> PlanMotion(const std::vector<VecX>& goals, std::uint64_t call_seed,
                            const std::vector<VecX>& before = {},
                            const std::vector<VecX>& after = {}, bool blend = true) {
    const VecX start = before.empty() ? commanded : before.back();
    auto path = PlanToFirstValid(goals, call_seed, start);
    if (!path) return tl::unexpected(path.error());
    Motion motion;
    motion.path = *path;
    std::vector<VecX> chain(before.begin(), before.end());
    if (!chain.empty()) chain.pop_back();  // == the path's first waypoint
    for (const VecX& q : path->waypoints) chain.push_back(q);
    for (const VecX& q : after) chain.push_back(q);
    if (blend && opt.blend_waypoints && chain.size() > 2) {
      auto blended = std::make_unique<plan::BlendedTrajectory>(
          plan::BlendThrough(chain, vmax, amax, opt.max_blend_fraction));
      // only the corner blends leave the polyline (elsewhere the curve is the straight segments
      // the arm would follow when stopping at each waypoint): check those at 10 ms
      bool valid = true;
      for (std::size_t k = 1; valid && k + 1 < blended->blend.size(); ++k) {
        const double half = 0.5 * blended->blend[k];
        for (double t = blended->tau[k] - half; valid && t <= blended->tau[k] + half;
             t += opt.blend_check_step) {
          valid = planner_->IsValid(blended->Position(t));
        }
      }
      if (valid) {
        motion.trajectory = std::move(blended);
        motion.blended = true;
      } else {
        rep.notes.push_back("the blended motion would collide: it stops at each waypoint");
      }
    }
    if (!motion.trajectory) {
      motion.trajectory =
          std::make_unique<plan::TimedTrajectory>(plan::TimeParameterize(chain, vmax, amax));
    }
    return motion;
  }

  // Plans from `start` to the first collision-free configuration of `goals` against the current
  // simulator state. The planner and its world stay (planner_) until the next plan.
  Result<plan::JointPath> PlanToFirstValid(const std::vector<VecX>& goals, std::uint64_t call_seed,
                                           const VecX& start) {
    RB_CHECK(!goals.empty());
    const auto t0 = std::chrono::steady_clock::now();
    // a carried tool swings with the tracking lag (about 0.05 rad at 1 rad/s): more clearance
    planner_.reset();
    plan::CollisionWorld& world =
        scratch.World(m, attached >= 0 ? opt.carry_padding : plan::kPlanningPadding);
    std::vector<double> q(sim.data()->qpos, sim.data()->qpos + m->nq);
    arm.Set(start, q.data());
    world.SetQpos(q.data());
    std::vector<int> extra;
    if (attached >= 0) {
      world.Attach(attached, GripperBase(m, arm));
      extra.push_back(attached);
    }
    // the carried part may touch its own gripper; the part about to be grasped may not: only
    // the approach and the closing touch it (a released standing piece tips over when a
    // transfer brushes it)
    const int tb = attached;
    const std::vector<int> grip = arm.gripper_bodies();
    auto allowed = [tb, grip](int b1, int b2) {
      return tb >= 0 && ((b1 == tb && Contains(grip, b2)) || (b2 == tb && Contains(grip, b1)));
    };
    planner_ = std::make_unique<plan::JointPlanner>(
        &world, arm, plan::ArmPlanningPairs(&world, arm, extra, allowed, plan::HomeQpos(m)));
    plan::JointPlanner& planner = *planner_;
    // a start state that already violates robot-robot clearance (MuJoCo does not collide the
    // robot with itself, so a keyframe can) may keep those contacts for this motion
    const plan::BodyPairFilter robot_pair = plan::RobotBodyPairs(m, arm);
    if (!planner.IsValid(start)) {
      const int n = planner.AllowCollisionsAt(start, robot_pair);
      if (n > 0)
        rep.notes.push_back("start-state robot self-contacts allowed: " + std::to_string(n) +
                            " pairs");
    }
    VecX goal = goals.front();
    for (const VecX& g : goals) {
      if (planner.IsValid(g)) {
        goal = g;
        break;
      }
    }
    auto path = planner.Plan(start, goal, opt.planner, call_seed);
    rep.plan_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!path && path.error().code == ErrorCode::kTimeout) {
      // the wall-clock safety net: an infrastructure error, never an execution outcome
      throw SimError(rep.skill + ": the planner hit its wall-clock safety net (" +
                     std::to_string(opt.planner.time_limit) + " s) before its iteration budget");
    }
    return path;
  }
  // points into one of the scratch worlds
  std::unique_ptr<plan::JointPlanner> planner_;

  // kHybrid: freezes what this skill does not move and what does not touch it (through a chain
  // of contacts): the resting parts, and the other arm with the part it holds (and the head).
  // The bodies that can move fall into groups, joined by the kinematic tree and by contacts; a
  // group is frozen when every one of its dofs is at rest, and wakes on its own when touched
  // (sim::Sim::FreezeGroups).
  void FreezeBystanders() {
    if (!hybrid || !opt.freeze_resting) return;
    const mjData* d = sim.data();
    const int nb = m->nbody;
    auto movable = [this](int b) { return m->body_weldid[b] != 0; };
    std::vector<char> awake(nb, 0);
    if (touch_body >= 0) awake[touch_body] = 1;
    if (attached >= 0) awake[attached] = 1;
    // the arm and the bodies it hangs from (the torso) move with the skill
    for (int b : arm.subtree_bodies()) awake[b] = 1;
    for (int p = m->body_parentid[arm.root_body()]; p > 0; p = m->body_parentid[p]) {
      if (movable(p)) awake[p] = 1;
    }
    // a body without a joint of its own moves with its parent (bodies come in tree order)
    for (int b = 1; b < nb; ++b) {
      if (movable(b) && m->body_jntnum[b] == 0 && awake[m->body_parentid[b]]) awake[b] = 1;
    }
    std::vector<int> root(nb);
    for (int b = 0; b < nb; ++b) root[b] = b;
    auto find = [&root](int b) {
      while (root[b] != b) b = root[b] = root[root[b]];
      return b;
    };
    auto join = [&](int a, int b) {
      if (movable(a) && movable(b) && !awake[a] && !awake[b]) root[find(a)] = find(b);
    };
    for (int b = 1; b < nb; ++b) join(b, m->body_parentid[b]);
    for (int i = 0; i < d->ncon; ++i) {
      join(m->geom_bodyid[d->contact[i].geom1], m->geom_bodyid[d->contact[i].geom2]);
    }
    // a group touching something awake is awake, and so on along the contacts
    std::vector<char> group_awake(nb, 0);
    auto is_awake = [&](int b) { return awake[b] || group_awake[find(b)]; };
    for (bool changed = true; changed;) {
      changed = false;
      for (int i = 0; i < d->ncon; ++i) {
        const int b1 = m->geom_bodyid[d->contact[i].geom1];
        const int b2 = m->geom_bodyid[d->contact[i].geom2];
        if (!movable(b1) || !movable(b2) || is_awake(b1) == is_awake(b2)) continue;
        group_awake[find(is_awake(b1) ? b2 : b1)] = 1;
        changed = true;
      }
    }
    std::map<int, std::vector<int>> groups;  // by root
    std::vector<char> resting(nb, 1);        // per root: every dof of the group at rest
    for (int b = 1; b < nb; ++b) {
      if (!movable(b) || is_awake(b)) continue;
      const int r = find(b);
      groups[r].push_back(b);
      for (int k = 0; k < m->body_dofnum[b]; ++k) {
        if (std::abs(d->qvel[m->body_dofadr[b] + k]) > opt.rest_speed) resting[r] = 0;
      }
    }
    std::vector<std::vector<int>> frozen;
    for (auto& [r, bodies] : groups) {
      if (resting[r]) frozen.push_back(std::move(bodies));
    }
    sim.FreezeGroups(std::move(frozen));
  }

  // Records why the skill stops early, as text (`why`'s, then `detail`) and as a value.
  void SetStop(const StopReason& why, const std::string& detail = "") {
    rep.failure = std::string(why.text) + detail;
    rep.failure_kind = why.kind;
  }
  // Stops the skill early: the report as it stands (Done), saying why.
  ExecutionReport Stop(const StopReason& why, const std::string& detail = "") {
    SetStop(why, detail);
    return Done();
  }

  // The report of the skill as it stands: contacts, knocked bystanders, the hold, the physics
  // warnings, wall time.
  ExecutionReport Done() {
    sim.Wake();
    rep.unexpected_contacts.assign(contacts.begin(), contacts.end());
    const mjData* d = sim.data();
    for (int b = 1; b < m->nbody; ++b) {
      if (m->body_jntnum[b] != 1 || m->jnt_type[m->body_jntadr[b]] != mjJNT_FREE) continue;
      if (b == touch_body || b == attached) continue;
      if ((Vec3(d->xpos + 3 * b) - start_pos[b]).norm() > opt.knock_distance) {
        rep.knocked.push_back(BodyName(m, b));
      }
    }
    rep.held = touch_body >= 0 && PadsHold(m, d, arm, touch_body);
    rep.physics_warnings = sim.TakeWarnings();
    rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  }
};

Executor::Executor(const mjModel* m, ExecutorOptions options)
    : m_(m),
      opt_(std::move(options)),
      left_(robot::ArmModel::Create(m, robot::NextageArmSpec(Arm::kLeft), "model")),
      right_(robot::ArmModel::Create(m, robot::NextageArmSpec(Arm::kRight), "model")),
      tools_(grasp::ToolCatalogue(m, "model")),
      scratch_(std::make_unique<Scratch>()) {}

Executor::~Executor() = default;
Executor::Executor(Executor&&) noexcept = default;
Executor& Executor::operator=(Executor&&) noexcept = default;

ExecutionReport Executor::ExecuteRegrasp(sim::Sim& sim, Arm which,
                                         const grasp::GraspCandidate& selected,
                                         const FaultSpec& fault) {
  const grasp::GraspCandidate& cand =
      fault.kind == FaultKind::kWrongCandidate && fault.substitute ? *fault.substitute : selected;
  const robot::ArmModel& a = arm(which);
  Run run(m_, sim, opt_, a, *scratch_, "regrasp", fault);
  ExecutionReport& rep = run.rep;
  auto done = [&run] { return run.Done(); };
  rep.executed_candidate = cand.id;
  Rng rng(DeriveSeed(opt_.seed, static_cast<std::uint64_t>(cand.id), "skills.regrasp"));

  run.touch_body = grasp::HeldBody(m_, sim.data(), a);
  if (run.touch_body < 0) {
    return run.Stop(stops::kNoPieceHeld);
  }
  run.FreezeBystanders();
  // goal configurations: from the candidate, else by IK
  VecX q_grasp = cand.q_grasp, q_pre = cand.q_pregrasp;
  if (q_grasp.size() != a.dof() || q_pre.size() != a.dof()) {
    auto g = run.Ik(cand.X_WT, run.Q(), rng);
    if (!g) {
      return run.Stop(stops::kIkCandidate);
    }
    auto p = run.Ik(cand.X_WT_pre, g->q, rng);
    if (!p) {
      return run.Stop(stops::kIkPregrasp);
    }
    q_grasp = g->q;
    q_pre = p->q;
  }

  // open and retreat
  run.Gripper(opt_.open_ctrl, opt_.open_time);
  Result<robot::IkSolution> retreat = MakeError(ErrorCode::kNoSolution, "none");
  for (const Pose& X : grasp::RetreatPoses(run.Tcp(), opt_.retreat_distance)) {
    retreat = run.Ik(X, run.Q(), rng);
    if (retreat) break;
  }
  if (!retreat) {
    return run.Stop(stops::kIkRetreat);
  }
  if (fault.kind != FaultKind::kBlockedMotion && fault.kind != FaultKind::kMissedPick) {
    // retreat, transfer to the pre-grasp and approach as one motion, through its corners
    // where that is collision-free (the first and last half of the retreat and the approach
    // stay straight)
    auto motion = run.PlanMotion({q_pre}, static_cast<std::uint64_t>(cand.id),
                                 {run.commanded, retreat->q}, {q_grasp});
    if (!motion) {
      return run.Stop(stops::kPlanningFailed, motion.error().message);
    }
    run.Track(*motion->trajectory, -1, Transit{true, true, true});
  } else {
    run.MoveStraight(retreat->q);
    // transfer to the pre-grasp, stopping at each waypoint
    auto motion =
        run.PlanMotion({q_pre}, static_cast<std::uint64_t>(cand.id), {}, {}, /*blend=*/false);
    if (!motion) {
      return run.Stop(stops::kPlanningFailed, motion.error().message);
    }
    if (!run.TrackUnlessBlocked(*motion->trajectory, fault)) return done();
    // the approach stops short
    auto shortq = run.Ik(cand.X_WT * Translate(Vec3(0, 0, -fault.missed_offset)), q_grasp, rng);
    run.MoveStraight(shortq ? shortq->q : q_pre);
  }
  run.Gripper(opt_.closed_ctrl, opt_.close_time);
  if (fault.kind == FaultKind::kGraspSlip) {
    run.Gripper(opt_.open_ctrl, opt_.open_time, /*until_still=*/false);
  }
  const Pose X = run.Tcp();
  rep.position_error = robot::PositionError(X, cand.X_WT);
  rep.rotation_error = robot::RotationError(X, cand.X_WT);
  rep.completed = true;
  return done();
}

namespace {

// Top-down grasp of a driver handle: z_T down, closing x_T along +-x_W (across the stand's row).
Pose ToolGraspPose(const Vec3& p, bool flip) {
  Eigen::Matrix3d R;
  const Vec3 x = flip ? Vec3(-1, 0, 0) : Vec3(1, 0, 0);
  const Vec3 z(0, 0, -1);
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

}  // namespace

ExecutionReport Executor::PickTool(sim::Sim& sim, int slot, const FaultSpec& fault) {
  const int use_slot = fault.kind == FaultKind::kWrongCandidate && fault.substitute_slot >= 0
                           ? fault.substitute_slot
                           : slot;
  const robot::ArmModel& a = arm(kToolArm);
  Run run(m_, sim, opt_, a, *scratch_, "pick_tool", fault);
  ExecutionReport& rep = run.rep;
  auto done = [&run] { return run.Done(); };
  rep.executed_slot = use_slot;
  Rng rng(DeriveSeed(opt_.seed, static_cast<std::uint64_t>(use_slot), "skills.pick"));
  const grasp::ToolInfo* tool = nullptr;
  for (const auto& t : tools_) {
    if (PadsHold(m_, sim.data(), a, t.body)) {
      return run.Stop(stops::kAlreadyHolds, t.name);
    }
    if (t.slot == use_slot) tool = &t;
  }
  if (!tool) {
    return run.Stop(stops::kNoDriverInSlot, std::to_string(use_slot));
  }
  run.touch_body = tool->body;
  run.FreezeBystanders();
  const Vec3 p_driver(sim.data()->xpos + 3 * tool->body);
  // top-down, then tilted about the closing axis (the hand leans towards the robot for the far
  // slots); per tilt both finger orientations; the first tilt with an IK solution wins, the
  // orientation closer to the current configuration within it
  Result<robot::IkSolution> grasp_q = MakeError(ErrorCode::kNoSolution, "none");
  Pose X_grasp;
  std::vector<double> tilts_deg{0.0};
  for (int k = 1; k <= opt_.tool_tilt_steps; ++k) {
    tilts_deg.push_back(k * opt_.tool_tilt_step_deg);
    tilts_deg.push_back(-k * opt_.tool_tilt_step_deg);
  }
  for (double tilt_deg : tilts_deg) {
    for (bool flip : {false, true}) {
      const Pose X = ToolGraspPose(p_driver + Vec3(0, 0, opt_.tool_grasp_height), flip) *
                     Pose(Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Vec3::UnitX()));
      auto s = run.Ik(X, run.Q(), rng);
      if (s && (!grasp_q || (s->q - run.Q()).norm() < (grasp_q->q - run.Q()).norm())) {
        grasp_q = s;
        X_grasp = X;
      }
    }
    if (grasp_q) break;
  }
  if (!grasp_q) {
    return run.Stop(stops::kIkPick);
  }
  auto pre = run.Ik(X_grasp * Translate(Vec3(0, 0, -opt_.tool_approach_distance)), grasp_q->q, rng);
  if (!pre) {
    return run.Stop(stops::kIkAboveDriver);
  }
  run.Gripper(opt_.open_ctrl, opt_.tool_open_time);
  if (fault.kind != FaultKind::kBlockedMotion && fault.kind != FaultKind::kMissedPick) {
    // transfer and approach as one motion (blended where collision-free)
    auto motion = run.PlanMotion({pre->q}, static_cast<std::uint64_t>(use_slot), {}, {grasp_q->q});
    if (!motion) {
      return run.Stop(stops::kPlanningFailed, motion.error().message);
    }
    run.Track(*motion->trajectory, -1, Transit{true, false, true});
  } else {
    auto motion =
        run.PlanMotion({pre->q}, static_cast<std::uint64_t>(use_slot), {}, {}, /*blend=*/false);
    if (!motion) {
      return run.Stop(stops::kPlanningFailed, motion.error().message);
    }
    if (!run.TrackUnlessBlocked(*motion->trajectory, fault)) return done();
    auto s = run.Ik(
        X_grasp * Translate(Vec3(0, 0, -fault.missed_offset - opt_.tool_missed_extra_offset)),
        grasp_q->q, rng);
    run.MoveStraight(s ? s->q : pre->q);
  }
  run.Gripper(opt_.closed_ctrl, opt_.close_time);
  if (fault.kind == FaultKind::kGraspSlip) {
    run.Gripper(opt_.open_ctrl, opt_.open_time, /*until_still=*/false);
  }
  // lift out of the stand
  // straight up in W, so the bit leaves its hole vertically
  // (as high as reach allows, down to 3/4 of the nominal lift)
  Result<robot::IkSolution> lift = MakeError(ErrorCode::kNoSolution, "none");
  for (double f = 1.0; f >= opt_.min_lift_fraction - 0.5 * opt_.lift_fraction_step && !lift;
       f -= opt_.lift_fraction_step) {
    lift = run.Ik(Translate(Vec3(0, 0, f * opt_.lift_distance)) * X_grasp, grasp_q->q, rng);
  }
  if (!lift) {
    return run.Stop(stops::kIkLift);
  }
  run.attached = tool->body;
  run.MoveStraight(lift->q);
  rep.completed = true;
  return done();
}

ExecutionReport Executor::HandOver(sim::Sim& sim, const FaultSpec& fault) {
  const robot::ArmModel& a = arm(kToolArm);
  Run run(m_, sim, opt_, a, *scratch_, "hand_over", fault);
  ExecutionReport& rep = run.rep;
  auto done = [&run] { return run.Done(); };
  Rng rng(DeriveSeed(opt_.seed, 0, "skills.handover"));
  for (const auto& t : tools_) {
    if (PadsHold(m_, sim.data(), a, t.body)) run.touch_body = t.body;
  }
  if (run.touch_body < 0) {
    return run.Stop(stops::kNoDriverHeld);
  }
  run.attached = run.touch_body;
  run.FreezeBystanders();
  const int site = mj_name2id(m_, mjOBJ_SITE, "handover");
  if (site < 0) {
    return run.Stop(stops::kNoHandoverSite);
  }
  // the TCP goes to the handover site; the hand keeps its orientation, tipped towards the worker
  // (about W's y axis) as far as reach needs
  const Pose X_now = run.Tcp();
  std::vector<VecX> goals;
  for (double pitch_deg = 0.0; pitch_deg <= opt_.handover_max_pitch_deg;
       pitch_deg += opt_.handover_pitch_step_deg) {
    Pose X_goal = Pose::Identity();
    X_goal.linear() =
        Eigen::AngleAxisd(-pitch_deg * M_PI / 180.0, Vec3::UnitY()).toRotationMatrix() *
        X_now.linear();
    X_goal.translation() = Vec3(sim.data()->site_xpos + 3 * site);
    auto g = run.Ik(X_goal, run.Q(), rng);
    if (g) goals.push_back(g->q);
  }
  if (goals.empty()) {
    return run.Stop(stops::kIkHandover);
  }
  auto motion = run.PlanMotion(goals, 1);
  if (!motion) {
    return run.Stop(stops::kPlanningFailed, motion.error().message);
  }
  const VecX goal_q = motion->path.waypoints.back();
  if (!run.TrackUnlessBlocked(*motion->trajectory, fault, Transit{true, false, false})) {
    return done();
  }
  if (fault.kind == FaultKind::kGraspSlip) {
    run.Gripper(opt_.open_ctrl, opt_.open_time + opt_.slip_extra_time, /*until_still=*/false);
  }
  {
    robot::Kinematics& kin = scratch_->Kin(scratch_->ik, m_, a);
    kin.SetBaseQpos(sim.data()->qpos);
    const Pose X_goal = kin.Fk(goal_q);
    rep.position_error = robot::PositionError(run.Tcp(), X_goal);
    rep.rotation_error = robot::RotationError(run.Tcp(), X_goal);
  }
  rep.completed = true;
  return done();
}

ExecutionReport Executor::ReturnTool(sim::Sim& sim, int slot, const FaultSpec& fault) {
  const robot::ArmModel& a = arm(kToolArm);
  Run run(m_, sim, opt_, a, *scratch_, "return_tool", fault);
  ExecutionReport& rep = run.rep;
  auto done = [&run] { return run.Done(); };
  rep.executed_slot = slot;
  Rng rng(DeriveSeed(opt_.seed, static_cast<std::uint64_t>(slot), "skills.return"));
  for (const auto& t : tools_) {
    if (PadsHold(m_, sim.data(), a, t.body)) run.touch_body = t.body;
  }
  const int site = mj_name2id(m_, mjOBJ_SITE, ("slot_" + std::to_string(slot)).c_str());
  if (run.touch_body < 0) return run.Stop(stops::kNoDriverHeld);
  if (site < 0) return run.Stop(stops::kNoSuchSlot);
  run.attached = run.touch_body;
  run.FreezeBystanders();
  // the grip on the driver as it is now; the driver goes back upright (the hand-over pitches it
  // towards the worker: the smallest rotation that brings its axis to +z_W), its origin
  // slot_release_height above its seat, the grip unchanged
  const Pose X_WD = BodyPose(sim.data(), run.touch_body);
  const Pose X_DT = X_WD.inverse() * run.Tcp();
  Pose X_WD_in = X_WD;
  X_WD_in.linear() =
      Quat::FromTwoVectors(X_WD.linear().col(2), Vec3::UnitZ()).toRotationMatrix() * X_WD.linear();
  X_WD_in.translation() =
      Vec3(sim.data()->site_xpos + 3 * site) + Vec3(0, 0, opt_.slot_release_height);
  const Pose X_in = X_WD_in * X_DT;
  // above the slot as high as reach allows, down to min_lift_fraction of the lift (the far
  // slots: the pick's lift ends there too)
  Result<robot::IkSolution> above = MakeError(ErrorCode::kNoSolution, "none");
  Result<robot::IkSolution> in = MakeError(ErrorCode::kNoSolution, "none");
  double height = 0.0;
  for (double f = 1.0; f >= opt_.min_lift_fraction - 0.5 * opt_.lift_fraction_step;
       f -= opt_.lift_fraction_step) {
    height = f * opt_.lift_distance;
    above = run.Ik(Translate(Vec3(0, 0, height)) * X_in, run.Q(), rng);
    if (!above) continue;
    in = run.Ik(X_in, above->q, rng);
    if (in) break;
  }
  if (!above || !in) {
    return run.Stop(stops::kIkAboveSlot);
  }
  auto motion = run.PlanMotion({above->q}, 100 + static_cast<std::uint64_t>(slot));
  if (!motion) {
    return run.Stop(stops::kPlanningFailed, motion.error().message);
  }
  if (!run.TrackUnlessBlocked(*motion->trajectory, fault, Transit{true, false, false})) {
    return done();
  }
  // descend along a vertical line (IK every descent_ik_step), so the bit stays above its hole
  std::vector<VecX> down{run.commanded};
  const int n_down = static_cast<int>(std::ceil(height / opt_.descent_ik_step));
  for (int i = 1; i <= n_down; ++i) {
    Pose X = X_in;
    X.translation() += Vec3(0, 0, height * (1.0 - double(i) / n_down));
    auto q = run.Ik(X, down.back(), rng);
    if (!q) {
      // the driver stays in the hand above the slot rather than dropping
      return run.Stop(stops::kIkDescent);
    }
    down.push_back(q->q);
  }
  // through the IK points without stopping when the blends stay within max_descent_corner_cut of
  // them (the points lie on a straight line, so consecutive directions barely differ)
  const plan::BlendedTrajectory down_blended =
      plan::BlendThrough(down, run.vmax, run.amax, opt_.max_blend_fraction);
  double cut = 0.0;
  for (std::size_t k = 1; k + 1 < down_blended.blend.size(); ++k) {
    cut = std::max(cut, down_blended.CornerCut(k));
  }
  if (opt_.blend_waypoints && cut <= opt_.max_descent_corner_cut) {
    run.Track(down_blended);
  } else {
    run.Track(plan::TimeParameterize(down, run.vmax, run.amax));
  }
  run.Gripper(opt_.open_ctrl, opt_.open_time);
  auto up = run.Ik(X_in * Translate(Vec3(0, 0, -opt_.tool_approach_distance)), in->q, rng);
  run.attached = -1;
  if (up) run.MoveStraight(up->q);
  rep.completed = true;
  return done();
}

}  // namespace replanbench::skills
