// The "Visual verification" section: how observable each step's change was, and how well each
// External checker's verdicts agree with the judge, per view level (scenario set and variant).
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "table_parts.h"

namespace replanbench::report::internal {
namespace {

using store::ExternalVerdict;

// a level of the view: the scenario set, the grid's visual variant the episode was played
// under (its scenario id's "@NAME") and the loop variant when not the paper's
std::string LevelOf(const ConfigRow& c, const EpisodeRow& e) {
  std::string level = c.scenario_set;
  const std::size_t at = e.scenario_id.find('@');
  if (at != std::string::npos) level += " " + e.scenario_id.substr(at);
  if (c.variant != "paper") level += " / " + c.variant;
  return level;
}

// Task Success of the counted steps, clustered by episode
struct TaskTally {
  std::vector<Cluster> clusters;
  void Add(const EpisodeRow& e) {
    Cluster c;
    for (const StepRow& s : e.steps) {
      if (e.InfraStep(s)) continue;
      ++c.size;
      c.successes += StepTaskSuccess(s) ? 1 : 0;
    }
    if (c.size > 0) clusters.push_back(c);
  }
};

struct Agreement {
  int after_success = 0, false_negatives = 0;
  int after_failure = 0, false_positives = 0;
};

struct Evidence {
  std::vector<double> visible, target_shift, gripper_shift, roi_change, contrast, luminance;
  std::vector<double> occlusion_requested, occlusion_achieved;  // the occluder's placement
};

// the q-quantile (nearest rank) of `v`, NaN when empty
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::floor(q * (v.size() - 1) + 0.5));
  return v[std::min(k, v.size() - 1)];
}

std::string Spread(const std::vector<double>& v, const char* fmt, double scale = 1) {
  if (v.empty()) return "-";
  std::vector<double> s;
  for (double x : v) s.push_back(scale * x);
  return Fmt(fmt, Quantile(s, 0.5)) + " [" + Fmt(fmt, Quantile(s, 0.1)) + ", " +
         Fmt(fmt, Quantile(s, 0.9)) + "]";
}

std::string Rate(int k, int n) {
  if (n == 0) return "n/a";
  return Pct(double(k) / n) + " " + CiText(Wilson(k, n)) + " (" + std::to_string(k) + "/" +
         std::to_string(n) + ")";
}

void AddEvidence(const std::string& json_text, Evidence* e) {
  if (json_text.empty()) return;
  const nlohmann::json j = nlohmann::json::parse(json_text, nullptr, false);
  if (!j.is_object() || !j.value("measured", false)) return;
  auto put = [&](const char* key, std::vector<double>* out, bool non_negative) {
    if (!j.contains(key) || !j[key].is_number()) return;
    const double v = j[key].get<double>();
    if (!non_negative || v >= 0) out->push_back(v);
  };
  put("target_visible_after", &e->visible, true);
  put("target_shift_px", &e->target_shift, true);
  put("gripper_shift_px", &e->gripper_shift, true);
  put("roi_change", &e->roi_change, true);
  put("target_contrast", &e->contrast, true);
  put("luminance_after", &e->luminance, true);
  // the worker's hand: the requested share of the target hidden and the share achieved
  if (j.contains("visual") && j["visual"].is_object() && j["visual"].contains("occlusion")) {
    const nlohmann::json& o = j["visual"]["occlusion"];
    if (o.is_object() && o.value("requested", -1.0) >= 0 && o.value("achieved_before", -1.0) >= 0) {
      e->occlusion_requested.push_back(o["requested"].get<double>());
      e->occlusion_achieved.push_back(o["achieved_before"].get<double>());
    }
  }
}

// "40 / 38 [36, 41]": the requested share and the achieved ones, in percent
std::string Placement(const Evidence& e) {
  if (e.occlusion_requested.empty()) return "-";
  return Fmt("%.0f", 100 * Quantile(e.occlusion_requested, 0.5)) + " / " +
         Spread(e.occlusion_achieved, "%.0f", 100);
}

}  // namespace

