#include "replanbench/grasp/candidates.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/rng.h"
#include "replanbench/plan/collision_world.h"

namespace replanbench::grasp {

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Pose Translate(const Vec3& t) {
  Pose X = Pose::Identity();
  X.translation() = t;
  return X;
}

Pose BodyPoseW(const mjData* d, int b) {
  return MakePose(Vec3(d->xpos + 3 * b), QuatFromWxyz(d->xquat + 4 * b));
}

// The largest collidable box of a body, or -1.
int MainBox(const mjModel* m, int body) {
  int best = -1;
  double vol = 0.0;
  for (int g = m->body_geomadr[body]; g >= 0 && g < m->body_geomadr[body] + m->body_geomnum[body];
       ++g) {
    if (m->geom_type[g] != mjGEOM_BOX) continue;
    if (m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0) continue;
    const double* s = m->geom_size + 3 * g;
    if (s[0] * s[1] * s[2] > vol) {
      vol = s[0] * s[1] * s[2];
      best = g;
    }
  }
  return best;
}

// The open configuration of an arm's gripper: the model's default (qpos0) for its joints.
void OpenGripper(const mjModel* m, const robot::ArmModel& arm, double* qpos) {
  for (int b : arm.gripper_bodies()) {
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      qpos[m->jnt_qposadr[j]] = m->qpos0[m->jnt_qposadr[j]];
    }
  }
}

}  // namespace

constexpr auto kStageNames =
    std::to_array<EnumName<Stage>>({{Stage::kSampled, "sampled"},
                                    {Stage::kCollisionFree, "collision_free"},
                                    {Stage::kReachable, "reachable"},
                                    {Stage::kPlannable, "plannable"}});
static_assert(CoversEnum(kStageNames));

const char* StageName(Stage s) { return NameOf(kStageNames, s, "sampled"); }

Vec3 ToInstructionPoint(const InstructionFrame& frame, const Vec3& p_W) {
  return frame.ToInstruction(p_W);
}

Piece ReadPiece(const mjModel* m, const mjData* d, const std::string& body_name) {
  const int b = mj_name2id(m, mjOBJ_BODY, body_name.c_str());
  if (b < 0) throw InputError("model: no body named '" + body_name + "'");
  const int g = MainBox(m, b);
  if (g < 0) throw InputError("model: body '" + body_name + "' has no collidable box geom");
  Piece p;
  p.body = b;
  p.name = body_name;
  p.X_WO = BodyPoseW(d, b);
  const double* s = m->geom_size + 3 * g;
  const int k = static_cast<int>(std::max_element(s, s + 3) - s);
  const Eigen::Matrix3d R_OG = QuatFromWxyz(m->geom_quat + 4 * g).toRotationMatrix();
  p.axis_O = R_OG.col(k);
  p.normal1_O = R_OG.col((k + 1) % 3);
  p.normal2_O = R_OG.col((k + 2) % 3);
  p.half_length = s[k];
  p.half_width = s[(k + 1) % 3];
  return p;
}

int HeldBody(const mjModel* m, const mjData* d, const robot::ArmModel& arm) {
  // the free body whose main box contains the TCP (inflated by 5 mm)
  const Vec3 p_tcp(d->site_xpos + 3 * arm.tcp_site());
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_jntnum[b] != 1 || m->jnt_type[m->body_jntadr[b]] != mjJNT_FREE) continue;
    const int g = MainBox(m, b);
    if (g < 0) continue;
    Pose X_WG = MakePose(Vec3(d->geom_xpos + 3 * g), Quat::Identity());
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = d->geom_xmat[9 * g + 3 * r + c];
    X_WG.linear() = R;
    const Vec3 p_G = X_WG.inverse() * p_tcp;
    const double* s = m->geom_size + 3 * g;
    if (std::abs(p_G.x()) <= s[0] + 0.005 && std::abs(p_G.y()) <= s[1] + 0.005 &&
        std::abs(p_G.z()) <= s[2] + 0.005) {
      return b;
    }
  }
  return -1;
}

