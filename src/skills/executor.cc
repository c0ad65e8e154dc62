#include "replanbench/skills/executor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "bodies.h"
#include "motion.h"
#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/plan/collision_world.h"
#include "replanbench/plan/trajectory.h"
#include "replanbench/sim/frames.h"
#include "stops.h"
#include "tracking.h"
#include "transit.h"

namespace replanbench::skills {

namespace {

using robot::VecX;

Pose Translate(const Vec3& t) {
  Pose X = Pose::Identity();
  X.translation() = t;
  return X;
}

constexpr double kPadContactDistance = 0.001;  // m: a pad within this distance touches

}  // namespace

constexpr auto kPhysicsModeNames = std::to_array<EnumName<PhysicsMode>>(
    {{PhysicsMode::kFull, "full"}, {PhysicsMode::kHybrid, "hybrid"}});
static_assert(CoversEnum(kPhysicsModeNames));

const char* PhysicsModeName(PhysicsMode mode) { return NameOf(kPhysicsModeNames, mode); }

std::optional<PhysicsMode> ParsePhysicsMode(std::string_view s) {
  return ParseName(kPhysicsModeNames, s);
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

// One skill execution: what it handles, its tracking controller and its motion planning, and
// the report they fill.
struct Executor::Run {
  const mjModel* m;
  sim::Sim& sim;
  const ExecutorOptions& opt;
  const robot::ArmModel& arm;
  ExecutorScratch& scratch;
  ExecutionReport rep;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  // a blocked motion or a missed pick is a fault of the motion itself: all of it in dynamics
  const bool hybrid;
  HandledParts parts;
  std::vector<Vec3> start_pos;  // every body's position at the start
  Tracker tracker;
  MotionPlanner motion;

  Run(const mjModel* model, sim::Sim& s, const ExecutorOptions& o, const robot::ArmModel& a,
      ExecutorScratch& scratch_data, const char* skill, const FaultSpec& fault)
      : m(model),
        sim(s),
        opt(o),
        arm(a),
        scratch(scratch_data),
        rep(Started(skill, fault)),
        hybrid(o.physics == PhysicsMode::kHybrid && fault.kind != FaultKind::kBlockedMotion &&
               fault.kind != FaultKind::kMissedPick),
        tracker(s, a, o, parts, rep, hybrid ? &scratch_data : nullptr),
        motion(model, a, o, scratch_data, tracker.vmax(), tracker.amax(), rep) {
    const mjData* d = sim.data();
    for (int b = 0; b < m->nbody; ++b) start_pos.emplace_back(d->xpos + 3 * b);
  }
  static ExecutionReport Started(const char* skill, const FaultSpec& fault) {
    ExecutionReport r;
    r.skill = skill;
    r.fault_injected = fault.kind;
    return r;
  }

  // frozen bystanders are the skill's: the Sim leaves it unfrozen, also on an exception
  ~Run() { sim.Wake(); }

  VecX Q() const { return tracker.Q(); }
  Pose Tcp() const { return tracker.Tcp(); }
  const VecX& commanded() const { return tracker.commanded(); }

  void Track(const plan::Trajectory& tr, double stop_time = -1, Transit transit = {}) {
    tracker.Track(tr, stop_time, transit);
  }
  void MoveStraight(const VecX& goal) { tracker.MoveStraight(goal); }
  void Gripper(double ctrl, double seconds, bool until_still = true) {
    tracker.Gripper(ctrl, seconds, until_still);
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

  Result<robot::IkSolution> Ik(const Pose& X, const VecX& seed, Rng& rng) {
    return motion.Ik(sim.data(), X, seed, rng);
  }
  // MotionPlanner::Plan from the current state and setpoint, carrying parts.attached.
  Result<Motion> PlanMotion(const std::vector<VecX>& goals, std::uint64_t call_seed,
                            const std::vector<VecX>& before = {},
                            const std::vector<VecX>& after = {}, bool blend = true) {
    return motion.Plan(sim.data(), parts.attached, tracker.commanded(), goals, call_seed, before,
                       after, blend);
  }

  // kHybrid: freezes what this skill does not move and what does not touch it.
  void FreezeBystanders() {
    if (!hybrid || !opt.freeze_resting) return;
    skills::FreezeBystanders(sim, arm, parts.touch_body, parts.attached, opt.rest_speed);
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
    rep.unexpected_contacts = tracker.Contacts();
    const mjData* d = sim.data();
    for (int b = 1; b < m->nbody; ++b) {
      if (m->body_jntnum[b] != 1 || m->jnt_type[m->body_jntadr[b]] != mjJNT_FREE) continue;
      if (b == parts.touch_body || b == parts.attached) continue;
      if ((Vec3(d->xpos + 3 * b) - start_pos[b]).norm() > opt.knock_distance) {
        rep.knocked.push_back(BodyName(m, b));
      }
    }
    rep.held = parts.touch_body >= 0 && PadsHold(m, d, arm, parts.touch_body);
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
      scratch_(std::make_unique<ExecutorScratch>()) {}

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

  run.parts.touch_body = grasp::HeldBody(m_, sim.data(), a);
  if (run.parts.touch_body < 0) {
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
                                 {run.commanded(), retreat->q}, {q_grasp});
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
  run.parts.touch_body = tool->body;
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
  run.parts.attached = tool->body;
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
    if (PadsHold(m_, sim.data(), a, t.body)) run.parts.touch_body = t.body;
  }
  if (run.parts.touch_body < 0) {
    return run.Stop(stops::kNoDriverHeld);
  }
  run.parts.attached = run.parts.touch_body;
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
    if (PadsHold(m_, sim.data(), a, t.body)) run.parts.touch_body = t.body;
  }
  const int site = mj_name2id(m_, mjOBJ_SITE, ("slot_" + std::to_string(slot)).c_str());
  if (run.parts.touch_body < 0) return run.Stop(stops::kNoDriverHeld);
  if (site < 0) return run.Stop(stops::kNoSuchSlot);
  run.parts.attached = run.parts.touch_body;
  run.FreezeBystanders();
  // the grip on the driver as it is now; the driver goes back upright (the hand-over pitches it
  // towards the worker: the smallest rotation that brings its axis to +z_W), its origin
  // slot_release_height above its seat, the grip unchanged
  const Pose X_WD = BodyPose(sim.data(), run.parts.touch_body);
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
  std::vector<VecX> down{run.commanded()};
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
      plan::BlendThrough(down, run.tracker.vmax(), run.tracker.amax(), opt_.max_blend_fraction);
  double cut = 0.0;
  for (std::size_t k = 1; k + 1 < down_blended.blend.size(); ++k) {
    cut = std::max(cut, down_blended.CornerCut(k));
  }
  if (opt_.blend_waypoints && cut <= opt_.max_descent_corner_cut) {
    run.Track(down_blended);
  } else {
    run.Track(plan::TimeParameterize(down, run.tracker.vmax(), run.tracker.amax()));
  }
  run.Gripper(opt_.open_ctrl, opt_.open_time);
  auto up = run.Ik(X_in * Translate(Vec3(0, 0, -opt_.tool_approach_distance)), in->q, rng);
  run.parts.attached = -1;
  if (up) run.MoveStraight(up->q);
  rep.completed = true;
  return done();
}

}  // namespace replanbench::skills
