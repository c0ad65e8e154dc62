#include "replanbench/sim/world.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <utility>

#include "replanbench/common/check.h"
#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"
#include "replanbench/sim/data_pool.h"
#include "replanbench/sim/mujoco_guard.h"

namespace replanbench::sim {

namespace {

std::string Trim(const char* s) {
  std::string out(s);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

}  // namespace

World::~World() {
  if (model_) mj_deleteModel(model_);
}

void World::ModelDeleter::operator()(mjModel* m) const {
  if (m) mj_deleteModel(m);
}

const mjModel* World::FrozenVariant(const std::vector<int>& bodies) const {
  RB_CHECK_MSG(std::is_sorted(bodies.begin(), bodies.end()) &&
                   std::adjacent_find(bodies.begin(), bodies.end()) == bodies.end(),
               "FrozenVariant takes sorted, unique body ids");
  std::lock_guard<std::mutex> lock(variants_mutex_);
  auto it = variants_.find(bodies);
  if (it != variants_.end()) return it->second.get();
  const mjModel* m = model_;
  std::vector<char> frozen(m->nbody, 0);
  for (int b : bodies) {
    RB_CHECK_MSG(b > 0 && b < m->nbody && m->body_weldid[b] != 0,
                 "only bodies that can move can be frozen");
    frozen[b] = 1;
  }
  auto collidable = [m](int g) { return m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0; };
  // One collision bit that no geom uses per collision class (contype, conaffinity) of the
  // frozen geoms: a frozen geom answers only to its class's bit, and a moving geom carries the
  // bits of the classes it collides with. So a moving geom meets exactly the frozen geoms it met
  // in the model (the robot's geoms, which never meet each other, keep not meeting a frozen
  // robot body), and frozen geoms meet neither each other nor the static cell.
  unsigned used = 0;
  for (int g = 0; g < m->ngeom; ++g) used |= unsigned(m->geom_contype[g] | m->geom_conaffinity[g]);
  std::vector<std::pair<int, int>> classes;  // (contype, conaffinity), in order of first geom
  std::vector<int> class_bit;
  std::vector<int> geom_class(m->ngeom, -1);
  int next_bit = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    if (!frozen[m->geom_bodyid[g]] || !collidable(g)) continue;
    const std::pair<int, int> c{m->geom_contype[g], m->geom_conaffinity[g]};
    auto it = std::find(classes.begin(), classes.end(), c);
    if (it == classes.end()) {
      while (next_bit < 31 && (used >> next_bit & 1u)) ++next_bit;
      RB_CHECK_MSG(next_bit < 31, "no free collision bit for frozen bodies");
      classes.push_back(c);
      class_bit.push_back(1 << next_bit++);
      it = classes.end() - 1;
    }
    geom_class[g] = static_cast<int>(it - classes.begin());
  }
  mjModel* v = nullptr;
  GuardedCallOrThrow("World::FrozenVariant: mj_copyModel", [&] { v = mj_copyModel(nullptr, m); });
  std::unique_ptr<mjModel, ModelDeleter> owned(v);
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    if (frozen[b] || m->body_weldid[b] == 0 || !collidable(g)) continue;
    for (std::size_t k = 0; k < classes.size(); ++k) {
      const auto [type, affinity] = classes[k];
      if ((m->geom_contype[g] & affinity) || (type & m->geom_conaffinity[g])) {
        v->geom_contype[g] |= class_bit[k];
      }
    }
  }
  for (int g = 0; g < m->ngeom; ++g) {
    if (geom_class[g] < 0) continue;
    v->geom_contype[g] = 0;
    v->geom_conaffinity[g] = class_bit[geom_class[g]];
  }
  const mjModel* out = owned.get();
  variants_.emplace(bodies, std::move(owned));
  return out;
}

