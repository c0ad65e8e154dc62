// Off-screen rendering of a sim::World with OSMesa (software GL, no display, no GPU). A Renderer
// owns one OSMesa context and buffer, MuJoCo's mjvScene and mjrContext (freed in reverse order
// while the GL context is current); make one per thread and reuse it for every frame. Not
// thread-safe. Every call takes an mjData whose kinematics are current (after Sim::Forward, Step
// or ResetToKeyframe) and only reads it.
//
// Images are top row first; depth in metres along the camera's viewing axis; segmentation holds
// body ids (-1 where nothing is drawn). Errors: an OSMesa context or framebuffer that cannot be
// made, or MuJoCo failing to make its render context, is a SimError; a frame size outside
// (0, max] or an unknown quality name is an InputError.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "replanbench/common/image.h"
#include "replanbench/render/scene_edits.h"
#include "replanbench/sim/world.h"

namespace replanbench::render {

// kFast: no shadows, no multisampling (about 5x faster on llvmpipe). kHigh: shadows from the
// lights that cast them, with the model's shadow map size, and 4x MSAA.
enum class Quality { kFast, kHigh };

// Parses "fast" / "high"; throws InputError naming `what` otherwise.
Quality ParseQuality(std::string_view text, std::string_view what = "--quality");
const char* QualityName(Quality q);

struct RenderOptions {
  int max_width = 1280;  // largest frame this renderer will draw, px
  int max_height = 720;
  Quality quality = Quality::kFast;
};

// Per-pixel body ids (-1 where no geom is drawn), top row first.
struct Segmentation {
  int width = 0;
  int height = 0;
  std::vector<int> body;

  int At(int x, int y) const { return body[static_cast<std::size_t>(y) * width + x]; }
  // Number of pixels of a body.
  long Count(int body_id) const;
  // A false-colour picture: each body a fixed colour derived from its id, background black.
  Image ToColorImage() const;
};

class Renderer {
 public:
  // Throws InputError when the sizes are not positive, SimError when no GL context can be made.
  Renderer(const sim::World& world, RenderOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RenderOptions& options() const { return options_; }

  // RGB image from a named camera of the model. width/height must not exceed the options'
  // maxima (InputError otherwise); an unknown camera is an InputError.
  Image Rgb(const mjData* data, std::string_view camera, int width, int height);
  // Distance along the camera's viewing axis to the nearest surface, m, per pixel, top row
  // first; the far plane (model vis.map.zfar * extent) where nothing is drawn.
  std::vector<float> Depth(const mjData* data, std::string_view camera, int width, int height);
  // Per-pixel body id of the visible geoms (always rendered without multisampling).
  Segmentation Segment(const mjData* data, std::string_view camera, int width, int height);
  // Visible pixels of `body` in the full scene over the pixels it covers when rendered alone,
  // in [0, 1]; 0 when the body is outside the view. Models occlusion by other bodies.
  double VisibleFraction(const mjData* data, std::string_view camera, std::string_view body,
                         int width, int height);
  // The two pixel counts behind VisibleFraction: `body`'s pixels in the full scene, and the
  // pixels it covers rendered alone (one segmentation pass each). A caller whose body and camera
  // have not moved may keep the second.
  long VisiblePixels(const mjData* data, std::string_view camera, std::string_view body, int width,
                     int height);
  long CoveredPixels(const mjData* data, std::string_view camera, std::string_view body, int width,
                     int height);
  // The segmentation of `body` rendered alone (its pixels hold its id, the rest -1).
  Segmentation SegmentAlone(const mjData* data, std::string_view camera, std::string_view body,
                            int width, int height);

  // Scales the diffuse, ambient and specular light of every light (and the headlight), for
  // lighting perturbations; 1 = the model's lighting.
  void SetLightScale(double scale) { light_scale_ = scale; }
  double light_scale() const { return light_scale_; }
  // Visual factors applied to every later frame (render/scene_edits.h); a default SceneEdits
  // draws the model as it is.
  void SetEdits(SceneEdits edits) { edits_ = std::move(edits); }
  const SceneEdits& edits() const { return edits_; }

 private:
  struct GlContext;
  struct MjContext;
  struct SceneDeleter {
    void operator()(mjvScene* scene) const;
  };
  enum class Pass { kColor, kSegment };

  void Prepare(const mjData* data, std::string_view camera, int width, int height, Pass pass,
               int only_body);
  void Draw(MjContext& context, int width, int height, bool read_depth = false);
  std::vector<int> ReadSegment(MjContext& context, int width, int height);
  MjContext& PlainContext();

  const sim::World& world_;
  RenderOptions options_;
  double light_scale_ = 1.0;
  SceneEdits edits_;
  // declaration order = construction order; destruction runs in reverse, so the MuJoCo
  // contexts go first while the GL context still exists
  std::unique_ptr<GlContext> gl_;
  std::unique_ptr<mjvScene, SceneDeleter> scene_;
  mjvOption option_;
  mjvCamera camera_;
  std::unique_ptr<MjContext> main_;
  std::unique_ptr<MjContext> plain_;  // no MSAA, for depth and segmentation at kHigh
  std::vector<unsigned char> rgb_buffer_;
  std::vector<float> depth_buffer_;
};

}  // namespace replanbench::render
