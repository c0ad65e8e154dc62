#include "replanbench/render/annotate.h"

#include <cmath>
#include <utility>

namespace replanbench::render {

std::optional<Pixel> ProjectToPixel(const mjModel* m, const mjData* d, int camera,
                                    const double* p_W, int width, int height) {
  return ProjectToPixel(EffectiveCameraPose(m, d, camera, SceneEdits{}), p_W, width, height);
}

std::optional<Pixel> ProjectToPixel(const CameraPose& camera, const double* p_W, int width,
                                    int height) {
  const double fovy = camera.fovy_deg * M_PI / 180.0;
  const double f = 0.5 * height / std::tan(0.5 * fovy);
  const double* c = camera.pos.data();
  const double* R = camera.xmat.data();  // columns: camera x, y, z in W
  // the point in the camera frame
  const double dx = p_W[0] - c[0], dy = p_W[1] - c[1], dz = p_W[2] - c[2];
  const double xc = R[0] * dx + R[3] * dy + R[6] * dz;
  const double yc = R[1] * dx + R[4] * dy + R[7] * dz;
  const double zc = R[2] * dx + R[5] * dy + R[8] * dz;
  if (zc >= -1e-6) return std::nullopt;  // behind the camera (it looks along -z)
  return Pixel{static_cast<int>(std::lround(0.5 * width + f * xc / -zc)),
               static_cast<int>(std::lround(0.5 * height - f * yc / -zc))};
}

void DrawBoxOutline(Image* image, Pixel centre, int half, const std::array<std::uint8_t, 3>& rgb) {
  const int u = centre.u, v = centre.v;
  for (int k = -half; k <= half; ++k) {
    for (auto [x, y] : {std::pair{u + k, v - half}, std::pair{u + k, v + half},
                        std::pair{u - half, v + k}, std::pair{u + half, v + k}}) {
      if (x < 0 || y < 0 || x >= image->width || y >= image->height) continue;
      std::uint8_t* p = image->At(x, y);
      p[0] = rgb[0];
      p[1] = rgb[1];
      p[2] = rgb[2];
    }
  }
}

}  // namespace replanbench::render
