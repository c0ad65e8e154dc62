#include "replanbench/skills/judge.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "replanbench/grasp/tools.h"

namespace replanbench::judge {

namespace {

constexpr double kHandoverTolerance = 0.03;  // m
constexpr double kInStandTolerance = 0.01;   // m

}  // namespace

double TravelRange(const grasp::CandidateSet& set, int axis, const InstructionFrame& frame) {
  double lo = set.p_I_current[axis], hi = set.p_I_current[axis];
  for (const auto* c : set.Feasible()) {
    const double v = frame.ToInstruction(c->X_WT.translation())[axis];
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return std::max(hi - lo, kMinTravelRange);
}

FixationExpectation MakeFixationExpectation(const grasp::CandidateSet& set, Direction direction) {
  FixationExpectation e;
  if (const auto arm = robot::ParseArm(set.arm)) e.arm = *arm;
  e.piece = set.piece;
  e.axis = DirectionAxis(direction);
  e.sign = DirectionSign(direction);
  e.travel_range = TravelRange(set, e.axis);
  return e;
}

Vec3 GraspPointI(const sim::Sim& sim, robot::Arm arm, const InstructionFrame& frame) {
  const mjModel* m = sim.model();
  const int site = mj_name2id(m, mjOBJ_SITE, robot::NextageArmSpec(arm).tcp_site.c_str());
  return frame.ToInstruction(Vec3(sim.data()->site_xpos + 3 * site));
}

JudgeResult JudgeFixationStep(sim::Sim& before, sim::Sim& after, const FixationExpectation& e,
                              const skills::ExecutionReport* report,
                              const InstructionFrame& frame) {
  before.Forward();
  after.Forward();
  JudgeResult r;
  const Vec3 p0 = GraspPointI(before, e.arm, frame);
  const Vec3 p1 = GraspPointI(after, e.arm, frame);
  r.displacement = p1[e.axis] - p0[e.axis];
  r.direction_ok = r.displacement * e.sign > 0;
  r.distance_ok = std::abs(r.displacement) >= e.MinDisplacement();
  const mjModel* m = after.model();
  const robot::ArmModel arm =
      robot::ArmModel::Create(m, robot::NextageArmSpec(e.arm), after.world().path());
  const int piece = mj_name2id(m, mjOBJ_BODY, e.piece.c_str());
  r.held = piece >= 0 && skills::PadsHold(m, after.data(), arm, piece);
  r.no_unexpected_contact = report == nullptr || !report->Faulted();
  r.success = r.direction_ok && r.distance_ok && r.held && r.no_unexpected_contact;
  if (r.success) {
    r.reason = "ok";
  } else if (!r.held) {
    r.reason = "the piece is not held";
  } else if (!r.no_unexpected_contact) {
    r.reason = "unexpected contact during the motion";
  } else if (!r.direction_ok) {
    r.reason = "the grasp moved the wrong way";
  } else {
    r.reason = "the grasp moved less than 10 % of the travel range";
  }
  return r;
}

SelectionResult SelectionValidity(const grasp::CandidateSet& set, const std::vector<int>& ids,
                                  const FixationExpectation& e) {
  SelectionResult out;
  out.all_valid = !ids.empty();
  const InstructionFrame frame;
  for (int id : ids) {
    SelectionVerdict v;
    v.id = id;
    const grasp::GraspCandidate* c = set.Find(id);
    v.exists = c != nullptr && c->stage == grasp::Stage::kPlannable;
    if (v.exists) {
      v.displacement = frame.ToInstruction(c->X_WT.translation())[e.axis] - set.p_I_current[e.axis];
      v.valid = v.displacement * e.sign > 0 && std::abs(v.displacement) >= e.MinDisplacement();
    }
    out.all_valid = out.all_valid && v.valid;
    out.verdicts.push_back(v);
  }
  return out;
}

ToolJudgeResult JudgeToolStep(const sim::Sim& after, int expected_slot) {
  const mjModel* m = after.model();
  const mjData* d = after.data();
  ToolJudgeResult r;
  const auto tools = grasp::ToolCatalogue(m, after.world().path());
  const robot::ArmModel arm = robot::ArmModel::Create(
      m, robot::NextageArmSpec(skills::Executor::kToolArm), after.world().path());
  const int handover = mj_name2id(m, mjOBJ_SITE, "handover");
  r.others_in_stand = true;
  for (const auto& t : tools) {
    const Vec3 p(d->xpos + 3 * t.body);
    if (t.slot == expected_slot) {
      r.in_gripper = skills::PadsHold(m, d, arm, t.body);
      const Vec3 p_tcp(d->site_xpos + 3 * arm.tcp_site());
      r.at_handover =
          handover >= 0 && (p_tcp - Vec3(d->site_xpos + 3 * handover)).norm() <= kHandoverTolerance;
    } else {
      const int site = mj_name2id(m, mjOBJ_SITE, t.slot_site.c_str());
      if ((p - Vec3(d->site_xpos + 3 * site)).norm() > kInStandTolerance) {
        r.others_in_stand = false;
      }
    }
  }
  r.success = r.in_gripper && r.at_handover && r.others_in_stand;
  r.reason = r.success        ? "ok"
             : !r.in_gripper  ? "the expected driver is not in the gripper"
             : !r.at_handover ? "the driver is not at the handover pose"
                              : "another driver left the stand";
  return r;
}

}  // namespace replanbench::judge