std::vector<Pose> RetreatPoses(const Pose& X_WT, double distance) {
  const Vec3 back = -X_WT.linear().col(2);
  const Vec3 up = Vec3::UnitZ();
  std::vector<Pose> out;
  for (double deg : {0.0, 30.0, 45.0, 60.0, 90.0}) {
    const double a = deg * M_PI / 180.0;
    Vec3 d = std::cos(a) * back + std::sin(a) * up;
    if (d.norm() < 1e-6) continue;
    d.normalize();
    if (deg > 0.0 && back.dot(up) > 0.99) break;  // already straight up
    Pose X = X_WT;
    X.translation() += distance * d;
    out.push_back(X);
  }
  return out;
}

std::vector<const GraspCandidate*> CandidateSet::Feasible() const {
  std::vector<const GraspCandidate*> out;
  for (const auto& c : all) {
    if (c.stage == Stage::kPlannable) out.push_back(&c);
  }
  return out;
}

const GraspCandidate* CandidateSet::Find(int id) const {
  for (const auto& c : all) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

namespace {

// What every funnel stage needs: the arm, its kinematics on the current base, the open-gripper
// state and the near-contact collision world (shared by the collision and plannable stages).
struct Funnel {
  const mjModel* m;
  const FunnelOptions& opt;
  const robot::ArmModel arm;
  const Piece piece;
  robot::Kinematics kin;
  std::vector<double> q_open;  // the whole qpos with the arm's gripper open
  plan::CollisionWorld world;  // contact padding: the gripper and the last centimetres
  CandidateSet set;

  Funnel(const mjModel* model, const mjData* d, robot::Arm which, robot::ArmModel a, Piece p,
         std::uint64_t seed, const FunnelOptions& o, const InstructionFrame& frame)
      : m(model),
        opt(o),
        arm(std::move(a)),
        piece(std::move(p)),
        kin(model, arm),
        q_open(d->qpos, d->qpos + model->nq),
        world(model, o.contact_padding) {
    set.arm = robot::ArmName(which);
    set.piece = piece.name;
    set.seed = seed;
    set.X_WO = piece.X_WO;
    set.q_start = arm.Get(d->qpos);
    kin.SetBaseQpos(d->qpos);
    set.X_WT_current = kin.Fk(set.q_start);
    set.p_I_current = frame.ToInstruction(set.X_WT_current.translation());
    OpenGripper(m, arm, q_open.data());
    world.SetQpos(q_open.data());
  }
};

// Stage 1: num_samples grasps on the piece's centre line (candidates.h, "Sampling").
void SampleGrasps(Funnel& f, const InstructionFrame& frame) {
  const FunnelOptions& opt = f.opt;
  const Piece& piece = f.piece;
  CandidateSet& set = f.set;
  Rng rng(DeriveSeed(set.seed, 0, "grasp.sample"));
  const double reach = piece.half_length - opt.pad_half_width - opt.end_margin;
  const bool standing =
      std::abs((piece.X_WO.linear() * piece.axis_O).z()) > std::cos(opt.standing_max_angle);
  for (int i = 0; i < opt.num_samples; ++i) {
    GraspCandidate c;
    c.id = i;
    c.s = rng.Uniform(-reach, reach);
    c.face = static_cast<int>(rng.UniformInt(4));
    c.flip = static_cast<int>(rng.UniformInt(2));
    c.tilt = rng.Uniform(-opt.max_tilt, opt.max_tilt);
    const Vec3 n1 = piece.normal1_O, n2 = piece.normal2_O;
    Vec3 x, z;
    switch (c.face) {
      case 0:
        z = -n2;
        x = n1;
        break;
      case 1:
        z = n2;
        x = n1;
        break;
      case 2:
        z = -n1;
        x = n2;
        break;
      default:
        z = n1;
        x = n2;
        break;
    }
    if (opt.nearest_flip) {
      // (the draw above still advances the stream, so the other samples stay where they were)
      const Vec3 x_W = piece.X_WO.linear() * x;
      c.flip = x_W.dot(set.X_WT_current.linear().col(0)) < 0 ? 1 : 0;
    }
    if (c.flip) x = -x;
    Eigen::Matrix3d R_OT;
    R_OT.col(0) = x;
    R_OT.col(1) = z.cross(x);
    R_OT.col(2) = z;
    if (standing) {
      // lean the side approach down: rotating about x_T by +a moves z_T towards -y_T
      const double lean = rng.Uniform(opt.standing_lean_min, opt.standing_lean_max);
      const Vec3 y_W = piece.X_WO.linear() * R_OT.col(1);
      c.tilt += y_W.z() > 0 ? lean : -lean;
    }
    R_OT = R_OT * Eigen::AngleAxisd(c.tilt, Vec3::UnitX()).toRotationMatrix();
    Pose X_OT = Pose::Identity();
    X_OT.linear() = R_OT;
    X_OT.translation() = c.s * piece.axis_O - opt.grasp_depth * z;
    c.X_WT = piece.X_WO * X_OT;
    c.X_WT_pre = c.X_WT * Translate(Vec3(0, 0, -opt.pregrasp_distance));
    c.p_I = frame.ToInstruction(c.X_WT.translation());
    c.q_I = frame.ToInstruction(Quat(c.X_WT.linear()));
    set.all.push_back(c);
  }
  set.funnel.sampled = opt.num_samples;
}

// Stage 2: the open gripper alone at pre-grasp and grasp, against everything but its own arm.
void FilterCollisions(Funnel& f) {
  CandidateSet& set = f.set;
  const std::vector<int>& gripper = f.arm.gripper_bodies();
  std::vector<int> arm_links;
  for (int b : f.arm.subtree_bodies()) {
    if (std::find(gripper.begin(), gripper.end(), b) == gripper.end()) arm_links.push_back(b);
  }
  const plan::PairList gripper_pairs =
      plan::BuildGroupPairs(f.m, gripper, arm_links, {}, /*respect_masks=*/false);
  for (auto& c : set.all) {
    bool hit = false;
    for (const Pose* X : {&c.X_WT_pre, &c.X_WT}) {
      f.world.SetQpos(f.q_open.data());
      f.world.MoveBodiesRigidly(gripper, (*X) * set.X_WT_current.inverse());
      if (f.world.InCollision(gripper_pairs)) {
        hit = true;
        c.rejection =
            X == &c.X_WT ? "gripper collides at the grasp" : "gripper collides at the pre-grasp";
        break;
      }
    }
    if (!hit) {
      c.stage = Stage::kCollisionFree;
      ++set.funnel.collision_free;
    }
  }
  f.world.SetQpos(f.q_open.data());
}

// Stage 3: IK for the grasp, then the pre-grasp from it, without a joint flip between them.
void FilterReachable(Funnel& f, Rng& ik_rng) {
  CandidateSet& set = f.set;
  for (auto& c : set.all) {
    if (c.stage != Stage::kCollisionFree) continue;
    auto g = robot::SolveIk(f.kin, c.X_WT, set.q_start, ik_rng, f.opt.ik);
    if (!g) {
      c.rejection = "no IK solution at the grasp (" + g.error().message + ")";
      continue;
    }
    auto p = robot::SolveIk(f.kin, c.X_WT_pre, g->q, ik_rng, f.opt.ik);
    if (!p) {
      c.rejection = "no IK solution at the pre-grasp (" + p.error().message + ")";
      continue;
    }
    if ((p->q - g->q).cwiseAbs().maxCoeff() > f.opt.max_approach_joint_change) {
      char why[64];
      std::snprintf(why, sizeof why, "approach needs a joint flip (> %g rad)",
                    f.opt.max_approach_joint_change);
      c.rejection = why;
      continue;
    }
    c.q_grasp = g->q;
    c.q_pregrasp = p->q;
    c.stage = Stage::kReachable;
    ++set.funnel.reachable;
  }
}

// The first collision along the straight segment a -> b at `samples` + 1 points, as
// " (at P%: pairs)", or "" when none of them collides.
std::string FirstCollisionOnSegment(plan::JointPlanner& planner, const VecX& a, const VecX& b,
                                    int samples) {
  for (int i = 0; i <= samples; ++i) {
    const VecX q = a + (b - a) * (static_cast<double>(i) / samples);
    if (!planner.IsValid(q)) {
      return " (at " + std::to_string(i * (100 / samples)) + "%: " + planner.DescribeCollisions(q) +
             ")";
    }
  }
  return "";
}

// Stage 4: from the retreat configuration, best-first (closest pre-grasp in joint space first),
// the grasp state and the approach segment free, and RRT-Connect to the pre-grasp.
void FilterPlannable(Funnel& f, Rng& ik_rng) {
  const FunnelOptions& opt = f.opt;
  const mjModel* m = f.m;
  const robot::ArmModel& arm = f.arm;
  CandidateSet& set = f.set;
  // the free-space search keeps the planning padding; the last centimetres near the piece
  // (retreat, approach, grasp) are checked with the small contact padding
  plan::CollisionWorld plan_world(m, opt.padding);
  plan_world.SetQpos(f.q_open.data());
  plan::JointPlanner planner(&plan_world, arm,
                             plan::ArmPlanningPairs(&plan_world, arm, {}, {}, plan::HomeQpos(m)));
  plan::JointPlanner near(&f.world, arm,
                          plan::ArmPlanningPairs(&f.world, arm, {}, {}, plan::HomeQpos(m)));
  const double step = planner.SegmentStep(opt.planner);
  const int held_body = f.piece.body;
  const std::vector<int> gripper = arm.gripper_bodies();
  auto gripper_or_held = [&](int b1, int b2) {
    const bool g1 = std::find(gripper.begin(), gripper.end(), b1) != gripper.end();
    const bool g2 = std::find(gripper.begin(), gripper.end(), b2) != gripper.end();
    return (g1 && b2 == held_body) || (g2 && b1 == held_body);
  };
  // robot-robot pairs that already overlap at the start state stay allowed (MuJoCo does not
  // collide the robot with itself, so a keyframe can overlap in FCL: the right arm of `fixation`
  // reaches past the waist pedestal box); the executor's planning makes the same allowance
  const plan::BodyPairFilter robot_pair = plan::RobotBodyPairs(m, arm);
  planner.AllowCollisionsAt(set.q_start, robot_pair);
  near.AllowCollisionsAt(set.q_start, robot_pair);
  const plan::PairList near_pairs = near.pairs();
  near.set_pairs(plan::ArmPlanningPairs(&f.world, arm, {}, gripper_or_held, plan::HomeQpos(m)));
  near.AllowCollisionsAt(set.q_start, robot_pair);
  const plan::PairList release_pairs = near.pairs();
  near.set_pairs(near_pairs);

  // the current grasp's retreat: the first retreat pose with an IK solution, its segment free
  // of everything but the released piece, its end clear of the planning padding
  Result<robot::IkSolution> retreat = MakeError(ErrorCode::kNoSolution, "no retreat pose");
  for (const Pose& X : RetreatPoses(set.X_WT_current, opt.retreat_distance)) {
    retreat = robot::SolveIk(f.kin, X, set.q_start, ik_rng, opt.ik);
    if (retreat) break;
  }
  bool retreat_ok = false;
  std::string retreat_why = "no IK solution for the retreat";
  if (retreat) {
    near.set_pairs(release_pairs);
    retreat_ok = near.SegmentValid(set.q_start, retreat->q, step);
    if (!retreat_ok) {
      retreat_why = "the retreat segment collides" +
                    FirstCollisionOnSegment(near, set.q_start, retreat->q, 10);
    } else if (!planner.IsValid(retreat->q)) {
      retreat_ok = false;
      retreat_why = "the retreat collides with the planning padding (" +
                    planner.DescribeCollisions(retreat->q) + ")";
    }
    near.set_pairs(near_pairs);
  }
  if (retreat_ok) set.q_retreat = retreat->q;

  std::vector<GraspCandidate*> order;
  for (auto& c : set.all) {
    if (c.stage == Stage::kReachable) order.push_back(&c);
  }
  if (retreat_ok) {
    std::stable_sort(order.begin(), order.end(), [&](const auto* a, const auto* b) {
      return (a->q_pregrasp - set.q_retreat).norm() < (b->q_pregrasp - set.q_retreat).norm();
    });
  }
  for (GraspCandidate* c : order) {
    const double tc = Now();
    if (!retreat_ok) {
      c->rejection = "the current grasp cannot retreat: " + retreat_why;
      continue;
    }
    if (opt.max_plannable > 0 && set.funnel.plannable >= opt.max_plannable) {
      c->rejection = "not checked (enough plannable candidates)";
      continue;
    }
    if (!near.IsValid(c->q_grasp)) {
      c->rejection = "the grasp state collides (" + near.DescribeCollisions(c->q_grasp) + ")";
      c->plan_time = Now() - tc;
      continue;
    }
    if (!near.SegmentValid(c->q_pregrasp, c->q_grasp, step)) {
      c->rejection = "approach segment collides" +
                     FirstCollisionOnSegment(near, c->q_pregrasp, c->q_grasp, 20);
      c->plan_time = Now() - tc;
      continue;
    }
    plan::PlanStatus status;
    auto path = planner.Plan(set.q_retreat, c->q_pregrasp, opt.planner,
                             static_cast<std::uint64_t>(c->id), &status);
    c->plan_time = Now() - tc;
    if (!path && path.error().code == ErrorCode::kTimeout) {
      // the wall-clock safety net: the set would depend on the machine's load
      throw SimError("grasp funnel: candidate " + std::to_string(c->id) +
                     ": the feasibility planner hit its wall-clock safety net (" +
                     std::to_string(opt.planner.time_limit) + " s) before its iteration budget");
    }
    if (!path) {
      c->rejection = std::string("planner: ") + plan::PlanStatusName(status);
      continue;
    }
    c->stage = Stage::kPlannable;
    c->rejection.clear();
    ++set.funnel.plannable;
  }
}

}  // namespace

CandidateSet GenerateCandidates(const mjModel* m, const mjData* d, robot::Arm which,
                                std::uint64_t seed, const FunnelOptions& opt,
                                const InstructionFrame& frame) {
  robot::ArmModel arm = robot::ArmModel::Create(m, robot::NextageArmSpec(which), "model");
  const int held = HeldBody(m, d, arm);
  if (held < 0) {
    throw InputError(std::string("grasp: the ") + robot::ArmName(which) +
                     " arm holds no piece in this state (no free body around its TCP)");
  }
  Funnel f(m, d, which, std::move(arm), ReadPiece(m, d, mj_id2name(m, mjOBJ_BODY, held)), seed, opt,
           frame);
  double t0 = Now();
  SampleGrasps(f, frame);
  f.set.funnel.t_sample = Now() - t0;
  t0 = Now();
  FilterCollisions(f);
  f.set.funnel.t_collision = Now() - t0;
  // one IK stream for the reachable and the plannable (retreat) stages, in that order
  Rng ik_rng(DeriveSeed(seed, 0, "grasp.ik"));
  t0 = Now();
  FilterReachable(f, ik_rng);
  f.set.funnel.t_ik = Now() - t0;
  t0 = Now();
  FilterPlannable(f, ik_rng);
  f.set.funnel.t_plan = Now() - t0;
  return std::move(f.set);
}

}  // namespace replanbench::grasp
