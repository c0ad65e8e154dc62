// Visual factors applied to a rendered scene, never to the model: after mjv_updateScene copies
// the model's lights, cameras and geoms into the renderer's mjvScene, SceneEdits changes that
// copy (the key light's direction, the lights' colour temperature, one camera's pose, geom
// colours) and adds visual-only geoms (the worker's hand and forearm). The mjModel and the
// mjData are only read, so an edit cannot leak into the physics or into another episode's
// frames; a default SceneEdits changes nothing (the scene is the model's, byte for byte).
//
// Frames: positions in metres, world frame W (WAIST); angles in degrees. Pure functions of their
// arguments; thread-safe. Errors: none (the caller checks ranges when it loads the factors).
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <vector>

namespace replanbench::render {

// A geom drawn into the scene only (no model entry: no contacts, no mass, no segmentation
// body; its pixels segment as the background).
struct ExtraGeom {
  int type = mjGEOM_BOX;  // mjtGeom: box, capsule, ellipsoid
  std::array<double, 3> size{};
  std::array<double, 3> pos{};                           // p_WG
  std::array<double, 9> mat{1, 0, 0, 0, 1, 0, 0, 0, 1};  // R_WG, row-major
  std::array<float, 4> rgba{1, 1, 1, 1};
};

// A colour given to one model geom (its material's texture is dropped).
struct GeomColor {
  int geom = -1;
  std::array<float, 4> rgba{1, 1, 1, 1};
};

struct SceneEdits {
  // The key light orbits the point on the bench top (z = kBenchTopZ) it aims at: azimuth about
  // the vertical and elevation above the bench top, added to its modelled ones (elevation kept
  // within [5, 89] degrees). key_light: the model light id; -1 leaves every light's pose.
  int key_light = -1;
  double key_azimuth_deg = 0;
  double key_elevation_deg = 0;
  // Correlated colour temperature of every light, K (0 = the model's colours): each light's
  // ambient, diffuse and specular colour is multiplied by KelvinToRgb(temperature_k).
  double temperature_k = 0;
  // One camera's pose offset: its position moved by camera_offset_m (W), then turned by pan
  // (about its own y, up), tilt (about its own x, right) and roll (about its viewing axis), in
  // that order, degrees. camera: the model camera id; -1 moves none.
  int camera = -1;
  std::array<double, 3> camera_offset_m{};
  std::array<double, 3> camera_rotation_deg{};  // pan, tilt, roll
  std::vector<GeomColor> colors;
  std::vector<ExtraGeom> extra;

  bool empty() const {
    return key_light < 0 && temperature_k == 0 && camera < 0 && colors.empty() && extra.empty();
  }
};

inline constexpr double kBenchTopZ = -0.19;  // the cell's bench top, m (W)

// A camera's pose as drawn: position p_WC and orientation R_WC (row-major; columns: the camera
// x, y, z axes in W; it looks along -z) and its vertical field of view, degrees.
struct CameraPose {
  std::array<double, 3> pos{};
  std::array<double, 9> xmat{};
  double fovy_deg = 45;
};

// The pose of model camera `camera` in `d` (cam_xpos, cam_xmat), with `edits`' offset when it
// moves that camera.
CameraPose EffectiveCameraPose(const mjModel* m, const mjData* d, int camera,
                               const SceneEdits& edits);

// RGB in [0, 1] of black-body light at `kelvin` (1000..40000 K), normalised so that 6600 K is
// white: T. Helland's fit of the CIE 1964 10-degree colour-matching data (t = kelvin / 100;
// red = 1 for t <= 66, else 1.2929 (t - 60)^-0.1332; green = 0.3901 ln t - 0.6318 for t <= 66,
// else 1.1299 (t - 60)^-0.0755; blue = 1 for t >= 66, 0 for t <= 19, else
// 0.5432 ln(t - 10) - 1.1962; each clamped to [0, 1]).
std::array<double, 3> KelvinToRgb(double kelvin);

// Applies `edits` to `scn` after mjv_updateScene of (m, d); `camera` is the camera the scene
// was updated for. Extra geoms beyond the scene's capacity are dropped.
void ApplySceneEdits(const mjModel* m, const mjData* d, int camera, const SceneEdits& edits,
                     mjvScene* scn);

}  // namespace replanbench::render
