// Hybrid against full physics (skills::PhysicsMode): the same executions played both ways from
// the same state, their judged outcomes compared, and the time each took.
//
// Regrasps: for each seed and arm (left: the lying extrusion_300, right: the standing
// extrusion_200), the funnel from the fixation keyframe, then --steps consecutive regrasps to
// feasible candidates drawn at random. Each regrasp starts from the full-physics state of the
// step before (both modes start from the same state), and is judged by the simulator for all
// four instructions (left, right, up, down: judge::JudgeFixationStep), plus completed, held,
// unexpected contacts and knocked bystanders. Tools: every driver picked from the tools keyframe
// and handed over, then, from that state, for every other driver: the held one returned, the
// other picked and handed over; each skill judged by its own report, the hand-over by
// judge::JudgeToolStep, the return by the driver's place in its slot, and the other drivers'
// places in the stand.
//
// An execution agrees when every judged outcome is the same in both modes. Prints the
// agreement, the largest differences of the final TCP pose (the grasp), and the CPU time (of the
// thread: the host is shared) and steps per execution in each mode. A plain program: counts over
// seeds (deterministic per seed) and timings of this host.
//
//   bench_physics [--seeds N] [--first-seed S] [--steps K] [--no-regrasp] [--no-tools] [--verbose]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "motion_args.h"
#include "replanbench/common/rng.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/grasp/tools.h"
#include "replanbench/sim/frames.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"
#include "replanbench/skills/judge.h"

