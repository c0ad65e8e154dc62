#include "replanbench/env/kinematic_environment.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "replanbench/common/check.h"
#include "replanbench/common/error.h"
#include "replanbench/common/rng.h"
#include "replanbench/env/grip_rules.h"
#include "replanbench/env/judge_rules.h"
#include "replanbench/env/registry.h"
#include "replanbench/loop/failure.h"

namespace replanbench::env {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr double kPixelsPerMetre = 400.0;
constexpr double kSlip = 0.03;

const std::vector<loop::ToolInfo>& ToolCatalogue() {
  static const std::vector<loop::ToolInfo> tools = {
      {"driver_2", "electric screwdriver with a 2 mm hex bit (for M2.5 socket screws)", 2.0},
      {"driver_2_5", "electric screwdriver with a 2.5 mm hex bit (for M3 socket screws)", 2.5},
      {"driver_3", "electric screwdriver with a 3 mm hex bit (for M4 socket screws)", 3.0},
      {"driver_4", "electric screwdriver with a 4 mm hex bit (for M5 socket screws)", 4.0},
      {"driver_5", "electric screwdriver with a 5 mm hex bit (for M6 socket screws)", 5.0},
      {"driver_6", "electric screwdriver with a 6 mm hex bit (for M8 socket screws)", 6.0}};
  return tools;
}

// the state the judges compare between frames
struct State {
  std::array<double, 3> grasp{};  // p_I of the acting gripper
  bool piece_held = true;         // fixation: the gripper holds the piece
  std::string held;               // tool in the gripper ("" none)
  bool handed_over = false;
  std::vector<std::string> dropped;
  GripSetting grip;                        // grip: the setting the piece is held with
  std::optional<GripMeasurement> gripped;  // grip: what the last played setting measured
};

struct Rgb {
  std::uint8_t r, g, b;
};

class KinematicEnvironment : public loop::Environment,
                             public loop::PromptFacts,
                             public loop::OracleFacts,
                             public loop::Forger {
 public:
  KinematicEnvironment(const loop::Scenario& scenario, std::uint64_t seed,
                       const loop::ImageOptions& images)
      : scenario_(scenario), images_(images), seed_(seed) {
    // the cell's keyframes, as the MuJoCo environment refuses any other
    const auto& names = KinematicEnvironmentFactory::kKeyframes;
    if (std::find(names.begin(), names.end(), scenario.start_keyframe) == names.end()) {
      std::string list;
      for (const char* k : names) list += std::string(list.empty() ? "" : ", ") + "'" + k + "'";
      throw InputError(scenario.file + ": at $.start_keyframe: no keyframe named '" +
                       scenario.start_keyframe + "' (the stand-in plays the cell's " + list + ")");
    }
    if (images.second_view) {
      throw InputError(scenario.file + ": the second view (loop option second_view) needs the " +
                       "mujoco backend (the stand-in has no head camera)");
    }
    if (!scenario.perturbations.visual.Nominal()) {
      throw InputError(scenario.file + ": at $.perturbations: expected no visual factors " +
                       "(occlusion, camera, contrast, light direction or colour) with the " +
                       "kinematic backend, found " +
                       loop::VisualFactorsJson(scenario.perturbations).dump() +
                       " (the MuJoCo cell draws them)");
    }
    if (scenario.task == loop::TaskKind::kFixation) {
      MakeGrasps();
    } else if (scenario.task == loop::TaskKind::kGrip) {
      if (!scenario.grip_start) {
        throw InputError(scenario.file +
                         ": at $.grip_start: a grip scenario needs its start setting");
      }
      state_.grip = *scenario.grip_start;
    } else {
      tools_ = ToolCatalogue();
      for (const loop::ToolInfo& t : tools_) candidates_.push_back({t.name, t.characteristics});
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
    return first_grasp_;
  }
  std::optional<loop::GraspInfo> CurrentGrasp() const override {
    if (scenario_.task != loop::TaskKind::kFixation) return std::nullopt;
    loop::GraspInfo g = first_grasp_;
    g.id = current_id_;
    g.p_I = state_.grasp;
    return g;
  }
  std::string CurrentTool() const override { return state_.handed_over ? state_.held : ""; }
  std::optional<GripLimits> GripRanges() const override {
    if (scenario_.task != loop::TaskKind::kGrip) return std::nullopt;
    return StandInGripLimits();
  }
  std::optional<GripSetting> CurrentGrip() const override {
    if (scenario_.task != loop::TaskKind::kGrip) return std::nullopt;
    return state_.grip;
  }

  void BeginStep(int step, const loop::ScenarioStep& expectation) override {
    step_ = step;
    expectation_ = expectation;
    step_start_frame_ = last_frame_;
    expected_tool_.clear();
    if (expectation.tool)
      expected_tool_ = ExpectedToolFor(tools_, *expectation.tool, CurrentTool());
    start_state_ = state_;
  }

  std::vector<loop::CandidateFact> CandidateFacts() const override {
    std::vector<loop::CandidateFact> out;
    if (!expectation_.displacement) return out;
    const loop::DisplacementExpectation& e = *expectation_.displacement;
    for (const loop::GraspInfo& g : grasps_) {
      out.push_back(MakeCandidateFact(g.id, g.p_I[e.axis], start_state_.grasp[e.axis], e.sign,
                                      travel_[e.axis], e.min_fraction));
    }
    return out;
  }

  std::string ExpectedTool() const override { return expected_tool_; }

  loop::JudgeResult JudgeSelection(const loop::Selection& selection) const override {
    if (expectation_.grip) {
      return JudgeGripSelection(selection, start_state_.grip, *expectation_.grip,
                                StandInGripLimits());
    }
    return JudgeStepSelection(
        selection, scenario_.task, [this](const std::string& t) { return ToolFits(t); },
        expected_tool_, CandidateFacts());
  }

  loop::TransitionJudgement JudgeTransition(int from, int to) const override {
    loop::TransitionJudgement j;
    const State& a = frames_.at(from);
    const State& b = frames_.at(to);
    nlohmann::json detail;
    if (expectation_.grip) {
      return JudgeGripTransition(a.grip, b.grip, b.gripped, *expectation_.grip,
                                 StandInGripLimits());
    }
    if (expectation_.displacement) {
      const loop::DisplacementExpectation& e = *expectation_.displacement;
      const double d = (b.grasp[e.axis] - a.grasp[e.axis]) * e.sign;
      j.measure = d / travel_[e.axis];
      j.ok = j.measure >= e.min_fraction && b.piece_held;
      detail = {{"axis", std::string(1, static_cast<char>('x' + e.axis))},
                {"sign", e.sign},
                {"displacement_m", d},
                {"travel_fraction", j.measure},
                {"min_fraction", e.min_fraction},
                {"held", b.piece_held}};
    } else if (expectation_.tool) {
      j.ok = b.handed_over && ToolFits(b.held);
      j.measure = j.ok ? 1 : 0;
      detail = {{"held", b.handed_over ? b.held : ""}, {"expected", expected_tool_}};
      if (expectation_.tool->relation) {
        detail["relation"] = ToolRelationName(*expectation_.tool->relation);
      }
    }
    j.detail_json = detail.dump();
    return j;
  }

  int StepStartFrame() const override { return step_start_frame_; }
  int LastFrame() const override { return last_frame_; }

  double VisibleFraction(int frame) const override { return visible_.at(frame); }
  double LightingScale() const override { return scenario_.perturbations.lighting; }

  loop::Selection ForgeSelection(loop::ForgedInput inject) override {
    loop::Selection s;
    s.reason = std::string("forged (") + loop::ForgedInputName(inject) + ")";
    if (inject == loop::ForgedInput::kWrongTool) {
      s.ids = {WrongTool()};
    } else {
      s.ids = ForgedFixationIds(CandidateFacts(), inject);
    }
    s.raw = "forged";
    return s;
  }

  loop::ExecutionResult ForgeExecution(loop::ForgedInput inject) override {
    if (inject == loop::ForgedInput::kNoExecution) return {false, "", "forged: nothing executed"};
    if (inject == loop::ForgedInput::kWrongTool) {
      const std::string tool = WrongTool();
      HandOver(tool);
      return {true, tool, "forged: wrong tool handed over"};
    }
    const std::string id = MostOpposite();
    MoveTo(id);
    return {true, id, "forged: moved against the instruction"};
  }

  loop::ExecutionResult Execute(const loop::ExecuteRequest& request) override {
    const std::string& target = request.selection->ids.front();
    FaultKind fault = FaultKind::kNone;
    for (const loop::Fault& f : scenario_.perturbations.faults) {
      if (f.step == request.step && f.attempt == request.attempt) fault = f.kind;
    }
    loop::ExecutionResult r{true, target, "ok"};
    if (scenario_.task == loop::TaskKind::kGrip) {
      PlayGrip(target, fault, &r);
    } else if (scenario_.task == loop::TaskKind::kTools) {
      std::string tool = target;
      if (fault == FaultKind::kWrongCandidate) tool = NeighbourTool(target);
      if (fault == FaultKind::kMissedPick) {
        // the held tool went back, the gripper closed on nothing
        state_.held.clear();
        state_.handed_over = false;
        loop::ExecutionResult missed{false, "", "fault missed_pick injected: nothing picked"};
        missed.failure_kind = loop::InjectedFailureKind(fault);
        return missed;
      }
      HandOver(tool);
      r.executed_id = tool;
      if (fault == FaultKind::kBlockedMotion) state_.handed_over = false;
      if (fault == FaultKind::kGraspSlip) {
        state_.dropped.push_back(state_.held);
        state_.held.clear();
        state_.handed_over = false;
      }
    } else {
      std::string id = target;
      if (fault == FaultKind::kWrongCandidate) id = OtherCandidate(target);
      const std::array<double, 3> before = state_.grasp;
      MoveTo(id);
      r.executed_id = id;
      if (fault == FaultKind::kBlockedMotion) {
        for (int i = 0; i < 3; ++i) state_.grasp[i] = 0.5 * (before[i] + state_.grasp[i]);
        r.executed = false;
      }
      if (fault == FaultKind::kGraspSlip || fault == FaultKind::kMissedPick)
        state_.piece_held = false;
      if (fault == FaultKind::kMissedPick) r.executed = false;
    }
    if (fault != FaultKind::kNone)
      r.detail = std::string("fault ") + FaultKindName(fault) + " injected";
    // the stand-in's only failures are the injected faults (and a grip that lost the piece)
    if (fault != FaultKind::kNone || scenario_.task != loop::TaskKind::kGrip) {
      r.failure_kind = loop::InjectedFailureKind(fault);
    }
    return r;
  }

  loop::Frame Capture(int index, const std::string& label) override {
    auto image = std::make_shared<Image>(Render());
    if (static_cast<int>(frames_.size()) <= index) {
      frames_.resize(index + 1);
      visible_.resize(index + 1, 1.0);
    }
    frames_[index] = state_;
    visible_[index] = visible_now_;
    last_frame_ = index;
    loop::Frame frame{index, label, image};
    frame.labels = std::make_shared<const LabelMask>(std::move(labels_now_));
    return frame;
  }

 private:
  void MakeGrasps() {
    Rng rng(DeriveSeed(seed_, 0, "kinematic.candidates"));
    const int n = 10 + static_cast<int>(rng.UniformInt(11));
    const double side = scenario_.arm == loop::Arm::kLeft ? 1.0 : -1.0;
    for (int i = 0; i < n; ++i) {
      loop::GraspInfo g;
      g.id = std::to_string(i);
      g.p_I = {rng.Uniform(-0.12, 0.12), rng.Uniform(-0.08, 0.08),
               0.35 + 0.01 * rng.Uniform(-1, 1)};
      const double yaw = 0.2 * rng.Uniform(-1, 1);
      g.q_I = {0.0, std::sin(0.5 * (side * 1.5708 + yaw)), 0.0,
               std::cos(0.5 * (side * 1.5708 + yaw))};
      grasps_.push_back(g);
    }
    std::array<double, 3> lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
    for (const loop::GraspInfo& g : grasps_) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], g.p_I[a]);
        hi[a] = std::max(hi[a], g.p_I[a]);
      }
    }
    for (int a = 0; a < 3; ++a) travel_[a] = std::max(hi[a] - lo[a], 1e-3);
    // the start grasp: the candidate nearest the centre of the face
    std::size_t best = 0;
    for (std::size_t i = 1; i < grasps_.size(); ++i) {
      auto r2 = [](const loop::GraspInfo& g) { return g.p_I[0] * g.p_I[0] + g.p_I[1] * g.p_I[1]; };
      if (r2(grasps_[i]) < r2(grasps_[best])) best = i;
    }
    first_grasp_ = grasps_[best];
    current_id_ = first_grasp_.id;
    state_.grasp = first_grasp_.p_I;
    for (const loop::GraspInfo& g : grasps_) candidates_.push_back({g.id, ""});
    funnel_.sampled = 100;
    funnel_.plannable = n;
    funnel_.reachable = n + static_cast<int>(rng.UniformInt(8));
    funnel_.collision_free = *funnel_.reachable + static_cast<int>(rng.UniformInt(20));
  }

  // the stand-in's grip: the setting is taken, the worker's action applied (grip_rules.h)
  void PlayGrip(const std::string& target, FaultKind fault, loop::ExecutionResult* r) {
    const std::optional<GripSetting> setting = ParseGripId(target);
    RB_CHECK(setting.has_value() && expectation_.grip.has_value());
    state_.grip = *setting;
    GripMeasurement m = StandInGrip(*setting, expectation_.grip->requirement);
    if (fault == FaultKind::kGraspSlip || fault == FaultKind::kMissedPick) {
      m.slip_mm = kStandInPadLength;
      m.held = false;
    }
    state_.gripped = m;
    state_.piece_held = m.held;
    r->grip = m;
    r->detail = GripMeasurementText(m);
    if (!m.held && fault == FaultKind::kNone) r->failure_kind = FailureKind::kDrop;
  }

  double SizeOf(const std::string& tool) const { return ToolSize(tools_, tool); }

  bool ToolFits(const std::string& tool) const {
    return ToolFitsExpectation(tools_, expectation_.tool,
                               start_state_.handed_over ? start_state_.held : "", tool);
  }

  // the tool farthest in size from the expected one
  std::string WrongTool() const {
    return ForgedWrongTool(
        tools_, [this](const std::string& t) { return ToolFits(t); }, expected_tool_, "");
  }

  std::string NeighbourTool(const std::string& tool) const {
    for (std::size_t i = 0; i < tools_.size(); ++i) {
      if (tools_[i].name == tool) return tools_[i + 1 < tools_.size() ? i + 1 : i - 1].name;
    }
    return tool;
  }

  // the next candidate of O after `id` (a deterministic wrong candidate)
  std::string OtherCandidate(const std::string& id) const {
    for (std::size_t i = 0; i < grasps_.size(); ++i) {
      if (grasps_[i].id == id) return grasps_[(i + 1) % grasps_.size()].id;
    }
    return id;
  }

  std::string MostOpposite() const {
    std::vector<loop::CandidateFact> facts = CandidateFacts();
    RB_CHECK(!facts.empty());
    auto it = std::min_element(facts.begin(), facts.end(),
                               [](const loop::CandidateFact& a, const loop::CandidateFact& b) {
                                 return a.displacement_m < b.displacement_m;
                               });
    return it->id;
  }

  void MoveTo(const std::string& id) {
    for (const loop::GraspInfo& g : grasps_) {
      if (g.id == id) {
        state_.grasp = g.p_I;
        state_.piece_held = true;
        current_id_ = id;
        return;
      }
    }
  }

  void HandOver(const std::string& tool) {
    state_.held = tool;
    state_.handed_over = true;
  }

  // drawing: the grip's pads (their box, moved by the slip; their shade, by the force)
  Rgb GripPads(int* x0, int* y0, int* x1, int* y1) const {
    const int half = 4 + static_cast<int>(std::lround(state_.grip.width_mm / 10.0));
    const int slip = static_cast<int>(std::lround(state_.gripped ? state_.gripped->slip_mm : 0));
    *x0 = 74 + slip;
    *y0 = 60 - half - 4;
    *x1 = 86 + slip;
    *y1 = 60 + half + 4;
    const int blue = 40 + static_cast<int>(std::lround(1.5 * state_.grip.force_n));
    return Rgb{30, 60, static_cast<std::uint8_t>(std::clamp(blue, 0, 255))};
  }

  Image Render() {
    Image img(kWidth, kHeight, 3);
    const double light = scenario_.perturbations.lighting;
    auto shade = [&](Rgb c) {
      auto s = [&](std::uint8_t v) {
        return static_cast<std::uint8_t>(std::clamp(std::lround(v * light), 0L, 255L));
      };
      return Rgb{s(c.r), s(c.g), s(c.b)};
    };
    // evidence labels: what each pixel shows last (a later rect paints over them)
    labels_now_ = LabelMask(kWidth, kHeight);
    auto rect = [&](int x0, int y0, int x1, int y1, Rgb c, std::vector<std::uint8_t>* mask,
                    std::uint8_t bits = 0) {
      const Rgb s = shade(c);
      for (int y = std::max(0, y0); y < std::min(kHeight, y1); ++y) {
        for (int x = std::max(0, x0); x < std::min(kWidth, x1); ++x) {
          std::uint8_t* p = img.At(x, y);
          p[0] = s.r;
          p[1] = s.g;
          p[2] = s.b;
          if (mask) (*mask)[y * kWidth + x] = 1;
          labels_now_.bits[y * kWidth + x] = bits;
        }
      }
    };
    auto outline = [&](int x0, int y0, int x1, int y1, Rgb c) {
      rect(x0, y0, x1, y0 + 1, c, nullptr);
      rect(x0, y1 - 1, x1, y1, c, nullptr);
      rect(x0, y0, x0 + 1, y1, c, nullptr);
      rect(x1 - 1, y0, x1, y1, c, nullptr);
    };
    auto col = [](double x_I) { return static_cast<int>(std::lround(80 + x_I * kPixelsPerMetre)); };
    auto row = [](double y_I) { return static_cast<int>(std::lround(60 - y_I * kPixelsPerMetre)); };

    rect(0, 0, kWidth, kHeight, {96, 96, 104}, nullptr);      // the cell
    rect(0, 100, kWidth, kHeight, {150, 130, 100}, nullptr);  // the bench
    std::vector<std::uint8_t> target(kWidth * kHeight, 0);
    int tx0 = 0, ty0 = 0, tx1 = 0, ty1 = 0;
    Rgb grip_pad{};
    if (scenario_.task == loop::TaskKind::kGrip) {
      // the held piece across the image, the pads at the commanded opening, shaded by force
      rect(20, 56, 140, 64, {190, 190, 195}, nullptr);
      grip_pad = GripPads(&tx0, &ty0, &tx1, &ty1);
      rect(tx0, ty0, tx1, ty0 + 4, grip_pad, &target, LabelMask::kTarget | LabelMask::kGripper);
      rect(tx0, ty1 - 4, tx1, ty1, grip_pad, &target, LabelMask::kTarget | LabelMask::kGripper);
    } else if (scenario_.task == loop::TaskKind::kFixation) {
      // the camera faces the robot from the worker's side: the robot's left (+x_I) is drawn
      // on the image's right
      rect(col(-0.14), row(0.10), col(0.14), row(-0.10), {190, 190, 195}, nullptr);  // frame
      const int gx = col(state_.grasp[0]), gy = row(state_.grasp[1]);
      tx0 = gx - 5;
      ty0 = gy - 5;
      tx1 = gx + 5;
      ty1 = gy + 5;
      if (!images_.occlusion_free) {
        // the arm, from the shoulder above the image to the gripper
        const int sx = scenario_.arm == loop::Arm::kLeft ? 140 : 20;
        for (int k = 0; k <= 40; ++k) {
          const int x = sx + (gx - sx) * k / 40, y = (gy - 6) * k / 40;
          rect(x - 2, y - 2, x + 2, y + 2, {60, 60, 70}, nullptr);
        }
      }
      // the acting gripper, drawn open (light) when it lost the piece
      rect(tx0, ty0, tx1, ty1, state_.piece_held ? Rgb{30, 60, 160} : Rgb{120, 150, 230}, &target,
           LabelMask::kTarget | LabelMask::kGripper);
      const int ox = scenario_.arm == loop::Arm::kLeft ? 20 : 140;
      rect(ox - 5, 30, ox + 5, 40, {30, 60, 160}, nullptr);  // the other gripper, idle
    } else {
      // the stand with six slots, the handover spot at the bottom right
      for (std::size_t i = 0; i < tools_.size(); ++i) {
        const int x = 20 + static_cast<int>(i) * 22;
        rect(x - 8, 20, x + 8, 24, {70, 70, 70}, nullptr);
        const bool present = !(state_.held == tools_[i].name) &&
                             std::find(state_.dropped.begin(), state_.dropped.end(),
                                       tools_[i].name) == state_.dropped.end();
        const int w = 2 + static_cast<int>(tools_[i].size_mm);
        if (present) rect(x - w / 2, 24, x + w / 2 + 1, 60, {230, 230, 225}, nullptr);
      }
      if (!state_.held.empty()) {
        const int w = 2 + static_cast<int>(SizeOf(state_.held));
        const int x = state_.handed_over ? 130 : 80;
        tx0 = x - w / 2;
        ty0 = 70;
        tx1 = x + w / 2 + 1;
        ty1 = 98;
        rect(tx0, ty0, tx1, ty1, {230, 230, 225}, &target, LabelMask::kTarget);
        rect(x - 6, 64, x + 6, 72, {30, 60, 160}, nullptr, LabelMask::kGripper);  // its gripper
      }
    }
    // occluders: boxes in W, drawn in the instruction-frame projection (x_I = y_W, y_I = z_W)
    for (const loop::Occluder& o : scenario_.perturbations.occluders) {
      const int x0 = col(o.pos[1] - o.half_size[1]), x1 = col(o.pos[1] + o.half_size[1]);
      const int y0 = row(o.pos[2] + o.half_size[2]), y1 = row(o.pos[2] - o.half_size[2]);
      rect(x0, y0, x1, y1, {40, 40, 40}, nullptr);
    }
    if (images_.annotate && tx1 > tx0) outline(tx0 - 2, ty0 - 2, tx1 + 2, ty1 + 2, {230, 40, 40});
    // visible fraction of the target: its pixels not painted over afterwards
    int total = 0, visible = 0;
    const Rgb target_colour =
        shade(scenario_.task == loop::TaskKind::kGrip       ? grip_pad
              : scenario_.task != loop::TaskKind::kFixation ? Rgb{230, 230, 225}
              : state_.piece_held                           ? Rgb{30, 60, 160}
                                                            : Rgb{120, 150, 230});
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        if (!target[y * kWidth + x]) continue;
        ++total;
        const std::uint8_t* p = img.At(x, y);
        if (p[0] == target_colour.r && p[1] == target_colour.g && p[2] == target_colour.b) {
          ++visible;
        }
      }
    }
    visible_now_ = total ? static_cast<double>(visible) / total : 1.0;
    return img;
  }

  loop::Scenario scenario_;
  loop::ImageOptions images_;
  std::uint64_t seed_;
  std::vector<loop::Candidate> candidates_;
  std::vector<loop::GraspInfo> grasps_;
  std::vector<loop::ToolInfo> tools_;
  loop::Funnel funnel_;
  std::array<double, 3> travel_{1, 1, 1};
  loop::GraspInfo first_grasp_;
  std::string current_id_;
  State state_;
  State start_state_;
  loop::ScenarioStep expectation_;
  std::string expected_tool_;
  int step_ = -1;
  int step_start_frame_ = 0;
  int last_frame_ = 0;
  std::vector<State> frames_;
  std::vector<double> visible_;
  double visible_now_ = 1.0;
  LabelMask labels_now_;  // the last Render's evidence labels
};

}  // namespace

std::unique_ptr<loop::Environment> KinematicEnvironmentFactory::Make(
    const loop::Scenario& scenario, std::uint64_t seed, const loop::ImageOptions& images) const {
  return std::make_unique<KinematicEnvironment>(scenario, seed, images);
}

std::string KinematicEnvironmentFactory::Backend() const {
  return EnvKindName(EnvKind::kKinematic);
}

}  // namespace replanbench::env
