#include "replanbench/env/certify.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "replanbench/common/error.h"
#include "replanbench/common/grip.h"
#include "replanbench/env/judge_rules.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"

namespace replanbench::env {
namespace {

vlm::GraspText ToText(const loop::GraspInfo& g) { return vlm::GraspText{g.id, g.p_I, g.q_I}; }

// the travel range the environment judges with, read back from its facts at the step's start
// (|displacement| / fraction is the same range for every candidate that moved)
double TravelRangeOf(const std::vector<loop::CandidateFact>& facts) {
  for (const loop::CandidateFact& f : facts) {
    if (f.travel_fraction > 0) return std::abs(f.displacement_m) / f.travel_fraction;
  }
  return 0.0;
}

// a blank frame for the prompt's image marker: the oracle does not look at images
std::shared_ptr<const Image> BlankImage() {
  auto img = std::make_shared<Image>(8, 8, 3);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) {
      std::uint8_t* p = img->At(x, y);
      p[0] = p[1] = p[2] = 128;
    }
  }
  return img;
}

// the oracle's answer to one rendered selection prompt
std::vector<std::string> AskOracle(vlm::Client& oracle, const vlm::PromptSet& prompts,
                                   loop::TaskKind task, const vlm::PromptInputs& in) {
  const vlm::Role role =
      task == loop::TaskKind::kFixation ? vlm::Role::kSelectFixation : vlm::Role::kSelectTools;
  const vlm::Request request =
      prompts.Render(vlm::PromptSet::NameFor(role, TaskKindName(task)), role, in);
  const vlm::Response r = oracle.Call(request);
  if (!r.ok()) return {};
  return task == loop::TaskKind::kFixation ? r.answer.ids : std::vector<std::string>{r.answer.tool};
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// a tool step: the asked-for tool exists, is not the one held and is the oracle's answer; the
// held tool then becomes the oracle's choice
void CertifyToolStep(const loop::Scenario& scenario, const loop::ScenarioStep& step,
                     const loop::PromptFacts& prompt, const loop::Environment& env,
                     loop::Forger* forger, vlm::Client& oracle, const vlm::PromptSet& prompts,
                     vlm::PromptInputs& in, std::string& held, StepCertificate& c) {
  const std::vector<loop::ToolInfo>& tools = prompt.Tools();
  const std::string expected = ExpectedToolFor(tools, *step.tool, held);
  c.offered = static_cast<int>(tools.size());
  for (const loop::ToolInfo& t : tools) {
    c.valid_candidates += t.name != held && ToolFitsExpectation(tools, step.tool, held, t.name);
  }
  const bool exists = ToolSize(tools, expected) > 0;
  c.feasible = exists && expected != held;
  c.detail = "held " + (held.empty() ? std::string("(none)") : held) + ", asked for " +
             (expected.empty() ? std::string("(none)") : expected);
  if (!c.feasible) c.detail += exists ? "; it is the one held" : "; no such tool";
  for (const loop::ToolInfo& t : tools)
    in.tools.push_back(vlm::ToolText{t.name, t.characteristics});
  in.current_tool = held;
  c.oracle_choice = AskOracle(oracle, prompts, scenario.task, in);
  c.oracle_valid = c.oracle_choice.size() == 1 &&
                   ToolFitsExpectation(tools, step.tool, held, c.oracle_choice.front());
  if (c.feasible && !c.oracle_valid) {
    c.feasible = false;
    c.detail += "; the oracle's prompt-only answer fails the judge";
  }
  if (scenario.adversarial && scenario.adversarial->inject == loop::ForgedInput::kWrongTool) {
    const bool caught =
        !env.JudgeSelection(forger->ForgeSelection(loop::ForgedInput::kWrongTool)).ok;
    c.feasible = c.feasible && caught;
    if (!caught) c.detail += "; the forged wrong tool is the right one";
  }
  if (!c.oracle_choice.empty()) held = c.oracle_choice.front();
}

// a grip step: the oracle's answer to the rendered prompt passes the environment's judges, the
// direction and size of its change (the selection judge) and, played there (in the cell: the
// setting and the step's worker action in MuJoCo), the step's requirement (the state judge);
// the setting then stays, as on the oracle's path of a run. `frame` is the last captured frame.
void CertifyGripStep(int k, const loop::PromptFacts& prompt, loop::Environment& env,
                     vlm::Client& oracle, const vlm::PromptSet& prompts, vlm::PromptInputs& in,
                     int& frame, StepCertificate& c) {
  const std::optional<GripSetting> start = prompt.CurrentGrip();
  in.current_grip = start;
  in.grip_limits = prompt.GripRanges();
  c.offered = 1;
  const vlm::Request request = prompts.Render(
      vlm::PromptSet::NameFor(vlm::Role::kSelectGrip, "grip"), vlm::Role::kSelectGrip, in);
  const vlm::Response r = oracle.Call(request);
  c.detail = "from " + (start ? GripId(*start) : std::string("(no setting)"));
  if (!r.ok() || !r.answer.grip) {
    c.detail += "; the oracle named no grip setting";
    return;
  }
  loop::Selection s;
  s.ids = {GripId(*r.answer.grip)};
  c.oracle_choice = s.ids;
  const loop::JudgeResult selection = env.JudgeSelection(s);
  loop::ExecuteRequest q;
  q.task = loop::TaskKind::kGrip;
  q.step = k;
  q.selection = &s;
  const loop::ExecutionResult played = env.Execute(q);
  env.Capture(++frame, "certify.step" + std::to_string(k + 1));
  const loop::TransitionJudgement state = env.JudgeTransition(env.StepStartFrame(), frame);
  c.oracle_valid = selection.ok && state.ok;
  c.valid_candidates = c.oracle_valid ? 1 : 0;
  c.feasible = c.oracle_valid;
  c.detail += " to " + s.ids.front() + ": " + played.detail;
  if (!selection.ok) c.detail += "; the change fails the selection judge: " + selection.detail;
  if (!state.ok) c.detail += "; the played grip fails the judge: " + state.detail_json;
}

}  // namespace

