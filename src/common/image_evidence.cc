#include "replanbench/common/image_evidence.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace replanbench {
namespace {

constexpr int kRoiMargin = 4;          // px the region of interest is grown by
constexpr int kRingWidth = 6;          // px of background ring for the contrast
constexpr double kChangeLevel = 12.0;  // grey levels (of 255) that count as a change

double Grey(const Image& img, int x, int y) {
  const std::uint8_t* p = img.At(x, y);
  double g = 0;
  for (int c = 0; c < img.channels; ++c) g += p[c];
  return g / img.channels;
}

double MeanGrey(const Image& img) {
  if (img.empty()) return 0;
  double sum = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) sum += Grey(img, x, y);
  }
  return sum / (255.0 * img.width * img.height);
}

// pixel count, centroid and bounding box of one label
struct Blob {
  long count = 0;
  double cx = 0, cy = 0;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // inclusive box; empty when x1 < x0
};

Blob Measure(const LabelMask& m, std::uint8_t bit) {
  Blob b;
  b.x0 = m.width;
  b.y0 = m.height;
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      if (!(m.bits[std::size_t(y) * m.width + x] & bit)) continue;
      ++b.count;
      b.cx += x;
      b.cy += y;
      b.x0 = std::min(b.x0, x);
      b.y0 = std::min(b.y0, y);
      b.x1 = std::max(b.x1, x);
      b.y1 = std::max(b.y1, y);
    }
  }
  if (b.count > 0) {
    b.cx /= b.count;
    b.cy /= b.count;
  }
  return b;
}

double Shift(const Blob& a, const Blob& b) {
  if (a.count == 0 || b.count == 0) return -1;
  return std::hypot(a.cx - b.cx, a.cy - b.cy);
}

// the visible change of a label, px: its shift, or the extent of its box when it is visible in
// one image only (it appeared or vanished); 0 when it is in neither
double Change(const Blob& a, const Blob& b) {
  if (a.count > 0 && b.count > 0) return Shift(a, b);
  const Blob& seen = a.count > 0 ? a : b;
  if (seen.count == 0) return 0;
  return std::max(seen.x1 - seen.x0 + 1, seen.y1 - seen.y0 + 1);
}

// grows the box (x0, y0, x1, y1) to hold `b`
void Include(const Blob& b, int* x0, int* y0, int* x1, int* y1) {
  if (b.count == 0) return;
  *x0 = std::min(*x0, b.x0);
  *y0 = std::min(*y0, b.y0);
  *x1 = std::max(*x1, b.x1);
  *y1 = std::max(*y1, b.y1);
}

bool Fits(const Image& img, const LabelMask& m) {
  return !img.empty() && !m.empty() && m.width == img.width && m.height == img.height &&
         m.bits.size() == std::size_t(m.width) * m.height;
}

}  // namespace

ImageEvidence MeasureImageEvidence(const Image& before, const LabelMask& before_labels,
                                   const Image& after, const LabelMask& after_labels) {
  ImageEvidence e;
  e.width = after.width;
  e.height = after.height;
  e.luminance_before = MeanGrey(before);
  e.luminance_after = MeanGrey(after);
  if (!Fits(before, before_labels) || !Fits(after, after_labels) || before.width != after.width ||
      before.height != after.height) {
    return e;
  }
  e.measured = true;

  // label blobs and their displacement
  const Blob tb = Measure(before_labels, LabelMask::kTarget);
  const Blob ta = Measure(after_labels, LabelMask::kTarget);
  const Blob gb = Measure(before_labels, LabelMask::kGripper);
  const Blob ga = Measure(after_labels, LabelMask::kGripper);
  e.target_px_before = tb.count;
  e.target_px_after = ta.count;
  e.gripper_px_before = gb.count;
  e.gripper_px_after = ga.count;
  e.target_shift_px = Shift(tb, ta);
  e.gripper_shift_px = Shift(gb, ga);
  const double shift = std::max(Change(tb, ta), Change(gb, ga));
  e.motion = after.width > 0 ? shift / after.width : 0;

  // masked pixel difference in the region of interest
  int x0 = after.width, y0 = after.height, x1 = -1, y1 = -1;
  for (const Blob* b : {&tb, &ta, &gb, &ga}) Include(*b, &x0, &y0, &x1, &y1);
  if (x1 >= x0) {
    x0 = std::max(0, x0 - kRoiMargin);
    y0 = std::max(0, y0 - kRoiMargin);
    x1 = std::min(after.width - 1, x1 + kRoiMargin);
    y1 = std::min(after.height - 1, y1 + kRoiMargin);
    long changed = 0, total = 0;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        ++total;
        if (std::abs(Grey(before, x, y) - Grey(after, x, y)) > kChangeLevel) ++changed;
      }
    }
    e.roi_change = total > 0 ? static_cast<double>(changed) / total : 0;
  }

  // contrast of the target against the ring of pixels around its box (after image)
  if (ta.count > 0) {
    double inside = 0, ring = 0;
    long n_ring = 0;
    const int rx0 = std::max(0, ta.x0 - kRingWidth), ry0 = std::max(0, ta.y0 - kRingWidth);
    const int rx1 = std::min(after.width - 1, ta.x1 + kRingWidth);
    const int ry1 = std::min(after.height - 1, ta.y1 + kRingWidth);
    for (int y = ry0; y <= ry1; ++y) {
      for (int x = rx0; x <= rx1; ++x) {
        const std::uint8_t bits = after_labels.bits[std::size_t(y) * after.width + x];
        const bool in_box = x >= ta.x0 && x <= ta.x1 && y >= ta.y0 && y <= ta.y1;
        if (bits & LabelMask::kTarget) {
          inside += Grey(after, x, y);
        } else if (!in_box) {
          ring += Grey(after, x, y);
          ++n_ring;
        }
      }
    }
    if (n_ring > 0) e.target_contrast = std::abs(inside / ta.count - ring / n_ring) / 255.0;
  }
  return e;
}

std::string EvidenceJson(const ImageEvidence& e) {
  nlohmann::json j = {{"measured", e.measured},
                      {"width", e.width},
                      {"height", e.height},
                      {"target_px_before", e.target_px_before},
                      {"target_px_after", e.target_px_after},
                      {"gripper_px_before", e.gripper_px_before},
                      {"gripper_px_after", e.gripper_px_after},
                      {"target_shift_px", e.target_shift_px},
                      {"gripper_shift_px", e.gripper_shift_px},
                      {"motion", e.motion},
                      {"roi_change", e.roi_change},
                      {"luminance_before", e.luminance_before},
                      {"luminance_after", e.luminance_after},
                      {"target_contrast", e.target_contrast},
                      {"target_visible_before", e.target_visible_before},
                      {"target_visible_after", e.target_visible_after},
                      {"lighting_scale", e.lighting_scale}};
  if (!e.visual_json.empty()) j["visual"] = nlohmann::json::parse(e.visual_json);
  return j.dump();
}

}  // namespace replanbench
