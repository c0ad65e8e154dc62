#include "replanbench/loop/vlm_models.h"

#include "replanbench/common/grip.h"
#include "replanbench/common/rng.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/answer.h"
#include "replanbench/vlm/wire.h"

namespace replanbench::loop {
namespace {

vlm::GraspText ToText(const GraspInfo& g) { return vlm::GraspText{g.id, g.p_I, g.q_I}; }

std::uint64_t SampleSeed(const EpisodeModelContext& c, int step, int attempt, const char* role) {
  return DeriveSeed(c.episode_seed, static_cast<std::uint64_t>(step) * 1000 + attempt, role);
}

// the prompt facts every role shares: grasps / tools in prompt order
void FillCandidates(const EpisodeModelContext& c, vlm::PromptInputs* in) {
  const PromptFacts& env = *c.prompt;
  if (c.scenario->task == TaskKind::kFixation) {
    if (auto g = env.FirstGrasp()) in->first_grasp = ToText(*g);
    if (auto g = env.CurrentGrasp()) in->current_grasp = ToText(*g);
    for (const std::string& id : c.prompt_order) {
      for (const GraspInfo& g : env.Grasps()) {
        if (g.id == id) in->candidates.push_back(ToText(g));
      }
    }
  } else if (c.scenario->task == TaskKind::kGrip) {
    in->current_grip = env.CurrentGrip();
    in->grip_limits = env.GripRanges();
  } else {
    for (const std::string& id : c.prompt_order) {
      for (const ToolInfo& t : env.Tools()) {
        if (t.name == id) in->tools.push_back(vlm::ToolText{t.name, t.characteristics});
      }
    }
    in->current_tool = env.CurrentTool();
  }
}

nlohmann::json ParsedJson(vlm::Role role, const vlm::Answer& a) {
  switch (role) {
    case vlm::Role::kSelectFixation:
      return {{"ids", a.ids}, {"reason", a.reason}};
    case vlm::Role::kSelectTools:
      return {{"tool", a.tool}, {"reason", a.reason}};
    case vlm::Role::kSelectGrip:
      if (!a.grip) break;
      return {{"width_mm", a.grip->width_mm}, {"force_n", a.grip->force_n}, {"reason", a.reason}};
    case vlm::Role::kInternal:
    case vlm::Role::kExternal:
      break;
  }
  return {{"verdict", vlm::VerdictName(a.verdict)}, {"reason", a.reason}};
}

// which grip rule a rejected proposal breaks, from the selection judge's detail
// (env/grip_rules.h): "direction" or "size"
std::string GripRuleBroken(const JudgeResult& judged) {
  const nlohmann::json d = nlohmann::json::parse(judged.detail, nullptr, false);
  if (d.is_object() && d.value("direction_ok", true) && !d.value("size_ok", true)) return "size";
  return "direction";
}

// the call, logged as a store row
vlm::Response CallAndLog(vlm::Client& client, const vlm::Request& request,
                         const EpisodeModelContext& c, int step, int attempt, const char* role) {
  vlm::Response r = client.Call(request);
  store::ModelCallRecord rec;
  rec.role = role;
  rec.backend = vlm::ProviderName(client.config().provider);
  rec.model_id = r.model.empty() ? client.config().model : r.model;
  rec.request_hash = !r.cassette_key.empty()
                         ? r.cassette_key
                         : vlm::CassetteKey(vlm::BuildWireRequest(client.config(), request));
  rec.prompt_template_hash = request.template_hash;
  rec.latency_s = r.latency_s;
  rec.latency_modelled = r.latency_modelled;
  rec.prompt_tokens = r.usage.prompt_tokens;
  rec.completion_tokens = r.usage.completion_tokens;
  rec.reasoning_tokens = r.usage.reasoning_tokens;
  rec.raw_answer = r.raw_text;
  rec.parsed_json = r.ok() ? ParsedJson(request.role, r.answer).dump() : "";
  rec.outcome_class = vlm::OutcomeName(r.outcome);
  rec.error = r.error;
  rec.http_attempts = r.http_attempts;
  if (request.oracle && request.oracle->evidence) {
    rec.evidence_json = EvidenceJson(*request.oracle->evidence);
  }
  c.calls->Add(step, attempt, std::move(rec));
  return r;
}

// transport and HTTP failures are infrastructure; every other failed answer is a bad answer
bool Infrastructure(const vlm::Response& r) {
  return r.outcome == vlm::Outcome::kTransport || r.outcome == vlm::Outcome::kHttpError;
}

tl::unexpected<Error> InfraError(const vlm::Response& r, const char* role) {
  return MakeError(
      r.outcome == vlm::Outcome::kTransport ? ErrorCode::kTransport : ErrorCode::kHttpStatus,
      std::string(role) + " model call failed (" + vlm::OutcomeName(r.outcome) + "): " + r.error);
}

Result<Verdict> ToVerdict(const vlm::Response& r, const char* role) {
  if (Infrastructure(r)) return InfraError(r, role);
  Verdict v;
  v.raw = r.raw_text;
  v.parsed = r.ok() && r.answer.verdict != vlm::Verdict::kNone;
  v.yes = v.parsed && r.answer.verdict == vlm::Verdict::kYes;
  v.reason = r.answer.reason;
  return v;
}

class VlmSelector : public Selector {
 public:
  VlmSelector(vlm::Client& client, const vlm::PromptSet& prompts, EpisodeModelContext c)
      : client_(client), prompts_(prompts), c_(std::move(c)) {}