namespace {

using namespace replanbench;
using skills::ExecutionReport;
using skills::PhysicsMode;

struct Tally {
  int executions = 0, agreed = 0;
  double max_position = 0, max_rotation = 0;  // final TCP, hybrid vs full
  double wall[2] = {0, 0};                    // s, full and hybrid
  long physics_steps[2] = {0, 0}, kinematic_steps[2] = {0, 0};
  int handbacks = 0;
  void Print(const char* what) const {
    const double n = std::max(1, executions);
    std::printf(
        "%s: %d executions, %d agree (%.1f %%); final TCP differs by at most %.2f mm, "
        "%.3f deg\n",
        what, executions, agreed, 100.0 * agreed / n, 1e3 * max_position,
        max_rotation * 180.0 / M_PI);
    std::printf("  full:   %.1f ms of CPU, %.0f physics steps per execution\n", 1e3 * wall[0] / n,
                physics_steps[0] / n);
    std::printf(
        "  hybrid: %.1f ms of CPU, %.0f physics + %.0f kinematic steps per execution; %d "
        "transits handed back to dynamics (speed-up %.2fx)\n",
        1e3 * wall[1] / n, physics_steps[1] / n, kinematic_steps[1] / n, handbacks,
        wall[1] > 0 ? wall[0] / wall[1] : 0.0);
  }
};

skills::ExecutorOptions Options(PhysicsMode mode, std::uint64_t seed) {
  skills::ExecutorOptions o;
  o.physics = mode;
  o.seed = seed;
  return o;
}

// The judged outcome of one execution as a string: equal strings, equal outcomes.
std::string Outcome(const ExecutionReport& r) {
  std::string s = r.completed ? "completed" : "stopped: " + r.failure;
  s += r.held ? ", held" : ", not held";
  for (const std::string& c : r.unexpected_contacts) s += ", contact " + c;
  for (const std::string& k : r.knocked) s += ", knocked " + k;
  return s;
}

void Compare(Tally& t, const ExecutionReport& full, const sim::Sim& full_sim,
             const ExecutionReport& hybrid, const sim::Sim& hybrid_sim, int tcp_site,
             const std::string& full_outcome, const std::string& hybrid_outcome,
             const std::string& what, bool verbose, double wall_full, double wall_hybrid) {
  ++t.executions;
  const bool agree = full_outcome == hybrid_outcome;
  if (agree) ++t.agreed;
  const Pose a = sim::SitePose(full_sim.data(), tcp_site);
  const Pose b = sim::SitePose(hybrid_sim.data(), tcp_site);
  const double dp = robot::PositionError(a, b), dr = robot::RotationError(a, b);
  t.max_position = std::max(t.max_position, dp);
  t.max_rotation = std::max(t.max_rotation, dr);
  t.wall[0] += wall_full;
  t.wall[1] += wall_hybrid;
  t.physics_steps[0] += full.physics_steps;
  t.physics_steps[1] += hybrid.physics_steps;
  t.kinematic_steps[0] += full.kinematic_steps;
  t.kinematic_steps[1] += hybrid.kinematic_steps;
  t.handbacks += hybrid.transit_handbacks;
  if (!agree || verbose) {
    std::printf("%s: %s | full: %s | hybrid: %s | dTCP %.2f mm %.3f deg\n", what.c_str(),
                agree ? "agree" : "DIFFER", full_outcome.c_str(), hybrid_outcome.c_str(), 1e3 * dp,
                dr * 180.0 / M_PI);
  }
}

// CPU seconds of this thread: the host is shared, and its wall clock counts the neighbours
double ThreadCpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

template <typename F>
double Timed(F&& f) {
  const double t0 = ThreadCpu();
  f();
  return ThreadCpu() - t0;
}

void Regrasps(Tally& tally, int first_seed, int seeds, int steps, bool verbose) {
  auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  for (robot::Arm arm : {robot::Arm::kLeft, robot::Arm::kRight}) {
    for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
      sim::Sim full_sim(world), hybrid_sim(world), before(world);
      full_sim.ResetToKeyframe("fixation");
      const auto set =
          grasp::GenerateCandidates(m, full_sim.data(), arm, static_cast<std::uint64_t>(seed));
      const auto feasible = set.Feasible();
      if (feasible.empty()) continue;
      skills::Executor full(m, Options(PhysicsMode::kFull, seed));
      skills::Executor hybrid(m, Options(PhysicsMode::kHybrid, seed));
      const int tcp = full.arm(arm).tcp_site();
      Rng rng(DeriveSeed(static_cast<std::uint64_t>(seed), 0, "bench.physics.regrasp"));
      for (int k = 0; k < steps; ++k) {
        const grasp::GraspCandidate& c = *feasible[rng.UniformInt(feasible.size())];
        const sim::State start = full_sim.Save();
        before.Restore(start);
        hybrid_sim.Restore(start);
        ExecutionReport rf, rh;
        const double wf = Timed([&] { rf = full.ExecuteRegrasp(full_sim, arm, c); });
        const double wh = Timed([&] { rh = hybrid.ExecuteRegrasp(hybrid_sim, arm, c); });
        full_sim.Forward();
        hybrid_sim.Forward();
        std::string of = Outcome(rf), oh = Outcome(rh);
        std::string moved;  // the grasp point's displacement per instruction, full / hybrid
        for (Direction dir :
             {Direction::kLeft, Direction::kRight, Direction::kUp, Direction::kDown}) {
          const auto e = judge::MakeFixationExpectation(set, dir);
          const judge::JudgeResult jf = judge::JudgeFixationStep(before, full_sim, e, &rf);
          before.Restore(start);
          const judge::JudgeResult jh = judge::JudgeFixationStep(before, hybrid_sim, e, &rh);
          before.Restore(start);
          of += jf.success ? " 1" : " 0";
          oh += jh.success ? " 1" : " 0";
          char one[96];
          std::snprintf(one, sizeof one, " %.2f/%.2f (min %.2f)", 1e3 * jf.displacement * e.sign,
                        1e3 * jh.displacement * e.sign, 1e3 * e.MinDisplacement());
          moved += one;
        }
        if (of != oh)
          std::printf("  grasp point moved, mm, left right up down:%s\n", moved.c_str());
        char what[96];
        std::snprintf(what, sizeof what, "%s seed %d step %d candidate %d",
                      arm == robot::Arm::kLeft ? "left" : "right", seed, k + 1, c.id);
        Compare(tally, rf, full_sim, rh, hybrid_sim, tcp, of, oh, what, verbose, wf, wh);
        if (!rf.held) break;  // the trial's hold is lost: every later step finds no piece
      }
    }
  }
}

