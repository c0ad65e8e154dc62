#include "replanbench/loop/mujoco_environment.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <tuple>

#include "replanbench/common/check.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/rng.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/grasp/tools.h"
#include "replanbench/loop/judge_rules.h"
#include "replanbench/render/annotate.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/frames.h"
#include "replanbench/skills/executor.h"
#include "replanbench/skills/judge.h"

namespace replanbench::loop {

// What an episode computes from a State, by a SHA-256 key of everything it reads: executions
// (the State they leave, the skills' report) and captures (the picture and its evidence). An
// ablation grid plays each trial under every configuration, from the same start state with the
// same seeds, so most executions and captures recur (see the header). Bounded: past kMaxEntries
// the oldest entry goes (only the number of reuses changes, never a result).
template <typename Entry>
class Memo {
 public:
  explicit Memo(std::size_t max_entries) : max_entries_(max_entries) {}

  std::optional<Entry> Find(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it == entries_.end()) return std::nullopt;
    ++reused_;
    return it->second;
  }
  void Put(const std::string& key, Entry entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++made_;
    if (!entries_.insert_or_assign(key, std::move(entry)).second) return;
    order_.push_back(key);
    while (order_.size() > max_entries_) {
      entries_.erase(order_.front());
      order_.pop_front();
    }
  }
  ReuseCounts Counts() {
    std::lock_guard<std::mutex> lock(mutex_);
    return {made_, reused_};
  }

 private:
  std::size_t max_entries_;
  std::mutex mutex_;
  std::map<std::string, Entry> entries_;
  std::deque<std::string> order_;
  long made_ = 0, reused_ = 0;
};

// Candidate sets by start keyframe, arm, seed and sample count (see the header); kept whether or
// not executions and captures are reused.
class FunnelCache : public Memo<grasp::CandidateSet> {
 public:
  FunnelCache() : Memo(512) {}

  template <typename Generate>
  grasp::CandidateSet Get(const std::string& key, Generate&& generate) {
    if (std::optional<grasp::CandidateSet> set = Find(key)) return *std::move(set);
    grasp::CandidateSet set = generate();  // outside the lock: two threads may both generate
    Put(key, set);
    return set;
  }
};

struct ExecutionEntry {
  sim::State after;
  ExecutionResult result;
  std::optional<skills::ExecutionReport> report;
  std::string handed_over;
  Rng rng{0};
};

struct CaptureEntry {
  std::shared_ptr<const Image> image;
  std::shared_ptr<const LabelMask> labels;  // null without the evidence
  long target_pixels = 0;                   // the target's pixels in the scene (evidence)
};

class EpisodeMemo {
 public:
  // a State is a few kB; a capture about 1 MB (640x360 RGB and its labels): a grid's trial
  // group (every configuration of one trial, played one after another) needs a few dozen, and
  // 64 keep 99 % of the paper grid's reuses at --jobs 2 (bench/RESULTS.md)
  Memo<ExecutionEntry> executions{4096};
  Memo<CaptureEntry> captures{64};
  Memo<long> covered{4096};  // Renderer::CoveredPixels by the body's and the camera's pose
};