std::shared_ptr<const World> World::Load(const std::string& path) {
  InstallMujocoHooks();
  if (!std::filesystem::exists(path)) {
    throw InputError(path +
                     ": model file not found (expected an MJCF file such as "
                     "models/cell.xml)");
  }
  std::shared_ptr<World> world(new World());
  world->path_ = path;
  char error[1024] = "";
  mjModel* m = nullptr;
  TakeThreadWarnings();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string guard_error =
      GuardedCall([&] { m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error)); });
  world->load_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!guard_error.empty()) {
    if (m) mj_deleteModel(m);
    throw InputError(path + ": MuJoCo could not load the model: " + Trim(guard_error.c_str()));
  }
  if (!m) {
    throw InputError(path + ": MuJoCo could not load the model: " + Trim(error));
  }
  world->model_ = m;
  world->load_warnings_ = TakeThreadWarnings();
  if (error[0]) world->load_warnings_.push_back(Trim(error));
  world->Finish();
  return world;
}

std::shared_ptr<const World> World::LoadXmlString(std::string_view xml, std::string_view name) {
  InstallMujocoHooks();
  std::shared_ptr<World> world(new World());
  world->path_ = std::string(name);
  auto vfs = std::make_unique<mjVFS>();
  char error[1024] = "";
  mjModel* m = nullptr;
  const std::string file(name);
  TakeThreadWarnings();
  const std::string guard_error = GuardedCall([&] {
    mj_defaultVFS(vfs.get());
    if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) == 0) {
      const int i = mj_findFileVFS(vfs.get(), file.c_str());
      std::memcpy(vfs->filedata[i], xml.data(), xml.size());
      m = mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error));
    }
  });
  mj_deleteVFS(vfs.get());
  if (!guard_error.empty() || !m) {
    if (m) mj_deleteModel(m);
    throw InputError(file + ": MuJoCo could not load the model: " +
                     Trim(guard_error.empty() ? error : guard_error.c_str()));
  }
  world->model_ = m;
  world->load_warnings_ = TakeThreadWarnings();
  if (error[0]) world->load_warnings_.push_back(Trim(error));
  world->Finish();
  return world;
}

std::shared_ptr<const World> World::LoadCell() {
  return Load(DataPath("models/cell.xml").string());
}

void World::Finish() {
  for (int j = 0; j < model_->njnt; ++j) {
    const int type = model_->jnt_type[j];
    if (type == mjJNT_HINGE || type == mjJNT_SLIDE) {
      compensated_dofs_.push_back(model_->jnt_dofadr[j]);
    }
  }
}

int World::Lookup(mjtObj type, const char* kind, std::string_view name) const {
  const std::string n(name);
  const int id = mj_name2id(model_, type, n.c_str());
  if (id < 0) throw InputError(path_ + ": no " + kind + " named '" + n + "'");
  return id;
}

int World::BodyId(std::string_view name) const { return Lookup(mjOBJ_BODY, "body", name); }
int World::JointId(std::string_view name) const { return Lookup(mjOBJ_JOINT, "joint", name); }
int World::SiteId(std::string_view name) const { return Lookup(mjOBJ_SITE, "site", name); }
int World::ActuatorId(std::string_view name) const {
  return Lookup(mjOBJ_ACTUATOR, "actuator", name);
}
int World::CameraId(std::string_view name) const { return Lookup(mjOBJ_CAMERA, "camera", name); }
int World::GeomId(std::string_view name) const { return Lookup(mjOBJ_GEOM, "geom", name); }
int World::KeyframeId(std::string_view name) const { return Lookup(mjOBJ_KEY, "keyframe", name); }
int World::TendonId(std::string_view name) const { return Lookup(mjOBJ_TENDON, "tendon", name); }

int World::JointQposAddress(std::string_view joint) const {
  return model_->jnt_qposadr[JointId(joint)];
}
int World::JointDofAddress(std::string_view joint) const {
  return model_->jnt_dofadr[JointId(joint)];
}

