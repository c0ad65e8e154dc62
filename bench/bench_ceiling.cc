// The motion ceiling of the MuJoCo cell: what a perfect model loses to the skills alone.
//
// Regrasps: for each seed, the right arm's funnel from the fixation keyframe, then
// --steps consecutive regrasps of the standing piece to feasible candidates drawn at random
// (a 5-step trial with a model that always picks a feasible candidate); each regrasp is judged
// by the simulator (completed, both pads on the piece, no unexpected contact, nothing knocked).
// A trial whose hold is lost stops there (every later step would find no piece).
//
// Tools: every driver picked from the tools keyframe and handed over; from that state, for every
// other driver: the held one returned to its slot, the other picked and handed over, and it
// returned too. Each skill is judged (completed, held / released in its slot, no unexpected
// contact, nothing knocked, the other drivers in the stand).
//
// Prints the counts of failures by cause. Not a Google Benchmark program: the figures are counts
// over seeds, not timings. Deterministic per seed.
//
//   bench_ceiling [--seeds N] [--first-seed S] [--steps K] [--no-regrasp] [--no-tools]
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "motion_args.h"
#include "replanbench/common/rng.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/grasp/tools.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"
#include "replanbench/skills/judge.h"

namespace {

using namespace replanbench;

struct Tally {
  int runs = 0;
  std::map<std::string, int> failures;  // cause -> count
  void Add(const std::string& cause) {
    ++runs;
    if (!cause.empty()) ++failures[cause];
  }
  int Failed() const {
    int n = 0;
    for (const auto& [cause, k] : failures) n += k;
    return n;
  }
  void Print(const char* what) const {
    std::printf("%s: %d, failed %d\n", what, runs, Failed());
    for (const auto& [cause, k] : failures) std::printf("  %4d  %s\n", k, cause.c_str());
  }
};

// The cause of a failed skill from its own report, or "" when it ran clean.
std::string ReportCause(const skills::ExecutionReport& r) {
  if (!r.completed) return r.skill + " stopped: " + r.failure;
  if (!r.unexpected_contacts.empty()) {
    return r.skill + ": unexpected contact " + r.unexpected_contacts.front();
  }
  if (!r.knocked.empty()) return r.skill + ": knocked " + r.knocked.front();
  if (!r.physics_warnings.empty()) return r.skill + ": physics warning " + r.physics_warnings[0];
  return "";
}

void Regrasps(int first_seed, int seeds, int steps) {
  auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  const int piece = mj_name2id(m, mjOBJ_BODY, "extrusion_200");
  Tally tally;
  int lost_trials = 0, empty_sets = 0;
  for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
    sim::Sim sim(world);
    sim.ResetToKeyframe("fixation");
    const auto set = grasp::GenerateCandidates(m, sim.data(), robot::Arm::kRight,
                                               static_cast<std::uint64_t>(seed));
    const auto feasible = set.Feasible();
    if (feasible.empty()) {
      ++empty_sets;
      continue;
    }
    skills::ExecutorOptions eo;
    eo.seed = static_cast<std::uint64_t>(seed);
    skills::Executor exec(m, eo);
    Rng rng(DeriveSeed(static_cast<std::uint64_t>(seed), 0, "bench.ceiling.regrasp"));
    for (int k = 0; k < steps; ++k) {
      const grasp::GraspCandidate& c = *feasible[rng.UniformInt(feasible.size())];
      const auto rep = exec.ExecuteRegrasp(sim, robot::Arm::kRight, c);
      sim.Forward();
      std::string cause = ReportCause(rep);
      const bool held = skills::PadsHold(m, sim.data(), exec.arm(robot::Arm::kRight), piece);
      if (!held) cause = "the piece is not held" + (cause.empty() ? "" : " (" + cause + ")");
      tally.Add(cause);
      std::printf("seed %d step %d candidate %d: %s\n", seed, k + 1, c.id,
                  cause.empty() ? "ok" : cause.c_str());
      if (!held) {
        ++lost_trials;
        break;
      }
    }
  }
  tally.Print("right-arm regrasps of the standing piece");
  std::printf("  trials %d (seeds %d..%d, %d steps each), hold lost in %d, empty sets %d\n", seeds,
              first_seed, first_seed + seeds - 1, steps, lost_trials, empty_sets);
}

// The cause of a bad tool state after `r`: `slot` held (or, released, back in its slot), every
// other driver in the stand.
std::string ToolCause(const sim::Sim& sim, const std::vector<grasp::ToolInfo>& tools,
                      const skills::ExecutionReport& r, int slot, bool released) {
  std::string cause = ReportCause(r);
  if (!cause.empty()) return cause;
  const mjData* d = sim.data();
  const mjModel* m = sim.model();
  for (const auto& t : tools) {
    const int site = mj_name2id(m, mjOBJ_SITE, t.slot_site.c_str());
    const double off = (Vec3(d->xpos + 3 * t.body) - Vec3(d->site_xpos + 3 * site)).norm();
    if (t.slot == slot && !released) continue;
    if (off > 0.01) {
      return r.skill + ": " + t.name +
             (t.slot == slot ? " not back in its slot" : " left the stand");
    }
  }
  if (!released) {
    const judge::ToolJudgeResult j = judge::JudgeToolStep(sim, slot);
    if (r.skill == "hand_over" && !j.success) return r.skill + ": " + j.reason;
    if (!r.held) return r.skill + ": the driver is not held";
  }
  return "";
}

void Tools() {
  auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  skills::Executor exec(m);
  const auto& tools = exec.tools();
  Tally picks, hands, returns;
  for (const auto& first : tools) {
    sim::Sim sim(world);
    sim.ResetToKeyframe("tools");
    auto report = [&](Tally& t, const skills::ExecutionReport& r, int slot, bool released,
                      const std::string& what) {
      sim.Forward();
      const std::string cause = ToolCause(sim, tools, r, slot, released);
      t.Add(cause);
      if (!cause.empty()) std::printf("%s: %s\n", what.c_str(), cause.c_str());
      return cause.empty();
    };
    if (!report(picks, exec.PickTool(sim, first.slot), first.slot, false, "pick " + first.name) ||
        !report(hands, exec.HandOver(sim), first.slot, false, "hand over " + first.name)) {
      continue;
    }
    const sim::State handed = sim.Save();
    for (const auto& next : tools) {
      if (next.slot == first.slot) continue;
      sim.Restore(handed);
      const std::string what = first.name + " -> " + next.name;
      if (!report(returns, exec.ReturnTool(sim, first.slot), first.slot, true, "return " + what) ||
          !report(picks, exec.PickTool(sim, next.slot), next.slot, false, "pick " + what) ||
          !report(hands, exec.HandOver(sim), next.slot, false, "hand over " + what)) {
        continue;
      }
      report(returns, exec.ReturnTool(sim, next.slot), next.slot, true, "return " + what + " back");
    }
  }
  picks.Print("tool picks");
  hands.Print("hand-overs");
  returns.Print("returns");
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines as they come
  const bench::MotionArgs o = bench::ParseMotionArgs(argc, argv, 40, false);
  const int seeds = o.seeds, first_seed = o.first_seed, steps = o.steps;
  const bool regrasp = o.regrasp, tools = o.tools;
  if (regrasp) Regrasps(first_seed, seeds, steps);
  if (tools) Tools();
  return 0;
}
