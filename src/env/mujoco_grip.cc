#include "replanbench/env/mujoco_grip.h"

#include <optional>
#include <string>
#include <vector>

#include "cell_render.h"
#include "replanbench/common/check.h"
#include "replanbench/common/error.h"
#include "replanbench/env/grip_rules.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/render/renderer.h"

namespace replanbench::env {

GripLimits CellGripLimits() {
  GripLimits l;
  l.width_min_mm = 45.0;
  l.width_max_mm = 140.0;
  l.force_min_n = 10.0;
  l.force_max_n = 100.0;
  l.piece_width_mm = 40.0;
  return l;
}

skills::WorkerAction WorkerActionFor(const loop::GripRequirement& requirement,
                                     double piece_weight_n) {
  if (requirement.kind == loop::GripRequirement::Kind::kFirm) {
    return {requirement.push_n, requirement.twist_nm, requirement.duration_s};
  }
  return {piece_weight_n, 0.0, requirement.duration_s};
}

GripMeasurement MeasurementOf(const skills::GripReport& report,
                              const skills::WorkerAction& action) {
  GripMeasurement m;
  m.slip_mm = 1e3 * report.slip_m;
  m.peak_force_n = report.peak_force_n;
  m.held = report.held;
  m.push_n = action.push_n;
  m.twist_nm = action.twist_nm;
  m.duration_s = action.duration_s;
  return m;
}

FailureKind GripFailureKind(const GripMeasurement& m, const loop::GripRequirement& requirement) {
  if (!m.held) return FailureKind::kGripDropped;
  if (MeetsGripRequirement(m, requirement)) return FailureKind::kNone;
  return requirement.kind == loop::GripRequirement::Kind::kFirm ? FailureKind::kGripSlip
                                                                : FailureKind::kGripTooFirm;
}

namespace {

skills::GripCommand CommandOf(const GripSetting& s) { return {1e-3 * s.width_mm, s.force_n}; }

// one captured frame: the state, the setting then, and the measurement of the execution that
// led to it (none for a frame no execution preceded)
struct GripFrame {
  sim::State state;
  GripSetting setting;
  std::optional<GripMeasurement> measured;
  double visible = 1.0;
};

class MujocoGripEnvironment : public loop::Environment,
                              public loop::PromptFacts,
                              public loop::OracleFacts {
 public:
  MujocoGripEnvironment(std::shared_ptr<const sim::World> world, const MujocoEnvironmentOptions& o,
                        const loop::Scenario& scenario, const loop::ImageOptions& images,
                        CoveredCache* covered)
      : world_(std::move(world)),
        meter_(*world_, o.camera, o.width, o.height, o.high_quality, covered),
        options_(o),
        scenario_(scenario),
        images_(images),
        sim_(world_),
        arm_(robot::ArmModel::Create(
            world_->model(),
            robot::NextageArmSpec(scenario.arm == loop::Arm::kLeft ? robot::Arm::kLeft
                                                                   : robot::Arm::kRight),
            world_->path())),
        limits_(CellGripLimits()) {
    const std::string& file = scenario.file;
    if (!scenario.perturbations.occluders.empty() || images.occlusion_free) {
      throw InputError(file +
                       ": the grip task in the mujoco backend has no occluders and no "
                       "occlusion-free render");
    }
    if (scenario.adversarial) {
      throw InputError(file + ": at $.adversarial: the grip task has no adversarial cases");
    }
    if (!scenario.grip_start) throw InputError(file + ": at $.grip_start: expected a setting");
    if (const std::string why = CheckGripSetting(*scenario.grip_start, limits_); !why.empty()) {
      throw InputError(file + ": at $.grip_start: " + why);
    }
    if (mj_name2id(world_->model(), mjOBJ_KEY, scenario.start_keyframe.c_str()) < 0) {
      throw InputError(file + ": at $.start_keyframe: " + world_->path() + ": no keyframe named '" +
                       scenario.start_keyframe + "'");
    }
    sim_.ResetToKeyframe(scenario.start_keyframe);
    piece_ = grasp::HeldBody(world_->model(), sim_.data(), arm_);
    // the start setting settles on the piece, no worker action
    const skills::GripReport r =
        piece_ < 0 ? skills::GripReport{}
                   : skills::PlayGrip(sim_, arm_, piece_, CommandOf(*scenario.grip_start), {});
    if (!r.held) {
      throw InputError(file + ": at $.start_keyframe: the " + ArmName(scenario.arm) +
                       " arm holds no piece in '" + scenario.start_keyframe + "'");
    }
    current_ = *scenario.grip_start;
    const mjModel* m = world_->model();
    piece_weight_n_ = m->body_subtreemass[piece_] * -m->opt.gravity[2];
  }

  const loop::PromptFacts* prompt_facts() const override { return this; }
  const loop::OracleFacts* oracle_facts() const override { return this; }

  const std::vector<loop::Candidate>& Candidates() const override { return none_; }
  const std::vector<loop::GraspInfo>& Grasps() const override { return grasps_; }
  const std::vector<loop::ToolInfo>& Tools() const override { return tools_; }
  std::optional<loop::GraspInfo> FirstGrasp() const override { return std::nullopt; }
  std::optional<loop::GraspInfo> CurrentGrasp() const override { return std::nullopt; }
  std::string CurrentTool() const override { return ""; }
  std::optional<GripLimits> GripRanges() const override { return limits_; }
  std::optional<GripSetting> CurrentGrip() const override { return current_; }

  void BeginStep(int, const loop::ScenarioStep& expectation) override {
    expectation_ = expectation;
    step_start_frame_ = last_frame_;
    step_start_setting_ = current_;
  }

  loop::JudgeResult JudgeSelection(const loop::Selection& selection) const override {
    if (!expectation_.grip) return {false, 0.0, "the step states no grip expectation"};
    return JudgeGripSelection(selection, step_start_setting_, *expectation_.grip, limits_);
  }

  loop::TransitionJudgement JudgeTransition(int from, int to) const override {
    if (!expectation_.grip) return {};
    const GripFrame& a = frames_.at(from);
    const GripFrame& b = frames_.at(to);
    return JudgeGripTransition(a.setting, b.setting, b.measured, *expectation_.grip, limits_);
  }

  int StepStartFrame() const override { return step_start_frame_; }
  int LastFrame() const override { return last_frame_; }

  std::vector<loop::CandidateFact> CandidateFacts() const override { return {}; }
  std::string ExpectedTool() const override { return ""; }
  double VisibleFraction(int frame) const override { return frames_.at(frame).visible; }
  double LightingScale() const override { return scenario_.perturbations.lighting; }

  loop::ExecutionResult Execute(const loop::ExecuteRequest& request) override {
    const std::optional<GripSetting> setting = ParseGripId(request.selection->ids.front());
    RB_CHECK(setting.has_value());
    loop::GripRequirement requirement;  // no step expectation: the setting alone, no action
    requirement.duration_s = 0;
    if (expectation_.grip) requirement = expectation_.grip->requirement;
    const skills::WorkerAction action = WorkerActionFor(requirement, piece_weight_n_);
    const skills::GripReport rep =
        skills::PlayGrip(sim_, arm_, piece_, CommandOf(*setting), action);
    const GripMeasurement m = MeasurementOf(rep, action);
    current_ = *setting;
    pending_ = m;
    loop::ExecutionResult r;
    r.executed = rep.held_before;
    r.executed_id = GripId(*setting);
    r.detail = rep.failure.empty() ? GripMeasurementText(m) : rep.failure;
    r.failure_kind = expectation_.grip ? GripFailureKind(m, requirement)
                     : m.held          ? FailureKind::kNone
                                       : FailureKind::kGripDropped;
    r.physics_warnings = rep.physics_warnings;
    r.grip = m;
    return r;
  }

  loop::Frame Capture(int index, const std::string& label) override {
    sim_.Forward();
    if (static_cast<int>(frames_.size()) <= index) frames_.resize(index + 1);
    GripFrame& f = frames_[index];
    f.state = sim_.Save();
    f.setting = current_;
    f.measured = pending_;
    pending_.reset();
    last_frame_ = index;
    return Render(index, label, &f);
  }

 private:
  loop::Frame Render(int index, const std::string& label, GripFrame* f) {
    render::Renderer& renderer = ThreadRenderer(*world_, options_.high_quality);
    renderer.SetLightScale(scenario_.perturbations.lighting);
    renderer.SetEdits({});  // the model's view: no visual factor of an earlier episode
    auto image = std::make_shared<Image>(
        renderer.Rgb(sim_.data(), options_.camera, options_.width, options_.height));
    const std::string target = world_->Name(mjOBJ_BODY, piece_);
    loop::Frame frame{index, label, nullptr};
    if (images_.evidence) {
      const render::Segmentation seg =
          renderer.Segment(sim_.data(), options_.camera, options_.width, options_.height);
      f->visible = meter_.Measure(target, seg.Count(piece_), sim_.data());
      frame.labels =
          TargetAndGripperLabels(*world_, seg, target, scenario_.arm == loop::Arm::kLeft);
    }
    if (images_.annotate) {
      AnnotateTcpsAndTarget(image.get(), *world_, sim_.data(), options_.camera,
                            {LeftTcp(), RightTcp()}, target, {});
    }
    frame.image = std::move(image);
    return frame;
  }

  int LeftTcp() const { return world_->SiteId(robot::NextageArmSpec(robot::Arm::kLeft).tcp_site); }
  int RightTcp() const {
    return world_->SiteId(robot::NextageArmSpec(robot::Arm::kRight).tcp_site);
  }

  std::shared_ptr<const sim::World> world_;
  mutable VisibleFractionMeter meter_;  // after world_, which it reads
  MujocoEnvironmentOptions options_;
  loop::Scenario scenario_;
  loop::ImageOptions images_;
  sim::Sim sim_;
  robot::ArmModel arm_;
  GripLimits limits_;
  int piece_ = -1;
  double piece_weight_n_ = 0;
  GripSetting current_;
  GripSetting step_start_setting_;
  std::optional<GripMeasurement> pending_;  // the last execution's, until a capture takes it
  loop::ScenarioStep expectation_;
  int step_start_frame_ = 0;
  int last_frame_ = 0;
  std::vector<GripFrame> frames_;
  std::vector<loop::Candidate> none_;
  std::vector<loop::GraspInfo> grasps_;
  std::vector<loop::ToolInfo> tools_;
};

}  // namespace

std::unique_ptr<loop::Environment> MujocoEnvironmentFactory::MakeGrip(
    const loop::Scenario& scenario, const loop::ImageOptions& images) const {
  return std::make_unique<MujocoGripEnvironment>(world_, options_, scenario, images,
                                                 covered_.get());
}

}  // namespace replanbench::env
