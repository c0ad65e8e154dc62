#include <cstdio>
#include <filesystem>
#include <string>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/store/store.h"
#include "replanbench/video/replay.h"
#include "replanbench/video/webm.h"

namespace replanbench::cli {

namespace {

struct VideoOptions {
  std::string db;
  video::ReplayRequest request;
  int fps = 10;
  std::string out;
  std::string strip;  // optional PNG motion strip
};

Exit RunVideo(VideoOptions o) {
  RequireRange("step", o.request.step, 0, 1000);
  RequireRange("attempt", o.request.attempt, 0, 1000);
  RequireRange("width", o.request.width, 16, kMaxImageSide);
  RequireRange("height", o.request.height, 16, kMaxImageSide);
  RequireRange("fps", o.fps, 1, 60);
  if (o.request.width % 2 || o.request.height % 2) {
    throw InputError("--width/--height: a video size must be even, found " +
                     std::to_string(o.request.width) + "x" + std::to_string(o.request.height));
  }
  o.request.fps = o.fps;
  store::Store db = store::Store::OpenReadOnly(o.db);
  const Result<std::vector<video::AttemptMotion>> replayed = video::ReplayEpisode(db, o.request);
  if (!replayed) throw InputError(replayed.error().message);  // the episode cannot be replayed
  const std::vector<video::AttemptMotion>& motions = *replayed;
  if (motions.empty()) {
    throw InputError(o.db + ": episode " + o.request.episode + ": no executed attempt" +
                     (o.request.step ? " in step " + std::to_string(o.request.step) : "") +
                     (o.request.attempt ? " numbered " + std::to_string(o.request.attempt) : ""));
  }
  // the attempts one after another (a whole step or episode)
  const std::filesystem::path out(o.out);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  video::WebmWriter writer(out, o.request.width, o.request.height, o.fps);
  std::vector<Image> all;
  for (const video::AttemptMotion& m : motions) {
    for (const Image& f : m.frames) writer.Add(f);
    std::printf("step %d attempt %d: %zu frames\n", m.step, m.attempt, m.frames.size());
    if (!o.strip.empty()) all.insert(all.end(), m.frames.begin(), m.frames.end());
  }
  writer.Close();
  std::printf("%s: %d frames at %d fps (%dx%d), replay checked against the stored state\n",
              o.out.c_str(), writer.frames(), o.fps, o.request.width, o.request.height);
  if (!o.strip.empty()) {
    WritePng(video::MotionStrip(all, 6, 160), o.strip);
    std::printf("%s: motion strip\n", o.strip.c_str());
  }
  return Exit::kDone;
}

}  // namespace

void AddVideoCommand(CLI::App& app) {
  auto o = std::make_shared<VideoOptions>();
  auto* sub = app.add_subcommand(
      "video",
      "Write the motion of a stored attempt (or of a step, or a whole episode) as a WebM video, "
      "replayed from the run's seeds and stored answers and checked to end in the stored state");
  sub->add_option("--db", o->db, "run directory (run.sqlite + images/)")->required();
  sub->add_option("--episode", o->request.episode, "episode key (as `export` lists them)")
      ->required();
  sub->add_option("--step", o->request.step, "step 1..n (default: every step)");
  sub->add_option("--attempt", o->request.attempt, "attempt 1..n (default: every executed one)");
  sub->add_option("--camera", o->request.camera, "camera of the cell")->capture_default_str();
  sub->add_option("--width", o->request.width, "frame width, px (even)")->capture_default_str();
  sub->add_option("--height", o->request.height, "frame height, px (even)")->capture_default_str();
  sub->add_option("--fps", o->fps, "frames per second of simulated time")->capture_default_str();
  sub->add_option("--strip", o->strip, "also write a motion strip (PNG) of the frames");
  sub->add_option("--out", o->out, "the video file (.webm)")->required();
  sub->callback([o] { CommandExit() = RunVideo(*o); });
}

}  // namespace replanbench::cli
