// Motion benchmarks: the grasp-candidate funnel per stage and planning per candidate on the
// cell's fixation keyframe, and one regrasp execution. Benchmarks are not tests.
#include <benchmark/benchmark.h>

#include "replanbench/grasp/candidates.h"
#include "replanbench/plan/collision_world.h"
#include "replanbench/plan/planner.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"

namespace {

using namespace replanbench;

std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::LoadCell();
  return world;
}

// The whole funnel for one seed; the counters report each stage's share of the time.
void BM_CandidateFunnel(benchmark::State& state) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("fixation");
  std::uint64_t seed = 1;
  double t_col = 0, t_ik = 0, t_plan = 0, plannable = 0;
  for (auto _ : state) {
    const auto set =
        grasp::GenerateCandidates(Cell()->model(), s.data(), robot::Arm::kLeft, seed++);
    t_col += set.funnel.t_collision;
    t_ik += set.funnel.t_ik;
    t_plan += set.funnel.t_plan;
    plannable += set.funnel.plannable;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["collision_s"] = t_col / n;
  state.counters["ik_s"] = t_ik / n;
  state.counters["plan_s"] = t_plan / n;
  state.counters["plannable"] = plannable / n;
}
BENCHMARK(BM_CandidateFunnel)->Unit(benchmark::kMillisecond)->Iterations(5);

// Planning one feasible candidate's transfer (retreat -> pre-grasp) with the executor's budget.
void BM_PlanPerCandidate(benchmark::State& state) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("fixation");
  const auto set = grasp::GenerateCandidates(Cell()->model(), s.data(), robot::Arm::kLeft, 3);
  const auto feasible = set.Feasible();
  if (feasible.empty() || set.q_retreat.size() == 0) {
    state.SkipWithError("no feasible candidate");
    return;
  }
  const mjModel* m = Cell()->model();
  const auto arm = robot::ArmModel::Create(m, robot::NextageArmSpec(robot::Arm::kLeft), "cell");
  plan::CollisionWorld world(m, plan::kPlanningPadding);
  world.SetQpos(s.data()->qpos);
  const int home = mj_name2id(m, mjOBJ_KEY, "home");
  plan::JointPlanner planner(
      &world, arm, plan::ArmPlanningPairs(&world, arm, {}, {}, m->key_qpos + home * m->nq));
  std::size_t k = 0;
  for (auto _ : state) {
    const auto* c = feasible[k++ % feasible.size()];
    auto path = planner.Plan(set.q_retreat, c->q_pregrasp,
                             skills::ExecutorOptions::DefaultPlanner(), c->id);
    benchmark::DoNotOptimize(path);
  }
}
BENCHMARK(BM_PlanPerCandidate)->Unit(benchmark::kMillisecond);

// One regrasp in the simulator (physics, planning, monitoring), from the fixation keyframe.
void BM_Regrasp(benchmark::State& state) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("fixation");
  const auto set = grasp::GenerateCandidates(Cell()->model(), s.data(), robot::Arm::kLeft, 3);
  if (set.Feasible().empty()) {
    state.SkipWithError("no feasible candidate");
    return;
  }
  const sim::State start = s.Save();
  skills::Executor exec(Cell()->model());
  double steps = 0;
  for (auto _ : state) {
    s.Restore(start);
    const auto rep = exec.ExecuteRegrasp(s, robot::Arm::kLeft, *set.Feasible().front());
    steps += rep.physics_steps;
  }
  state.counters["physics_steps"] = steps / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Regrasp)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
