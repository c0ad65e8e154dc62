#include "transit.h"

#include <cmath>
#include <map>

#include "bodies.h"
#include "replanbench/sim/frames.h"

namespace replanbench::skills {

using robot::VecX;

KinematicTransit::KinematicTransit(sim::Sim& sim, const robot::ArmModel& arm,
                                   robot::Kinematics& kin, int attached, const ExecutorOptions& opt,
                                   Transit zones, const VecX& q_end)
    : sim_(sim),
      m_(sim.model()),
      arm_(arm),
      kin_(kin),
      attached_(attached),
      opt_(opt),
      zones_(zones) {
  kin_.SetBaseQpos(sim_.data()->qpos);
  p_start_ = sim::SitePose(sim_.data(), arm_.tcp_site()).translation();
  p_end_ = kin_.Fk(q_end).translation();
}

bool KinematicTransit::Clear(const Vec3& p) const {
  const double near = opt_.dynamic_distance;
  return (!zones_.part_at_start || (p - p_start_).norm() >= near) &&
         (!zones_.part_at_end || (p - p_end_).norm() >= near);
}

bool KinematicTransit::ClearAt(const VecX& q) { return Clear(kin_.Fk(q).translation()); }

// A contact of a moving body (the arm, its gripper, the carried part) with anything, except
// the carried part against its gripper.
bool KinematicTransit::MovingContact() const {
  const mjData* d = sim_.data();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int b1 = m_->geom_bodyid[c.geom1], b2 = m_->geom_bodyid[c.geom2];
    if (!moving_[b1] && !moving_[b2]) continue;
    if (attached_ >= 0 && ((b1 == attached_ && Contains(arm_.gripper_bodies(), b2)) ||
                           (b2 == attached_ && Contains(arm_.gripper_bodies(), b1)))) {
      continue;
    }
    return true;
  }
  return false;
}

bool KinematicTransit::Enter(const VecX& setpoint) {
  mjData* d = sim_.data();
  const mjModel* m = m_;
  moving_.assign(m->nbody, 0);
  for (int b : arm_.subtree_bodies()) moving_[b] = 1;
  if (attached_ >= 0) moving_[attached_] = 1;
  if (MovingContact()) return false;
  if ((arm_.Get(d->qpos) - setpoint).cwiseAbs().maxCoeff() > opt_.max_kinematic_entry_error) {
    return false;
  }
  std::vector<char> driven(m->nv, 0);
  for (int k : arm_.dof_adr()) driven[k] = 1;
  if (attached_ >= 0) {
    const int j = m->body_jntadr[attached_];
    for (int k = 0; k < 6; ++k) driven[m->jnt_dofadr[j] + k] = 1;
  }
  for (int k = 0; k < m->nv; ++k) {
    if (!driven[k] && std::abs(d->qvel[k]) > opt_.rest_speed) return false;
  }
  for (int k = 0; k < m->nv; ++k) {
    if (!driven[k]) d->qvel[k] = 0;
  }
  kin_.SetBaseQpos(d->qpos);
  // everything that can move but the arm and its part: the free bodies and the rest of the
  // robot (the other arm, the torso, the head), whose contacts with each other are not computed
  std::vector<int> still;
  for (int b = 1; b < m->nbody; ++b) {
    if (!moving_[b] && m->body_weldid[b] != 0) still.push_back(b);
  }
  still_model_ = sim_.world().FrozenVariant(still);
  if (attached_ >= 0) {
    // the grip from one consistent frame (xpos lags qpos by the last step), the part's last
    // pose from its qpos
    X_TA_ = sim::SitePose(d, arm_.tcp_site()).inverse() * BodyPose(d, attached_);
    const double* qa = d->qpos + m->jnt_qposadr[m->body_jntadr[attached_]];
    p_prev_ = Vec3(qa[0], qa[1], qa[2]);
    q_prev_ = Quat(qa[3], qa[4], qa[5], qa[6]).normalized();
  }
  active_ = true;
  return true;
}

bool KinematicTransit::Stride(const VecX& q, const VecX& qd, int steps) {
  mjData* d = sim_.data();
  const mjModel* m = m_;
  const double dt = steps * m->opt.timestep;
  saved_qpos_.assign(d->qpos, d->qpos + m->nq);
  saved_qvel_.assign(d->qvel, d->qvel + m->nv);
  arm_.Set(q, d->qpos);
  for (int k = 0; k < arm_.dof(); ++k) d->qvel[arm_.dof_adr()[k]] = qd[k];
  Vec3 p_prev = p_prev_;
  Quat q_prev = q_prev_;
  if (attached_ >= 0) {
    // the carried part moves rigidly with the hand; its velocity from the last step
    const Pose X_WA = kin_.Fk(q) * X_TA_;
    const int j = m->body_jntadr[attached_];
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
  sim_.AdvanceKinematic(dt, still_model_);
  if (MovingContact()) {
    std::copy(saved_qpos_.begin(), saved_qpos_.end(), d->qpos);
    std::copy(saved_qvel_.begin(), saved_qvel_.end(), d->qvel);
    d->time = time_before;
    p_prev_ = p_prev;
    q_prev_ = q_prev;
    active_ = false;
    return false;
  }
  return true;
}

void FreezeBystanders(sim::Sim& sim, const robot::ArmModel& arm, int touch_body, int attached,
                      double rest_speed) {
  const mjModel* m = sim.model();
  const mjData* d = sim.data();
  const int nb = m->nbody;
  auto movable = [m](int b) { return m->body_weldid[b] != 0; };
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
      if (std::abs(d->qvel[m->body_dofadr[b] + k]) > rest_speed) resting[r] = 0;
    }
  }
  std::vector<std::vector<int>> frozen;
  for (auto& [r, bodies] : groups) {
    if (resting[r]) frozen.push_back(std::move(bodies));
  }
  sim.FreezeGroups(std::move(frozen));
}

}  // namespace replanbench::skills
