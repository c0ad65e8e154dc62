// The loaded cell (constant model) and the per-episode simulation state (mutable data). A World
// wraps one mjModel, is constant after Load and may be shared by any number of threads through
// std::shared_ptr<const World>; a Sim owns one mjData for one episode on one thread (move-only,
// not thread-safe).
//
// Frames: W is the robot's WAIST frame (x towards the worker, y to the robot's left, z up); the
// floor is at z = -0.97 m. Units: m, rad, kg, s, N. Errors: a missing file, a model MuJoCo cannot
// compile and a name lookup that finds nothing are InputErrors naming the file (and the name); a
// MuJoCo error while making, resetting, stepping or restoring the data is a SimError (Step resets
// the data first, so a broken mjData is never reused). Physics warnings are not errors:
// Sim::TakeWarnings collects them.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace replanbench::sim {

class World {
 public:
  // Loads an MJCF file (with its includes). Throws InputError naming the file and MuJoCo's
  // message when the file is missing or malformed.
  static std::shared_ptr<const World> Load(const std::string& path);
  // Loads MJCF text held in memory (tests); `name` stands for the file in messages.
  static std::shared_ptr<const World> LoadXmlString(std::string_view xml,
                                                    std::string_view name = "inline.xml");
  // The default scene: DataPath("models/cell.xml").
  static std::shared_ptr<const World> LoadCell();

  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  const mjModel* model() const { return model_; }
  const std::string& path() const { return path_; }
  // Warnings MuJoCo printed while compiling the model (empty for a clean model).
  const std::vector<std::string>& load_warnings() const { return load_warnings_; }
  // Seconds mj_loadXML took.
  double load_seconds() const { return load_seconds_; }

  // Name lookups; each throws InputError("<file>: no <kind> named '<name>'") when absent.
  int BodyId(std::string_view name) const;
  int JointId(std::string_view name) const;
  int SiteId(std::string_view name) const;
  int ActuatorId(std::string_view name) const;
  int CameraId(std::string_view name) const;
  int GeomId(std::string_view name) const;
  int KeyframeId(std::string_view name) const;
  int TendonId(std::string_view name) const;
  // Index into qpos / qvel of a named joint's first coordinate.
  int JointQposAddress(std::string_view joint) const;
  int JointDofAddress(std::string_view joint) const;
  // Name of an object (empty string for an unnamed one).
  std::string Name(mjtObj type, int id) const;

  // The degrees of freedom Sim::Step gravity-compensates: every hinge and slide joint (the
  // robot and its grippers), never a free joint.
  const std::vector<int>& compensated_dofs() const { return compensated_dofs_; }

  // A copy of the model in which the geoms of `bodies` (bodies that can move: free bodies or
  // robot links; sorted, unique) generate no contacts with the static cell (geoms welded to the
  // world) nor with each other, and keep exactly the contacts the model gives them with the rest
  // (one spare collision bit per collision class of the frozen geoms); everything else is the
  // model's. Sim::Freeze steps with it. Made once per body set and kept for the World's life;
  // thread-safe. The sizes equal model()'s, so any mjData of the World may be stepped with it.
  const mjModel* FrozenVariant(const std::vector<int>& bodies) const;

 private:
  struct ModelDeleter {
    void operator()(mjModel* m) const;
  };
  World() = default;
  int Lookup(mjtObj type, const char* kind, std::string_view name) const;
  void Finish();

  mjModel* model_ = nullptr;
  std::string path_;
  std::vector<std::string> load_warnings_;
  double load_seconds_ = 0;
  std::vector<int> compensated_dofs_;
  mutable std::mutex variants_mutex_;
  mutable std::map<std::vector<int>, std::unique_ptr<mjModel, ModelDeleter>> variants_;
};

// A snapshot of everything that determines the future of a Sim (MuJoCo 2.2.2 has no
// mj_getState). Restoring a State and stepping reproduces the original run bit for bit.
struct State {
  double time = 0;
  std::vector<mjtNum> qpos, qvel, act, ctrl, qacc_warmstart, qfrc_applied, xfrc_applied;
  std::vector<mjtNum> mocap_pos, mocap_quat;
  std::array<int, mjNWARNING> warning_counts{};
};

class Sim;

// An observer of stepping on one thread (video::MotionRecorder records motion with it): while
// one is installed (ScopedStepObserver), every Sim on that thread calls OnStep after each
// physics step and each kinematic advance, with the state that step left. It reads the Sim,
// never writes it, and must not throw (it runs inside MuJoCo's error guard), so a run with an
// observer has the results of one without. A kinematic advance that the caller rolls back (a
// transit stride that met a contact) has been observed all the same.
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void OnStep(const Sim& sim) noexcept = 0;
};