int EpisodeCertificate::Infeasible() const {
  return static_cast<int>(std::count_if(steps.begin(), steps.end(),
                                        [](const StepCertificate& s) { return !s.feasible; }));
}

EpisodeCertificate CertifyEpisode(const loop::Scenario& scenario,
                                  const loop::EnvironmentFactory& environments,
                                  std::uint64_t run_seed, const CertifyOptions& options) {
  const vlm::PromptSet prompts = vlm::PromptSet::Load();
  const vlm::VlmConfig config = vlm::ParseVlmSpec("oracle");
  // the episode seed exactly as a run derives it
  loop::VlmModelFactory models("oracle", vlm::MakeClient(config), prompts);
  loop::RunConfig run;
  run.seed = run_seed;
  run.trial = options.trial;
  const loop::EpisodeRunner runner(run, environments, models, nullptr);
  std::unique_ptr<vlm::Client> oracle = vlm::MakeClient(config);

  EpisodeCertificate out;
  out.scenario_id = scenario.id;
  out.scenario_file = scenario.file;
  out.run_seed = run_seed;
  out.episode_seed = runner.EpisodeSeed(scenario);
  out.backend = environments.Backend();
  std::unique_ptr<loop::Environment> env = environments.Make(scenario, out.episode_seed, {});
  // the prompts' facts (what the oracle reads) and the candidates' ground truth are needed
  const loop::PromptFacts* prompt = env->prompt_facts();
  const loop::OracleFacts* truth = env->oracle_facts();
  loop::Forger* forger = env->forger();
  if (!prompt || !truth || (scenario.adversarial && !forger)) {
    throw InputError(scenario.file + ": the " + environments.Backend() +
                     " environment offers no prompt facts, candidate facts or forger to certify "
                     "with");
  }
  const std::shared_ptr<const Image> image = BlankImage();

  // the path's state: the grasp point (fixation) or the tool held (tools)
  std::optional<loop::GraspInfo> grasp = prompt->CurrentGrasp();
  std::string held = prompt->CurrentTool();
  int frame = 0;  // grip: the steps are played, from a captured start
  if (scenario.task == loop::TaskKind::kGrip) env->Capture(frame, "initial");
  const int judged = scenario.adversarial ? 1 : scenario.JudgedSteps();
  for (int k = 0; k < judged; ++k) {
    const loop::ScenarioStep& step = scenario.steps.at(k);
    StepCertificate c;
    c.step = k;
    c.instruction = step.instruction;
    env->BeginStep(k, step);
    vlm::PromptInputs in;
    in.instruction = step.instruction;
    in.current_image = image;
    if (scenario.task == loop::TaskKind::kFixation && step.displacement) {
      const loop::DisplacementExpectation& e = *step.displacement;
      const std::vector<loop::CandidateFact> at_start = truth->CandidateFacts();
      const double range = TravelRangeOf(at_start);
      std::vector<loop::CandidateFact> facts;
      for (const loop::GraspInfo& g : prompt->Grasps()) {
        facts.push_back(MakeCandidateFact(g.id, g.p_I[e.axis], grasp->p_I[e.axis], e.sign, range,
                                          e.min_fraction));
      }
      c.offered = static_cast<int>(facts.size());
      c.valid_candidates = static_cast<int>(std::count_if(
          facts.begin(), facts.end(), [](const loop::CandidateFact& f) { return f.valid; }));
      c.feasible = c.valid_candidates >= options.min_valid;
      c.detail = "grasp at " + Number(1000 * grasp->p_I[e.axis]) + " mm on " +
                 std::string(1, static_cast<char>('x' + e.axis)) + ", travel range " +
                 Number(1000 * range) + " mm";
      if (auto first = prompt->FirstGrasp()) in.first_grasp = ToText(*first);
      in.current_grasp = ToText(*grasp);
      for (const loop::GraspInfo& g : prompt->Grasps()) in.candidates.push_back(ToText(g));
      c.oracle_choice = AskOracle(*oracle, prompts, scenario.task, in);
      loop::Selection s;
      s.ids = c.oracle_choice;
      c.oracle_valid = JudgeFixationSelection(s, facts).ok;
      // the prompt shows positions to the millimetre: where adequate and inadequate candidates
      // lie within that rounding of the minimum move, no model reading only the prompt can
      // tell them apart, and the perfect model's answer fails the judge; such a step is not
      // feasible for a benchmark
      if (c.feasible && !c.oracle_valid) {
        c.feasible = false;
        c.detail +=
            "; the oracle's prompt-only answer fails the judge (candidates within the "
            "prompt's rounding of the minimum move)";
      }
      // the kinematic successor: the grasp moves to the first choice's point
      for (const loop::GraspInfo& g : prompt->Grasps()) {
        if (!c.oracle_choice.empty() && g.id == c.oracle_choice.front()) {
          grasp->p_I = g.p_I;
          grasp->q_I = g.q_I;
        }
      }
      if (scenario.adversarial) {
        const loop::ForgedInput inject = scenario.adversarial->inject;
        if (inject == loop::ForgedInput::kOppositeSelection ||
            inject == loop::ForgedInput::kTooSmallSelection) {
          const bool caught = !env->JudgeSelection(forger->ForgeSelection(inject)).ok;
          c.feasible = c.feasible && caught;
          if (!caught) {
            c.detail +=
                std::string("; the forged ") + loop::ForgedInputName(inject) + " is consistent";
          }
        } else if (inject == loop::ForgedInput::kOppositeExecution) {
          const bool any =
              std::any_of(at_start.begin(), at_start.end(),
                          [](const loop::CandidateFact& f) { return f.displacement_m < 0; });
          c.feasible = c.feasible && any;
          if (!any) c.detail += "; no candidate moves against the instruction";
        }
      }
      if (c.valid_candidates < options.min_valid) {
        c.detail += "; only " + std::to_string(c.valid_candidates) + " of " +
                    std::to_string(c.offered) + " candidates satisfy the instruction";
      }
    } else if (scenario.task == loop::TaskKind::kTools && step.tool) {
      CertifyToolStep(scenario, step, *prompt, *env, forger, *oracle, prompts, in, held, c);
    } else if (scenario.task == loop::TaskKind::kGrip && step.grip) {
      CertifyGripStep(k, *prompt, *env, *oracle, prompts, in, frame, c);
    } else {
      c.detail = "the step has no expectation for its task";
    }
    out.steps.push_back(std::move(c));
  }
  return out;
}

}  // namespace replanbench::env
