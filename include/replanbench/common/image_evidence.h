// Evidence measured on a pair of captured images (before, after) by the harness: what a
// verifier looking at the two pictures has to go on. The synthetic External Correction Model's
// verdict probabilities are functions of these values (vlm/synthetic.h), and every value is
// stored with the external model call (model_calls.evidence_json), for real models too.
//
// The measurement needs, per image, a label mask the environment derives from the renderer's
// segmentation (MuJoCo) or from what it drew (the kinematic stand-in): which pixels show the
// target (the held piece, or the tool) and which show the acting gripper. Pure functions of
// their inputs; thread-safe. Units: pixels, fractions and grey levels, each field below says
// which. Errors: none; a mask missing or of the wrong size leaves `measured` false.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "replanbench/common/image.h"

namespace replanbench {

// Per-pixel label bits of a captured frame, top row first, the image's size.
struct LabelMask {
  static constexpr std::uint8_t kTarget = 1;   // the target is visible at this pixel
  static constexpr std::uint8_t kGripper = 2;  // the acting gripper is visible at this pixel
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> bits;

  LabelMask() = default;
  LabelMask(int w, int h) : width(w), height(h), bits(std::size_t(w) * h, 0) {}
  bool empty() const { return bits.empty(); }
};

// What the two images show. Shifts are centroid displacements of a label's pixels between the
// images, in pixels and as a fraction of the image width; -1 where the label is missing from
// either image. Grey levels are the mean of the channels, scaled to [0, 1].
struct ImageEvidence {
  bool measured = false;  // both masks given and of the images' size
  int width = 0;          // image size, px (the after image)
  int height = 0;
  long target_px_before = 0;  // visible target pixels
  long target_px_after = 0;
  long gripper_px_before = 0;  // visible acting-gripper pixels
  long gripper_px_after = 0;
  double target_shift_px = -1;   // target centroid displacement
  double gripper_shift_px = -1;  // gripper centroid displacement
  double motion = 0;             // the larger visible change of target and gripper / width: a
                                 // label's shift, or its box extent when it is in one image
                                 // only (it appeared or vanished); 0 when neither is seen
  double roi_change = 0;         // fraction of pixels in the region of interest (the union of
                                 // both labels' boxes in both images, grown by 4 px) whose grey
                                 // level changed by more than 12/255
  double luminance_before = 0;   // mean grey of the whole image
  double luminance_after = 0;
  double target_contrast = 0;  // |mean grey of the target - mean grey of the 6 px ring
                               // around its box| in the after image (0 when not visible)
  // Filled by the caller from the environment's ground truth (the renderer counts the pixels a
  // body covers alone), not measured here: the target's visible fraction per image and the
  // scene's lighting scale (1 = nominal).
  double target_visible_before = 1;
  double target_visible_after = 1;
  double lighting_scale = 1;
  // The scene's visual factors and their measured effect (a JSON object text from the
  // environment, written as "visual"); "" (not written) at the nominal view.
  std::string visual_json;
};

// Measures `before` against `after`. Without masks (or with masks of another size) only the
// luminances are measured and `measured` stays false.
ImageEvidence MeasureImageEvidence(const Image& before, const LabelMask& before_labels,
                                   const Image& after, const LabelMask& after_labels);

// The evidence as a JSON object text, every field by its name above (model_calls.evidence_json).
std::string EvidenceJson(const ImageEvidence& e);

}  // namespace replanbench
