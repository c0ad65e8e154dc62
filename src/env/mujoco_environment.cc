#include "replanbench/env/mujoco_environment.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <tuple>

#include "cell_render.h"
#include "replanbench/common/check.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/provenance.h"
#include "replanbench/common/rng.h"
#include "replanbench/env/execution_failure.h"
#include "replanbench/env/judge_rules.h"
#include "replanbench/env/memo.h"
#include "replanbench/env/registry.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/grasp/tools.h"
#include "replanbench/loop/failure.h"
#include "replanbench/loop/resume.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/frames.h"
#include "replanbench/skills/executor.h"
#include "replanbench/skills/judge.h"
#include "visual_factors.h"

namespace replanbench::env {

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

namespace {

// what an execution left behind: the final State, the skills' report, the driver held, the
// fault stream
struct ExecutionEntry : Memoizable::Entry {
  sim::State after;
  loop::ExecutionResult result;
  std::optional<skills::ExecutionReport> report;
  std::string handed_over;
  Rng rng{0};
};

Direction DirectionOf(int axis, int sign) {
  if (axis == 0) return sign > 0 ? Direction::kLeft : Direction::kRight;
  if (axis == 1) return sign > 0 ? Direction::kUp : Direction::kDown;
  return sign > 0 ? Direction::kBack : Direction::kFront;
}

std::array<double, 3> Arr(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
std::array<double, 4> Arr(const Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }

class MujocoEnvironment : public loop::Environment,
                          public loop::PromptFacts,
                          public loop::OracleFacts,
                          public loop::Forger,
                          public Memoizable {
 public:
  MujocoEnvironment(std::shared_ptr<const sim::World> world, const MujocoEnvironmentOptions& o,
                    const loop::Scenario& scenario, std::uint64_t seed,
                    const loop::ImageOptions& images, FunnelCache* funnels, CoveredCache* covered)
      : world_(std::move(world)),
        meter_(*world_, o.camera, o.width, o.height, o.high_quality, covered),
        edits_(StaticEdits(*world_, scenario.perturbations, o.camera)),
        seed_(seed),
        options_(o),
        scenario_(scenario),
        images_(images),
        sim_(world_),
        executor_(world_->model(), ExecutorOptionsFor(seed, o.physics)),
        arm_(scenario.arm == loop::Arm::kLeft ? robot::Arm::kLeft : robot::Arm::kRight),
        rng_(DeriveSeed(seed, 0, "mujoco.faults")) {
    if (!scenario.perturbations.occluders.empty()) {
      throw InputError(scenario.file +
                       ": at $.perturbations.occluders: expected none with the mujoco backend "
                       "(its occluder is the worker's hand: $.perturbations.occlusion), found " +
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
    meter_.SetView(edits_, VisualKeyText(scenario.perturbations));
    if (scenario.task == loop::TaskKind::kFixation) {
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
      funnel_ = loop::Funnel{f.sampled, f.collision_free, f.reachable, f.plannable};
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

  const loop::PromptFacts* prompt_facts() const override { return this; }
  const loop::OracleFacts* oracle_facts() const override { return this; }
  loop::Forger* forger() override { return this; }

  const std::vector<loop::Candidate>& Candidates() const override { return candidates_; }
  const std::vector<loop::GraspInfo>& Grasps() const override { return grasps_; }
  const std::vector<loop::ToolInfo>& Tools() const override { return tools_; }
  loop::Funnel CandidateFunnel() const override { return funnel_; }

  std::optional<loop::GraspInfo> FirstGrasp() const override {
    if (scenario_.task != loop::TaskKind::kFixation) return std::nullopt;
    return first_;
  }
  std::optional<loop::GraspInfo> CurrentGrasp() const override {
    if (scenario_.task != loop::TaskKind::kFixation) return std::nullopt;
    loop::GraspInfo g;
    g.id = "current";
    g.p_I = Arr(judge::GraspPointI(sim_, arm_, frame_));
    const Pose X_WT = sim::SitePose(sim_.data(), executor_.arm(arm_).tcp_site());
    g.q_I = Arr(frame_.ToInstruction(Quat(X_WT.linear())));
    return g;
  }
  std::string CurrentTool() const override { return handed_over_; }

  void BeginStep(int step, const loop::ScenarioStep& expectation) override {
    judged_.clear();
    step_ = step;
    expectation_ = expectation;
    step_start_frame_ = last_frame_;
    start_tool_ = handed_over_;
    expected_tool_.clear();
    if (expectation.displacement) {
      const loop::DisplacementExpectation& d = *expectation.displacement;
      fixation_ = judge::MakeFixationExpectation(set_, DirectionOf(d.axis, d.sign));
      fixation_.min_fraction = d.min_fraction;
      step_start_point_ = judge::GraspPointI(sim_, arm_, frame_);
    }
    if (expectation.tool) expected_tool_ = ExpectedToolFor(tools_, *expectation.tool, start_tool_);
  }

  std::vector<loop::CandidateFact> CandidateFacts() const override {
    std::vector<loop::CandidateFact> out;
    if (!expectation_.displacement) return out;
    for (const grasp::GraspCandidate* c : set_.Feasible()) {
      out.push_back(MakeCandidateFact(std::to_string(c->id), c->p_I[fixation_.axis],
                                      step_start_point_[fixation_.axis], fixation_.sign,
                                      fixation_.travel_range, fixation_.min_fraction));
    }
    return out;
  }

  std::string ExpectedTool() const override { return expected_tool_; }

  loop::JudgeResult JudgeSelection(const loop::Selection& selection) const override {
    return JudgeStepSelection(
        selection, scenario_.task, [this](const std::string& t) { return ToolFits(t); },
        expected_tool_, CandidateFacts());
  }

  // Judged once per (from, to) between captures: the loop's state judge and the recorder's
  // execution judge ask for the same pair (cleared by a new step, execution or capture).
  loop::TransitionJudgement JudgeTransition(int from, int to) const override {
    const bool with_report = to == last_frame_ && last_report_.has_value();
    const auto key = std::make_tuple(from, to, with_report);
    auto it = judged_.find(key);
    if (it != judged_.end()) return it->second;
    loop::TransitionJudgement j = JudgeNow(from, to);
    judged_.emplace(key, j);
    return j;
  }

  loop::TransitionJudgement JudgeNow(int from, int to) const {
    loop::TransitionJudgement j;
    MakeScratch();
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
      for (const loop::ToolInfo& t : tools_) {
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
    MakeScratch();
    sim::Sim& s = *judge_before_;
    s.Restore(frames_.at(frame));
    const std::string& target = targets_.at(frame);
    double visible = 1.0;
    if (!target.empty()) {
      render::Renderer& renderer = ThreadRenderer(*world_, options_.high_quality);
      render::SceneEdits edits = edits_;
      if (occluders_.at(frame)) edits.extra = occluders_[frame]->geoms;
      renderer.SetEdits(edits);
      const render::Segmentation seg =
          renderer.Segment(s.data(), options_.camera, options_.width, options_.height);
      visible = MeasureVisibleFraction(target, seg.Count(world_->BodyId(target)), s.data());
    }
    visible_[frame] = visible;
    return visible;
  }
  double LightingScale() const override { return scenario_.perturbations.lighting; }
  std::string VisualJson(int before, int after) const override {
    return VisualEvidenceJson(scenario_.perturbations, occluders_.at(before), occluders_.at(after));
  }

  loop::Selection ForgeSelection(loop::ForgedInput inject) override {
    loop::Selection s;
    s.reason = std::string("forged (") + loop::ForgedInputName(inject) + ")";
    s.raw = "forged";
    if (inject == loop::ForgedInput::kWrongTool) {
      s.ids = {WrongTool()};
      return s;
    }
    s.ids = ForgedFixationIds(CandidateFacts(), inject);
    return s;
  }

  loop::ExecutionResult ForgeExecution(loop::ForgedInput inject) override {
    if (inject == loop::ForgedInput::kNoExecution) return {false, "", "forged: nothing executed"};
    loop::Selection s;
    if (inject == loop::ForgedInput::kWrongTool) {
      s.ids = {WrongTool()};
    } else {
      s = ForgeSelection(loop::ForgedInput::kOppositeSelection);
      s.ids.resize(std::min<std::size_t>(s.ids.size(), 1));
    }
    if (s.ids.empty() || s.ids[0].empty()) return {false, "", "forged: no candidate to execute"};
    loop::ExecuteRequest request{scenario_.task, step_, -1, &s, &candidates_};
    loop::ExecutionResult r = Execute(request);
    r.detail = std::string("forged ") + loop::ForgedInputName(inject) + ": " + r.detail;
    return r;
  }

  loop::ExecutionResult Execute(const loop::ExecuteRequest& request) override {
    judged_.clear();
    return Play(request);
  }

  // The skills' result is a function of the start State, the selection, the fault and the fault
  // stream, the driver held and the episode seed (the skills draw from streams derived from it
  // per call). Both paths end in Sim::Restore of the State the execution left, so the data is
  // the same either way. Only quiescent Sims are keyed.
  std::optional<std::string> ExecutionKey(const loop::ExecuteRequest& request) override {
    if (!sim_.Quiescent()) return std::nullopt;
    return KeyOf(request);
  }

  std::shared_ptr<const Entry> KeepExecution(const loop::ExecutionResult& r) override {
    if (!sim_.Quiescent()) return nullptr;
    auto e = std::make_shared<ExecutionEntry>();
    e->after = sim_.Save();
    e->result = r;
    e->report = last_report_;
    e->handed_over = handed_over_;
    e->rng = rng_;
    sim_.Restore(e->after);
    return e;
  }

  loop::ExecutionResult TakeExecution(const Entry& entry) override {
    const auto& e = static_cast<const ExecutionEntry&>(entry);
    judged_.clear();
    sim_.Restore(e.after);
    last_report_ = e.report;
    handed_over_ = e.handed_over;
    rng_ = e.rng;
    return e.result;
  }

  std::string KeyOf(const loop::ExecuteRequest& request) const {
    std::string bytes = "execution v1";
    AppendText(skills::PhysicsModeName(options_.physics), &bytes);
    AppendText(std::to_string(options_.num_samples), &bytes);
    AppendText(std::to_string(seed_), &bytes);
    AppendText(TaskKindName(scenario_.task), &bytes);
    AppendText(ArmName(scenario_.arm), &bytes);
    AppendText(scenario_.start_keyframe, &bytes);
    const FaultKind fault = FaultAt(request);
    AppendText(fault == FaultKind::kNone ? "" : FaultKindName(fault), &bytes);
    AppendText(request.selection->ids.front(), &bytes);
    AppendText(handed_over_, &bytes);
    AppendText(rng_.StateText(), &bytes);
    AppendState(sim_.Save(), &bytes);
    return Sha256Hex(bytes);
  }

  // the fault injected into this execution (the scenario's last one for it), kNone for none
  FaultKind FaultAt(const loop::ExecuteRequest& request) const {
    FaultKind kind = FaultKind::kNone;
    for (const loop::Fault& f : scenario_.perturbations.faults) {
      if (f.step == request.step && f.attempt == request.attempt) kind = f.kind;
    }
    return kind;
  }

  loop::ExecutionResult Play(const loop::ExecuteRequest& request) {
    skills::FaultSpec fault;
    fault.kind = FaultAt(request);
    const std::string& target = request.selection->ids.front();
    loop::ExecutionResult r;
    if (scenario_.task == loop::TaskKind::kFixation) {
      const grasp::GraspCandidate* c = set_.Find(std::stoi(target));
      RB_CHECK(c != nullptr);
      if (fault.kind == skills::FaultKind::kWrongCandidate) {
        fault.substitute = skills::PickWrongCandidate(set_, c->id, rng_);
      }
      skills::ExecutionReport rep = executor_.ExecuteRegrasp(sim_, arm_, *c, fault);
      r.executed = rep.completed;
      r.executed_id = std::to_string(rep.executed_candidate);
      r.detail = DescribeReport(rep);
      r.physics_warnings = rep.physics_warnings;
      r.failure_kind = ReportFailureKind(rep);
      last_report_ = rep;
    } else {
      // return the driver held now, pick the selected one, hand it over
      std::string detail;
      if (!handed_over_.empty()) {
        const skills::ExecutionReport back = executor_.ReturnTool(sim_, slots_.at(handed_over_));
        detail += DescribeReport(back) + "; ";
        r.physics_warnings = back.physics_warnings;
        r.failure_kind = ReportFailureKind(back);
        handed_over_.clear();
      }
      const int slot = slots_.at(target);
      if (fault.kind == skills::FaultKind::kWrongCandidate) fault.substitute_slot = (slot + 1) % 6;
      skills::ExecutionReport pick = executor_.PickTool(sim_, slot, fault);
      detail += DescribeReport(pick);
      r.physics_warnings.insert(r.physics_warnings.end(), pick.physics_warnings.begin(),
                                pick.physics_warnings.end());
      r.executed = pick.completed;
      r.failure_kind = loop::FirstFailureKind({r.failure_kind, ReportFailureKind(pick)});
      if (pick.completed) {
        skills::ExecutionReport hand = executor_.HandOver(sim_);
        detail += "; " + DescribeReport(hand);
        r.physics_warnings.insert(r.physics_warnings.end(), hand.physics_warnings.begin(),
                                  hand.physics_warnings.end());
        r.executed = hand.completed;
        r.failure_kind = loop::FirstFailureKind({r.failure_kind, ReportFailureKind(hand)});
        for (const loop::ToolInfo& t : tools_) {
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

  loop::Frame Capture(int index, const std::string& label) override {
    RecordFrame(index);
    return EndCapture(index, label, *RenderCapture());
  }

  // A capture is a function of the State after mj_forward, the lighting, the camera and image
  // options, the target body and the acting arm: one made elsewhere in the run with the same
  // key is taken over (the picture is immutable). The visible fraction keeps this episode's
  // body-alone count (MeasureVisibleFraction), so it is the one a fresh render gives.
  std::string BeginCapture(int index) override {
    RecordFrame(index);
    return CaptureKey(frames_[index], targets_[index]);
  }

  std::shared_ptr<const Entry> RenderCapture() override {
    return std::make_shared<CaptureEntry>(Render(targets_.at(last_frame_)));
  }

  loop::Frame EndCapture(int index, const std::string& label, const Entry& picture) override {
    const auto& entry = static_cast<const CaptureEntry&>(picture);
    loop::Frame frame{index, label, entry.image};
    frame.second_image = entry.second_image;
    occluders_[index] = entry.occluder;
    if (images_.evidence) {
      const std::string& target = targets_[index];
      visible_[index] = target.empty() ? 1.0 : MeasureVisibleFraction(target, entry.target_pixels);
      frame.labels = entry.labels;
    }
    return frame;
  }

  // the state now as captured frame `index`
  void RecordFrame(int index) {
    judged_.clear();
    sim_.Forward();
    if (static_cast<int>(frames_.size()) <= index) {
      frames_.resize(index + 1);
      visible_.resize(index + 1, kNotMeasured);
      targets_.resize(index + 1);
      occluders_.resize(index + 1);
    }
    frames_[index] = sim_.Save();
    targets_[index] = TargetBody();
    visible_[index] = kNotMeasured;
    last_frame_ = index;
  }

  CaptureEntry Render(const std::string& target) {
    CaptureSetup c{*world_, options_, scenario_.perturbations, edits_, images_, scenario_.file};
    c.left_arm = scenario_.arm == loop::Arm::kLeft;
    c.tcp_sites = {executor_.arm(robot::Arm::kLeft).tcp_site(),
                   executor_.arm(robot::Arm::kRight).tcp_site()};
    return RenderCapturePicture(c, sim_.data(), target);
  }

  std::string CaptureKey(const sim::State& state, const std::string& target) const {
    return CaptureKeyText(options_.camera, options_.width, options_.height, options_.high_quality,
                          scenario_.perturbations.lighting, VisualKeyText(scenario_.perturbations),
                          target, ArmName(scenario_.arm), images_, state);
  }

 private:
  static skills::ExecutorOptions ExecutorOptionsFor(std::uint64_t seed,
                                                    skills::PhysicsMode physics) {
    skills::ExecutorOptions o;
    o.seed = seed;
    o.physics = physics;
    return o;
  }

  // two scratch simulators per episode (an mjData costs more to make than to restore)
  void MakeScratch() const {
    if (judge_before_) return;
    judge_before_.emplace(world_);
    judge_after_.emplace(world_);
  }

  double MeasureVisibleFraction(const std::string& body, long visible,
                                const mjData* d = nullptr) const {
    return meter_.Measure(body, visible, d ? d : sim_.data());
  }

  std::string TargetBody() const {
    if (scenario_.task == loop::TaskKind::kFixation) return set_.piece;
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

  std::shared_ptr<const sim::World> world_;
  mutable VisibleFractionMeter meter_;  // after world_, which it reads
  render::SceneEdits edits_;            // the scenario's lights, webcam and colours
  std::uint64_t seed_;
  MujocoEnvironmentOptions options_;
  loop::Scenario scenario_;
  loop::ImageOptions images_;
  sim::Sim sim_;
  skills::Executor executor_;
  robot::Arm arm_;
  Rng rng_;
  InstructionFrame frame_;
  grasp::CandidateSet set_;
  std::vector<loop::Candidate> candidates_;
  std::vector<loop::GraspInfo> grasps_;
  std::vector<loop::ToolInfo> tools_;
  std::map<std::string, int> slots_;
  loop::Funnel funnel_;
  loop::GraspInfo first_;
  loop::ScenarioStep expectation_;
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
  std::vector<std::string> targets_;                         // the target body of each frame
  std::vector<std::optional<OccluderPlacement>> occluders_;  // the worker's hand in each frame
  mutable std::vector<double> visible_;                      // kNotMeasured until measured
  mutable std::optional<sim::Sim> judge_before_, judge_after_;
  mutable std::map<std::tuple<int, int, bool>, loop::TransitionJudgement> judged_;  // this step's
};

}  // namespace

MujocoEnvironmentFactory::MujocoEnvironmentFactory(std::shared_ptr<const sim::World> world,
                                                   MujocoEnvironmentOptions options)
    : world_(std::move(world)),
      options_(std::move(options)),
      funnels_(std::make_shared<FunnelCache>()),
      covered_(std::make_shared<CoveredCache>()) {}

std::string MujocoEnvironmentFactory::Backend() const { return EnvKindName(EnvKind::kMujoco); }

loop::InputHashes MujocoEnvironmentFactory::Inputs() const {
  loop::InputHashes in = Settings();
  in["model:models/cell.xml"] = loop::FileSha256(DataPath("models/cell.xml"));
  return in;
}

std::map<std::string, std::string> MujocoEnvironmentFactory::Settings() const {
  std::map<std::string, std::string> s = {{"physics", skills::PhysicsModeName(options_.physics)}};
  if (options_.num_samples != 100) s["funnel_samples"] = std::to_string(options_.num_samples);
  return s;
}

std::unique_ptr<loop::Environment> MujocoEnvironmentFactory::Make(
    const loop::Scenario& scenario, std::uint64_t seed, const loop::ImageOptions& images) const {
  if (scenario.task == loop::TaskKind::kGrip) return MakeGrip(scenario, images);
  return std::make_unique<MujocoEnvironment>(world_, options_, scenario, seed, images,
                                             funnels_.get(), covered_.get());
}

}  // namespace replanbench::env
