#include "visual_factors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cell_render.h"
#include "replanbench/common/error.h"

namespace replanbench::env {

namespace {

constexpr double kHandHalf[3] = {0.09, 0.045, 0.012};  // along, across, thickness, m
constexpr double kForearmRadius = 0.035;
constexpr double kForearmHalf = 0.16;
constexpr std::array<float, 4> kSkin = {0.87f, 0.68f, 0.55f, 1.0f};
constexpr std::array<float, 4> kSleeve = {0.18f, 0.26f, 0.45f, 1.0f};
constexpr int kMaxIterations = 18;

std::array<float, 4> Rgba(const std::array<double, 4>& c) {
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
          static_cast<float>(c[3])};
}

// the target's pixels rendered alone: centroid, major axis (pointing down the image) and
// half-extent along it
struct Footprint {
  long count = 0;
  double cu = 0, cv = 0;
  double au = 0, av = 1;
  double half = 0;
};

Footprint FootprintOf(const render::Segmentation& seg, int body) {
  Footprint f;
  double su = 0, sv = 0;
  for (int y = 0; y < seg.height; ++y) {
    for (int x = 0; x < seg.width; ++x) {
      if (seg.At(x, y) != body) continue;
      ++f.count;
      su += x + 0.5;
      sv += y + 0.5;
    }
  }
  if (f.count == 0) return f;
  f.cu = su / f.count;
  f.cv = sv / f.count;
  double cuu = 0, cuv = 0, cvv = 0;
  for (int y = 0; y < seg.height; ++y) {
    for (int x = 0; x < seg.width; ++x) {
      if (seg.At(x, y) != body) continue;
      const double du = x + 0.5 - f.cu, dv = y + 0.5 - f.cv;
      cuu += du * du;
      cuv += du * dv;
      cvv += dv * dv;
    }
  }
  // the major eigenvector of the 2x2 covariance
  const double angle = 0.5 * std::atan2(2 * cuv, cuu - cvv);
  f.au = std::cos(angle);
  f.av = std::sin(angle);
  if (f.av < 0 || (std::abs(f.av) < 1e-9 && f.au < 0)) {
    f.au = -f.au;
    f.av = -f.av;
  }
  for (int y = 0; y < seg.height; ++y) {
    for (int x = 0; x < seg.width; ++x) {
      if (seg.At(x, y) != body) continue;
      f.half = std::max(f.half, std::abs((x + 0.5 - f.cu) * f.au + (y + 0.5 - f.cv) * f.av));
    }
  }
  return f;
}

// the hand's edge at `edge_px` along the footprint's axis, at depth `depth` (m along the view)
std::vector<render::ExtraGeom> HandAt(const render::CameraPose& cam, int width, int height,
                                      const Footprint& f, double edge_px, double depth) {
  const double focal = 0.5 * height / std::tan(0.5 * cam.fovy_deg * M_PI / 180.0);
  const double qu = f.cu + edge_px * f.au, qv = f.cv + edge_px * f.av;
  const double e[3] = {(qu - 0.5 * width) / focal * depth, -(qv - 0.5 * height) / focal * depth,
                       -depth};
  const double a[3] = {f.au, -f.av, 0};  // the image axis in the camera frame
  const double b[3] = {f.av, f.au, 0};
  const double z[3] = {0, 0, 1};
  const std::array<double, 9>& R = cam.xmat;
  auto world_point = [&](double along) {
    std::array<double, 3> p{};
    for (int i = 0; i < 3; ++i) {
      double c = 0;
      for (int k = 0; k < 3; ++k) c += R[3 * i + k] * (e[k] + along * a[k]);
      p[i] = cam.pos[i] + c;
    }
    return p;
  };
  // R_WG with the given camera-frame columns
  auto world_mat = [&](const double* c0, const double* c1, const double* c2) {
    std::array<double, 9> m{};
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        m[3 * i + 0] += R[3 * i + k] * c0[k];
        m[3 * i + 1] += R[3 * i + k] * c1[k];
        m[3 * i + 2] += R[3 * i + k] * c2[k];
      }
    }
    return m;
  };
  render::ExtraGeom hand;
  hand.type = mjGEOM_BOX;
  hand.size = {kHandHalf[0], kHandHalf[1], kHandHalf[2]};
  hand.pos = world_point(kHandHalf[0]);
  hand.mat = world_mat(a, b, z);
  hand.rgba = kSkin;
  render::ExtraGeom forearm;
  forearm.type = mjGEOM_CAPSULE;
  forearm.size = {kForearmRadius, kForearmHalf, 0};
  forearm.pos = world_point(2 * kHandHalf[0] + kForearmHalf - 0.02);
  forearm.mat = world_mat(b, z, a);  // its axis (local z) along the image axis
  forearm.rgba = kSleeve;
  return {hand, forearm};
}

}  // namespace

