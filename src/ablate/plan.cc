#include "replanbench/ablate/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "replanbench/common/provenance.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/synthetic.h"

namespace replanbench::ablate {
namespace {

// The paper's figures for o4-mini: average attempts per step and per-role latency.
constexpr double kPaperAttempts = 1.2;
constexpr double kPaperLatencySelect = 17.7, kPaperLatencyInternal = 13.0,
                 kPaperLatencyExternal = 10.0;
// Prompt text per role, in tokens (rendered prompts of the shipped templates are about this
// size: instructions, 15 candidate poses or 6 tools, the history), plus images.
constexpr double kTextSelect = 1200, kTextInternal = 1000, kTextExternal = 350;
constexpr double kImageTokens = 765;  // a 640x480 image at detail auto (OpenAI's tiling)
constexpr double kAnswerTokens = 60;  // the visible JSON answer
// Reasoning tokens per call when no profile says (o4-mini-like, medium effort).
constexpr double kReasoningDefault = 1500;

struct RoleCost {
  double latency_s = 0, prompt = 0, reasoning = 0;
};

double LogNormalMean(double median, double sigma) { return median * std::exp(sigma * sigma / 2); }

// expected attempts of a step when each is rejected with probability q, at most `max` attempts
double ExpectedAttempts(double q, int max) {
  double e = 0, p = 1;
  for (int k = 0; k < std::max(1, max); ++k) {
    e += p;
    p *= q;
  }
  return e;
}

}  // namespace

Plan MakePlan(const Grid& grid, const ScenarioLibrary& library, int jobs, int max_in_flight) {
  Plan plan;
  plan.jobs = std::max(1, jobs);
  plan.max_in_flight = std::max(0, max_in_flight);
  plan.concurrency = plan.max_in_flight > 0 ? std::min(plan.jobs, plan.max_in_flight) : plan.jobs;
  const std::vector<WorkUnit> units = ExpandGrid(grid, library);
  const std::filesystem::path config_file =
      grid.vlm_config.empty()
          ? std::filesystem::path()
          : (grid.vlm_config.is_absolute() ? grid.vlm_config : DataPath(grid.vlm_config));
  for (const std::string& name : grid.vlms) {
    const vlm::VlmConfig config = vlm::ParseVlmSpec(name, config_file);
    VlmPlan v;
    v.vlm = name;
    v.model = config.model;
    v.synthetic = config.provider == vlm::Provider::kSynthetic;
    const vlm::SyntheticProfile* profile = nullptr;
    std::map<std::string, vlm::SyntheticProfile> profiles;
    if (v.synthetic) {
      profiles = vlm::LoadSyntheticProfiles(config.profiles_file);
      auto it = profiles.find(config.profile);
      if (it != profiles.end()) {
        // a sweep point plays the profile with its parameter set (checked by the grid loader)
        for (const auto& [parameter, value] : config.profile_overrides) {
          vlm::SetProfileParameter(&it->second, parameter, value, name);
        }
        profile = &it->second;
      }
    }
    auto role = [&](vlm::Role r, double paper_latency, double text, int images) {
      RoleCost c;
      c.prompt = text + images * (profile ? profile->tokens.tokens_per_image : kImageTokens);
      if (profile) {
        auto l = profile->latency.find(r);
        c.latency_s = l != profile->latency.end() ? l->second.mean_s : paper_latency;
        c.reasoning = LogNormalMean(profile->tokens.reasoning_tokens_median,
                                    profile->tokens.reasoning_tokens_sigma);
      } else {
        c.latency_s = paper_latency;
        c.reasoning = config.reasoning() ? kReasoningDefault : 0;
      }
      return c;
    };
    const RoleCost fix = role(vlm::Role::kSelectFixation, kPaperLatencySelect, kTextSelect, 1);
    const RoleCost tools = role(vlm::Role::kSelectTools, kPaperLatencySelect, kTextSelect / 2, 1);
    const RoleCost internal = role(vlm::Role::kInternal, kPaperLatencyInternal, kTextInternal, 1);
    const RoleCost external = role(vlm::Role::kExternal, kPaperLatencyExternal, kTextExternal, 2);
    v.attempts_basis = profile ? "the synthetic profile's error and detection rates"
                               : "the paper's average of ~1.2 attempts per step (assumed)";
    v.latency_basis = profile ? "the synthetic profile's modelled latency (not slept)"
                              : "the paper's 17.7 / 13 / 10 s (selection / internal / external)";
    for (const WorkUnit& u : units) {
      if (u.vlm != name) continue;
      ++v.episodes;
      const loop::Scenario& s = *u.scenario;
      const int steps = s.JudgedSteps();
      v.steps += steps;
      auto add = [&](const RoleCost& c, double calls) {
        v.calls_expected += calls;
        v.prompt_tokens += calls * c.prompt;
        v.reasoning_tokens += calls * c.reasoning;
        v.completion_tokens += calls * (c.reasoning + kAnswerTokens);
        v.model_time_s += calls * c.latency_s;
      };
      if (s.adversarial) {  // one isolated check per step
        v.calls_min += steps;
        add(s.adversarial->check == loop::Adversarial::Check::kInternal ? internal : external,
            steps);
        continue;
      }
      const bool in = loop::InternalOn(u.corrections), ex = loop::ExternalOn(u.corrections);
      const bool fixation = s.task == loop::TaskKind::kFixation;
      const RoleCost& sel = fixation ? fix : tools;
      v.calls_min += steps * (1 + (in ? 1 : 0) + (ex ? 1 : 0));
      // probability that an attempt is rejected by a check (and so retried)
      double attempts = 1;
      if (profile && (in || ex)) {
        const double bad = fixation
                               ? profile->p_opposite + profile->p_too_small + profile->p_out_of_set
                               : profile->p_wrong_tool + profile->p_tool_out_of_set;
        double q = 0, pass_bad = bad;
        if (in) {
          q += bad * profile->internal_detection + (1 - bad) * profile->internal_false_alarm;
          pass_bad = bad * (1 - profile->internal_detection);
        }
        if (ex) {
          const double pass = 1 - q;
          const double fn = 1 / (1 + std::exp(-profile->fn_logit_base));
          const double bad_share = pass > 0 ? pass_bad / pass : 0;
          q += pass * (bad_share * (1 - profile->external_false_positive) + (1 - bad_share) * fn);
        }
        const int max = std::max(in ? grid.loop.max_internal_rejections : 1,
                                 ex ? grid.loop.max_external_failures : 1);
        attempts = ExpectedAttempts(std::clamp(q, 0.0, 1.0), max);
      } else if (in || ex) {
        attempts = kPaperAttempts;
      }
      add(sel, steps * attempts);
      if (in) add(internal, steps * attempts);
      if (ex) add(external, steps * attempts);
    }
    // price by VLM name, else by model id
    // (a synthetic configuration is also priced as the model its profile imitates)
    auto price = grid.pricing.find(name);
    if (price == grid.pricing.end()) price = grid.pricing.find(v.model);
    if (price == grid.pricing.end() && v.synthetic) price = grid.pricing.find(config.profile);
    if (price != grid.pricing.end()) {
      v.priced = true;
      v.price_key = price->first;
      v.cost_usd = (v.prompt_tokens * price->second.input_usd_per_mtok +
                    v.completion_tokens * price->second.output_usd_per_mtok) /
                   1e6;
      plan.cost_usd += v.cost_usd;
    }
    v.wall_s = v.model_time_s / plan.concurrency;
    plan.wall_s += v.wall_s;
    plan.vlms.push_back(v);
  }
  return plan;
}

std::string FormatPlan(const Plan& p) {
  std::string out;
  char buf[512];
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    out += buf;
  };
  line(
      "plan (ESTIMATES; nothing was run): %d job(s), max in flight %s -> %d concurrent "
      "request(s)\n",
      p.jobs, p.max_in_flight ? std::to_string(p.max_in_flight).c_str() : "unlimited",
      p.concurrency);
  for (const VlmPlan& v : p.vlms) {
    line("\n%s (model %s)%s\n", v.vlm.c_str(), v.model.c_str(),
         v.synthetic ? " [synthetic: the API time is modelled, a run takes only CPU time]" : "");
    line("  episodes %d, judged steps %d\n", v.episodes, v.steps);
    line("  model calls: min %.0f (one attempt per step), expected %.0f (%s)\n", v.calls_min,
         v.calls_expected, v.attempts_basis.c_str());
    line("  tokens expected: prompt %.3g, completion %.3g (of which reasoning %.3g)\n",
         v.prompt_tokens, v.completion_tokens, v.reasoning_tokens);
    if (v.priced) {
      line("  cost expected: $%.2f (grid pricing \"%s\"%s)\n", v.cost_usd, v.price_key.c_str(),
           v.synthetic ? "; what the real model would cost, the synthetic run is free" : "");
    } else {
      line("  cost: not priced (the grid's pricing has no \"%s\", \"%s\"%s)\n", v.vlm.c_str(),
           v.model.c_str(), v.synthetic ? " or the profile name" : "");
    }
    line("  API time %.1f h; wall at %d concurrent: %.2f h (latency: %s)\n", v.model_time_s / 3600,
         p.concurrency, v.wall_s / 3600, v.latency_basis.c_str());
  }
  line(
      "\ntotal: expected cost $%.2f; wall %.2f h (model latency only; the harness's own CPU "
      "time and rate limits are not included)\n",
      p.cost_usd, p.wall_s / 3600);
  return out;
}

std::vector<std::string> PlanWarnings(const Plan& plan, const PlanLimits& limits) {
  std::vector<std::string> out;
  char buf[256];
  if (plan.cost_usd > limits.warn_cost_usd) {
    std::snprintf(buf, sizeof buf, "warning: the expected cost $%.2f is above --warn-cost-usd %.2f",
                  plan.cost_usd, limits.warn_cost_usd);
    out.push_back(buf);
  }
  if (plan.wall_s / 3600 > limits.warn_hours) {
    std::snprintf(buf, sizeof buf,
                  "warning: the expected wall time %.1f h is above --warn-hours %.1f",
                  plan.wall_s / 3600, limits.warn_hours);
    out.push_back(buf);
  }
  return out;
}

}  // namespace replanbench::ablate