std::string World::Name(mjtObj type, int id) const {
  const char* n = mj_id2name(model_, type, id);
  return n ? n : "";
}

// ---- Sim ----

void Sim::DataDeleter::operator()(mjData* d) const {
  if (discard) {
    DiscardData(d);
  } else {
    ReleaseData(d);
  }
}

Sim::Sim(std::shared_ptr<const World> world) : world_(std::move(world)) {
  RB_CHECK(world_ != nullptr);
  mjData* d = nullptr;
  const mjModel* m = world_->model();
  GuardedCallOrThrow("Sim: mj_makeData", [&] { d = MakeData(m); });
  data_.reset(d);
  GuardedCallOrThrow("Sim: mj_forward", [&] { mj_forward(m, d); });
  CollectWarnings();
}

void Sim::ResetToKeyframe(std::string_view keyframe) {
  const int key = world_->KeyframeId(keyframe);
  const mjModel* m = world_->model();
  mjData* d = data_.get();
  Wake();
  GuardedCallOrThrow("Sim::ResetToKeyframe", [&] {
    mj_resetDataKeyframe(m, d, key);
    mj_forward(m, d);
  });
  seen_warning_counts_.fill(0);
  CollectWarnings();
}

namespace {
thread_local StepObserver* t_step_observer = nullptr;
}  // namespace

ScopedStepObserver::ScopedStepObserver(StepObserver* observer) : previous_(t_step_observer) {
  t_step_observer = observer;
}

ScopedStepObserver::~ScopedStepObserver() { t_step_observer = previous_; }

void Sim::Step(int n) {
  mjData* d = data_.get();
  const std::vector<int>& dofs = world_->compensated_dofs();
  const int* dof = dofs.data();
  const int ndof = static_cast<int>(dofs.size());
  int done = 0;
  while (done < n) {
    const mjModel* m = StepModel();
    const bool frozen = !frozen_.empty();
    bool touched = false;
    const std::string error = GuardedCall([&] {
      for (; done < n && !touched; ++done) {
        // split step: qfrc_bias of this state feeds forward into qfrc_applied
        mj_step1(m, d);
        for (int k = 0; k < ndof; ++k) d->qfrc_applied[dof[k]] = d->qfrc_bias[dof[k]];
        mj_step2(m, d);
        if (frozen) {
          PinFrozen();
          // the groups touched wake: the next step uses the variant of those still frozen
          touched = WakeTouched();
        }
        if (StepObserver* observer = t_step_observer) observer->OnStep(*this);
      }
    });
    if (!error.empty()) {
      // a data after an error is never reused (nor kept for another Sim)
      Wake();
      GuardedCall([&] { mj_resetData(world_->model(), d); });
      data_.get_deleter().discard = true;
      seen_warning_counts_.fill(0);
      TakeThreadWarnings();
      ThrowSimError("Sim::Step", error);
    }
  }
  CollectWarnings();
}

void Sim::AdvanceKinematic(double dt, const mjModel* collision_model) {
  const mjModel* m = collision_model ? collision_model : StepModel();
  RB_CHECK(m->ngeom == world_->model()->ngeom && m->nq == world_->model()->nq);
  mjData* d = data_.get();
  d->time += dt;
  GuardedCallOrThrow("Sim::AdvanceKinematic", [&] {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_collision(m, d);
  });
  if (!frozen_.empty()) WakeTouched();
  CollectWarnings();
  if (StepObserver* observer = t_step_observer) observer->OnStep(*this);
}

void Sim::Freeze(std::vector<int> bodies) { FreezeGroups({std::move(bodies)}); }

