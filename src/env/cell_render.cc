#include "cell_render.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "replanbench/common/hash.h"
#include "replanbench/render/annotate.h"

namespace replanbench::env {

render::Renderer& ThreadRenderer(const sim::World& world, bool high_quality) {
  thread_local std::map<std::pair<const sim::World*, bool>, std::unique_ptr<render::Renderer>>
      renderers;
  auto& r = renderers[{&world, high_quality}];
  if (!r) {
    render::RenderOptions o;
    o.quality = high_quality ? render::Quality::kHigh : render::Quality::kFast;
    r = std::make_unique<render::Renderer>(world, o);
  }
  return *r;
}

std::shared_ptr<const LabelMask> TargetAndGripperLabels(const sim::World& world,
                                                        const render::Segmentation& seg,
                                                        const std::string& target, bool left_arm) {
  auto labels = std::make_shared<LabelMask>(seg.width, seg.height);
  const int target_id = target.empty() ? -2 : world.BodyId(target);
  const std::string arm = left_arm ? "LARM" : "RARM";
  std::vector<int> gripper_ids;
  for (const char* part : {"_gripper_base", "_gripper_finger_a", "_gripper_finger_b"}) {
    gripper_ids.push_back(world.BodyId(arm + part));
  }
  for (std::size_t i = 0; i < seg.body.size(); ++i) {
    const int b = seg.body[i];
    if (b == target_id) labels->bits[i] |= LabelMask::kTarget;
    if (std::find(gripper_ids.begin(), gripper_ids.end(), b) != gripper_ids.end()) {
      labels->bits[i] |= LabelMask::kGripper;
    }
  }
  return labels;
}

double VisibleFractionMeter::Measure(const std::string& body, long visible, const mjData* d) {
  const int b = world_.BodyId(body);
  const int cam = world_.CameraId(camera_);
  std::vector<double> pose(d->xpos + 3 * b, d->xpos + 3 * b + 3);
  pose.insert(pose.end(), d->xmat + 9 * b, d->xmat + 9 * b + 9);
  pose.insert(pose.end(), d->cam_xpos + 3 * cam, d->cam_xpos + 3 * cam + 3);
  pose.insert(pose.end(), d->cam_xmat + 9 * cam, d->cam_xmat + 9 * cam + 9);
  bool same = body_ == body && pose_.size() == pose.size();
  for (std::size_t i = 0; same && i < pose.size(); ++i) same = std::abs(pose[i] - pose_[i]) <= 1e-4;
  if (!same) {
    covered_ = CoveredPixels(body, pose, d);
    body_ = body;
    pose_ = pose;
  }
  if (covered_ == 0) return 0.0;
  return std::min(1.0, static_cast<double>(visible) / static_cast<double>(covered_));
}

// a function of the body's and the camera's pose (`pose`), kept across episodes
long VisibleFractionMeter::CoveredPixels(const std::string& body, const std::vector<double>& pose,
                                         const mjData* d) {
  std::string bytes = "covered v1";
  AppendText(camera_, &bytes);
  AppendText(std::to_string(width_) + "x" + std::to_string(height_), &bytes);
  AppendText(body, &bytes);
  bytes.append(reinterpret_cast<const char*>(pose.data()), pose.size() * sizeof(double));
  if (!view_key_.empty()) AppendText(view_key_, &bytes);
  const std::string key = Sha256Hex(bytes);
  if (std::optional<long> n = covered_cache_->Find(key)) return *n;
  render::Renderer& renderer = ThreadRenderer(world_, high_quality_);
  renderer.SetEdits(edits_);
  const long n = renderer.CoveredPixels(d, camera_, body, width_, height_);
  covered_cache_->Put(key, n);
  return n;
}

void AnnotateTcpsAndTarget(Image* img, const sim::World& world, const mjData* d,
                           const std::string& camera, std::array<int, 2> tcp_sites,
                           const std::string& target, const render::SceneEdits& edits) {
  const mjModel* m = world.model();
  const render::CameraPose cam = render::EffectiveCameraPose(m, d, world.CameraId(camera), edits);
  for (int site : tcp_sites) {
    if (auto p = render::ProjectToPixel(cam, d->site_xpos + 3 * site, img->width, img->height)) {
      render::DrawBoxOutline(img, *p, 12, {230, 30, 30});
    }
  }
  const int body = target.empty() ? -1 : mj_name2id(m, mjOBJ_BODY, target.c_str());
  if (body < 0) return;
  if (auto p = render::ProjectToPixel(cam, d->xpos + 3 * body, img->width, img->height)) {
    render::DrawBoxOutline(img, *p, 18, {30, 200, 60});
  }
}

std::string CaptureKeyText(const std::string& camera, int width, int height, bool high_quality,
                           double lighting, const std::string& visual, const std::string& target,
                           const std::string& arm, const loop::ImageOptions& images,
                           const sim::State& state) {
  std::string bytes = "capture v1";
  AppendText(camera, &bytes);
  AppendText(
      std::to_string(width) + "x" + std::to_string(height) + (high_quality ? " high" : " fast"),
      &bytes);
  bytes.append(reinterpret_cast<const char*>(&lighting), sizeof lighting);
  if (!visual.empty()) AppendText(visual, &bytes);
  AppendText(target, &bytes);
  AppendText(arm, &bytes);
  AppendText(images.evidence ? "evidence" : "", &bytes);
  AppendText(images.annotate ? "annotate" : "", &bytes);
  if (images.second_view) AppendText("head", &bytes);
  AppendState(state, &bytes);
  return Sha256Hex(bytes);
}

void AppendState(const sim::State& s, std::string* out) {
  auto put = [out](const void* p, std::size_t n) { out->append(static_cast<const char*>(p), n); };
  auto vec = [&](const std::vector<mjtNum>& v) {
    const std::size_t n = v.size();
    put(&n, sizeof n);
    put(v.data(), n * sizeof(mjtNum));
  };
  put(&s.time, sizeof s.time);
  for (const auto* v : {&s.qpos, &s.qvel, &s.act, &s.ctrl, &s.qacc_warmstart, &s.qfrc_applied,
                        &s.xfrc_applied, &s.mocap_pos, &s.mocap_quat}) {
    vec(*v);
  }
  put(s.warning_counts.data(), sizeof s.warning_counts);
}

void AppendText(std::string_view text, std::string* out) {
  const std::size_t n = text.size();
  out->append(reinterpret_cast<const char*>(&n), sizeof n);
  out->append(text);
}

}  // namespace replanbench::env