  Result<Selection> Select(const SelectionRequest& q) override {
    const vlm::Role role = q.task == TaskKind::kFixation ? vlm::Role::kSelectFixation
                           : q.task == TaskKind::kTools  ? vlm::Role::kSelectTools
                                                         : vlm::Role::kSelectGrip;
    vlm::PromptInputs in;
    const PromptView view = q.context->View();
    in.instruction = view.instruction;
    in.history = view.history;
    in.feedback = view.feedback;
    FillCandidates(c_, &in);
    in.current_image = q.image->image;
    vlm::Request request =
        prompts_.Render(vlm::PromptSet::NameFor(role, TaskKindName(q.task)), role, in);
    vlm::Oracle oracle;
    if (c_.oracle && q.task == TaskKind::kFixation) {
      for (const CandidateFact& f : c_.oracle->CandidateFacts()) {
        oracle.candidates.push_back({f.id, f.displacement_m, f.travel_fraction, f.valid});
      }
    } else if (c_.oracle && q.task == TaskKind::kTools) {
      oracle.expected_tool = c_.oracle->ExpectedTool();
    }
    request.oracle = oracle;
    request.sample_seed = SampleSeed(c_, q.step, q.attempt, "selection");
    const vlm::Response r = CallAndLog(client_, request, c_, q.step, q.attempt, "selection");
    if (Infrastructure(r)) return InfraError(r, "selection");

    Selection s;
    s.raw = r.raw_text;
    vlm::Answer answer = r.answer;
    bool parsed = r.ok();
    if (r.outcome == vlm::Outcome::kInvalidIds) {
      // keep the ids so that format validation names the offending one
      vlm::ParseResult again = vlm::ParseAnswer(role, r.raw_text, r.finish_reason, {});
      if (again.outcome == vlm::Outcome::kOk) {
        answer = again.answer;
        parsed = true;
      }
    }
    if (!parsed) {
      s.parsed = false;
      s.parse_error = std::string(vlm::OutcomeName(r.outcome)) + ": " + r.error;
      return s;
    }
    if (role == vlm::Role::kSelectGrip) {
      s.ids = {answer.grip ? GripId(*answer.grip) : ""};
    } else {
      s.ids =
          role == vlm::Role::kSelectFixation ? answer.ids : std::vector<std::string>{answer.tool};
    }
    s.reason = answer.reason;
    return s;
  }

 private:
  vlm::Client& client_;
  const vlm::PromptSet& prompts_;
  EpisodeModelContext c_;
};

class VlmInternal : public InternalChecker {
 public:
  VlmInternal(vlm::Client& client, const vlm::PromptSet& prompts, EpisodeModelContext c)
      : client_(client), prompts_(prompts), c_(std::move(c)) {}

