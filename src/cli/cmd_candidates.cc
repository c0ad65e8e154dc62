#include <cstdio>
#include <string>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/sim/world.h"

namespace replanbench::cli {

namespace {

struct CandidatesOptions {
  std::string model;
  std::string keyframe = "fixation";
  std::string arm = "left";
  std::uint64_t seed = 1;
  int samples = 100;
  bool json = false;
  bool all = false;
  std::string save;
};

Exit RunCandidates(const CandidatesOptions& o) {
  RequireRange("samples", o.samples, 1, 1000000);
  const auto parsed_arm = robot::ParseArm(o.arm);
  if (!parsed_arm) throw InputError("--arm: expected left or right, found '" + o.arm + "'");
  const robot::Arm arm = *parsed_arm;
  auto world = o.model.empty() ? sim::World::LoadCell() : sim::World::Load(o.model);
  sim::Sim sim(world);
  sim.ResetToKeyframe(o.keyframe);
  grasp::FunnelOptions fo;
  fo.num_samples = o.samples;
  const grasp::CandidateSet set =
      grasp::GenerateCandidates(world->model(), sim.data(), arm, o.seed, fo);
  if (!o.save.empty()) grasp::SaveCandidateSet(set, o.save);
  if (o.json) {
    std::printf("%s\n", grasp::CandidateSetToJson(set, !o.all).c_str());
    return Exit::kDone;
  }
  const auto& f = set.funnel;
  std::printf("piece %s held by the %s arm, seed %llu\n", set.piece.c_str(), set.arm.c_str(),
              static_cast<unsigned long long>(set.seed));
  std::printf("funnel: sampled %d -> collision-free %d -> reachable %d -> plannable %d\n",
              f.sampled, f.collision_free, f.reachable, f.plannable);
  std::printf("stage time (s): sample %.4f  collision %.4f  ik %.4f  plan %.4f\n", f.t_sample,
              f.t_collision, f.t_ik, f.t_plan);
  std::printf("current grasp p_I = (%+.3f, %+.3f, %+.3f)\n", set.p_I_current.x(),
              set.p_I_current.y(), set.p_I_current.z());
  for (const auto& c : set.all) {
    if (!o.all && c.stage != grasp::Stage::kPlannable) continue;
    std::printf("  id %3d  %-14s s %+.3f face %d  p_I (%+.3f, %+.3f, %+.3f)  %s\n", c.id,
                grasp::StageName(c.stage), c.s, c.face, c.p_I.x(), c.p_I.y(), c.p_I.z(),
                c.rejection.c_str());
  }
  return Exit::kDone;
}

}  // namespace

void AddCandidatesCommand(CLI::App& app) {
  auto o = std::make_shared<CandidatesOptions>();
  auto* sub = app.add_subcommand(
      "candidates",
      "Sample grasp candidates on the piece an arm holds and print the funnel (sampled -> "
      "collision-free -> IK-reachable -> plannable) and the feasible set O");
  sub->add_option("--model", o->model, "MJCF file (default: models/cell.xml)");
  sub->add_option("--keyframe", o->keyframe, "start state")->capture_default_str();
  sub->add_option("--arm", o->arm, "left or right")->capture_default_str();
  AddSeedOption(sub, "--seed", &o->seed, "sampling and planning seed");
  sub->add_option("--samples", o->samples, "grasps to sample")->capture_default_str();
  sub->add_flag("--json", o->json, "print the candidate set as JSON");
  sub->add_flag("--all", o->all, "include rejected samples with their reasons");
  sub->add_option("--save", o->save, "write the whole candidate set (JSON) to this file");
  sub->callback([o] { CommandExit() = RunCandidates(*o); });
}

}  // namespace replanbench::cli