Table BuildVisualVerification(const RunData& recorded) {
  const RunData run = Rescore(recorded, Scoring::kEpisodeEnds);
  // External calls after executions, by (level, VLM); Task Success by (level, VLM, corrections)
  std::map<std::pair<std::string, std::string>, Agreement> agree;
  std::map<std::tuple<std::string, std::string, store::CorrectionMode>, TaskTally> tasks;
  for (const EpisodeRow& e : run.episodes) {
    const auto c = run.configs.find(e.config_key);
    if (c == run.configs.end()) continue;
    const std::string level = LevelOf(c->second, e);
    tasks[{level, c->second.vlm_config, c->second.corrections}].Add(e);
    for (const StepRow& s : e.steps) {
      for (const AttemptRow& a : s.attempts) {
        const bool judged = a.external_verdict == ExternalVerdict::kYes ||
                            a.external_verdict == ExternalVerdict::kNo;
        if (!judged || !a.truth_execution_succeeded) continue;
        Agreement& g = agree[{level, c->second.vlm_config}];
        const bool yes = a.external_verdict == ExternalVerdict::kYes;
        if (*a.truth_execution_succeeded) {
          ++g.after_success;
          g.false_negatives += yes ? 0 : 1;
        } else {
          ++g.after_failure;
          g.false_positives += yes ? 1 : 0;
        }
      }
    }
  }
  const std::string title =
      "Visual verification: External verdicts against the judge, and Task Success with and "
      "without External Correction, per view level";
  if (agree.empty()) {
    return EmptyTable("visual_verification", title, "no External call after an execution");
  }
  Table t;
  t.id = "visual_verification";
  t.title = title;
  t.header = {{{"Level"},
               {"VLM"},
               {"FN rate (after successful executions)"},
               {"FP rate (after failed executions)"},
               {"Agreement"},
               {"Task Succ. w/o External"},
               {"Task Succ. Full"}}};
  t.align = "llccccc";
  const bool synthetic = AnySynthetic(run);
  std::string last_level;
  for (const auto& [key, g] : agree) {
    const auto& [level, vlm] = key;
    bool vlm_synthetic = false;
    for (const auto& [k, c] : run.configs) {
      if (c.vlm_config == vlm) vlm_synthetic = vlm_synthetic || c.synthetic;
    }
    auto task = [&](store::CorrectionMode mode) {
      const auto it = tasks.find({level, vlm, mode});
      return it == tasks.end() ? std::string("-") : PropCell(ClusteredWilson(it->second.clusters));
    };
    const int n = g.after_success + g.after_failure;
    const int right = g.after_success - g.false_negatives + g.after_failure - g.false_positives;
    if (level != last_level && !t.rows.empty()) t.rule_before.push_back(int(t.rows.size()));
    last_level = level;
    t.rows.push_back({{level},
                      {VlmName(vlm, vlm_synthetic)},
                      {Rate(g.false_negatives, g.after_success)},
                      {Rate(g.false_positives, g.after_failure)},
                      {Rate(right, n)},
                      {task(store::CorrectionMode::kInternal)},
                      {task(store::CorrectionMode::kFull)}});
  }
  t.notes.push_back(
      "Every External call after an execution, at every attempt, scored against the judge "
      "(truth_execution_succeeded): FN = NO after a successful execution, FP = YES after a "
      "failed one (injected faults, adversarial cases, wrong moves); 95 % Wilson intervals over "
      "calls (not clustered). Task Success over the level's steps (unreached steps fail), "
      "clustered by episode, under the internal-only (w/o External) and Full corrections.");
  t.notes.push_back(
      "pixel [pixel] is the built-in pixel agent: its External checker reads only the two "
      "images (classical OpenCV perception with the webcam's calibration, "
      "include/replanbench/vlm/pixel_model.h); oracle [oracle] is the ground-truth verifier.");
  if (synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildVisualObservability(const RunData& recorded) {
  const RunData run = Rescore(recorded, Scoring::kEpisodeEnds);
  std::map<std::string, Evidence> evidence;
  std::map<std::string, int> calls;
  for (const EpisodeRow& e : run.episodes) {
    const auto c = run.configs.find(e.config_key);
    if (c == run.configs.end()) continue;
    const std::string level = LevelOf(c->second, e);
    for (const StepRow& s : e.steps) {
      for (const AttemptRow& a : s.attempts) {
        for (const CallRow& call : a.calls) {
          if (call.role != "external" || call.evidence_json.empty()) continue;
          ++calls[level];
          AddEvidence(call.evidence_json, &evidence[level]);
        }
      }
    }
  }
  const std::string title =
      "Visual verification: observability of the step's change in the images the External "
      "checkers saw, per view level (median [10th, 90th percentile])";
  if (evidence.empty()) {
    return EmptyTable("visual_observability", title, "no External call with image evidence");
  }
  Table t;
  t.id = "visual_observability";
  t.title = title;
  t.header = {{{"Level"},
               {"External calls"},
               {"Target visible after (%)"},
               {"Target shift (px)"},
               {"Gripper shift (px)"},
               {"ROI change (%)"},
               {"Target contrast"},
               {"Luminance after"},
               {"Occluder requested / achieved (%)"}}};
  t.align = "lcccccccc";
  for (const auto& [level, ev] : evidence) {
    t.rows.push_back({{level},
                      {std::to_string(calls[level])},
                      {Spread(ev.visible, "%.0f", 100)},
                      {Spread(ev.target_shift, "%.1f")},
                      {Spread(ev.gripper_shift, "%.1f")},
                      {Spread(ev.roi_change, "%.1f", 100)},
                      {Spread(ev.contrast, "%.2f")},
                      {Spread(ev.luminance, "%.2f")},
                      {Placement(ev)}});
  }
  t.notes.push_back(
      "The harness's own measurements on the before/after images shown to each External call "
      "(model_calls.evidence_json, common/image_evidence.h: segmentation and label masks, which "
      "no checker reads), pooled over VLM and correction configurations; shifts are centroid "
      "displacements, the ROI the union of target and gripper, contrast the target's grey-level "
      "difference to its surround. The occluder's placement: the share of the target the "
      "worker's hand was asked to hide and the share it hid in the before images "
      "(evidence_json.visual.occlusion; the placement is checked to +-5 pp).");
  return t;
}

}  // namespace replanbench::report::internal
