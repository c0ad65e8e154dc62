#include "replanbench/ablate/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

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
// The harness's CPU time per judged step on the 2-vCPU bench host (bench/RESULTS.md, 2026-12):
// the seed-0 paper grid (1840 judged steps, a fifth of the five-seed grid's 9200) took 124 s of
// CPU in the MuJoCo cell, hybrid physics, memo on, and 350 s without the memo (2.8x); full
// physics costs 2.5x a hybrid step (bench_step's median step 0.238 s vs 0.095 s). The
// kinematic stand-in is a stated constant, 4 ms a step (a latency-free bench_throughput run).
constexpr double kCpuStepHybrid = 0.067, kFullPhysicsFactor = 2.5, kNoReuseFactor = 2.8,
                 kCpuStepKinematic = 0.004;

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

// expected attempts of a step under the checks that are on: from the profile's error and
// detection rates (an attempt rejected by a check is retried), else the paper's average
double AttemptsPerStep(const vlm::SyntheticProfile* profile, bool fixation, bool in, bool ex,
                       const loop::LoopOptions& loop) {
  if (!profile) return kPaperAttempts;
  const double bad = fixation ? profile->p_opposite + profile->p_too_small + profile->p_out_of_set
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
  const int max =
      std::max(in ? loop.max_internal_rejections : 1, ex ? loop.max_external_failures : 1);
  return ExpectedAttempts(std::clamp(q, 0.0, 1.0), max);
}

// "42 s", "3.5 min", "2.25 h"
std::string Span(double seconds) {
  char buf[32];
  if (seconds < 90) {
    std::snprintf(buf, sizeof buf, "%.0f s", seconds);
  } else if (seconds < 5400) {
    std::snprintf(buf, sizeof buf, "%.1f min", seconds / 60);
  } else {
    std::snprintf(buf, sizeof buf, "%.2f h", seconds / 3600);
  }
  return buf;
}

// the harness's CPU time per judged step where the run plays, and what the figure rests on
void EstimateCpu(const PlanOptions& o, Plan* plan) {
  if (o.env == env::EnvKind::kKinematic) {
    plan->cpu_step_s = kCpuStepKinematic;
    plan->cpu_basis = "kinematic stand-in; a stated constant of 4 ms a step";
    return;
  }
  const bool full = o.physics == skills::PhysicsMode::kFull;
  plan->cpu_step_s =
      kCpuStepHybrid * (full ? kFullPhysicsFactor : 1.0) * (o.reuse ? 1.0 : kNoReuseFactor);
  plan->cpu_basis = std::string("MuJoCo cell, ") + (full ? "full" : "hybrid") + " physics, memo " +
                    (o.reuse ? "on" : "off") +
                    "; per-step constant measured on a 2-vCPU host, bench/RESULTS.md";
}

}  // namespace

Plan MakePlan(const Grid& grid, const ScenarioLibrary& library, const PlanOptions& options) {
  Plan plan;
  plan.jobs = std::max(1, options.jobs);
  plan.max_in_flight = std::max(0, options.max_in_flight);
  plan.concurrency = plan.max_in_flight > 0 ? std::min(plan.jobs, plan.max_in_flight) : plan.jobs;
  plan.cpu_parallel = std::min(plan.jobs, std::max(1, options.cores));
  EstimateCpu(options, &plan);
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
    v.built_in = v.synthetic || config.provider == vlm::Provider::kOracle ||
                 config.provider == vlm::Provider::kPixel;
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
                      : v.built_in
                          ? "built in: no API calls"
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
        (v.built_in ? v.modelled_latency_s : v.api_time_s) += calls * c.latency_s;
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
      const double attempts =
          (in || ex) ? AttemptsPerStep(profile, fixation, in, ex, grid.loop) : 1.0;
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
    // a built-in model answers at once: only a real model's calls take wall time
    if (config.provider == vlm::Provider::kOracle || config.provider == vlm::Provider::kPixel) {
      v.modelled_latency_s = 0;
    }
    v.wall_s = v.api_time_s / plan.concurrency;
    plan.wall_s += v.wall_s;
    plan.steps += v.steps;
    plan.vlms.push_back(v);
  }
  plan.cpu_s = plan.steps * plan.cpu_step_s;
  plan.wall_s += plan.cpu_s / plan.cpu_parallel;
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
  double api_s = 0;
  for (const VlmPlan& v : p.vlms) {
    line("\n%s (model %s)%s\n", v.vlm.c_str(), v.model.c_str(),
         v.synthetic  ? " [synthetic, built in: no API calls; the results are synthetic]"
         : v.built_in ? " [built in: the perfect model, no API calls]"
                      : "");
    line("  episodes %d, judged steps %d\n", v.episodes, v.steps);
    line("  model calls: min %.0f (one attempt per step), expected %.0f (%s)\n", v.calls_min,
         v.calls_expected, v.attempts_basis.c_str());
    line("  tokens expected: prompt %.3g, completion %.3g (of which reasoning %.3g)\n",
         v.prompt_tokens, v.completion_tokens, v.reasoning_tokens);
    if (v.priced) {
      line("  cost expected: $%.2f (grid pricing \"%s\"%s)\n", v.cost_usd, v.price_key.c_str(),
           v.built_in ? "; what the real model would cost, the built-in run is free" : "");
    } else {
      line("  cost: not priced (the grid's pricing has no \"%s\", \"%s\"%s)\n", v.vlm.c_str(),
           v.model.c_str(), v.synthetic ? " or the profile name" : "");
    }
    if (v.built_in) {
      line("  API time: none (built in)");
      if (v.synthetic) {
        line("; modelled latency %s (the profile's, recorded, never slept)",
             Span(v.modelled_latency_s).c_str());
      }
      line("\n");
    } else {
      line("  API time %s; at %d concurrent: %s (latency: %s)\n", Span(v.api_time_s).c_str(),
           p.concurrency, Span(v.wall_s).c_str(), v.latency_basis.c_str());
    }
    api_s += v.wall_s;
  }
  line("\nharness CPU: %d judged steps x %.3f s = %s (%s); at %d job(s) on %d core(s): %s\n",
       p.steps, p.cpu_step_s, Span(p.cpu_s).c_str(), p.cpu_basis.c_str(), p.jobs, p.cpu_parallel,
       Span(p.cpu_s / p.cpu_parallel).c_str());
  line(
      "total: expected cost $%.2f; wall %s (an estimate: the harness's CPU time plus real models' "
      "API time %s; rate limits are not included)\n",
      p.cost_usd, Span(p.wall_s).c_str(), Span(api_s).c_str());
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
