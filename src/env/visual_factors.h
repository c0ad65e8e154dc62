// The scenario's visual factors as the MuJoCo cell draws them (private to env): the scene edits
// of the lights, the webcam and the colours, and the worker's hand and forearm placed so that a
// requested share of the target is hidden in the webcam's view (scenarios/README.md, "Visual
// factors").
//
// Occluder placement: a hand (a box, 18 x 9 x 2.4 cm) on a forearm in a sleeve (a capsule,
// radius 3.5 cm, 32 cm long), fronto-parallel to the camera halfway between the camera and the
// target, lying along the target's major image axis and reaching in from the lower side of the
// image. Its fingertips' edge is the one free parameter: sliding it along that axis hides a
// share of the target that falls monotonically from everything to nothing, so bisection on the
// edge (measuring each guess with a segmentation pass) finds the requested share. The share is
// that of the target's body-alone pixels which the hand hides and the scene without the hand
// shows. Solved anew for every capture (the hand follows the target), with the capture's state.
//
// Threads: per episode; the renderer is the calling thread's. Errors: none here; a placement
// outside the tolerance is reported in the result (the caller raises it).
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/env/memo.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/world.h"

namespace replanbench::env {

// The edits of lights, webcam (`camera`) and colours for `p` (no occluder); empty when nominal.
render::SceneEdits StaticEdits(const sim::World& world, const loop::Perturbations& p,
                               const std::string& camera);

// Bytes that key a capture or a body-alone count under `p`'s visual factors ("" when nominal).
std::string VisualKeyText(const loop::Perturbations& p);

inline constexpr double kOcclusionTolerance = 0.05;  // +-5 percentage points

struct OccluderPlacement {
  double requested = 0;                  // share of the target to hide
  double achieved = 0;                   // measured on the segmentation with the hand placed
  int iterations = 0;                    // segmentation passes of the bisection
  std::vector<render::ExtraGeom> geoms;  // the hand and forearm (empty: nothing could be placed)
  bool Ok() const { return std::abs(achieved - requested) <= kOcclusionTolerance; }
};

// Places the hand for `target` in `d` as seen by `camera` at width x height under `base` edits
// (left set on the renderer when it returns).
OccluderPlacement PlaceOccluder(render::Renderer& renderer, const sim::World& world,
                                const mjData* d, const std::string& camera, int width, int height,
                                const std::string& target, double requested,
                                const render::SceneEdits& base);

// The message of a placement outside the tolerance (an infrastructure error of the step).
std::string OcclusionMissed(const OccluderPlacement& p, const std::string& target,
                            const std::string& scenario_file);

// The stored External evidence's "visual" object: the factors (VisualFactorsJson) and, with an
// occlusion, the requested and achieved shares in the before and after images; "" when nominal.
std::string VisualEvidenceJson(const loop::Perturbations& p,
                               const std::optional<OccluderPlacement>& before,
                               const std::optional<OccluderPlacement>& after);

// A capture's pictures, its evidence and where the worker's hand was (kept by the memo).
struct CaptureEntry : Memoizable::Entry {
  std::shared_ptr<const Image> image;
  std::shared_ptr<const Image> second_image;  // the head camera's, with the second view
  std::shared_ptr<const LabelMask> labels;    // null without the evidence
  long target_pixels = 0;                     // the target's pixels in the scene (evidence)
  std::optional<OccluderPlacement> occluder;
};

inline constexpr const char* kHeadCamera = "head_left";

// What a capture of the cell is drawn with.
struct CaptureSetup {
  const sim::World& world;
  const MujocoEnvironmentOptions& options;
  const loop::Perturbations& perturbations;
  const render::SceneEdits& edits;  // StaticEdits of the perturbations
  const loop::ImageOptions& images;
  const std::string& scenario_file;
  bool left_arm = true;
  std::array<int, 2> tcp_sites{};  // both arms' TCP sites, for the annotation
};

// The webcam's picture of `d` under the visual factors (the hand placed for `target`; a
// placement off by more than the tolerance is a SimError), with the evidence where
// `images.evidence`, the annotation where `images.annotate`, and the head camera's picture
// (same scene: lights, colours and hand) where `images.second_view`. On this thread's renderer.
CaptureEntry RenderCapturePicture(const CaptureSetup& c, const mjData* d,
                                  const std::string& target);

}  // namespace replanbench::env
