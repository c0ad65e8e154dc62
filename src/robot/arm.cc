#include "replanbench/robot/arm.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/sim/data_pool.h"
#include "replanbench/sim/frames.h"

namespace replanbench::robot {

constexpr auto kArmNames =
    std::to_array<EnumName<Arm>>({{Arm::kLeft, "left"}, {Arm::kRight, "right"}});
static_assert(CoversEnum(kArmNames));

const char* ArmName(Arm arm) { return NameOf(kArmNames, arm); }

std::optional<Arm> ParseArm(std::string_view s) { return ParseName(kArmNames, s); }

Arm OtherArm(Arm arm) { return arm == Arm::kLeft ? Arm::kRight : Arm::kLeft; }

ArmSpec NextageArmSpec(Arm arm) {
  const std::string p = arm == Arm::kLeft ? "LARM" : "RARM";
  ArmSpec spec;
  for (int i = 0; i < 6; ++i) spec.joints.push_back(p + "_JOINT" + std::to_string(i));
  spec.tcp_site = p + "_tcp";
  spec.flange_site = p + "_flange";
  spec.gripper_prefix = p + "_gripper_";
  spec.gripper_actuator = p + "_gripper";
  return spec;
}

ArmModel ArmModel::Create(const mjModel* m, const ArmSpec& spec, const std::string& model_name) {
  RB_CHECK(m != nullptr);
  ArmModel a;
  a.spec_ = spec;
  const int n = static_cast<int>(spec.joints.size());
  if (n == 0) throw InputError(model_name + ": arm description has no joints");
  a.lower_.resize(n);
  a.upper_.resize(n);
  for (int i = 0; i < n; ++i) {
    const int j = mj_name2id(m, mjOBJ_JOINT, spec.joints[i].c_str());
    if (j < 0) {
      throw InputError::At(model_name, "joint " + spec.joints[i], "a joint of that name",
                           "no such joint");
    }
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) {
      throw InputError::At(model_name, "joint " + spec.joints[i], "a hinge or slide joint",
                           "a free or ball joint");
    }
    a.joint_ids_.push_back(j);
    a.qpos_adr_.push_back(m->jnt_qposadr[j]);
    a.dof_adr_.push_back(m->jnt_dofadr[j]);
    if (m->jnt_limited[j]) {
      a.lower_[i] = m->jnt_range[2 * j];
      a.upper_[i] = m->jnt_range[2 * j + 1];
    } else {
      a.lower_[i] = -M_PI;
      a.upper_[i] = M_PI;
    }
  }
  a.tcp_site_ = mj_name2id(m, mjOBJ_SITE, spec.tcp_site.c_str());
  if (a.tcp_site_ < 0) {
    throw InputError::At(model_name, "site " + spec.tcp_site, "a site of that name",
                         "no such site");
  }
  a.root_body_ = m->jnt_bodyid[a.joint_ids_.front()];
  a.flange_body_ = m->jnt_bodyid[a.joint_ids_.back()];
  for (int b = 0; b < m->nbody; ++b) {
    const char* name = mj_id2name(m, mjOBJ_BODY, b);
    if (!spec.gripper_prefix.empty() && name &&
        std::string(name).rfind(spec.gripper_prefix, 0) == 0) {
      a.gripper_bodies_.push_back(b);
    }
    // subtree membership: walk up the parents
    for (int p = b; p > 0; p = m->body_parentid[p]) {
      if (p == a.root_body_) {
        a.subtree_bodies_.push_back(b);
        break;
      }
    }
  }
  return a;
}

VecX ArmModel::Get(const double* qpos) const {
  VecX q(dof());
  for (int i = 0; i < dof(); ++i) q[i] = qpos[qpos_adr_[i]];
  return q;
}

void ArmModel::Set(const VecX& q, double* qpos) const {
  RB_CHECK(q.size() == dof());
  for (int i = 0; i < dof(); ++i) qpos[qpos_adr_[i]] = q[i];
}

VecX ArmModel::Clamp(const VecX& q) const { return q.cwiseMax(lower_).cwiseMin(upper_); }

bool ArmModel::WithinLimits(const VecX& q, double tol) const {
  for (int i = 0; i < dof(); ++i) {
    if (q[i] < lower_[i] - tol || q[i] > upper_[i] + tol) return false;
  }
  return true;
}