void Sim::FreezeGroups(std::vector<std::vector<int>> groups) {
  Wake();
  const mjModel* m = world_->model();
  const mjData* d = data_.get();
  std::vector<char> taken(m->nbody, 0);
  for (std::vector<int>& bodies : groups) {
    std::sort(bodies.begin(), bodies.end());
    bodies.erase(std::unique(bodies.begin(), bodies.end()), bodies.end());
    if (bodies.empty()) continue;
    FrozenGroup g;
    for (int b : bodies) {
      RB_CHECK_MSG(b > 0 && b < m->nbody && m->body_weldid[b] != 0,
                   "only bodies that can move can be frozen");
      RB_CHECK_MSG(!taken[b], "a body is frozen in one group only");
      taken[b] = 1;
      // a body without joints of its own moves with the body it is welded to: that one too
      RB_CHECK_MSG(std::binary_search(bodies.begin(), bodies.end(), m->body_weldid[b]),
                   "a frozen body's group holds the body it is welded to");
      // a body's joints are consecutive, and so are their qpos (up to the next joint's) and dofs
      if (m->body_jntnum[b] > 0) {
        const int j_end = m->body_jntadr[b] + m->body_jntnum[b];
        const int q_end = j_end < m->njnt ? m->jnt_qposadr[j_end] : m->nq;
        for (int a = m->jnt_qposadr[m->body_jntadr[b]]; a < q_end; ++a) g.qpos_adr.push_back(a);
      }
      for (int k = 0; k < m->body_dofnum[b]; ++k) g.dof_adr.push_back(m->body_dofadr[b] + k);
    }
    for (int a : g.qpos_adr) g.qpos.push_back(d->qpos[a]);
    for (int a : g.dof_adr) g.warmstart.push_back(d->qacc_warmstart[a]);
    g.bodies = std::move(bodies);
    groups_.push_back(std::move(g));
  }
  UpdateFrozen();
  PinFrozen();
}

void Sim::UpdateFrozen() {
  const mjModel* m = world_->model();
  frozen_.clear();
  frozen_body_.assign(m->nbody, 0);
  for (std::size_t i = 0; i < groups_.size(); ++i) {
    for (int b : groups_[i].bodies) {
      frozen_.push_back(b);
      frozen_body_[b] = static_cast<int>(i) + 1;
    }
  }
  std::sort(frozen_.begin(), frozen_.end());
  step_model_ = frozen_.empty() ? nullptr : world_->FrozenVariant(frozen_);
  if (frozen_.empty()) frozen_body_.clear();
}

void Sim::Wake() {
  step_model_ = nullptr;
  groups_.clear();
  frozen_.clear();
  frozen_body_.clear();
}

void Sim::PinFrozen() {
  mjData* d = data_.get();
  for (const FrozenGroup& g : groups_) {
    for (std::size_t i = 0; i < g.qpos_adr.size(); ++i) d->qpos[g.qpos_adr[i]] = g.qpos[i];
    for (std::size_t i = 0; i < g.dof_adr.size(); ++i) {
      d->qvel[g.dof_adr[i]] = 0.0;
      d->qacc_warmstart[g.dof_adr[i]] = g.warmstart[i];
    }
  }
}

bool Sim::WakeTouched() {
  const mjModel* m = world_->model();
  const mjData* d = data_.get();
  std::vector<char> touched(groups_.size(), 0);
  bool any = false;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    for (int b : {m->geom_bodyid[c.geom1], m->geom_bodyid[c.geom2]}) {
      if (frozen_body_[b]) {
        touched[frozen_body_[b] - 1] = 1;
        any = true;
      }
    }
  }
  if (!any) return false;
  ++wake_count_;
  std::vector<FrozenGroup> keep;
  for (std::size_t i = 0; i < groups_.size(); ++i) {
    if (!touched[i]) keep.push_back(std::move(groups_[i]));
  }
  groups_ = std::move(keep);
  UpdateFrozen();
  return true;
}

void Sim::Forward() {
  const mjModel* m = world_->model();
  mjData* d = data_.get();
  GuardedCallOrThrow("Sim::Forward", [&] { mj_forward(m, d); });
  CollectWarnings();
}