// The judged state of the stand after a tool skill: which drivers are away from their slots,
// the hand-over judge for `slot`.
std::string ToolOutcome(const sim::Sim& sim, const std::vector<grasp::ToolInfo>& tools,
                        const ExecutionReport& r, int slot) {
  std::string s = Outcome(r);
  const mjData* d = sim.data();
  const mjModel* m = sim.model();
  for (const auto& t : tools) {
    const int site = mj_name2id(m, mjOBJ_SITE, t.slot_site.c_str());
    const double off = (Vec3(d->xpos + 3 * t.body) - Vec3(d->site_xpos + 3 * site)).norm();
    s += off > 0.01 ? " out:" + t.name : "";
  }
  if (r.skill == "hand_over") s += judge::JudgeToolStep(sim, slot).success ? " handed" : " not";
  return s;
}

void Tools(Tally& tally, bool verbose) {
  auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  skills::Executor full(m, Options(PhysicsMode::kFull, 1));
  skills::Executor hybrid(m, Options(PhysicsMode::kHybrid, 1));
  const auto& tools = full.tools();
  const int tcp = full.arm(skills::Executor::kToolArm).tcp_site();
  sim::Sim full_sim(world), hybrid_sim(world);
  // one skill both ways from the full-physics state; false when the full one failed
  auto play = [&](const std::string& what, int slot, auto&& skill) {
    hybrid_sim.Restore(full_sim.Save());
    ExecutionReport rf, rh;
    const double wf = Timed([&] { rf = skill(full, full_sim); });
    const double wh = Timed([&] { rh = skill(hybrid, hybrid_sim); });
    full_sim.Forward();
    hybrid_sim.Forward();
    const std::string of = ToolOutcome(full_sim, tools, rf, slot);
    const std::string oh = ToolOutcome(hybrid_sim, tools, rh, slot);
    Compare(tally, rf, full_sim, rh, hybrid_sim, tcp, of, oh, what, verbose, wf, wh);
    return rf.completed && rf.unexpected_contacts.empty() && rf.knocked.empty();
  };
  auto pick = [&](int slot) {
    return [slot](skills::Executor& e, sim::Sim& s) { return e.PickTool(s, slot); };
  };
  auto hand = [](skills::Executor& e, sim::Sim& s) { return e.HandOver(s); };
  auto back = [](int slot) {
    return [slot](skills::Executor& e, sim::Sim& s) { return e.ReturnTool(s, slot); };
  };
  for (const auto& first : tools) {
    full_sim.ResetToKeyframe("tools");
    if (!play("pick " + first.name, first.slot, pick(first.slot)) ||
        !play("hand over " + first.name, first.slot, hand)) {
      continue;
    }
    const sim::State handed = full_sim.Save();
    for (const auto& next : tools) {
      if (next.slot == first.slot) continue;
      full_sim.Restore(handed);
      const std::string w = first.name + " -> " + next.name;
      if (!play("return " + w, first.slot, back(first.slot)) ||
          !play("pick " + w, next.slot, pick(next.slot)) ||
          !play("hand over " + w, next.slot, hand)) {
        continue;
      }
      play("return " + w + " back", next.slot, back(next.slot));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines as they come
  const bench::MotionArgs o = bench::ParseMotionArgs(argc, argv, 20, true);
  const int seeds = o.seeds, first_seed = o.first_seed, steps = o.steps;
  const bool regrasp = o.regrasp, tools = o.tools, verbose = o.verbose;
  Tally r, t;
  if (regrasp) {
    Regrasps(r, first_seed, seeds, steps, verbose);
    r.Print("regrasps (left and right arm)");
  }
  if (tools) {
    Tools(t, verbose);
    t.Print("tool skills (pick, hand-over, return)");
  }
  Tally all = r;
  all.executions += t.executions;
  all.agreed += t.agreed;
  all.max_position = std::max(r.max_position, t.max_position);
  all.max_rotation = std::max(r.max_rotation, t.max_rotation);
  for (int k = 0; k < 2; ++k) {
    all.wall[k] += t.wall[k];
    all.physics_steps[k] += t.physics_steps[k];
    all.kinematic_steps[k] += t.kinematic_steps[k];
  }
  all.handbacks += t.handbacks;
  all.Print("all");
  return 0;
}