void MjDataDeleter::operator()(mjData* d) const { sim::ReleaseData(d); }

MjDataPtr MakeMjData(const mjModel* m) { return MjDataPtr(sim::MakeData(m)); }

Kinematics::Kinematics(const mjModel* m, const ArmModel& arm)
    : m_(m), arm_(arm), d_(MakeMjData(m)) {
  RB_CHECK(d_ != nullptr);
  mju_copy(d_->qpos, m->qpos0, m->nq);
}

void Kinematics::SetBaseQpos(const double* qpos) { mju_copy(d_->qpos, qpos, m_->nq); }

void Kinematics::Apply(const VecX& q, bool with_com) {
  arm_.Set(q, d_->qpos);
  mj_kinematics(m_, d_.get());
  if (with_com) mj_comPos(m_, d_.get());
}

Pose Kinematics::SiteFk(const VecX& q, int site_id) {
  Apply(q, false);
  return sim::SitePose(d_.get(), site_id);
}

Pose Kinematics::Fk(const VecX& q) { return SiteFk(q, arm_.tcp_site()); }

Jacobian6 Kinematics::TcpJacobian(const VecX& q) {
  Apply(q, true);
  std::vector<double> jacp(3 * m_->nv), jacr(3 * m_->nv);
  mj_jacSite(m_, d_.get(), jacp.data(), jacr.data(), arm_.tcp_site());
  Jacobian6 J(6, arm_.dof());
  for (int i = 0; i < arm_.dof(); ++i) {
    const int c = arm_.dof_adr()[i];
    for (int r = 0; r < 3; ++r) {
      J(r, i) = jacp[r * m_->nv + c];
      J(3 + r, i) = jacr[r * m_->nv + c];
    }
  }
  return J;
}

double PositionError(const Pose& a, const Pose& b) {
  return (a.translation() - b.translation()).norm();
}

double RotationError(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

namespace {

// 6-vector error (position, weighted rotation vector), both in W.
Eigen::Matrix<double, 6, 1> PoseError(const Pose& X, const Pose& target, double w_rot) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - X.translation();
  const Eigen::AngleAxisd aa(target.linear() * X.linear().transpose());
  e.tail<3>() = w_rot * aa.angle() * aa.axis();
  return e;
}

}  // namespace

Result<IkSolution> SolveIk(Kinematics& kin, const Pose& target, const VecX& seed, Rng& rng,
                           const IkOptions& opt) {
  const ArmModel& arm = kin.arm();
  const int n = arm.dof();
  RB_CHECK(seed.size() == n);
  double best_pos = 1e9, best_rot = 1e9;
  for (int s = 0; s < std::max(1, opt.num_seeds); ++s) {
    VecX q(n);
    if (s == 0) {
      q = arm.Clamp(seed);
    } else {
      for (int i = 0; i < n; ++i) q[i] = rng.Uniform(arm.lower()[i], arm.upper()[i]);
    }
    for (int it = 0; it < opt.max_iterations; ++it) {
      const Pose X = kin.Fk(q);
      const double pe = PositionError(X, target);
      const double re = RotationError(X, target);
      if (pe <= opt.position_tolerance && re <= opt.rotation_tolerance) {
        return IkSolution{q, pe, re, s, it};
      }
      best_pos = std::min(best_pos, pe);
      best_rot = std::min(best_rot, re);
      Eigen::Matrix<double, 6, 1> e = PoseError(X, target, opt.rotation_weight);
      Jacobian6 J = kin.TcpJacobian(q);
      J.bottomRows<3>() *= opt.rotation_weight;
      // damped least squares step, limited per joint, then clamped into the limits
      const Eigen::Matrix<double, 6, 6> JJt =
          J * J.transpose() + opt.damping * opt.damping * Eigen::Matrix<double, 6, 6>::Identity();
      VecX dq = J.transpose() * JJt.ldlt().solve(e);
      const double m = dq.cwiseAbs().maxCoeff();
      if (m > opt.max_step) dq *= opt.max_step / m;
      q = arm.Clamp(q + dq);
    }
  }
  return MakeError(ErrorCode::kNoSolution,
                   "IK: no solution within limits after " + std::to_string(opt.num_seeds) +
                       " seeds (best position error " + std::to_string(best_pos) +
                       " m, rotation error " + std::to_string(best_rot) + " rad)");
}

}  // namespace replanbench::robot
