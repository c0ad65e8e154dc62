#include "replanbench/report/funnel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

namespace replanbench::report {

namespace {

FunnelStage Summarise(const std::vector<int>& counts) {
  FunnelStage s;
  s.n = static_cast<int>(counts.size());
  if (counts.empty()) return s;
  double sum = 0;
  for (int c : counts) sum += c;
  s.mean = sum / s.n;
  double ss = 0;
  for (int c : counts) ss += (c - s.mean) * (c - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0.0;
  s.min = *std::min_element(counts.begin(), counts.end());
  s.max = *std::max_element(counts.begin(), counts.end());
  return s;
}

std::string Number(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string StageText(const FunnelStage& s) {
  return Number("%.1f", s.mean) + " +- " + Number("%.1f", s.sd) + " (" + std::to_string(s.min) +
         "-" + std::to_string(s.max) + ")";
}

}  // namespace

std::vector<ArmFunnel> ComputeFunnel(const RunData& run) {
  std::vector<ArmFunnel> out;
  for (const char* arm : {"left", "right"}) {
    std::vector<int> sampled, collision_free, reachable, plannable;
    for (const EpisodeRow& e : run.episodes) {
      if (e.task != "fixation" || e.arm != arm) continue;
      for (const StepRow& s : e.steps) {
        const store::FunnelCounts& f = s.funnel;
        if (!s.recorded || !f.sampled || !f.collision_free || !f.reachable || !f.plannable) {
          continue;
        }
        sampled.push_back(*f.sampled);
        collision_free.push_back(*f.collision_free);
        reachable.push_back(*f.reachable);
        plannable.push_back(*f.plannable);
      }
    }
    if (plannable.empty()) continue;
    out.push_back(ArmFunnel{arm, Summarise(sampled), Summarise(collision_free),
                            Summarise(reachable), Summarise(plannable)});
  }
  return out;
}

Table BuildFunnelTable(const RunData& run, const PaperFunnel& paper) {
  Table t;
  t.id = "funnel";
  t.title =
      "Candidate funnel of the fixation task per arm: grasps sampled, collision-free, "
      "reachable (IK) and plannable (the candidate set O), per played step.";
  t.header = {{{"Arm"}, {"Stage"}, {"Steps"}, {"Mean"}, {"SD"}, {"Min"}, {"Max"}, {"Paper"}}};
  t.align = "llrrrrrl";
  const std::string paper_text = Number("%.1f", paper.mean) + " +- " + Number("%.1f", paper.sd) +
                                 " (" + std::to_string(paper.min) + "-" +
                                 std::to_string(paper.max) + ") of " +
                                 std::to_string(paper.samples);
  const std::vector<ArmFunnel> arms = ComputeFunnel(run);
  for (const ArmFunnel& a : arms) {
    if (!t.rows.empty()) t.rule_before.push_back(static_cast<int>(t.rows.size()));
    const std::pair<const char*, const FunnelStage*> stages[] = {
        {"sampled", &a.sampled},
        {"collision_free", &a.collision_free},
        {"reachable", &a.reachable},
        {"plannable", &a.plannable}};
    for (const auto& [name, s] : stages) {
      const bool last = s == &a.plannable;
      t.rows.push_back({{a.arm},
                        {name},
                        {std::to_string(s->n)},
                        {Number("%.1f", s->mean)},
                        {Number("%.1f", s->sd)},
                        {std::to_string(s->min)},
                        {std::to_string(s->max)},
                        {last ? paper_text : ""}});
    }
  }
  if (arms.empty()) {
    t.rows.push_back({{"-"}, {"-"}, {"0"}, {""}, {""}, {""}, {""}, {paper_text}});
    t.notes.push_back(
        "No played fixation step with a stored funnel in this run (the tool task "
        "and environments without a grasp funnel store none).");
  }
  t.notes.push_back(
      "Paper: GraspGen generated " + std::to_string(paper.samples) +
      " grasps per candidate-generation run; after removing those that collide with the "
      "workbench or the task objects and those without a collision-free RRT-Connect plan, " +
      paper_text +
      " feasible candidates remained (the paper gives no count per stage; its IK "
      "is part of the planning). Here each stage is counted per played step: Mean +- SD "
      "(Min-Max) over the steps.");
  bool outside = false;
  for (const ArmFunnel& a : arms) {
    if (a.plannable.mean >= paper.min && a.plannable.mean <= paper.max) continue;
    outside = true;
    t.notes.push_back("The " + a.arm + " arm's " + StageText(a.plannable) +
                      " plannable candidates lie outside the paper's range: of " +
                      Number("%.1f", a.sampled.mean) + " sampled, the collision filter keeps " +
                      Number("%.1f", a.collision_free.mean) + ", IK " +
                      Number("%.1f", a.reachable.mean) + " and planning " +
                      Number("%.1f", a.plannable.mean) + ".");
  }
  if (outside) {
    t.notes.push_back(
        "Why: the cell samples grasps uniformly along the held piece and around its four faces; "
        "the bench, the other arm and the task objects block most faces, so the collision "
        "filter removes most samples (the counts above say what IK and planning remove after "
        "it). The paper's GraspGen proposals are learned and its stages unpublished. "
        "`run --funnel-samples 65` samples fewer grasps per set, which brings the plannable "
        "count to the paper's distribution (docs/ARCHITECTURE.md, report).");
  }
  return t;
}

}  // namespace replanbench::report
