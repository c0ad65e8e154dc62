// Internal: the pixel agent's image measurements (pixel_model.h), OpenCV on 8-bit RGB images.
#pragma once

#include <string>

#include "replanbench/common/image.h"
#include "replanbench/common/pose.h"
#include "replanbench/vlm/pixel_model.h"

namespace replanbench::vlm::internal {

// The fixation check for an instruction along instruction axis `axis`, world direction `d_W`
// (unit): the grasp's shift between `before` and `after` that way, at least `min_shift_m`; read
// along the piece held on that axis when the calibration names one, else from the gripper's
// image shift.
PixelVerdict CheckFixation(const Image& before, const Image& after, int axis, const Vec3& d_W,
                           double min_shift_m, const std::string& direction_word,
                           const PixelCalibration& calibration);

}  // namespace replanbench::vlm::internal