  Result<Verdict> Check(const InternalRequest& q) override {
    vlm::PromptInputs in;
    in.instruction = *q.instruction;
    FillCandidates(c_, &in);
    in.proposal.reason = q.selection->reason;
    if (q.task == TaskKind::kFixation) {
      in.proposal.ids = q.selection->ids;
    } else if (q.task == TaskKind::kGrip) {
      if (!q.selection->ids.empty()) in.proposal.grip = ParseGripId(q.selection->ids.front());
    } else if (!q.selection->ids.empty()) {
      in.proposal.tool = q.selection->ids.front();
    }
    in.current_image = q.image->image;
    vlm::Request request =
        prompts_.Render(vlm::PromptSet::NameFor(vlm::Role::kInternal, TaskKindName(q.task)),
                        vlm::Role::kInternal, in);
    vlm::Oracle oracle;
    const JudgeResult judged = c_.truth->JudgeSelection(*q.selection);
    oracle.proposal_consistent = judged.ok;
    if (q.task == TaskKind::kGrip && !judged.ok) oracle.grip_error = GripRuleBroken(judged);
    if (c_.oracle && q.task == TaskKind::kFixation) {
      for (const CandidateFact& f : c_.oracle->CandidateFacts()) {
        oracle.candidates.push_back({f.id, f.displacement_m, f.travel_fraction, f.valid});
      }
    }
    request.oracle = oracle;
    request.sample_seed = SampleSeed(c_, q.step, q.attempt, "internal");
    return ToVerdict(CallAndLog(client_, request, c_, q.step, q.attempt, "internal"), "internal");
  }

 private:
  vlm::Client& client_;
  const vlm::PromptSet& prompts_;
  EpisodeModelContext c_;
};

class VlmExternal : public ExternalChecker {
 public:
  VlmExternal(vlm::Client& client, const vlm::PromptSet& prompts, EpisodeModelContext c)
      : client_(client), prompts_(prompts), c_(std::move(c)) {}

  Result<Verdict> Check(const ExternalRequest& q) override {
    vlm::PromptInputs in;
    in.instruction = *q.instruction;
    // the template's before image is the last of the frames given (x_t, or the initial one)
    in.before_image = q.before.back()->image;
    in.after_image = q.after->image;
    vlm::Request request =
        prompts_.Render(vlm::PromptSet::NameFor(vlm::Role::kExternal, TaskKindName(q.task)),
                        vlm::Role::kExternal, in);
    std::vector<vlm::ContentPart> extra;
    if (q.before.size() > 1) {
      extra.push_back(vlm::ContentPart::Text(
          "<figure_0> The environment before the first attempt at this instruction:\n"));
      extra.push_back(vlm::ContentPart::Picture(q.before.front()->image));
    }
    // the second view: the head camera's pictures of the same two moments
    const Frame& head_before = *q.before.back();
    const bool second = head_before.second_image && q.after->second_image;
    if (second) {
      extra.push_back(vlm::ContentPart::Text(
          "<figure_h0> A second view, from the robot's head camera above the bench, of the "
          "same moment as the before image (the images named in the instructions below are "
          "the webcam's):\n"));
      extra.push_back(vlm::ContentPart::Picture(head_before.second_image));
      extra.push_back(vlm::ContentPart::Text(
          "<figure_h1> The head camera's view of the same moment as the after image:\n"));
      extra.push_back(vlm::ContentPart::Picture(q.after->second_image));
    }
    if (q.history) {
      std::string text = "- Previous action history:";
      const auto lines = q.history->Lines(0, q.history->entries().size());
      if (lines.empty()) text += " (none)";
      for (const std::string& l : lines) text += "\n  - " + l;
      extra.push_back(vlm::ContentPart::Text(text + "\n"));
    }
    request.user_content.insert(request.user_content.begin(), extra.begin(), extra.end());
    vlm::Oracle oracle;
    if (q.grip) {
      // beyond the paper: the gripper's own measurements, after the instruction
      request.user_content.push_back(
          vlm::ContentPart::Text("- " + GripMeasurementText(*q.grip) + "\n"));
      oracle.grip_measurements_shown = true;
    }
    oracle.execution_succeeded =
        c_.truth->JudgeTransition(q.before.front()->index, q.after->index).ok;
    // the evidence on the two images the template shows, measured by the harness
    static const LabelMask kNoLabels;
    const Frame& shown_before = *q.before.back();
    ImageEvidence evidence = MeasureImageEvidence(
        *shown_before.image, shown_before.labels ? *shown_before.labels : kNoLabels,
        *q.after->image, q.after->labels ? *q.after->labels : kNoLabels);
    if (c_.oracle) {
      oracle.visible_fraction_before = c_.oracle->VisibleFraction(q.before.front()->index);
      oracle.visible_fraction_after = c_.oracle->VisibleFraction(q.after->index);
      oracle.lighting_scale = c_.oracle->LightingScale();
      evidence.target_visible_before = c_.oracle->VisibleFraction(shown_before.index);
      evidence.target_visible_after = oracle.visible_fraction_after;
      evidence.lighting_scale = oracle.lighting_scale;
      evidence.visual_json = c_.oracle->VisualJson(shown_before.index, q.after->index);
    }
    if (second) {
      // where the store keeps the second view's pictures (images.sha256)
      nlohmann::json v = evidence.visual_json.empty() ? nlohmann::json::object()
                                                      : nlohmann::json::parse(evidence.visual_json);
      v["second_view"] = {{"camera", "head_left"},
                          {"before_image", store::ImageSha(*head_before.second_image)},
                          {"after_image", store::ImageSha(*q.after->second_image)}};
      evidence.visual_json = v.dump();
    }
    oracle.evidence = evidence;
    request.oracle = oracle;
    request.sample_seed = SampleSeed(c_, q.step, q.attempt, "external");
    return ToVerdict(CallAndLog(client_, request, c_, q.step, q.attempt, "external"), "external");
  }

