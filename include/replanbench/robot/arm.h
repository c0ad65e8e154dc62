// Arm description, forward kinematics, Jacobians and inverse kinematics on a private mjData.
//
// Constant model / mutable data: ArmModel is built once from a const mjModel and only reads it;
// Kinematics owns a private mjData (one per thread) and never touches the simulator's data.
// Frames: W is the model's world frame (the cell's WAIST frame); X_WT is the pose of the arm's
// TCP site in W. Units: m, rad.
//
// Threads: an ArmModel is read-only and may be shared; a Kinematics belongs to one thread.
// Errors: a missing joint or site, or a joint that is not a hinge or slide, is an InputError
// naming the model; IK without a converged seed is a Result with ErrorCode::kNoSolution; a size
// mismatch (q of the wrong length) is a broken invariant.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/pose.h"
#include "replanbench/common/rng.h"

namespace replanbench::robot {

enum class Arm { kLeft, kRight };
const char* ArmName(Arm arm);  // "left" / "right"
// Parses "left"/"right"; nullopt when unknown.
std::optional<Arm> ParseArm(std::string_view s);
Arm OtherArm(Arm arm);

// Names an arm in a model: its joints (in chain order) and the TCP site.
struct ArmSpec {
  std::vector<std::string> joints;
  std::string tcp_site;
  std::string flange_site;     // may be empty
  std::string gripper_prefix;  // bodies whose names start with this belong to the gripper
  std::string gripper_actuator;
};

// The NEXTAGE cell's naming contract: LARM_JOINT0..5, LARM_tcp, LARM_flange, LARM_gripper_*.
ArmSpec NextageArmSpec(Arm arm);

using VecX = Eigen::VectorXd;
using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// Ids and limits of one arm resolved in a model. Constant after Create.
class ArmModel {
 public:
  // Throws InputError naming the model and the missing name when a joint or site is absent, or
  // when a joint is not a hinge/slide joint.
  static ArmModel Create(const mjModel* m, const ArmSpec& spec, const std::string& model_name);

  int dof() const { return static_cast<int>(joint_ids_.size()); }
  const ArmSpec& spec() const { return spec_; }
  const std::vector<int>& joint_ids() const { return joint_ids_; }
  const std::vector<int>& qpos_adr() const { return qpos_adr_; }
  const std::vector<int>& dof_adr() const { return dof_adr_; }
  const VecX& lower() const { return lower_; }
  const VecX& upper() const { return upper_; }
  int tcp_site() const { return tcp_site_; }
  // Body of the first joint: the arm's kinematic subtree starts here.
  int root_body() const { return root_body_; }
  // Body carrying the last joint (the flange link).
  int flange_body() const { return flange_body_; }
  // Bodies whose names start with spec().gripper_prefix (empty prefix: none).
  const std::vector<int>& gripper_bodies() const { return gripper_bodies_; }
  // Bodies in the subtree of root_body() (the arm links and the gripper).
  const std::vector<int>& subtree_bodies() const { return subtree_bodies_; }

  // The arm's joints read from / written into a full qpos vector.
  VecX Get(const double* qpos) const;
  void Set(const VecX& q, double* qpos) const;
  // Clamps q into the joint limits.
  VecX Clamp(const VecX& q) const;
  bool WithinLimits(const VecX& q, double tol = 1e-9) const;

 private:
  ArmSpec spec_;
  std::vector<int> joint_ids_, qpos_adr_, dof_adr_;
  VecX lower_, upper_;
  int tcp_site_ = -1;
  int root_body_ = -1;
  int flange_body_ = -1;
  std::vector<int> gripper_bodies_;
  std::vector<int> subtree_bodies_;
};

// Gives the data back to sim's pool (sim/data_pool.h), which MakeData below takes it from.
struct MjDataDeleter {
  void operator()(mjData* d) const;
};
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;
// A reset mjData of `m` from sim's pool (what mj_makeData gives, without faulting in new pages).
MjDataPtr MakeMjData(const mjModel* m);

// FK and Jacobians for one arm on a private mjData. Not thread-safe: one per thread.
class Kinematics {
 public:
  Kinematics(const mjModel* m, const ArmModel& arm);

  // The configuration of everything that is not this arm (the other arm, the torso, objects);
  // a full qpos of size nq. Defaults to the model's qpos0.
  void SetBaseQpos(const double* qpos);

  // Pose of the TCP site in W at arm configuration q.
  Pose Fk(const VecX& q);
  // Pose of any site at q.
  Pose SiteFk(const VecX& q, int site_id);
  // 6 x dof Jacobian of the TCP site in W: rows 0-2 linear velocity, rows 3-5 angular velocity.
  Jacobian6 TcpJacobian(const VecX& q);

  const ArmModel& arm() const { return arm_; }
  const mjModel* model() const { return m_; }

 private:
  void Apply(const VecX& q, bool with_com);
  const mjModel* m_;
  ArmModel arm_;
  MjDataPtr d_;
};

// Damped-least-squares IK options. Tolerances are on the TCP pose error.
struct IkOptions {
  double position_tolerance = 5e-4;                 // m
  double rotation_tolerance = 0.25 * M_PI / 180.0;  // rad
  int max_iterations = 150;
  int num_seeds = 8;             // the given seed first, then random seeds within the limits
  double damping = 0.05;         // lambda of (J J^T + lambda^2 I)
  double max_step = 0.3;         // rad per iteration, per joint
  double rotation_weight = 0.3;  // m per rad: weight of the orientation error
};

struct IkSolution {
  VecX q;
  double position_error = 0.0;  // m
  double rotation_error = 0.0;  // rad
  int seed_index = 0;           // which seed converged (0 = the given one)
  int iterations = 0;
};

// Solves X_WT(q) = target within the joint limits. Tries `seed` first, then random seeds drawn
// from `rng`. Returns ErrorCode::kNoSolution when no seed converges.
Result<IkSolution> SolveIk(Kinematics& kin, const Pose& X_WT_target, const VecX& seed, Rng& rng,
                           const IkOptions& options = {});

// Position (m) and rotation (rad) distance between two poses.
double PositionError(const Pose& a, const Pose& b);
double RotationError(const Pose& a, const Pose& b);

}  // namespace replanbench::robot
