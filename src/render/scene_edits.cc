#include "replanbench/render/scene_edits.h"

#include <algorithm>
#include <cmath>

namespace replanbench::render {

namespace {

constexpr double kDeg = M_PI / 180.0;

using Mat3 = std::array<double, 9>;  // row-major

Mat3 Mul(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
    }
  }
  return c;
}

Mat3 Transposed(const Mat3& a) { return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]}; }

// rotation by `deg` about axis 0 (x), 1 (y) or 2 (z)
Mat3 Rot(int axis, double deg) {
  const double c = std::cos(deg * kDeg), s = std::sin(deg * kDeg);
  if (axis == 0) return {1, 0, 0, 0, c, -s, 0, s, c};
  if (axis == 1) return {c, 0, s, 0, 1, 0, -s, 0, c};
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

void Apply(const Mat3& r, float* v) {
  const double x = v[0], y = v[1], z = v[2];
  for (int i = 0; i < 3; ++i) {
    v[i] = static_cast<float>(r[3 * i] * x + r[3 * i + 1] * y + r[3 * i + 2] * z);
  }
}

// the key light orbits its aim point on the bench top
void TurnKeyLight(const mjModel* m, const mjData* d, const SceneEdits& e, mjvScene* scn) {
  if (e.key_light < 0 || e.key_light >= m->nlight) return;
  const double* p = d->light_xpos + 3 * e.key_light;
  const double* dir = d->light_xdir + 3 * e.key_light;
  mjvLight* light = nullptr;
  for (int i = 0; i < scn->nlight; ++i) {
    mjvLight& l = scn->lights[i];
    if (!l.headlight && l.pos[0] == static_cast<float>(p[0]) &&
        l.pos[1] == static_cast<float>(p[1]) && l.pos[2] == static_cast<float>(p[2])) {
      light = &l;
    }
  }
  if (!light || dir[2] > -1e-6) return;
  const double t = (kBenchTopZ - p[2]) / dir[2];
  const double aim[3] = {p[0] + t * dir[0], p[1] + t * dir[1], kBenchTopZ};
  const double v[3] = {p[0] - aim[0], p[1] - aim[1], p[2] - aim[2]};
  const double r = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double az = std::atan2(v[1], v[0]) + e.key_azimuth_deg * kDeg;
  double el = std::atan2(v[2], std::hypot(v[0], v[1])) + e.key_elevation_deg * kDeg;
  el = std::clamp(el, 5 * kDeg, 89 * kDeg);
  const double u[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  for (int k = 0; k < 3; ++k) {
    light->pos[k] = static_cast<float>(aim[k] + r * u[k]);
    light->dir[k] = static_cast<float>(-u[k]);
  }
}

void MoveCamera(const mjModel* m, const mjData* d, int camera, const SceneEdits& e, mjvScene* scn) {
  if (e.camera < 0 || e.camera != camera) return;
  const CameraPose before = EffectiveCameraPose(m, d, camera, SceneEdits{});
  const CameraPose after = EffectiveCameraPose(m, d, camera, e);
  const Mat3 turn = Mul(after.xmat, Transposed(before.xmat));  // R_WC' R_WC^T
  for (mjvGLCamera& c : scn->camera) {
    float rel[3];
    for (int k = 0; k < 3; ++k) rel[k] = static_cast<float>(c.pos[k] - before.pos[k]);
    Apply(turn, rel);
    for (int k = 0; k < 3; ++k) c.pos[k] = static_cast<float>(after.pos[k] + rel[k]);
    Apply(turn, c.forward);
    Apply(turn, c.up);
  }
}

void Recolour(const SceneEdits& e, mjvScene* scn) {
  if (e.colors.empty()) return;
  for (int i = 0; i < scn->ngeom; ++i) {
    mjvGeom& g = scn->geoms[i];
    if (g.objtype != mjOBJ_GEOM) continue;
    for (const GeomColor& c : e.colors) {
      if (c.geom != g.objid) continue;
      std::copy(c.rgba.begin(), c.rgba.end(), g.rgba);
      g.texid = -1;
    }
  }
}

void AddExtraGeoms(const SceneEdits& e, mjvScene* scn) {
  for (const ExtraGeom& x : e.extra) {
    if (scn->ngeom >= scn->maxgeom) return;
    mjvGeom* g = scn->geoms + scn->ngeom;
    mjv_initGeom(g, x.type, x.size.data(), x.pos.data(), x.mat.data(), x.rgba.data());
    g->category = mjCAT_DECOR;
    g->segid = scn->ngeom;
    ++scn->ngeom;
  }
}

}  // namespace

CameraPose EffectiveCameraPose(const mjModel* m, const mjData* d, int camera,
                               const SceneEdits& edits) {
  CameraPose pose;
  std::copy(d->cam_xpos + 3 * camera, d->cam_xpos + 3 * camera + 3, pose.pos.begin());
  std::copy(d->cam_xmat + 9 * camera, d->cam_xmat + 9 * camera + 9, pose.xmat.begin());
  pose.fovy_deg = m->cam_fovy[camera];
  if (edits.camera != camera) return pose;
  for (int k = 0; k < 3; ++k) pose.pos[k] += edits.camera_offset_m[k];
  const std::array<double, 3>& r = edits.camera_rotation_deg;
  pose.xmat = Mul(pose.xmat, Mul(Rot(1, r[0]), Mul(Rot(0, r[1]), Rot(2, r[2]))));
  return pose;
}

std::array<double, 3> KelvinToRgb(double kelvin) {
  const double t = std::clamp(kelvin, 1000.0, 40000.0) / 100.0;
  double r = 1, g = 1, b = 1;
  if (t > 66) {
    r = 1.29293618606 * std::pow(t - 60, -0.1332047592);
    g = 1.12989086089 * std::pow(t - 60, -0.0755148492);
  } else {
    g = 0.39008157876 * std::log(t) - 0.63184144378;
  }
  if (t < 66) b = t <= 19 ? 0.0 : 0.54320678911 * std::log(t - 10) - 1.19625408914;
  auto unit = [](double x) { return std::clamp(x, 0.0, 1.0); };
  return {unit(r), unit(g), unit(b)};
}

void ApplySceneEdits(const mjModel* m, const mjData* d, int camera, const SceneEdits& edits,
                     mjvScene* scn) {
  if (edits.empty()) return;
  TurnKeyLight(m, d, edits, scn);
  if (edits.temperature_k > 0) {
    const std::array<double, 3> rgb = KelvinToRgb(edits.temperature_k);
    for (int i = 0; i < scn->nlight; ++i) {
      mjvLight& l = scn->lights[i];
      for (int k = 0; k < 3; ++k) {
        const float s = static_cast<float>(rgb[k]);
        l.ambient[k] *= s;
        l.diffuse[k] *= s;
        l.specular[k] *= s;
      }
    }
  }
  MoveCamera(m, d, camera, edits, scn);
  Recolour(edits, scn);
  AddExtraGeoms(edits, scn);
}

}  // namespace replanbench::render
