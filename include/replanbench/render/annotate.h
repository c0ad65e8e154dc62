// Annotations on rendered images: where a world point falls in a MuJoCo camera's image, and the
// boxes drawn there (the `annotate_images` loop option labels the TCPs and the target).
//
// Camera model: MuJoCo's (the camera looks along its own -z, y up; cam_xmat's columns are the
// camera axes in the world frame), a pinhole with the camera's vertical field of view and the
// principal point at the image centre. Pixels: (u, v) = (column, row), (0, 0) the top-left
// pixel, the image top row first (as Renderer returns it). Positions in metres, world frame W.
// Pure functions of their arguments (the data is read, never written): thread-safe; no errors.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <optional>

#include "replanbench/common/image.h"
#include "replanbench/render/scene_edits.h"

namespace replanbench::render {

struct Pixel {
  int u = 0;  // column
  int v = 0;  // row
};

// The pixel of `p_W` (3 values, m) in a `width` x `height` image of camera `camera`, from the
// camera pose in `d` (cam_xpos, cam_xmat: current after mj_kinematics / mj_forward); nullopt for
// a point behind the camera. The pixel may lie outside the image.
std::optional<Pixel> ProjectToPixel(const mjModel* m, const mjData* d, int camera,
                                    const double* p_W, int width, int height);
// The same through a camera pose as drawn (render/scene_edits.h: a moved camera).
std::optional<Pixel> ProjectToPixel(const CameraPose& camera, const double* p_W, int width,
                                    int height);

// Draws the outline of the square of half-size `half` px centred on `centre` in colour `rgb`
// (the first three channels of an RGB image), clipped to the image.
void DrawBoxOutline(Image* image, Pixel centre, int half, const std::array<std::uint8_t, 3>& rgb);

}  // namespace replanbench::render
