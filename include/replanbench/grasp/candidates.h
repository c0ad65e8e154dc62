// Object-fixation Action Targets: grasp candidates on the extrusion an arm holds, and the
// funnel that filters them (the paper's GraspGen + collision + MoveIt feasibility, rebuilt):
// sampled -> collision-free (the open gripper alone) -> reachable (IK) -> plannable
// (RRT-Connect from the retreat configuration). docs/ARCHITECTURE.md (grasp) gives the sampling
// and each stage. Candidate ids are the sampling indices, stable whatever the filters remove.
//
// Frames: X_WT is the TCP pose in W; p_I/q_I the same grasp in the instruction frame. Units: m,
// rad. Threads: GenerateCandidates builds its own collision world, planner and IK data per call
// and only reads the model and the mjData. Errors: an arm that holds no piece, a body without a
// box geom and a bad candidate file (strict JSON) are InputErrors; a feasibility plan that hits
// the wall-clock safety net is a SimError; IK and planning failures are each candidate's
// recorded rejection, never an error.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/pose.h"
#include "replanbench/plan/planner.h"
#include "replanbench/robot/arm.h"

namespace replanbench::grasp {

using robot::VecX;

enum class Stage { kSampled = 0, kCollisionFree = 1, kReachable = 2, kPlannable = 3 };
const char* StageName(Stage s);

// The held piece: a body whose collision boxes form a long prism.
struct Piece {
  int body = -1;
  std::string name;
  Pose X_WO;                    // body pose in W
  Vec3 axis_O = Vec3::UnitZ();  // unit long axis in the body frame
  Vec3 normal1_O, normal2_O;    // unit face normals in the body frame (normal1 x normal2 = axis)
  double half_length = 0.0;     // m
  double half_width = 0.0;      // m, half the profile (0.02 for a 40 mm profile)
  Vec3 AxisW() const { return X_WO.linear() * axis_O; }
  Vec3 CentreW() const { return X_WO.translation(); }
};

// Reads a piece's geometry from its collidable box geoms and its pose from `d`. Throws
// InputError when the body is unknown or has no box geom.
Piece ReadPiece(const mjModel* m, const mjData* d, const std::string& body_name);
// The free body whose largest collidable box contains `arm`'s TCP in `d` (the box inflated by
// 5 mm), or -1: the piece the arm holds or is about to hold (contacts are not consulted).
int HeldBody(const mjModel* m, const mjData* d, const robot::ArmModel& arm);

// Retreat poses of a grasp X_WT, in order of preference: `distance` straight back along -z_T,
// then back and up (30, 45, 60 deg towards +z_W), then straight up. The funnel and the executor
// take the first with an IK solution (a side grasp near the edge of the workspace often cannot
// back off horizontally).
std::vector<Pose> RetreatPoses(const Pose& X_WT, double distance);

struct GraspCandidate {
  int id = -1;
  Stage stage = Stage::kSampled;  // the last funnel stage passed
  std::string rejection;          // why the next stage rejected it (empty when plannable)
  double s = 0.0;                 // m along the piece axis from its centre
  int face = 0;                   // 0..3: approach direction around the profile
  int flip = 0;                   // 0/1: finger orientation
  double tilt = 0.0;              // rad about the closing axis
  Pose X_WT;                      // TCP at the grasp, W
  Pose X_WT_pre;                  // TCP at the pre-grasp, W
  Vec3 p_I = Vec3::Zero();        // grasp point in the instruction frame (WAIST origin)
  Quat q_I = Quat::Identity();    // TCP orientation in the instruction frame
  VecX q_grasp, q_pregrasp;       // IK solutions (empty before the reachable stage)
  double plan_time = 0.0;         // s spent in the plannable stage
};

struct FunnelCounts {
  int sampled = 0, collision_free = 0, reachable = 0, plannable = 0;
  // wall-clock seconds of each stage over the whole set
  double t_sample = 0, t_collision = 0, t_ik = 0, t_plan = 0;
};

struct FunnelOptions {
  int num_samples = 100;                  // grasps sampled per set
  double end_margin = 0.005;              // m beyond the pad half-width at each end of the piece
  double pad_half_width = 0.035;          // m, half the pad length along the piece
  double max_tilt = 10.0 * M_PI / 180.0;  // rad, the uniform tilt about the closing axis
  // The 2F-140 is symmetric about its approach axis, so both finger orientations of a grasp hold
  // the piece the same way. true: take the one whose closing axis is nearer the current grasp's
  // (less wrist roll to get there; the other needs about pi of JOINT5 and up to 3.5 s more
  // transfer); false: draw it at random.
  bool nearest_flip = true;
  // a standing piece (axis within 45 deg of vertical) is approached from above at an angle: the
  // side approaches lean down by a further uniform [min, max] about the closing axis. The right
  // arm of `fixation` reaches the standing piece horizontally only at the edge of its workspace
  // (IK fails a few cm lower or farther back), and a shallow approach puts the pre-grasp pads
  // into the tool stand plate; 30-70 deg gives 11-17 plannable of 100 (seeds 1-4).
  double standing_lean_min = 30.0 * M_PI / 180.0;  // rad
  double standing_lean_max = 70.0 * M_PI / 180.0;  // rad
  double standing_max_angle = M_PI / 4;            // rad between the axis and +z_W: standing
  // rad, the largest per-joint change between the grasp's and the pre-grasp's IK solutions (a
  // larger one is a joint flip: the straight approach would swing the arm)
  double max_approach_joint_change = 1.0;
  double grasp_depth = 0.005;       // m the TCP sits off the centre line towards the approach
  double contact_padding = 0.001;   // m, padding of the near-contact checks (gripper, approach)
  double pregrasp_distance = 0.10;  // m back along the approach axis
  double retreat_distance = 0.10;   // m the current grasp backs off before moving
  double padding = plan::kPlanningPadding;  // m, padding of the free-space feasibility plans
  robot::IkOptions ik;
  plan::PlannerOptions planner = FastFeasibility();
  int max_plannable = 0;  // stop after this many plannable (0: check all)
  static plan::PlannerOptions FastFeasibility() {
    plan::PlannerOptions o;
    o.time_limit = 10.0;  // safety net only (see plan::PlannerOptions)
    o.max_iterations = 1500;
    o.simplify = false;
    return o;
  }
};

struct CandidateSet {
  std::string arm;    // "left" / "right"
  std::string piece;  // body name
  std::uint64_t seed = 0;
  Pose X_WO;          // the piece's pose when sampled
  Pose X_WT_current;  // the current grasp (TCP) when sampled
  Vec3 p_I_current = Vec3::Zero();
  VecX q_start;    // the arm's configuration when sampled
  VecX q_retreat;  // start of the feasibility plans (empty when the retreat failed)
  FunnelCounts funnel;
  std::vector<GraspCandidate> all;  // every sample, in id order, with its stage
  // The feasible set O (stage kPlannable), in id order.
  std::vector<const GraspCandidate*> Feasible() const;
  const GraspCandidate* Find(int id) const;  // in `all`; null when absent
};

// Runs the funnel for the piece `arm` holds in `d` (the arm's current state). Throws InputError
// when the arm holds nothing. Structural robot overlaps are taken from plan::HomeQpos(m).
CandidateSet GenerateCandidates(const mjModel* m, const mjData* d, robot::Arm arm,
                                std::uint64_t seed, const FunnelOptions& options = {},
                                const InstructionFrame& frame = InstructionFrame());

// The instruction-frame coordinates of a world point / orientation (WAIST origin).
Vec3 ToInstructionPoint(const InstructionFrame& frame, const Vec3& p_W);

// JSON (pretty, stable key order). Loading is strict: unknown keys, wrong types and missing
// fields are InputErrors naming the file and the JSON path.
std::string CandidateSetToJson(const CandidateSet& set, bool feasible_only = false);
void SaveCandidateSet(const CandidateSet& set, const std::filesystem::path& file);
CandidateSet LoadCandidateSet(const std::filesystem::path& file);
CandidateSet ParseCandidateSet(const std::string& text, const std::string& origin);

}  // namespace replanbench::grasp
