// An FCL collision world built from a MuJoCo model's geoms (box, sphere, capsule, cylinder,
// ellipsoid as FCL primitives; a plane as a 20 mm slab; a mesh as a BVH of its triangles;
// visual-only geoms left out) and kept in step with a configuration through a private mjData.
// Which pairs are checked is an explicit PairList (BuildPairs: MuJoCo's own filters plus the
// caller's exclusions). docs/ARCHITECTURE.md (plan) gives the details.
//
// Units: m (padding, distances). Not thread-safe: one CollisionWorld per thread; the model is
// only read. Errors: none thrown; misuse (a geom index without a shape) is a broken invariant
// (RB_CHECK).
#pragma once

#include <mujoco/mujoco.h>

#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "replanbench/common/pose.h"
#include "replanbench/robot/arm.h"

namespace replanbench::plan {

// Geom pairs to check, as MuJoCo geom ids.
class CollisionWorld;

struct PairList {
  std::vector<std::pair<int, int>> pairs;
  std::size_t size() const { return pairs.size(); }
};

// A contact found by FCL between two geoms.
struct GeomContact {
  int geom1 = -1;
  int geom2 = -1;
  double depth = 0.0;  // penetration depth, m, when FCL reports one (GJK/EPA estimate)
};

// Body-pair predicate: true when contacts between these two bodies are allowed (ignored).
using BodyPairFilter = std::function<bool(int body1, int body2)>;

// Body pairs that both belong to the robot (the subtree of the arm's top-level ancestor).
BodyPairFilter RobotBodyPairs(const mjModel* m, const robot::ArmModel& arm);
// The "home" keyframe's qpos (the reference for structural robot overlaps), else qpos0.
const double* HomeQpos(const mjModel* m);

// Pairs of collidable geoms with at least one geom on a `moving` body: moving x static and
// moving x moving. MuJoCo's filters apply (contype/conaffinity, same weld body, parent-child
// when filterparent is on, <exclude> pairs); adjacent (parent-child) bodies are always left out,
// as MoveIt's allowed-collision matrix does; then `allowed` (may be empty).
// With respect_masks false the contype/conaffinity filter is skipped (the cell disables robot
// self-contacts in MuJoCo, but the planner must still avoid them).
PairList BuildPairs(const mjModel* m, const std::vector<int>& moving_bodies,
                    const BodyPairFilter& allowed = {}, bool respect_masks = true);

// Pairs between the geoms of `group_bodies` and every other collidable geom outside the group
// and outside `ignore_bodies`, with MuJoCo's contype/conaffinity filter and `allowed`.
PairList BuildGroupPairs(const mjModel* m, const std::vector<int>& group_bodies,
                         const std::vector<int>& ignore_bodies, const BodyPairFilter& allowed = {},
                         bool respect_masks = true);

// Planning pairs for one arm: its subtree plus `extra_moving` (attached objects) against
// everything, masks ignored. Pairs between two bodies of the robot (the subtree of the arm's
// top-level ancestor) that already collide at `reference_qpos` (the home keyframe: structural
// overlaps of the link primitives) are left out, as MoveIt's "default" collisions are.
PairList ArmPlanningPairs(CollisionWorld* world, const robot::ArmModel& arm,
                          const std::vector<int>& extra_moving, const BodyPairFilter& allowed,
                          const double* reference_qpos);

class CollisionWorld {
 public:
  // `padding` (m) inflates every primitive (radii, half-sizes; meshes are not padded), so that
  // discrete checks along a path keep a clearance between samples.
  explicit CollisionWorld(const mjModel* m, double padding = 0.0);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  const mjModel* model() const { return m_; }
  double padding() const { return padding_; }
  // True when geom g has an FCL shape (is collidable).
  bool HasShape(int g) const;

  // Sets the whole configuration (qpos of size nq) and updates every geom transform.
  void SetQpos(const double* qpos);
  // Overwrites some qpos entries (arm joints), reruns kinematics, updates the transforms.
  void SetJoints(const std::vector<int>& qpos_adr, const robot::VecX& values);
  const double* qpos() const;

  // From now on `body` moves rigidly with `parent` at their relative pose in the current state
  // (an object held in a gripper), whatever its own joint says.
  void Attach(int body, int parent);
  void DetachAll();

  // Moves the geoms of `bodies` rigidly: X_new = delta_W * X_current, until the next Set*.
  // Used to place a gripper at a candidate pose without solving IK.
  void MoveBodiesRigidly(const std::vector<int>& bodies, const Pose& delta_W);

  // True when any listed pair collides; the colliding pairs go to `contacts` when given
  // (then every pair is checked, else the first hit returns).
  bool InCollision(const PairList& pairs, std::vector<GeomContact>* contacts = nullptr);

  // Pose of geom g in W as FCL holds it now.
  Pose GeomPose(int g) const;

 private:
  struct Entry;
  void UpdateTransforms();
  const mjModel* m_;
  robot::MjDataPtr d_;
  double padding_ = 0.0;
  std::vector<std::unique_ptr<Entry>> entries_;  // by geom id; null when not collidable
  std::vector<std::pair<int, int>> attached_;    // (body, parent)
  std::vector<Pose> attached_rel_;               // X_parent_body
};

}  // namespace replanbench::plan