// Installs an observer on the calling thread for its lifetime (the previous one afterwards).
class ScopedStepObserver {
 public:
  explicit ScopedStepObserver(StepObserver* observer);
  ~ScopedStepObserver();
  ScopedStepObserver(const ScopedStepObserver&) = delete;
  ScopedStepObserver& operator=(const ScopedStepObserver&) = delete;

 private:
  StepObserver* previous_;
};

class Sim {
 public:
  explicit Sim(std::shared_ptr<const World> world);
  Sim(Sim&&) noexcept = default;
  Sim& operator=(Sim&&) noexcept = default;
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

  // Resets the data to a keyframe (qpos, qvel, act, ctrl, mocap, time) and runs mj_forward.
  // Throws InputError when the keyframe does not exist. Wakes frozen bodies.
  void ResetToKeyframe(std::string_view keyframe);
  // Advances n steps of model()->opt.timestep. Hinge and slide joints are gravity-compensated
  // (qfrc_applied on those dofs is set to qfrc_bias before each step, like the robot's own
  // servo feed-forward); position actuators then only correct tracking errors. Throws SimError
  // when MuJoCo raises an error; the data is then reset to the model's defaults (a data after
  // an error is never reused).
  void Step(int n = 1);
  // mj_forward: positions, velocities, forces for the current state, no time advance.
  void Forward();
  // Advances the time by `dt` without dynamics: the caller has set qpos and qvel; recomputes the
  // kinematics (mj_kinematics, mj_comPos) and the contacts (mj_collision) of that state, with
  // `collision_model` (the World's model or one of its FrozenVariants: a caller that holds
  // bodies still may leave out their resting contacts) or, when null, the model Step uses.
  // Nothing is integrated, no force is computed (kinematic motion).
  void AdvanceKinematic(double dt, const mjModel* collision_model = nullptr);

  // Resting bodies that a task does not touch. FreezeGroups pins the bodies of each group (at
  // rest; free bodies, or robot links with every body welded to them) where they are: Step then
  // uses World::FrozenVariant of all of them, so they make no contacts with their supports nor
  // with each other, and puts their qpos, their warm start and a zero qvel back after each step.
  // The first step or kinematic advance in which anything touches a frozen body wakes that
  // body's group (and every other group touched then): from the next step on the variant of
  // the groups still frozen, or the World's model when none is. Freeze(bodies) is one group.
  // Wake() wakes every group; Restore and ResetToKeyframe wake too. A State saved while frozen
  // restores unfrozen.
  void Freeze(std::vector<int> bodies);
  void FreezeGroups(std::vector<std::vector<int>> groups);
  void Wake();
  // The bodies frozen now (empty when none).
  const std::vector<int>& frozen() const { return frozen_; }
  // How many times a touch woke frozen bodies since this Sim was made.
  int wake_count() const { return wake_count_; }

  // True when no body is frozen and no physics warning waits to be taken (the thread's pending
  // ones are collected first): the Sim's whole state is then its State, which is what lets an
  // execution be reused by the State it started from (loop::MujocoEnvironment).
  bool Quiescent();

  State Save() const;
  // Restores a State saved from a Sim of the same World and runs mj_forward.
  void Restore(const State& state);

  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }
  const mjModel* model() const { return world_->model(); }
  const World& world() const { return *world_; }
  const std::shared_ptr<const World>& world_ptr() const { return world_; }

  // Physics warnings seen since the last call: MuJoCo's warning-hook messages and increments of
  // d->warning[] counters ("mjWARN_BADQACC x3 (info 7)").
  std::vector<std::string> TakeWarnings();

 private:
  struct DataDeleter {
    DataDeleter() noexcept : discard(false) {}
    bool discard;  // after a MuJoCo error: deleted, not kept for another Sim
    void operator()(mjData* d) const;
  };
  void CollectWarnings();
  const mjModel* StepModel() const { return step_model_ ? step_model_ : world_->model(); }
  struct FrozenGroup {
    std::vector<int> bodies;              // sorted
    std::vector<int> qpos_adr, dof_adr;   // their joints' addresses
    std::vector<mjtNum> qpos, warmstart;  // pinned values
  };
  void UpdateFrozen();  // frozen_, frozen_body_ and step_model_ from groups_
  void PinFrozen();
  // Wakes the groups a contact of the current data touches; true when it woke any.
  bool WakeTouched();

  std::shared_ptr<const World> world_;
  std::unique_ptr<mjData, DataDeleter> data_;
  const mjModel* step_model_ = nullptr;  // FrozenVariant while bodies are frozen
  std::vector<FrozenGroup> groups_;
  std::vector<int> frozen_;       // every group's bodies, sorted
  std::vector<int> frozen_body_;  // per body: 1 + its group while frozen, else 0
  int wake_count_ = 0;
  std::vector<std::string> warnings_;
  std::array<int, mjNWARNING> seen_warning_counts_{};
};

}  // namespace replanbench::sim
