// replanbench render: one off-screen image of the cell at a keyframe.
#include <cstdio>
#include <string>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/common/provenance.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/world.h"

namespace replanbench::cli {

namespace {

struct RenderCommandOptions {
  std::string model;
  std::string keyframe = "home";
  std::string camera = "webcam";
  int width = 1280;
  int height = 720;
  std::string out = "cell.png";
  std::string segmentation;
  std::string quality = "fast";
  double light_scale = 1.0;
};

Exit RunRender(const RenderCommandOptions& o) {
  RequireRange("width", o.width, 1, kMaxImageSide);
  RequireRange("height", o.height, 1, kMaxImageSide);
  const render::Quality quality = render::ParseQuality(o.quality);
  const std::string model = o.model.empty() ? DataPath("models/cell.xml").string() : o.model;
  auto world = sim::World::Load(model);
  sim::Sim sim(world);
  sim.ResetToKeyframe(o.keyframe);
  render::Renderer renderer(*world, {o.width, o.height, quality});
  renderer.SetLightScale(o.light_scale);
  const Image rgb = renderer.Rgb(sim.data(), o.camera, o.width, o.height);
  WritePng(rgb, o.out);
  std::printf("wrote %s (%dx%d, camera %s, keyframe %s, quality %s)\n", o.out.c_str(), o.width,
              o.height, o.camera.c_str(), o.keyframe.c_str(), render::QualityName(quality));
  if (!o.segmentation.empty()) {
    const render::Segmentation seg = renderer.Segment(sim.data(), o.camera, o.width, o.height);
    WritePng(seg.ToColorImage(), o.segmentation);
    std::printf("wrote %s (per-body false colours)\n", o.segmentation.c_str());
  }
  return Exit::kDone;
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto opts = std::make_shared<RenderCommandOptions>();
  auto* sub = app.add_subcommand(
      "render", "Render the cell off-screen (OSMesa) at a keyframe and write a PNG");
  sub->add_option("--model", opts->model, "MJCF scene (default: models/cell.xml)");
  sub->add_option("--keyframe", opts->keyframe, "keyframe: home, fixation or tools")
      ->capture_default_str();
  sub->add_option("--camera", opts->camera, "camera: webcam, head_left or head_right")
      ->capture_default_str();
  sub->add_option("--width", opts->width, "image width, px (1 to 4096)")->capture_default_str();
  sub->add_option("--height", opts->height, "image height, px (1 to 4096)")->capture_default_str();
  sub->add_option("--out", opts->out, "output PNG")->capture_default_str();
  sub->add_option("--segmentation", opts->segmentation,
                  "also write a per-body false-colour segmentation PNG here");
  sub->add_option("--quality", opts->quality,
                  "fast (no shadows, no MSAA) or high (shadows + 4x MSAA)")
      ->capture_default_str();
  sub->add_option("--light-scale", opts->light_scale, "scale every light's intensity")
      ->capture_default_str();
  sub->callback([opts] { CommandExit() = RunRender(*opts); });
}

}  // namespace replanbench::cli