bool Sim::Quiescent() {
  CollectWarnings();
  return frozen_.empty() && warnings_.empty();
}

State Sim::Save() const {
  const mjModel* m = world_->model();
  const mjData* d = data_.get();
  State s;
  s.time = d->time;
  s.qpos.assign(d->qpos, d->qpos + m->nq);
  s.qvel.assign(d->qvel, d->qvel + m->nv);
  s.act.assign(d->act, d->act + m->na);
  s.ctrl.assign(d->ctrl, d->ctrl + m->nu);
  s.qacc_warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
  s.qfrc_applied.assign(d->qfrc_applied, d->qfrc_applied + m->nv);
  s.xfrc_applied.assign(d->xfrc_applied, d->xfrc_applied + 6 * m->nbody);
  s.mocap_pos.assign(d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
  s.mocap_quat.assign(d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  for (int i = 0; i < mjNWARNING; ++i) s.warning_counts[i] = d->warning[i].number;
  return s;
}

void Sim::Restore(const State& s) {
  const mjModel* m = world_->model();
  mjData* d = data_.get();
  RB_CHECK_MSG(s.qpos.size() == std::size_t(m->nq) && s.qvel.size() == std::size_t(m->nv) &&
                   s.ctrl.size() == std::size_t(m->nu),
               "State saved from a different World");
  Wake();
  d->time = s.time;
  std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
  std::copy(s.qvel.begin(), s.qvel.end(), d->qvel);
  std::copy(s.act.begin(), s.act.end(), d->act);
  std::copy(s.ctrl.begin(), s.ctrl.end(), d->ctrl);
  std::copy(s.qacc_warmstart.begin(), s.qacc_warmstart.end(), d->qacc_warmstart);
  std::copy(s.qfrc_applied.begin(), s.qfrc_applied.end(), d->qfrc_applied);
  std::copy(s.xfrc_applied.begin(), s.xfrc_applied.end(), d->xfrc_applied);
  std::copy(s.mocap_pos.begin(), s.mocap_pos.end(), d->mocap_pos);
  std::copy(s.mocap_quat.begin(), s.mocap_quat.end(), d->mocap_quat);
  for (int i = 0; i < mjNWARNING; ++i) {
    d->warning[i].number = s.warning_counts[i];
    seen_warning_counts_[i] = s.warning_counts[i];
  }
  GuardedCallOrThrow("Sim::Restore", [&] { mj_forward(m, d); });
  // mj_forward renormalises free-joint quaternions in qpos (not idempotent in the last bit) and
  // leaves its own warm start behind: put the saved ones back so stepping replays bit for bit
  std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
  std::copy(s.qacc_warmstart.begin(), s.qacc_warmstart.end(), d->qacc_warmstart);
  CollectWarnings();
}

void Sim::CollectWarnings() {
  for (std::string& w : TakeThreadWarnings()) warnings_.push_back(std::move(w));
  static constexpr const char* kNames[mjNWARNING] = {
      "mjWARN_INERTIA", "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL", "mjWARN_VGEOMFULL",
      "mjWARN_BADQPOS", "mjWARN_BADQVEL",     "mjWARN_BADQACC",   "mjWARN_BADCTRL"};
  const mjData* d = data_.get();
  for (int i = 0; i < mjNWARNING; ++i) {
    const int now = d->warning[i].number;
    if (now > seen_warning_counts_[i]) {
      warnings_.push_back(std::string(kNames[i]) + " x" +
                          std::to_string(now - seen_warning_counts_[i]) + " (info " +
                          std::to_string(d->warning[i].lastinfo) + ")");
    }
    seen_warning_counts_[i] = now;
  }
}

std::vector<std::string> Sim::TakeWarnings() {
  CollectWarnings();
  std::vector<std::string> out;
  out.swap(warnings_);
  return out;
}

}  // namespace replanbench::sim