namespace {

// the bytes of a State, for the execution memo's key
void AppendState(const sim::State& s, std::string* out) {
  auto put = [out](const void* p, std::size_t n) { out->append(static_cast<const char*>(p), n); };
  auto vec = [&](const std::vector<mjtNum>& v) {
    const std::size_t n = v.size();
    put(&n, sizeof n);
    put(v.data(), n * sizeof(mjtNum));
  };
  put(&s.time, sizeof s.time);
  for (const auto* v : {&s.qpos, &s.qvel, &s.act, &s.ctrl, &s.qacc_warmstart, &s.qfrc_applied,
                        &s.xfrc_applied, &s.mocap_pos, &s.mocap_quat}) {
    vec(*v);
  }
  put(s.warning_counts.data(), sizeof s.warning_counts);
}

void AppendText(std::string_view text, std::string* out) {
  const std::size_t n = text.size();
  out->append(reinterpret_cast<const char*>(&n), sizeof n);
  out->append(text);
}

// one renderer per thread and world: a GL context costs far more than a frame
render::Renderer& ThreadRenderer(const sim::World& world, bool high_quality) {
  thread_local std::map<std::pair<const sim::World*, bool>, std::unique_ptr<render::Renderer>>
      renderers;
  auto& r = renderers[{&world, high_quality}];
  if (!r) {
    render::RenderOptions o;
    o.quality = high_quality ? render::Quality::kHigh : render::Quality::kFast;
    r = std::make_unique<render::Renderer>(world, o);
  }
  return *r;
}

Direction DirectionOf(int axis, int sign) {
  if (axis == 0) return sign > 0 ? Direction::kLeft : Direction::kRight;
  if (axis == 1) return sign > 0 ? Direction::kUp : Direction::kDown;
  return sign > 0 ? Direction::kBack : Direction::kFront;
}

std::array<double, 3> Arr(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
std::array<double, 4> Arr(const Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }

class MujocoEnvironment : public Environment,
                          public PromptFacts,
                          public OracleFacts,
                          public Forger {
 public:
  MujocoEnvironment(std::shared_ptr<const sim::World> world, const MujocoEnvironmentOptions& o,
                    const Scenario& scenario, std::uint64_t seed, const ImageOptions& images,
                    FunnelCache* funnels, EpisodeMemo* memo)
      : world_(std::move(world)),
        memo_(memo),
        seed_(seed),
        options_(o),
        scenario_(scenario),
        images_(images),
        sim_(world_),
        executor_(world_->model(), ExecutorOptionsFor(seed, o.physics)),
        arm_(scenario.arm == Arm::kLeft ? robot::Arm::kLeft : robot::Arm::kRight),
        rng_(DeriveSeed(seed, 0, "mujoco.faults")) {
    if (!scenario.perturbations.occluders.empty()) {
      throw InputError(scenario.file +
                       ": at $.perturbations.occluders: expected none with the "
                       "mujoco backend (the cell has no occluder bodies), found " +
                       std::to_string(scenario.perturbations.occluders.size()));
    }
    if (images.occlusion_free) {
      throw InputError(scenario.file +
                       ": the occlusion-free render is not available with the "
                       "mujoco backend (use --env kinematic, or drop --occlusion-free)");
    }
    // checked here, not caught from ResetToKeyframe: the message names the scenario file
    if (mj_name2id(world_->model(), mjOBJ_KEY, scenario.start_keyframe.c_str()) < 0) {
      throw InputError(scenario.file + ": at $.start_keyframe: " + world_->path() +
                       ": no keyframe named '" + scenario.start_keyframe + "'");
    }
    sim_.ResetToKeyframe(scenario.start_keyframe);
    if (scenario.task == TaskKind::kFixation) {
      grasp::FunnelOptions fo;
      fo.num_samples = o.num_samples;
      auto generate = [&] {
        return grasp::GenerateCandidates(world_->model(), sim_.data(), arm_, seed, fo);
      };
      const std::string key = scenario.start_keyframe + "|" + ArmName(scenario.arm) + "|" +
                              std::to_string(seed) + "|" + std::to_string(fo.num_samples);
      set_ = funnels ? funnels->Get(key, generate) : generate();
      for (const grasp::GraspCandidate* c : set_.Feasible()) {
        const std::string id = std::to_string(c->id);
        candidates_.push_back({id, ""});
        grasps_.push_back({id, Arr(c->p_I), Arr(c->q_I)});
      }
      first_.id = "first";
      first_.p_I = Arr(set_.p_I_current);
      first_.q_I = Arr(frame_.ToInstruction(Quat(set_.X_WT_current.linear())));
      const grasp::FunnelCounts& f = set_.funnel;
      funnel_ = Funnel{f.sampled, f.collision_free, f.reachable, f.plannable};
    } else {
      for (const grasp::ToolInfo& t : executor_.tools()) {
        char size[16];
        std::snprintf(size, sizeof size, "%g", t.hex_mm);
        tools_.push_back({t.name,
                          std::string("electric screwdriver with a ") + size + " mm hex bit, " +
                              t.colour + " handle",
                          t.hex_mm});
        candidates_.push_back({t.name, tools_.back().characteristics});
        slots_[t.name] = t.slot;
      }
    }
  }

  const PromptFacts* prompt_facts() const override { return this; }
  const OracleFacts* oracle_facts() const override { return this; }
  Forger* forger() override { return this; }

  const std::vector<Candidate>& Candidates() const override { return candidates_; }
  const std::vector<GraspInfo>& Grasps() const override { return grasps_; }
  const std::vector<ToolInfo>& Tools() const override { return tools_; }
  Funnel CandidateFunnel() const override { return funnel_; }

  std::optional<GraspInfo> FirstGrasp() const override {
    if (scenario_.task != TaskKind::kFixation) return std::nullopt;
    return first_;
  }
  std::optional<GraspInfo> CurrentGrasp() const override {
    if (scenario_.task != TaskKind::kFixation) return std::nullopt;
    GraspInfo g;
    g.id = "current";
    g.p_I = Arr(judge::GraspPointI(sim_, arm_, frame_));
    const Pose X_WT = sim::SitePose(sim_.data(), executor_.arm(arm_).tcp_site());
    g.q_I = Arr(frame_.ToInstruction(Quat(X_WT.linear())));
    return g;
  }
  std::string CurrentTool() const override { return handed_over_; }

  void BeginStep(int step, const ScenarioStep& expectation) override {
    judged_.clear();
    step_ = step;
    expectation_ = expectation;
    step_start_frame_ = last_frame_;
    start_tool_ = handed_over_;
    expected_tool_.clear();
    if (expectation.displacement) {
      const DisplacementExpectation& d = *expectation.displacement;
      fixation_ = judge::MakeFixationExpectation(set_, DirectionOf(d.axis, d.sign));
      fixation_.min_fraction = d.min_fraction;
      step_start_point_ = judge::GraspPointI(sim_, arm_, frame_);
    }
    if (expectation.tool) expected_tool_ = ExpectedToolFor(tools_, *expectation.tool, start_tool_);
  }

  std::vector<CandidateFact> CandidateFacts() const override {
    std::vector<CandidateFact> out;
    if (!expectation_.displacement) return out;
    for (const grasp::GraspCandidate* c : set_.Feasible()) {
      out.push_back(MakeCandidateFact(std::to_string(c->id), c->p_I[fixation_.axis],
                                      step_start_point_[fixation_.axis], fixation_.sign,
                                      fixation_.travel_range, fixation_.min_fraction));
    }
    return out;
  }

  std::string ExpectedTool() const override { return expected_tool_; }

  JudgeResult JudgeSelection(const Selection& selection) const override {
    return JudgeStepSelection(
        selection, scenario_.task, [this](const std::string& t) { return ToolFits(t); },
        expected_tool_, CandidateFacts());
  }

  // Judged once per (from, to) between captures: the loop's state judge and the recorder's
  // execution judge ask for the same pair (cleared by a new step, execution or capture).
  TransitionJudgement JudgeTransition(int from, int to) const override {
    const bool with_report = to == last_frame_ && last_report_.has_value();
    const auto key = std::make_tuple(from, to, with_report);
    auto it = judged_.find(key);
    if (it != judged_.end()) return it->second;
    TransitionJudgement j = JudgeNow(from, to);
    judged_.emplace(key, j);
    return j;
  }

  TransitionJudgement JudgeNow(int from, int to) const {
    TransitionJudgement j;
    // two scratch simulators per episode (an mjData costs more to make than to restore)
    if (!judge_before_) {
      judge_before_.emplace(world_);
      judge_after_.emplace(world_);
    }
    sim::Sim& before = *judge_before_;
    sim::Sim& after = *judge_after_;
    before.Restore(frames_.at(from));
    after.Restore(frames_.at(to));
    const skills::ExecutionReport* report =
        to == last_frame_ && last_report_ ? &*last_report_ : nullptr;
    if (expectation_.displacement) {
      const judge::JudgeResult r =
          judge::JudgeFixationStep(before, after, fixation_, report, frame_);
      j.ok = r.success;
      j.measure = r.displacement * fixation_.sign / fixation_.travel_range;
      j.detail_json = nlohmann::json{
          {"displacement_m", r.displacement},
          {"travel_range_m", fixation_.travel_range},
          {"travel_fraction", j.measure},
          {"held", r.held},
          {"no_unexpected_contact", r.no_unexpected_contact},
          {"reason",
           r.reason}}.dump();
    } else if (expectation_.tool) {
      std::string held;
      for (const ToolInfo& t : tools_) {
        if (judge::JudgeToolStep(after, slots_.at(t.name)).success) held = t.name;
      }
      j.ok = !held.empty() && ToolFits(held);
      j.measure = j.ok ? 1 : 0;
      j.detail_json = nlohmann::json{{"handed_over", held}, {"expected", expected_tool_}}.dump();
    }
    return j;
  }

  int StepStartFrame() const override { return step_start_frame_; }
  int LastFrame() const override { return last_frame_; }
  double VisibleFraction(int frame) const override {
    if (visible_.at(frame) != kNotMeasured) return visible_[frame];
    // measured on demand from the frame's saved state (same renderer, same cache)
    if (!judge_before_) {
      judge_before_.emplace(world_);
      judge_after_.emplace(world_);
    }
    sim::Sim& s = *judge_before_;
    s.Restore(frames_.at(frame));
    const std::string& target = targets_.at(frame);
    double visible = 1.0;
    if (!target.empty()) {
      render::Renderer& renderer = ThreadRenderer(*world_, options_.high_quality);
      const render::Segmentation seg =
          renderer.Segment(s.data(), options_.camera, options_.width, options_.height);
      visible = MeasureVisibleFraction(target, seg.Count(world_->BodyId(target)), s.data());
    }
    visible_[frame] = visible;
    return visible;
  }
  double LightingScale() const override { return scenario_.perturbations.lighting; }

  Selection ForgeSelection(const std::string& inject) override {
    Selection s;
    s.reason = "forged (" + inject + ")";
    s.raw = "forged";
    if (inject == "wrong_tool") {
      s.ids = {WrongTool()};
      return s;
    }
    s.ids = ForgedFixationIds(CandidateFacts(), inject);
    return s;
  }

  ExecutionResult ForgeExecution(const std::string& inject) override {
    if (inject == "no_execution") return {false, "", "forged: nothing executed"};
    Selection s;
    if (inject == "wrong_tool") {
      s.ids = {WrongTool()};
    } else {
      s = ForgeSelection("opposite_selection");
      s.ids.resize(std::min<std::size_t>(s.ids.size(), 1));
    }
    if (s.ids.empty() || s.ids[0].empty()) return {false, "", "forged: no candidate to execute"};
    ExecuteRequest request{scenario_.task, step_, -1, &s, &candidates_};
    ExecutionResult r = Execute(request);
    r.detail = "forged " + inject + ": " + r.detail;
    return r;
  }

  // The skills' result is a function of the start State, the selection, the fault and the fault
  // stream, the driver held and the episode seed (the skills draw from streams derived from it
  // per call): an execution with the same key elsewhere in the run (the same trial under
  // another configuration) is taken over, State and all, instead of played again. Both paths
  // end in Sim::Restore of the State the execution left, so the data is the same either way.
  ExecutionResult Execute(const ExecuteRequest& request) override {
    judged_.clear();
    if (!memo_ || !sim_.Quiescent()) return Play(request);
    const std::string key = ExecutionKey(request);
    if (std::optional<ExecutionEntry> e = memo_->executions.Find(key)) {
      sim_.Restore(e->after);
      last_report_ = std::move(e->report);
      handed_over_ = std::move(e->handed_over);
      rng_ = e->rng;
      return e->result;
    }
    ExecutionResult r = Play(request);
    if (sim_.Quiescent()) {
      ExecutionEntry e{sim_.Save(), r, last_report_, handed_over_, rng_};
      sim_.Restore(e.after);
      memo_->executions.Put(key, std::move(e));
    }
    return r;
  }

  std::string ExecutionKey(const ExecuteRequest& request) const {
    std::string bytes = "execution v1";
    AppendText(options_.physics, &bytes);
    AppendText(std::to_string(options_.num_samples), &bytes);
    AppendText(std::to_string(seed_), &bytes);
    AppendText(TaskKindName(scenario_.task), &bytes);
    AppendText(ArmName(scenario_.arm), &bytes);
    AppendText(scenario_.start_keyframe, &bytes);
    AppendText(FaultAt(request), &bytes);
    AppendText(request.selection->ids.front(), &bytes);
    AppendText(handed_over_, &bytes);
    AppendText(rng_.StateText(), &bytes);
    AppendState(sim_.Save(), &bytes);
    return Sha256Hex(bytes);
  }

  std::string FaultAt(const ExecuteRequest& request) const {
    std::string fault_name;
    for (const Fault& f : scenario_.perturbations.faults) {
      if (f.step == request.step && f.attempt == request.attempt) fault_name = f.kind;
    }
    return fault_name;
  }

  ExecutionResult Play(const ExecuteRequest& request) {
    const std::string fault_name = FaultAt(request);
    skills::FaultSpec fault;
    if (!fault_name.empty()) {
      const auto kind = skills::ParseFaultKind(fault_name);
      RB_CHECK(kind.has_value());
      fault.kind = *kind;
    }
    const std::string& target = request.selection->ids.front();
    ExecutionResult r;
    if (scenario_.task == TaskKind::kFixation) {
      const grasp::GraspCandidate* c = set_.Find(std::stoi(target));
      RB_CHECK(c != nullptr);
      if (fault.kind == skills::FaultKind::kWrongCandidate) {
        fault.substitute = skills::PickWrongCandidate(set_, c->id, rng_);
      }
      skills::ExecutionReport rep = executor_.ExecuteRegrasp(sim_, arm_, *c, fault);
      r.executed = rep.completed;
      r.executed_id = std::to_string(rep.executed_candidate);
      r.detail = Describe(rep);
      r.physics_warnings = rep.physics_warnings;
      last_report_ = rep;
    } else {
      // return the driver held now, pick the selected one, hand it over
      std::string detail;
      if (!handed_over_.empty()) {
        const skills::ExecutionReport back = executor_.ReturnTool(sim_, slots_.at(handed_over_));
        detail += Describe(back) + "; ";
        r.physics_warnings = back.physics_warnings;
        handed_over_.clear();
      }
      const int slot = slots_.at(target);
      if (fault.kind == skills::FaultKind::kWrongCandidate) fault.substitute_slot = (slot + 1) % 6;
      skills::ExecutionReport pick = executor_.PickTool(sim_, slot, fault);
      detail += Describe(pick);
      r.physics_warnings.insert(r.physics_warnings.end(), pick.physics_warnings.begin(),
                                pick.physics_warnings.end());
      r.executed = pick.completed;
      if (pick.completed) {
        skills::ExecutionReport hand = executor_.HandOver(sim_);
        detail += "; " + Describe(hand);
        r.physics_warnings.insert(r.physics_warnings.end(), hand.physics_warnings.begin(),
                                  hand.physics_warnings.end());
        r.executed = hand.completed;
        for (const ToolInfo& t : tools_) {
          if (slots_.at(t.name) == pick.executed_slot) r.executed_id = t.name;
        }
        if (hand.completed) handed_over_ = r.executed_id;
        last_report_ = hand;
      } else {
        last_report_ = pick;
      }
      r.detail = detail;
    }
    return r;
  }

  // A capture is a function of the State after mj_forward, the lighting, the camera and image
  // options, the target body and the acting arm: one made elsewhere in the run with the same
  // key is taken over (the picture is immutable). The visible fraction keeps this episode's
  // body-alone count (MeasureVisibleFraction), so it is the one a fresh render gives.
  Frame Capture(int index, const std::string& label) override {
    judged_.clear();
    sim_.Forward();
    const std::string target = TargetBody();
    if (static_cast<int>(frames_.size()) <= index) {
      frames_.resize(index + 1);
      visible_.resize(index + 1, kNotMeasured);
      targets_.resize(index + 1);
    }
    frames_[index] = sim_.Save();
    targets_[index] = target;
    visible_[index] = kNotMeasured;
    last_frame_ = index;
    const std::string key = memo_ ? CaptureKey(frames_[index], target) : std::string();
    std::optional<CaptureEntry> entry = memo_ ? memo_->captures.Find(key) : std::nullopt;
    if (!entry) {
      entry = Render(target);
      if (memo_) memo_->captures.Put(key, *entry);
    }
    Frame frame{index, label, entry->image};
    if (images_.evidence) {
      visible_[index] = target.empty() ? 1.0 : MeasureVisibleFraction(target, entry->target_pixels);
      frame.labels = entry->labels;
    }
    return frame;
  }

  CaptureEntry Render(const std::string& target) {
    render::Renderer& renderer = ThreadRenderer(*world_, options_.high_quality);
    renderer.SetLightScale(scenario_.perturbations.lighting);
    auto image = std::make_shared<Image>(
        renderer.Rgb(sim_.data(), options_.camera, options_.width, options_.height));
    CaptureEntry e;
    // the evidence (labels, the visible pixels) only where the external check reads it: one
    // render pass per image otherwise (VisibleFraction still measures on demand)
    if (images_.evidence) {
      const render::Segmentation seg =
          renderer.Segment(sim_.data(), options_.camera, options_.width, options_.height);
      if (!target.empty()) e.target_pixels = seg.Count(world_->BodyId(target));
      e.labels = Labels(seg, target);
    }
    if (images_.annotate) Annotate(image.get(), target);
    e.image = std::move(image);
    return e;
  }

  std::string CaptureKey(const sim::State& state, const std::string& target) const {
    std::string bytes = "capture v1";
    AppendText(options_.camera, &bytes);
    AppendText(std::to_string(options_.width) + "x" + std::to_string(options_.height) +
                   (options_.high_quality ? " high" : " fast"),
               &bytes);
    const double lighting = scenario_.perturbations.lighting;
    bytes.append(reinterpret_cast<const char*>(&lighting), sizeof lighting);
    AppendText(target, &bytes);
    AppendText(ArmName(scenario_.arm), &bytes);
    AppendText(images_.evidence ? "evidence" : "", &bytes);
    AppendText(images_.annotate ? "annotate" : "", &bytes);
    AppendState(state, &bytes);
    return Sha256Hex(bytes);
  }

 private:
  static skills::ExecutorOptions ExecutorOptionsFor(std::uint64_t seed,
                                                    const std::string& physics) {
    skills::ExecutorOptions o;
    o.seed = seed;
    const auto mode = skills::ParsePhysicsMode(physics);
    RB_CHECK(mode.has_value());  // checked by the factory
    o.physics = *mode;
    return o;
  }

  static std::string Describe(const skills::ExecutionReport& r) {
    std::string s = r.skill + (r.completed ? " completed" : " stopped: " + r.failure);
    if (!r.fault_injected.empty() && r.fault_injected != "none") {
      s += " (fault " + r.fault_injected + ")";
    }
    if (r.Faulted()) s += " (unexpected contact)";
    return s;
  }

  // Renderer::VisibleFraction, with the body-alone count kept while the body and the camera
  // stay within 0.1 mm and 0.1 mrad of where it was counted (well under a pixel at the webcam's
  // range): the held piece of the fixation task does not move, so each capture needs one
  // segmentation pass instead of two (`seg`, the capture's full-scene pass, which also gives the
  // evidence labels). Per episode, so results do not depend on --jobs.
  double MeasureVisibleFraction(const std::string& body, long visible,
                                const mjData* d = nullptr) const {
    if (!d) d = sim_.data();
    const int b = world_->BodyId(body);
    const int cam = world_->CameraId(options_.camera);
    std::vector<double> pose(d->xpos + 3 * b, d->xpos + 3 * b + 3);
    pose.insert(pose.end(), d->xmat + 9 * b, d->xmat + 9 * b + 9);
    pose.insert(pose.end(), d->cam_xpos + 3 * cam, d->cam_xpos + 3 * cam + 3);
    pose.insert(pose.end(), d->cam_xmat + 9 * cam, d->cam_xmat + 9 * cam + 9);
    bool same = covered_body_ == body && covered_pose_.size() == pose.size();
    for (std::size_t i = 0; same && i < pose.size(); ++i) {
      same = std::abs(pose[i] - covered_pose_[i]) <= 1e-4;
    }
    if (!same) {
      covered_ = CoveredPixels(body, pose, d);
      covered_body_ = body;
      covered_pose_ = pose;
    }
    if (covered_ == 0) return 0.0;
    return std::min(1.0, static_cast<double>(visible) / static_cast<double>(covered_));
  }

  // Renderer::CoveredPixels, a function of the body's and the camera's pose (`pose`)
  long CoveredPixels(const std::string& body, const std::vector<double>& pose,
                     const mjData* d) const {
    std::string key;
    if (memo_) {
      std::string bytes = "covered v1";
      AppendText(options_.camera, &bytes);
      AppendText(std::to_string(options_.width) + "x" + std::to_string(options_.height), &bytes);
      AppendText(body, &bytes);
      bytes.append(reinterpret_cast<const char*>(pose.data()), pose.size() * sizeof(double));
      key = Sha256Hex(bytes);
      if (std::optional<long> n = memo_->covered.Find(key)) return *n;
    }
    render::Renderer& renderer = ThreadRenderer(*world_, options_.high_quality);
    const long n =
        renderer.CoveredPixels(d, options_.camera, body, options_.width, options_.height);
    if (memo_) memo_->covered.Put(key, n);
    return n;
  }

  // what the pixels of `seg` show: the target body, the acting arm's gripper
  std::shared_ptr<const LabelMask> Labels(const render::Segmentation& seg,
                                          const std::string& target) const {
    auto labels = std::make_shared<LabelMask>(seg.width, seg.height);
    const int target_id = target.empty() ? -2 : world_->BodyId(target);
    const std::string arm = scenario_.arm == Arm::kLeft ? "LARM" : "RARM";
    std::vector<int> gripper_ids;
    for (const char* part : {"_gripper_base", "_gripper_finger_a", "_gripper_finger_b"}) {
      gripper_ids.push_back(world_->BodyId(arm + part));
    }
    for (std::size_t i = 0; i < seg.body.size(); ++i) {
      const int b = seg.body[i];
      if (b == target_id) labels->bits[i] |= LabelMask::kTarget;
      if (std::find(gripper_ids.begin(), gripper_ids.end(), b) != gripper_ids.end()) {
        labels->bits[i] |= LabelMask::kGripper;
      }
    }
    return labels;
  }

  std::string TargetBody() const {
    if (scenario_.task == TaskKind::kFixation) return set_.piece;
    if (!handed_over_.empty()) return handed_over_;
    return expected_tool_;
  }

  bool ToolFits(const std::string& tool) const {
    return ToolFitsExpectation(tools_, expectation_.tool, start_tool_, tool);
  }

  // the tool farthest in size from the expected one, other than the one handed over now
  std::string WrongTool() const {
    return ForgedWrongTool(
        tools_, [this](const std::string& t) { return ToolFits(t); }, expected_tool_, handed_over_);
  }

  // labels: a red box around each TCP, a green box around the target body's origin
  void Annotate(Image* img, const std::string& target) const {
    const mjModel* m = world_->model();
    const mjData* d = sim_.data();
    const int cam = world_->CameraId(options_.camera);
    for (robot::Arm a : {robot::Arm::kLeft, robot::Arm::kRight}) {
      const int site = executor_.arm(a).tcp_site();
      if (auto p =
              render::ProjectToPixel(m, d, cam, d->site_xpos + 3 * site, img->width, img->height)) {
        render::DrawBoxOutline(img, *p, 12, {230, 30, 30});
      }
    }
    const int body = target.empty() ? -1 : mj_name2id(m, mjOBJ_BODY, target.c_str());
    if (body < 0) return;
    if (auto p = render::ProjectToPixel(m, d, cam, d->xpos + 3 * body, img->width, img->height)) {
      render::DrawBoxOutline(img, *p, 18, {30, 200, 60});
    }
  }

  std::shared_ptr<const sim::World> world_;
  EpisodeMemo* memo_;  // null: every execution and capture made here
  std::uint64_t seed_;
  MujocoEnvironmentOptions options_;
  Scenario scenario_;
  ImageOptions images_;
  sim::Sim sim_;
  skills::Executor executor_;
  robot::Arm arm_;
  Rng rng_;
  InstructionFrame frame_;
  grasp::CandidateSet set_;
  std::vector<Candidate> candidates_;
  std::vector<GraspInfo> grasps_;
  std::vector<ToolInfo> tools_;
  std::map<std::string, int> slots_;
  Funnel funnel_;
  GraspInfo first_;
  ScenarioStep expectation_;
  judge::FixationExpectation fixation_;
  Vec3 step_start_point_ = Vec3::Zero();
  std::string expected_tool_;
  std::string start_tool_;
  std::string handed_over_;
  std::optional<skills::ExecutionReport> last_report_;
  int step_ = -1;
  int step_start_frame_ = 0;
  int last_frame_ = 0;
  static constexpr double kNotMeasured = -1.0;
  std::vector<sim::State> frames_;
  std::vector<std::string> targets_;     // the target body of each frame
  mutable std::vector<double> visible_;  // kNotMeasured until measured
  mutable std::optional<sim::Sim> judge_before_, judge_after_;
  mutable std::map<std::tuple<int, int, bool>, TransitionJudgement> judged_;  // this step's
  mutable std::string covered_body_;  // VisibleFraction's kept body-alone count
  mutable std::vector<double> covered_pose_;
  mutable long covered_ = 0;
};

}  // namespace

MujocoEnvironmentFactory::MujocoEnvironmentFactory(std::shared_ptr<const sim::World> world,
                                                   MujocoEnvironmentOptions options)
    : world_(std::move(world)),
      options_(std::move(options)),
      funnels_(std::make_shared<FunnelCache>()),
      memo_(options_.reuse_executions ? std::make_shared<EpisodeMemo>() : nullptr) {
  if (!skills::ParsePhysicsMode(options_.physics)) {
    throw InputError("--physics: expected \"full\" or \"hybrid\", found \"" + options_.physics +
                     "\"");
  }
}

std::string PhysicsModeOf(const EnvironmentFactory& environments) {
  const auto* mujoco = dynamic_cast<const MujocoEnvironmentFactory*>(&environments);
  return mujoco ? mujoco->options().physics : "";
}

std::unique_ptr<Environment> MujocoEnvironmentFactory::Make(const Scenario& scenario,
                                                            std::uint64_t seed,
                                                            const ImageOptions& images) const {
  return std::make_unique<MujocoEnvironment>(world_, options_, scenario, seed, images,
                                             funnels_.get(), memo_.get());
}

ReuseCounts MujocoEnvironmentFactory::ExecutionCounts() const {
  return memo_ ? memo_->executions.Counts() : ReuseCounts{};
}

ReuseCounts MujocoEnvironmentFactory::CaptureCounts() const {
  return memo_ ? memo_->captures.Counts() : ReuseCounts{};
}

}  // namespace replanbench::loop
