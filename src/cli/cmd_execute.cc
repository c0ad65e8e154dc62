#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"
#include "replanbench/skills/judge.h"
#include "replanbench/video/motion.h"
#include "replanbench/video/webm.h"
#ifdef RB_HAVE_RENDER
#include "replanbench/render/renderer.h"
#endif

namespace replanbench::cli {

namespace {

// the default of --candidate and --tool: not given
constexpr int kUnset = std::numeric_limits<int>::min();

struct ExecuteOptions {
  std::string model;
  std::string keyframe;  // default: fixation, or tools with --tool
  std::string arm = "left";
  std::uint64_t seed = 1;
  int candidate = kUnset;
  int tool = kUnset;
  std::string axis = "x";
  std::string sign = "+";
  std::string fault = "none";
  std::string physics = "hybrid";
  std::string out;
  int width = 640, height = 360;
  std::string video;  // --video FILE.webm: the skills' motion
  int video_width = 320, video_height = 240, fps = 10;
};

// Writes the recorded motion as a WebM video (--video).
void WriteVideo(const sim::World& world, std::vector<video::MotionSample> samples,
                const ExecuteOptions& o) {
  const std::vector<Image> frames =
      video::RenderMotion(world, samples, "webcam", o.video_width, o.video_height);
  video::WebmWriter writer(o.video, o.video_width, o.video_height, o.fps);
  for (const Image& f : frames) writer.Add(f);
  writer.Close();
  std::printf("%s: %d frames at %d fps\n", o.video.c_str(), writer.frames(), o.fps);
}

nlohmann::ordered_json ReportJson(const skills::ExecutionReport& r) {
  return {{"skill", r.skill},
          {"completed", r.completed},
          {"failure", r.failure},
          {"fault_injected", FaultKindName(r.fault_injected)},
          {"executed_candidate", r.executed_candidate},
          {"executed_slot", r.executed_slot},
          {"unexpected_contacts", r.unexpected_contacts},
          {"knocked", r.knocked},
          {"notes", r.notes},
          {"physics_warnings", r.physics_warnings},
          {"held", r.held},
          {"position_error_m", r.position_error},
          {"rotation_error_rad", r.rotation_error},
          {"sim_time_s", r.sim_time},
          {"physics_steps", r.physics_steps},
          {"kinematic_steps", r.kinematic_steps},
          {"kinematic_checks", r.kinematic_checks},
          {"transit_handbacks", r.transit_handbacks},
          {"plan_time_s", r.plan_time},
          {"wall_time_s", r.wall_time}};
}

void WriteWebcam([[maybe_unused]] const sim::World& world, [[maybe_unused]] const mjData* d,
                 [[maybe_unused]] const std::filesystem::path& file,
                 [[maybe_unused]] const ExecuteOptions& o) {
#ifdef RB_HAVE_RENDER
  static std::unique_ptr<render::Renderer> renderer;
  if (!renderer) renderer = std::make_unique<render::Renderer>(world);
  WritePng(renderer->Rgb(d, "webcam", o.width, o.height), file);
#else
  std::fprintf(stderr, "note: built without the render module; %s not written\n",
               file.string().c_str());
#endif
}

// The options checked; the fault they name.
skills::FaultSpec CheckOptions(const ExecuteOptions& o) {
  if (o.out.empty()) throw InputError("--out: a directory is required");
  skills::FaultSpec fault;
  const auto fault_kind = skills::ParseFaultKind(o.fault);
  if (!fault_kind) {
    throw InputError(
        "--fault: expected none, grasp_slip, missed_pick, blocked_motion or "
        "wrong_candidate, found '" +
        o.fault + "'");
  }
  fault.kind = *fault_kind;
  if (o.candidate != kUnset) RequireRange("candidate", o.candidate, 0, 1 << 30);
  if (o.tool != kUnset) RequireRange("tool", o.tool, 0, 5);
  RequireRange("width", o.width, 1, kMaxImageSide);
  RequireRange("height", o.height, 1, kMaxImageSide);
  if (!o.video.empty()) RequireRange("fps", o.fps, 1, 60);
  if (o.tool == kUnset && o.candidate == kUnset) {
    throw InputError("--candidate ID or --tool SLOT is required");
  }
  return fault;
}

Exit RunExecute(const ExecuteOptions& o) {
  skills::FaultSpec fault = CheckOptions(o);
  const bool tool_mode = o.tool != kUnset;
  std::filesystem::create_directories(o.out);
  auto world = o.model.empty() ? sim::World::LoadCell() : sim::World::Load(o.model);
  sim::Sim sim(world);
  sim.ResetToKeyframe(!o.keyframe.empty() ? o.keyframe : tool_mode ? "tools" : "fixation");
  sim::Sim before(world);
  before.Restore(sim.Save());
  skills::ExecutorOptions eo;
  eo.seed = o.seed;
  const auto physics = skills::ParsePhysicsMode(o.physics);
  if (!physics) {
    throw InputError("--physics: expected \"full\" or \"hybrid\", found \"" + o.physics + "\"");
  }
  eo.physics = *physics;
  skills::Executor exec(world->model(), eo);
  nlohmann::ordered_json out;
  out["synthetic"] = "simulated cell; judge = simulator ground truth";
  out["physics"] = o.physics;
  WriteWebcam(*world, sim.data(), std::filesystem::path(o.out) / "before.png", o);
  Rng rng(DeriveSeed(o.seed, 0, "cli.execute"));
  // --video: the positions every 1/fps s of simulated time while the skills run
  video::MotionRecorder recorder(1.0 / o.fps);
  std::optional<sim::ScopedStepObserver> observe;
  if (!o.video.empty()) {
    observe.emplace(&recorder);
    recorder.Start(sim);
  }

  if (tool_mode) {
    if (o.tool > 5)
      throw InputError("--tool: expected a slot 0..5, found " + std::to_string(o.tool));
    if (fault.kind == skills::FaultKind::kWrongCandidate) fault.substitute_slot = (o.tool + 1) % 6;
    const auto pick = exec.PickTool(sim, o.tool, fault);
    const auto hand = pick.completed ? exec.HandOver(sim) : skills::ExecutionReport{};
    recorder.Stop();
    WriteWebcam(*world, sim.data(), std::filesystem::path(o.out) / "after.png", o);
    const auto j = judge::JudgeToolStep(sim, o.tool);
    out["pick"] = ReportJson(pick);
    out["hand_over"] = ReportJson(hand);
    out["judge"] = {{"success", j.success},
                    {"in_gripper", j.in_gripper},
                    {"at_handover", j.at_handover},
                    {"others_in_stand", j.others_in_stand},
                    {"reason", j.reason}};
    std::printf("tool slot %d: pick %s, hand-over %s; judge: %s (%s)\n", o.tool,
                pick.completed ? "completed" : pick.failure.c_str(),
                hand.completed ? "completed" : hand.failure.c_str(),
                j.success ? "SUCCESS" : "FAILURE", j.reason.c_str());
  } else {
    const auto parsed_arm = robot::ParseArm(o.arm);
    if (!parsed_arm) throw InputError("--arm: expected left or right");
    const robot::Arm arm = *parsed_arm;
    Direction dir;
    if (o.axis == "x" && (o.sign == "+" || o.sign == "-")) {
      dir = o.sign == "+" ? Direction::kLeft : Direction::kRight;
    } else if (o.axis == "y" && (o.sign == "+" || o.sign == "-")) {
      dir = o.sign == "+" ? Direction::kUp : Direction::kDown;
    } else {
      throw InputError("--axis/--sign: expected x|y and +|-, found '" + o.axis + "' '" + o.sign +
                       "'");
    }
    const grasp::CandidateSet set =
        grasp::GenerateCandidates(world->model(), sim.data(), arm, o.seed);
    const grasp::GraspCandidate* c = set.Find(o.candidate);
    if (!c || c->stage != grasp::Stage::kPlannable) {
      std::string ids;
      for (const auto* f : set.Feasible()) ids += " " + std::to_string(f->id);
      throw InputError("--candidate: " + std::to_string(o.candidate) +
                       " is not in the feasible set O of seed " + std::to_string(o.seed) +
                       " (feasible:" + ids + ")");
    }
    if (fault.kind == skills::FaultKind::kWrongCandidate) {
      fault.substitute = skills::PickWrongCandidate(set, c->id, rng);
    }
    const auto rep = exec.ExecuteRegrasp(sim, arm, *c, fault);
    recorder.Stop();
    WriteWebcam(*world, sim.data(), std::filesystem::path(o.out) / "after.png", o);
    const auto e = judge::MakeFixationExpectation(set, dir);
    const auto j = judge::JudgeFixationStep(before, sim, e, &rep);
    const auto sel = judge::SelectionValidity(set, {c->id}, e);
    out["execution"] = ReportJson(rep);
    out["instruction"] = {{"direction", DirectionName(dir)},
                          {"axis", e.axis},
                          {"sign", e.sign},
                          {"travel_range_m", e.travel_range},
                          {"min_displacement_m", e.MinDisplacement()}};
    out["judge"] = {{"success", j.success},
                    {"direction_ok", j.direction_ok},
                    {"distance_ok", j.distance_ok},
                    {"held", j.held},
                    {"no_unexpected_contact", j.no_unexpected_contact},
                    {"displacement_m", j.displacement},
                    {"reason", j.reason}};
    out["selection_valid"] = sel.all_valid;
    std::printf(
        "regrasp candidate %d (executed %d): %s; final error %.1f mm / %.1f deg; "
        "judge (%s): %s (%s), displacement %+.1f mm, travel range %.0f mm\n",
        c->id, rep.executed_candidate, rep.completed ? "completed" : rep.failure.c_str(),
        rep.position_error * 1e3, rep.rotation_error * 180 / M_PI, DirectionName(dir),
        j.success ? "SUCCESS" : "FAILURE", j.reason.c_str(), j.displacement * 1e3,
        e.travel_range * 1e3);
  }
  observe.reset();
  if (!o.video.empty()) WriteVideo(*world, recorder.Take(), o);
  std::ofstream f(std::filesystem::path(o.out) / "verdict.json");
  f << out.dump(2) << "\n";
  return Exit::kDone;
}

}  // namespace

void AddExecuteCommand(CLI::App& app) {
  auto o = std::make_shared<ExecuteOptions>();
  auto* sub = app.add_subcommand(
      "execute",
      "Execute one regrasp (--candidate ID) or tool pick + hand-over (--tool SLOT) in the "
      "simulated cell; write before/after webcam PNGs and the simulator judge's verdict");
  sub->add_option("--model", o->model, "MJCF file (default: models/cell.xml)");
  sub->add_option("--keyframe", o->keyframe, "start state (default fixation, tools with --tool)");
  sub->add_option("--arm", o->arm, "left or right")->capture_default_str();
  AddSeedOption(sub, "--seed", &o->seed, "candidate and planning seed");
  sub->add_option("--candidate", o->candidate, "grasp candidate id (from 'candidates')");
  sub->add_option("--tool", o->tool, "tool stand slot 0..5");
  sub->add_option("--axis", o->axis, "instruction axis: x (left/right) or y (up/down)")
      ->capture_default_str();
  sub->add_option("--sign", o->sign, "instruction sign: + or -")->capture_default_str();
  sub->add_option("--fault", o->fault,
                  "inject: none, grasp_slip, missed_pick, blocked_motion, wrong_candidate")
      ->capture_default_str();
  sub->add_option(
         "--physics", o->physics,
         "the skills' physics: hybrid (free-space transit kinematic, contact in dynamics, resting "
         "bystanders frozen) or full (dynamics throughout, for validation)")
      ->capture_default_str();
  sub->add_option("--out", o->out, "output directory")->required();
  sub->add_option("--video", o->video,
                  "also write the motion of the regrasp (pick and hand-over) as a WebM video");
  sub->add_option("--video-width", o->video_width, "video frame width, px (even)")
      ->capture_default_str();
  sub->add_option("--video-height", o->video_height, "video frame height, px (even)")
      ->capture_default_str();
  sub->add_option("--fps", o->fps, "video frames per second of simulated time")
      ->capture_default_str();
  sub->callback([o] { CommandExit() = RunExecute(*o); });
}

}  // namespace replanbench::cli