render::SceneEdits StaticEdits(const sim::World& world, const loop::Perturbations& p,
                               const std::string& camera) {
  render::SceneEdits e;
  const loop::VisualFactors& v = p.visual;
  const mjModel* m = world.model();
  if (v.light_azimuth_deg != 0 || v.light_elevation_deg != 0) {
    e.key_light = mj_name2id(m, mjOBJ_LIGHT, "key");
    e.key_azimuth_deg = v.light_azimuth_deg;
    e.key_elevation_deg = v.light_elevation_deg;
  }
  e.temperature_k = v.light_temperature_k;
  if (v.camera_offset_m != std::array<double, 3>{} ||
      v.camera_rotation_deg != std::array<double, 3>{}) {
    e.camera = world.CameraId(camera);
    e.camera_offset_m = v.camera_offset_m;
    e.camera_rotation_deg = v.camera_rotation_deg;
  }
  if (v.tool_stand_rgba) {
    const int stand = world.BodyId("tool_stand");
    for (int g = 0; g < m->ngeom; ++g) {
      if (m->geom_bodyid[g] == stand) e.colors.push_back({g, Rgba(*v.tool_stand_rgba)});
    }
  }
  if (v.background_rgba) {
    for (const char* name : {"bench_top", "wall"}) {
      e.colors.push_back({world.GeomId(name), Rgba(*v.background_rgba)});
    }
  }
  return e;
}

std::string VisualKeyText(const loop::Perturbations& p) {
  if (p.visual.Nominal()) return "";
  return loop::VisualFactorsJson(p).dump();
}

OccluderPlacement PlaceOccluder(render::Renderer& renderer, const sim::World& world,
                                const mjData* d, const std::string& camera, int width, int height,
                                const std::string& target, double requested,
                                const render::SceneEdits& base) {
  OccluderPlacement out;
  out.requested = requested;
  renderer.SetEdits(base);
  const int body = world.BodyId(target);
  const Footprint f = FootprintOf(renderer.SegmentAlone(d, camera, target, width, height), body);
  if (f.count == 0) return out;  // outside the view: nothing to hide
  const long shown = renderer.Segment(d, camera, width, height).Count(body);
  const render::CameraPose cam =
      render::EffectiveCameraPose(world.model(), d, world.CameraId(camera), base);
  // halfway along the view axis between the camera and the target's origin
  const double* x = d->xpos + 3 * body;
  double depth = 0;
  for (int i = 0; i < 3; ++i) depth -= cam.xmat[3 * i + 2] * (x[i] - cam.pos[i]);
  depth *= 0.5;
  auto hidden_at = [&](double edge, std::vector<render::ExtraGeom>* geoms) {
    *geoms = HandAt(cam, width, height, f, edge, depth);
    render::SceneEdits e = base;
    e.extra.insert(e.extra.end(), geoms->begin(), geoms->end());
    renderer.SetEdits(e);
    ++out.iterations;
    const long seen = renderer.Segment(d, camera, width, height).Count(body);
    return static_cast<double>(shown - seen) / static_cast<double>(f.count);
  };
  // hidden(edge) falls from the most the hand can hide (edge before the target) to 0 (after)
  double lo = -f.half - 2, hi = f.half + 2;
  std::vector<render::ExtraGeom> geoms;
  double best = hidden_at(lo, &geoms);
  out.geoms = geoms;
  out.achieved = best;
  // the most it hides is short of the request: nothing better to find
  for (int i = 0; best >= requested && i < kMaxIterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double h = hidden_at(mid, &geoms);
    if (std::abs(h - requested) < std::abs(out.achieved - requested)) {
      out.achieved = h;
      out.geoms = geoms;
    }
    if (std::abs(h - requested) <= 0.005) break;
    (h > requested ? lo : hi) = mid;
  }
  render::SceneEdits placed = base;
  placed.extra = out.geoms;
  renderer.SetEdits(placed);
  return out;
}

