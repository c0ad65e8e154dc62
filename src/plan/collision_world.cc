#include "replanbench/plan/collision_world.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/ellipsoid.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <set>

#include "replanbench/common/check.h"

namespace replanbench::plan {

namespace {

constexpr double kPlaneThickness = 0.02;    // m, slab below a plane's surface
constexpr double kInfinitePlaneHalf = 5.0;  // m, half side of an unbounded plane

bool Collidable(const mjModel* m, int g) {
  return m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0;
}

bool MaskCompatible(const mjModel* m, int g1, int g2) {
  return (m->geom_contype[g1] & m->geom_conaffinity[g2]) ||
         (m->geom_contype[g2] & m->geom_conaffinity[g1]);
}

// MuJoCo's body-pair filters: same weld body, parent-child (filterparent), <exclude>.
bool BodiesFiltered(const mjModel* m, int b1, int b2) {
  const int w1 = m->body_weldid[b1];
  const int w2 = m->body_weldid[b2];
  if (w1 == w2) return true;
  if (!(m->opt.disableflags & mjDSBL_FILTERPARENT) && w1 != 0 && w2 != 0) {
    const int p1 = m->body_weldid[m->body_parentid[w1]];
    const int p2 = m->body_weldid[m->body_parentid[w2]];
    if (p1 == w2 || p2 == w1) return true;
  }
  const int lo = std::min(b1, b2), hi = std::max(b1, b2);
  const int sig = ((lo + 1) << 16) + hi + 1;
  for (int i = 0; i < m->nexclude; ++i) {
    if (m->exclude_signature[i] == sig) return true;
  }
  return false;
}

std::shared_ptr<fcl::CollisionGeometryd> MakeShape(const mjModel* m, int g, double pad,
                                                   Pose* offset) {
  const double* size = m->geom_size + 3 * g;
  const double s[3] = {size[0] + pad, size[1] + pad, size[2] + pad};
  *offset = Pose::Identity();
  switch (m->geom_type[g]) {
    case mjGEOM_BOX:
      return std::make_shared<fcl::Boxd>(2 * s[0], 2 * s[1], 2 * s[2]);
    case mjGEOM_SPHERE:
      return std::make_shared<fcl::Sphered>(s[0]);
    case mjGEOM_CAPSULE:
      return std::make_shared<fcl::Capsuled>(s[0], 2 * size[1]);
    case mjGEOM_CYLINDER:
      return std::make_shared<fcl::Cylinderd>(s[0], 2 * s[1]);
    case mjGEOM_ELLIPSOID:
      return std::make_shared<fcl::Ellipsoidd>(s[0], s[1], s[2]);
    case mjGEOM_PLANE: {
      const double hx = size[0] > 0 ? s[0] : kInfinitePlaneHalf;
      const double hy = size[1] > 0 ? s[1] : kInfinitePlaneHalf;
      offset->translation() = Vec3(0, 0, -kPlaneThickness / 2 + pad);
      return std::make_shared<fcl::Boxd>(2 * hx, 2 * hy, kPlaneThickness);
    }
    case mjGEOM_MESH: {
      const int mesh = m->geom_dataid[g];
      if (mesh < 0) return nullptr;
      auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      std::vector<fcl::Vector3d> verts;
      std::vector<fcl::Triangle> tris;
      const int v0 = m->mesh_vertadr[mesh];
      for (int v = 0; v < m->mesh_vertnum[mesh]; ++v) {
        const float* p = m->mesh_vert + 3 * (v0 + v);
        verts.emplace_back(p[0], p[1], p[2]);
      }
      const int f0 = m->mesh_faceadr[mesh];
      for (int f = 0; f < m->mesh_facenum[mesh]; ++f) {
        const int* t = m->mesh_face + 3 * (f0 + f);
        tris.emplace_back(t[0], t[1], t[2]);
      }
      bvh->beginModel();
      bvh->addSubModel(verts, tris);
      bvh->endModel();
      return bvh;
    }
    default:
      return nullptr;  // heightfields and SDFs are not used by the cell
  }
}

}  // namespace

struct CollisionWorld::Entry {
  std::shared_ptr<fcl::CollisionGeometryd> shape;
  std::unique_ptr<fcl::CollisionObjectd> object;
  Pose offset;  // shape frame in the geom frame
  Pose X_WG;    // geom pose in W
};

PairList BuildPairs(const mjModel* m, const std::vector<int>& moving_bodies,
                    const BodyPairFilter& allowed, bool respect_masks) {
  std::vector<char> moving(m->nbody, 0);
  for (int b : moving_bodies) moving[b] = 1;
  PairList out;
  for (int g1 = 0; g1 < m->ngeom; ++g1) {
    if (!Collidable(m, g1)) continue;
    for (int g2 = g1 + 1; g2 < m->ngeom; ++g2) {
      if (!Collidable(m, g2)) continue;
      const int b1 = m->geom_bodyid[g1];
      const int b2 = m->geom_bodyid[g2];
      if (!moving[b1] && !moving[b2]) continue;
      if (respect_masks && !MaskCompatible(m, g1, g2)) continue;
      if (BodiesFiltered(m, b1, b2)) continue;
      // adjacent links never count, also below a body welded to the world
      if (m->body_parentid[b1] == b2 || m->body_parentid[b2] == b1) continue;
      if (allowed && allowed(b1, b2)) continue;
      out.pairs.emplace_back(g1, g2);
    }
  }
  return out;
}

PairList BuildGroupPairs(const mjModel* m, const std::vector<int>& group_bodies,
                         const std::vector<int>& ignore_bodies, const BodyPairFilter& allowed,
                         bool respect_masks) {
  std::vector<char> group(m->nbody, 0), ignore(m->nbody, 0);
  for (int b : group_bodies) group[b] = 1;
  for (int b : ignore_bodies) ignore[b] = 1;
  PairList out;
  for (int g1 = 0; g1 < m->ngeom; ++g1) {
    if (!Collidable(m, g1) || !group[m->geom_bodyid[g1]]) continue;
    for (int g2 = 0; g2 < m->ngeom; ++g2) {
      const int b2 = m->geom_bodyid[g2];
      if (!Collidable(m, g2) || group[b2] || ignore[b2]) continue;
      if (respect_masks && !MaskCompatible(m, g1, g2)) continue;
      if (allowed && allowed(m->geom_bodyid[g1], b2)) continue;
      out.pairs.emplace_back(g1, g2);
    }
  }
  return out;
}

BodyPairFilter RobotBodyPairs(const mjModel* m, const robot::ArmModel& arm) {
  int top = arm.root_body();
  while (m->body_parentid[top] != 0) top = m->body_parentid[top];
  std::vector<char> robot(m->nbody, 0);
  for (int b = 1; b < m->nbody; ++b) {
    for (int p = b; p > 0; p = m->body_parentid[p]) {
      if (p == top) {
        robot[b] = 1;
        break;
      }
    }
  }
  return [robot](int b1, int b2) { return robot[b1] && robot[b2]; };
}

const double* HomeQpos(const mjModel* m) {
  const int k = mj_name2id(m, mjOBJ_KEY, "home");
  return k >= 0 ? m->key_qpos + k * m->nq : m->qpos0;
}

PairList ArmPlanningPairs(CollisionWorld* world, const robot::ArmModel& arm,
                          const std::vector<int>& extra_moving, const BodyPairFilter& allowed,
                          const double* reference_qpos) {
  const mjModel* m = world->model();
  std::vector<int> moving = arm.subtree_bodies();
  moving.insert(moving.end(), extra_moving.begin(), extra_moving.end());
  PairList all = BuildPairs(m, moving, allowed, /*respect_masks=*/false);
  const BodyPairFilter robot_pair = RobotBodyPairs(m, arm);
  std::vector<double> saved(world->qpos(), world->qpos() + m->nq);
  world->SetQpos(reference_qpos);
  PairList out;
  for (const auto& pr : all.pairs) {
    const int b1 = m->geom_bodyid[pr.first], b2 = m->geom_bodyid[pr.second];
    if (robot_pair(b1, b2)) {
      PairList one{{pr}};
      if (world->InCollision(one)) continue;
    }
    out.pairs.push_back(pr);
  }
  world->SetQpos(saved.data());
  return out;
}

CollisionWorld::CollisionWorld(const mjModel* m, double padding)
    : m_(m), d_(robot::MakeMjData(m)), padding_(padding) {
  RB_CHECK(d_ != nullptr);
  entries_.resize(m->ngeom);
  for (int g = 0; g < m->ngeom; ++g) {
    if (!Collidable(m, g)) continue;
    auto e = std::make_unique<Entry>();
    e->shape = MakeShape(m, g, padding, &e->offset);
    if (!e->shape) continue;
    e->object = std::make_unique<fcl::CollisionObjectd>(e->shape);
    entries_[g] = std::move(e);
  }
  mju_copy(d_->qpos, m->qpos0, m->nq);
  mj_kinematics(m_, d_.get());
  UpdateTransforms();
}

CollisionWorld::~CollisionWorld() = default;

bool CollisionWorld::HasShape(int g) const { return entries_[g] != nullptr; }

const double* CollisionWorld::qpos() const { return d_->qpos; }

void CollisionWorld::SetQpos(const double* qpos) {
  mju_copy(d_->qpos, qpos, m_->nq);
  mj_kinematics(m_, d_.get());
  UpdateTransforms();
}

void CollisionWorld::SetJoints(const std::vector<int>& qpos_adr, const robot::VecX& values) {
  RB_CHECK(static_cast<int>(qpos_adr.size()) == values.size());
  for (std::size_t i = 0; i < qpos_adr.size(); ++i) d_->qpos[qpos_adr[i]] = values[i];
  mj_kinematics(m_, d_.get());
  UpdateTransforms();
}

namespace {

Pose BodyPose(const mjData* d, int b) {
  Pose X = Pose::Identity();
  X.translation() = Vec3(d->xpos + 3 * b);
  X.linear() = QuatFromWxyz(d->xquat + 4 * b).toRotationMatrix();
  return X;
}

}  // namespace

void CollisionWorld::Attach(int body, int parent) {
  attached_.emplace_back(body, parent);
  attached_rel_.push_back(BodyPose(d_.get(), parent).inverse() * BodyPose(d_.get(), body));
}

void CollisionWorld::DetachAll() {
  attached_.clear();
  attached_rel_.clear();
  UpdateTransforms();
}

void CollisionWorld::UpdateTransforms() {
  for (int g = 0; g < m_->ngeom; ++g) {
    Entry* e = entries_[g].get();
    if (!e) continue;
    Pose X = Pose::Identity();
    X.translation() = Vec3(d_->geom_xpos + 3 * g);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = d_->geom_xmat[9 * g + 3 * r + c];
    X.linear() = R;
    e->X_WG = X;
  }
  // attached bodies follow their parent at the stored relative pose
  for (std::size_t i = 0; i < attached_.size(); ++i) {
    const auto [body, parent] = attached_[i];
    const Pose X_WB_now = BodyPose(d_.get(), body);
    const Pose X_WB_held = BodyPose(d_.get(), parent) * attached_rel_[i];
    const Pose delta = X_WB_held * X_WB_now.inverse();
    for (int g = m_->body_geomadr[body];
         g >= 0 && g < m_->body_geomadr[body] + m_->body_geomnum[body]; ++g) {
      if (entries_[g]) entries_[g]->X_WG = delta * entries_[g]->X_WG;
    }
  }
  for (int g = 0; g < m_->ngeom; ++g) {
    Entry* e = entries_[g].get();
    if (!e) continue;
    const Pose X = e->X_WG * e->offset;
    e->object->setTransform(X.linear(), X.translation());
    e->object->computeAABB();
  }
}

void CollisionWorld::MoveBodiesRigidly(const std::vector<int>& bodies, const Pose& delta_W) {
  for (int b : bodies) {
    for (int g = m_->body_geomadr[b]; g >= 0 && g < m_->body_geomadr[b] + m_->body_geomnum[b];
         ++g) {
      Entry* e = entries_[g].get();
      if (!e) continue;
      e->X_WG = delta_W * e->X_WG;
      const Pose X = e->X_WG * e->offset;
      e->object->setTransform(X.linear(), X.translation());
      e->object->computeAABB();
    }
  }
}

bool CollisionWorld::InCollision(const PairList& pairs, std::vector<GeomContact>* contacts) {
  fcl::CollisionRequestd request;
  request.enable_contact = contacts != nullptr;
  bool any = false;
  for (const auto& [g1, g2] : pairs.pairs) {
    Entry* a = entries_[g1].get();
    Entry* b = entries_[g2].get();
    if (!a || !b) continue;
    if (!a->object->getAABB().overlap(b->object->getAABB())) continue;
    fcl::CollisionResultd result;
    if (fcl::collide(a->object.get(), b->object.get(), request, result) > 0) {
      any = true;
      if (!contacts) return true;
      double depth = 0.0;
      for (std::size_t k = 0; k < result.numContacts(); ++k) {
        depth = std::max(depth, result.getContact(k).penetration_depth);
      }
      contacts->push_back({g1, g2, depth});
    }
  }
  return any;
}

Pose CollisionWorld::GeomPose(int g) const {
  RB_CHECK(entries_[g] != nullptr);
  return entries_[g]->X_WG;
}

}  // namespace replanbench::plan