 private:
  vlm::Client& client_;
  const vlm::PromptSet& prompts_;
  EpisodeModelContext c_;
};

}  // namespace

VlmModelFactory::VlmModelFactory(std::string name, std::unique_ptr<vlm::Client> client,
                                 vlm::PromptSet prompts)
    : name_(std::move(name)), client_(std::move(client)), prompts_(std::move(prompts)) {}

EpisodeModels VlmModelFactory::Make(const EpisodeModelContext& context) {
  const std::string& file = context.scenario->file;
  if (!context.prompt) {
    throw InputError(file + ": the environment states no prompt facts (grasps, tools), which " +
                     name_ + " needs");
  }
  if (Synthetic() && !context.oracle) {
    throw InputError(file + ": the environment offers no oracle facts, which the synthetic " +
                     "models (" + name_ + ") need");
  }
  EpisodeModels m;
  m.selector = std::make_unique<VlmSelector>(*client_, prompts_, context);
  m.internal = std::make_unique<VlmInternal>(*client_, prompts_, context);
  m.external = std::make_unique<VlmExternal>(*client_, prompts_, context);
  return m;
}

// the oracle and the pixel agent are no measurements of a model either: their results carry the
// synthetic flag, and the report labels them `oracle` and `pixel` by name (report/tables.cc,
// html.cc)
bool VlmModelFactory::Synthetic() const {
  const vlm::Provider p = client_->config().provider;
  return p == vlm::Provider::kSynthetic || p == vlm::Provider::kOracle ||
         p == vlm::Provider::kPixel;
}

nlohmann::json VlmModelFactory::Describe() const {
  const vlm::VlmConfig& c = client_->config();
  nlohmann::json j = {{"name", c.name},
                      {"provider", vlm::ProviderName(c.provider)},
                      {"model", c.model},
                      {"api", vlm::ApiName(c.api)}};
  if (c.reasoning_effort) j["reasoning_effort"] = *c.reasoning_effort;
  if (c.temperature) j["temperature"] = *c.temperature;
  if (c.max_output_tokens) j["max_output_tokens"] = *c.max_output_tokens;
  if (!c.profile.empty()) j["profile"] = c.profile;
  if (c.provider == vlm::Provider::kOracle) {
    j["label"] = "oracle";
    j["selector"] = "perfect model: solves the instruction from the rendered prompt alone";
    j["checkers"] = "ground-truth verifiers: answer from the judges (the harness's ceiling)";
  }
  if (c.provider == vlm::Provider::kPixel) {
    j["label"] = "pixel";
    j["selector"] = "perfect model: solves the instruction from the rendered prompt alone";
    j["internal"] = "prompt-only consistency check of the proposal against the instruction";
    j["external"] =
        "classical perception on the two images only (OpenCV; the webcam's calibration and the "
        "tool stand's catalogue from configs/pixel_checker.json)";
  }
  return j;
}

}  // namespace replanbench::loop
