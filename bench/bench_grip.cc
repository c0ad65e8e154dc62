// The grip against the commanded force (skills::PlayGrip): for each arm's held piece in the
// fixation keyframe (left: the lying extrusion_300, right: the standing extrusion_200) and each
// commanded grasp force over the gripper's range, the worker's action (a push along the piece and
// a twist about it) played from the keyframe, and the slip, the peak pad force, the settled pad
// force and whether the piece is still held printed as a Markdown table. A plain program: the
// numbers are deterministic; the time per play is this host's.
//
//   bench_grip [--push N] [--twist NM] [--push-ratio R] [--twist-ratio R] [--duration S]
//              [--from N] [--to N] [--step N]
// (--push-ratio and --twist-ratio add that many N and N m per N of the commanded force)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "replanbench/robot/arm.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/grip.h"

namespace {

using namespace replanbench;

struct Args {
  skills::WorkerAction action{30.0, 0.5, 0.5};
  double push_ratio = 0, twist_ratio = 0;  // N and N m per N of grasp force, added
  double from = 10, to = 100, step = 10;
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const double v = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--push")) {
      a.action.push_n = v;
    } else if (!std::strcmp(argv[i], "--twist")) {
      a.action.twist_nm = v;
    } else if (!std::strcmp(argv[i], "--duration")) {
      a.action.duration_s = v;
    } else if (!std::strcmp(argv[i], "--push-ratio")) {
      a.push_ratio = v;
    } else if (!std::strcmp(argv[i], "--twist-ratio")) {
      a.twist_ratio = v;
    } else if (!std::strcmp(argv[i], "--from")) {
      a.from = v;
    } else if (!std::strcmp(argv[i], "--to")) {
      a.to = v;
    } else if (!std::strcmp(argv[i], "--step")) {
      a.step = v;
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      std::exit(2);
    }
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  const auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  std::printf("worker's action: push %.1f N along the piece, twist %.2f N m about it, %.2f s\n\n",
              args.action.push_n, args.action.twist_nm, args.action.duration_s);
  std::printf(
      "| arm | piece | force N | slip mm | peak pad force N | settled pad force N | "
      "held | ms per play |\n|---|---|---|---|---|---|---|---|\n");
  for (const robot::Arm a : {robot::Arm::kLeft, robot::Arm::kRight}) {
    const robot::ArmModel arm = robot::ArmModel::Create(m, robot::NextageArmSpec(a), "cell");
    const char* piece_name = a == robot::Arm::kLeft ? "extrusion_300" : "extrusion_200";
    const int piece = world->BodyId(piece_name);
    for (double f = args.from; f <= args.to + 1e-9; f += args.step) {
      sim::Sim sim(world);
      sim.ResetToKeyframe("fixation");
      const auto t0 = std::chrono::steady_clock::now();
      skills::WorkerAction action = args.action;
      action.push_n += args.push_ratio * f;
      action.twist_nm += args.twist_ratio * f;
      const skills::GripReport r = skills::PlayGrip(sim, arm, piece, {0.08, f}, action);
      const double ms =
          1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("| %s | %s | %.0f | %.3f | %.1f | %.1f | %s | %.0f |\n", robot::ArmName(a),
                  piece_name, f, 1e3 * r.slip_m, r.peak_force_n, r.settled_force_n,
                  r.held ? "yes" : "no", ms);
    }
  }
  return 0;
}
