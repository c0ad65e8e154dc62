// What the MuJoCo environment draws, measures and keys besides the renderer itself (private to
// env): one renderer per thread and world, the evidence labels of a segmentation, the visible
// fraction, the annotation boxes, and the bytes of a State and of a text for SHA-256 keys.
//
// Threads: ThreadRenderer is per calling thread; the rest are pure. Errors: a body or camera
// name the cell does not have is the World's InputError.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "replanbench/common/image.h"
#include "replanbench/common/image_evidence.h"
#include "replanbench/env/memo.h"
#include "replanbench/loop/environment.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/world.h"

namespace replanbench::env {

// The renderer of this thread for `world` (a GL context costs far more than a frame).
render::Renderer& ThreadRenderer(const sim::World& world, bool high_quality);

// What the pixels of `seg` show: the target body (kTarget; none when `target` is "") and the
// acting arm's gripper (kGripper: its base and both fingers).
std::shared_ptr<const LabelMask> TargetAndGripperLabels(const sim::World& world,
                                                        const render::Segmentation& seg,
                                                        const std::string& target, bool left_arm);

// A red box around each TCP site (`tcp_sites`) and a green box around the target body's origin,
// as seen through `camera` (moved by `edits`); what projects outside the image is not drawn.
void AnnotateTcpsAndTarget(Image* img, const sim::World& world, const mjData* d,
                           const std::string& camera, std::array<int, 2> tcp_sites,
                           const std::string& target, const render::SceneEdits& edits);

// Renderer::CoveredPixels by the body's and the camera's pose, across episodes (a pure function
// of its key).
class CoveredCache : public Memo<long> {
 public:
  CoveredCache() : Memo(4096) {}
};

// Renderer::VisibleFraction of one episode, with the body-alone count kept while the body and
// the camera stay within 0.1 mm and 0.1 mrad of where it was counted (well under a pixel at the
// webcam's range): the held piece of the fixation task does not move, so each capture needs one
// segmentation pass instead of two. Per episode, so results do not depend on --jobs.
class VisibleFractionMeter {
 public:
  VisibleFractionMeter(const sim::World& world, std::string camera, int width, int height,
                       bool high_quality, CoveredCache* covered)
      : world_(world),
        camera_(std::move(camera)),
        width_(width),
        height_(height),
        high_quality_(high_quality),
        covered_cache_(covered) {}
  // `visible`: the body's pixels in the full scene; the fraction of its body-alone pixels (0..1).
  double Measure(const std::string& body, long visible, const mjData* d);
  // The episode's view: the body-alone counts are rendered with `edits` (a moved camera) and
  // keyed with `key` (VisualKeyText; "" when nominal).
  void SetView(render::SceneEdits edits, std::string key) {
    edits_ = std::move(edits);
    edits_.extra.clear();
    view_key_ = std::move(key);
  }

 private:
  long CoveredPixels(const std::string& body, const std::vector<double>& pose, const mjData* d);

  const sim::World& world_;
  std::string camera_;
  int width_, height_;
  bool high_quality_;
  CoveredCache* covered_cache_;
  render::SceneEdits edits_;
  std::string view_key_;
  std::string body_;  // the kept count's body, pose and count
  std::vector<double> pose_;
  long covered_ = 0;
};

// The SHA-256 key of a capture: a function of the camera and image options, the lighting scale,
// the visual factors (`visual`: VisualKeyText, "" when nominal), the target body, the acting
// arm, the image options and the State after mj_forward.
std::string CaptureKeyText(const std::string& camera, int width, int height, bool high_quality,
                           double lighting, const std::string& visual, const std::string& target,
                           const std::string& arm, const loop::ImageOptions& images,
                           const sim::State& state);

// Appends the bytes of every field of `s` (sizes included), or of `text` after its length.
void AppendState(const sim::State& s, std::string* out);
void AppendText(std::string_view text, std::string* out);

}  // namespace replanbench::env