CaptureEntry RenderCapturePicture(const CaptureSetup& c, const mjData* d,
                                  const std::string& target) {
  const MujocoEnvironmentOptions& o = c.options;
  render::Renderer& renderer = ThreadRenderer(c.world, o.high_quality);
  renderer.SetLightScale(c.perturbations.lighting);
  CaptureEntry e;
  renderer.SetEdits(c.edits);
  if (c.perturbations.visual.occlusion && !target.empty()) {
    e.occluder = PlaceOccluder(renderer, c.world, d, o.camera, o.width, o.height, target,
                               *c.perturbations.visual.occlusion, c.edits);
    if (!e.occluder->Ok()) throw SimError(OcclusionMissed(*e.occluder, target, c.scenario_file));
  }
  auto image = std::make_shared<Image>(renderer.Rgb(d, o.camera, o.width, o.height));
  // the evidence (labels, the visible pixels) only where the external check reads it: one
  // render pass per image otherwise (VisibleFraction still measures on demand)
  if (c.images.evidence) {
    const render::Segmentation seg = renderer.Segment(d, o.camera, o.width, o.height);
    if (!target.empty()) e.target_pixels = seg.Count(c.world.BodyId(target));
    e.labels = TargetAndGripperLabels(c.world, seg, target, c.left_arm);
  }
  if (c.images.annotate) {
    AnnotateTcpsAndTarget(image.get(), c.world, d, o.camera, c.tcp_sites, target, c.edits);
  }
  e.image = std::move(image);
  if (c.images.second_view) {
    auto head = std::make_shared<Image>(renderer.Rgb(d, kHeadCamera, o.width, o.height));
    if (c.images.annotate) {
      AnnotateTcpsAndTarget(head.get(), c.world, d, kHeadCamera, c.tcp_sites, target, c.edits);
    }
    e.second_image = std::move(head);
  }
  return e;
}

std::string OcclusionMissed(const OccluderPlacement& p, const std::string& target,
                            const std::string& scenario_file) {
  char text[256];
  std::snprintf(text, sizeof text,
                "%s: at $.perturbations.occlusion.fraction: the worker's hand hides %.3f of %s "
                "in the webcam's view, requested %.3f (tolerance %.2f; %d segmentation passes)",
                scenario_file.c_str(), p.achieved, target.c_str(), p.requested, kOcclusionTolerance,
                p.iterations);
  return text;
}

std::string VisualEvidenceJson(const loop::Perturbations& p,
                               const std::optional<OccluderPlacement>& before,
                               const std::optional<OccluderPlacement>& after) {
  if (p.visual.Nominal()) return "";
  nlohmann::json j = {{"factors", loop::VisualFactorsJson(p)}};
  if (p.visual.occlusion) {
    auto achieved = [](const std::optional<OccluderPlacement>& o) {
      return o ? nlohmann::json(o->achieved) : nlohmann::json();
    };
    j["occlusion"] = {{"requested", *p.visual.occlusion},
                      {"achieved_before", achieved(before)},
                      {"achieved_after", achieved(after)}};
  }
  return j.dump();
}

}  // namespace replanbench::env
