#include "pixel_vision.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace replanbench::vlm {
namespace internal {
namespace {

constexpr double kPi = 3.14159265358979323846;

// a read-only view of an RGB image (no copy)
cv::Mat View(const Image& image) {
  const int type = image.channels == 1 ? CV_8UC1 : CV_8UC3;
  return cv::Mat(image.height, image.width, type,
                 const_cast<std::uint8_t*>(image.pixels.data()));  // NOLINT: read only
}

cv::Mat Grey(const Image& image) {
  cv::Mat grey;
  if (image.channels == 1) return View(image).clone();
  cv::cvtColor(View(image), grey, cv::COLOR_RGB2GRAY);
  return grey;
}

double Median(const cv::Mat& grey) {
  int hist[256] = {};
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) ++hist[row[x]];
  }
  const long half = static_cast<long>(grey.total()) / 2;
  long seen = 0;
  for (int i = 0; i < 256; ++i) {
    seen += hist[i];
    if (seen > half) return i;
  }
  return 255;
}

cv::Rect Clip(const cv::Rect& r, const cv::Mat& m) { return r & cv::Rect(0, 0, m.cols, m.rows); }

cv::Rect Grow(const cv::Rect& r, int by) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by);
}

std::string Fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

// the dark component of `before` that overlaps the change most, cropped to the change's
// neighbourhood: the gripper's fingers and body (the darkest moving part of the cell)
std::optional<cv::Rect> GripperBox(const cv::Mat& grey_before, const cv::Mat& change) {
  const double dark_level = 0.45 * Median(grey_before);
  cv::Mat dark = grey_before < dark_level;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
  cv::Mat near;
  cv::dilate(change, near, cv::Mat::ones(7, 7, CV_8U));
  std::vector<int> overlap(n, 0);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const std::uint8_t* c = near.ptr<std::uint8_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (l[x] > 0 && c[x]) ++overlap[l[x]];
    }
  }
  int best = 0;
  for (int k = 1; k < n; ++k) {
    if (overlap[k] > overlap[best]) best = k;
  }
  if (best == 0 || overlap[best] < 8) return std::nullopt;
  const cv::Rect component(
      stats.at<int>(best, cv::CC_STAT_LEFT), stats.at<int>(best, cv::CC_STAT_TOP),
      stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  const cv::Rect box = component & Grow(cv::boundingRect(near), 20);
  if (box.width < 6 || box.height < 6) return std::nullopt;
  return box;
}

struct Colour {
  bool white = false;
  double hue = 0;  // OpenCV's 0..180
};

Colour ColourOf(const std::array<double, 3>& rgb) {
  const double mx = std::max({rgb[0], rgb[1], rgb[2]}), mn = std::min({rgb[0], rgb[1], rgb[2]});
  Colour c;
  if (mx <= 0 || (mx - mn) / mx < 0.2) {
    c.white = true;
    return c;
  }
  const double d = mx - mn;
  double h = 0;
  if (mx == rgb[0]) {
    h = std::fmod((rgb[1] - rgb[2]) / d + 6.0, 6.0);
  } else if (mx == rgb[1]) {
    h = (rgb[2] - rgb[0]) / d + 2.0;
  } else {
    h = (rgb[0] - rgb[1]) / d + 4.0;
  }
  c.hue = h * 30.0;  // 60 degrees per unit, halved
  return c;
}

// pixels of `hsv` inside `box` that show colour `c`
int CountColour(const cv::Mat& hsv, const cv::Rect& box, const Colour& c) {
  int n = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    const cv::Vec3b* row = hsv.ptr<cv::Vec3b>(y);
    for (int x = box.x; x < box.x + box.width; ++x) {
      const cv::Vec3b p = row[x];
      if (c.white) {
        n += p[1] < 40 && p[2] > 150 ? 1 : 0;
      } else {
        const double dh = std::abs(p[0] - c.hue);
        n += std::min(dh, 180.0 - dh) <= 10 && p[1] >= 100 && p[2] >= 50 ? 1 : 0;
      }
    }
  }
  return n;
}

// the pixel box of world points
cv::Rect BoxOf(const PixelCamera& camera, const std::vector<Vec3>& points, const cv::Mat& m) {
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const Vec3& p : points) {
    if (auto q = camera.Project(p)) {
      u0 = std::min(u0, q->x());
      u1 = std::max(u1, q->x());
      v0 = std::min(v0, q->y());
      v1 = std::max(v1, q->y());
    }
  }
  if (u0 > u1) return cv::Rect();
  return Clip(
      cv::Rect(cv::Point(static_cast<int>(std::floor(u0)), static_cast<int>(std::floor(v0))),
               cv::Point(static_cast<int>(std::ceil(u1)) + 1, static_cast<int>(std::ceil(v1)) + 1)),
      m);
}

// the longest run of dark samples along the image of the segment a-b (world): the gripper's
// fingers where they close on the piece; t in [0, 1] along the segment
struct Run {
  bool found = false;
  double t_lo = 0, t_hi = 0;
  double mid() const { return 0.5 * (t_lo + t_hi); }
  double length() const { return t_hi - t_lo; }
};

constexpr int kLineSamples = 240;

std::vector<cv::Point> LinePixels(const PixelCamera& camera, const Vec3& a, const Vec3& b,
                                  const cv::Mat& m) {
  std::vector<cv::Point> out;
  for (int i = 0; i < kLineSamples; ++i) {
    const auto q = camera.Project(a + (b - a) * (double(i) / (kLineSamples - 1)));
    const cv::Point p =
        q ? cv::Point(static_cast<int>(std::lround(q->x())), static_cast<int>(std::lround(q->y())))
          : cv::Point(-1, -1);
    out.push_back(p.inside(cv::Rect(1, 1, m.cols - 2, m.rows - 2)) ? p : cv::Point(-1, -1));
  }
  return out;
}

Run DarkRun(const cv::Mat& grey, const std::vector<cv::Point>& line, double dark_level) {
  Run best, current;
  int gap = 0;
  for (int i = 0; i < static_cast<int>(line.size()); ++i) {
    bool dark = false;
    if (line[i].x >= 0) {
      for (int dy = -1; dy <= 1 && !dark; ++dy) {
        for (int dx = -1; dx <= 1 && !dark; ++dx) {
          dark = grey.at<std::uint8_t>(line[i].y + dy, line[i].x + dx) < dark_level;
        }
      }
    }
    const double t = double(i) / (kLineSamples - 1);
    if (dark) {
      if (!current.found) current = Run{true, t, t};
      current.t_hi = t;
      gap = 0;
    } else if (current.found && ++gap > 2) {
      if (current.length() > best.length() || !best.found) best = current;
      current = Run{};
    }
  }
  if (current.found && (current.length() > best.length() || !best.found)) best = current;
  return best;
}

}  // namespace
}  // namespace internal

PixelCamera::PixelCamera(const PixelCalibration& c, int width, int height) {
  p_WC_ = Vec3(c.p_WC[0], c.p_WC[1], c.p_WC[2]);
  Vec3 x(c.xyaxes[0], c.xyaxes[1], c.xyaxes[2]), y(c.xyaxes[3], c.xyaxes[4], c.xyaxes[5]);
  // MuJoCo's xyaxes: y is made orthogonal to x, z completes the frame
  x.normalize();
  y = (y - y.dot(x) * x).normalized();
  R_WC_.col(0) = x;
  R_WC_.col(1) = y;
  R_WC_.col(2) = x.cross(y);
  f_ = 0.5 * height / std::tan(0.5 * c.fovy_deg * internal::kPi / 180.0);
  cx_ = 0.5 * width;
  cy_ = 0.5 * height;
}

std::optional<Vec3> PixelCamera::Project(const Vec3& p_W) const {
  const Vec3 q = R_WC_.transpose() * (p_W - p_WC_);
  const double depth = -q.z();
  if (depth <= 1e-6) return std::nullopt;
  return Vec3(cx_ + f_ * q.x() / depth, cy_ - f_ * q.y() / depth, depth);
}

Vec3 PixelCamera::BackProject(double u, double v, double depth) const {
  const Vec3 q((u - cx_) / f_ * depth, -(v - cy_) / f_ * depth, -depth);
  return p_WC_ + R_WC_ * q;
}

namespace internal {

namespace {

// the grasp read along the piece's line: where the fingers cover it before and after
std::optional<PixelVerdict> OnPiece(const cv::Mat& gb, const cv::Mat& ga, const PixelPiece& piece,
                                    const Vec3& d_W, double min_shift_m, const std::string& word,
                                    const PixelCalibration& cal, PixelVerdict v) {
  const PixelCamera camera(cal, gb.cols, gb.rows);
  const Vec3 a(piece.from_W[0], piece.from_W[1], piece.from_W[2]);
  const Vec3 b(piece.to_W[0], piece.to_W[1], piece.to_W[2]);
  const std::vector<cv::Point> line = LinePixels(camera, a, b, gb);
  const double dark_level = 0.45 * Median(gb);
  const Run before = DarkRun(gb, line, dark_level), after = DarkRun(ga, line, dark_level);
  // the fingers off the piece's line in either image (a grasp from the side): the gripper's
  // own image shift decides
  if (!before.found || !after.found) return std::nullopt;
  // the rest of the line: the piece itself must stay where it was
  int changed = 0, counted = 0;
  for (int i = 0; i < static_cast<int>(line.size()); ++i) {
    const double t = double(i) / (kLineSamples - 1);
    const double margin = 0.03;
    if (line[i].x < 0 || (t >= before.t_lo - margin && t <= before.t_hi + margin) ||
        (t >= after.t_lo - margin && t <= after.t_hi + margin)) {
      continue;
    }
    ++counted;
    changed += std::abs(int(gb.at<std::uint8_t>(line[i])) - int(ga.at<std::uint8_t>(line[i]))) >
                       cal.change_threshold
                   ? 1
                   : 0;
  }
  v.piece_change = counted ? double(changed) / counted : 0;
  v.grip_kept = before.length() > 0 ? after.length() / before.length() : 1;
  const Vec3 u = (b - a).normalized();
  const double moved = piece.read_from_end ? after.t_lo - before.t_lo : after.mid() - before.mid();
  v.along_m = moved * (b - a).norm() * u.dot(d_W);
  const std::string measured =
      Fmt("the grip on the piece moved %.1f mm the instructed way (", 1000 * v.along_m) + word +
      Fmt("), kept %.0f%% of its extent; %.0f%% of the piece's line changed", 100 * v.grip_kept,
          100 * v.piece_change);
  if (v.piece_change > cal.max_piece_change) {
    v.reason = measured + ": the piece moved (not held)";
  } else if (!piece.read_from_end && v.grip_kept < cal.min_grip_kept) {
    v.reason = measured + ": the fingers no longer close on the piece";
  } else if (v.along_m < min_shift_m) {
    v.reason = measured + Fmt(": less than %.1f mm the instructed way", 1000 * min_shift_m);
  } else {
    v.yes = true;
    v.reason = measured + ": the grasp moved " + word;
  }
  return v;
}

}  // namespace

PixelVerdict CheckFixation(const Image& before, const Image& after, int axis, const Vec3& d_W,
                           double min_shift_m, const std::string& word,
                           const PixelCalibration& cal) {
  PixelVerdict v;
  if (before.width != after.width || before.height != after.height || before.empty()) {
    v.reason = "the two images differ in size";
    return v;
  }
  const cv::Mat gb = Grey(before), ga = Grey(after);
  // change detection
  cv::Mat diff, change;
  cv::absdiff(gb, ga, diff);
  change = diff > cal.change_threshold;
  cv::morphologyEx(change, change, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));
  v.changed_px = cv::countNonZero(change);
  if (v.changed_px < cal.min_change_px) {
    v.reason = "no visible change between the images (" + std::to_string(v.changed_px) +
               " changed pixels): the grasp did not move";
    return v;
  }
  for (const PixelPiece& piece : cal.pieces) {
    if (piece.axis != axis) continue;
    if (auto on_piece = OnPiece(gb, ga, piece, d_W, min_shift_m, word, cal, v)) return *on_piece;
  }
  const std::optional<cv::Rect> box = GripperBox(gb, change);
  if (!box) {
    v.reason = "no gripper found in the changed region";
    return v;
  }
  // the gripper found again in the after image
  const cv::Rect search = Clip(Grow(*box, 50), ga);
  cv::Mat score;
  cv::matchTemplate(ga(search), gb(*box), score, cv::TM_CCOEFF_NORMED);
  double best = 0;
  cv::Point at;
  cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
  v.match = best;
  // sub-pixel: the vertex of a parabola through the peak and its neighbours, per axis
  auto vertex = [&](int x, int y, int dx, int dy) {
    if (x - dx < 0 || y - dy < 0 || x + dx >= score.cols || y + dy >= score.rows) return 0.0;
    const double a = score.at<float>(y - dy, x - dx), b = score.at<float>(y, x),
                 c = score.at<float>(y + dy, x + dx);
    const double d = a - 2 * b + c;
    return d < 0 ? std::clamp(0.5 * (a - c) / d, -0.5, 0.5) : 0.0;
  };
  const cv::Point2d shift(search.x + at.x + vertex(at.x, at.y, 1, 0) - box->x,
                          search.y + at.y + vertex(at.x, at.y, 0, 1) - box->y);
  // the instructed direction in the image, at the gripper
  const PixelCamera camera(cal, before.width, before.height);
  const Vec3 p = camera.BackProject(box->x + 0.5 * box->width, box->y + 0.5 * box->height,
                                    cal.work_distance_m);
  const auto a = camera.Project(p), b = camera.Project(p + 0.01 * d_W);
  if (!a || !b) {
    v.reason = "the instructed direction does not project into the image";
    return v;
  }
  cv::Point2d dir(b->x() - a->x(), b->y() - a->y());
  const double px_per_m = std::hypot(dir.x, dir.y) / 0.01;
  dir /= std::hypot(dir.x, dir.y);
  v.along_px = shift.dot(dir);
  v.across_px = std::abs(shift.x * dir.y - shift.y * dir.x);
  v.along_m = v.along_px / px_per_m;
  const std::string measured =
      Fmt("gripper shift %.1f px along the image direction of ", v.along_px) + word +
      Fmt(" (%.1f mm at the gripper's depth), %.1f px across, match %.2f", 1000 * v.along_m,
          v.across_px, v.match);
  if (v.match < cal.min_match) {
    v.reason = measured + ": the gripper changed its appearance (not the same grasp)";
  } else if (v.along_m < min_shift_m) {
    v.reason = measured + Fmt(": less than %.1f mm the instructed way", 1000 * min_shift_m);
  } else if (v.across_px > cal.max_across_px + 0.25 * std::abs(v.along_px)) {
    v.reason = measured + ": the gripper also moved across the instructed direction";
  } else {
    v.yes = true;
    v.reason = measured + ": the grasp moved " + word;
  }
  return v;
}
}  // namespace internal

std::string PixelHeldTool(const Image& image, const PixelCalibration& cal) {
  using internal::BoxOf;
  using internal::Colour;
  using internal::ColourOf;
  using internal::CountColour;
  if (image.empty() || image.channels != 3) return "";
  cv::Mat hsv;
  cv::cvtColor(internal::View(image), hsv, cv::COLOR_RGB2HSV);
  const PixelCamera camera(cal, image.width, image.height);
  const Vec3 lo(cal.handover_min_W[0], cal.handover_min_W[1], cal.handover_min_W[2]);
  const Vec3 hi(cal.handover_max_W[0], cal.handover_max_W[1], cal.handover_max_W[2]);
  std::vector<Vec3> corners;
  for (int k = 0; k < 8; ++k) {
    corners.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  }
  const cv::Rect handover = BoxOf(camera, corners, hsv);
  std::string held;
  int held_px = 0;
  for (const PixelTool& t : cal.tools) {
    const Colour colour = ColourOf(t.rgb);
    const Vec3 c(t.p_W_handle[0], t.p_W_handle[1], t.p_W_handle[2]);
    const cv::Rect slot = BoxOf(camera,
                                {c + Vec3(0, -0.02, -0.09), c + Vec3(0, 0.02, -0.09),
                                 c + Vec3(0, -0.02, 0.09), c + Vec3(0, 0.02, 0.09)},
                                hsv);
    const double in_slot =
        slot.area() > 0 ? double(CountColour(hsv, slot, colour)) / slot.area() : 0;
    if (in_slot >= cal.slot_full_fraction) continue;  // in its slot
    const int n = handover.area() > 0 ? CountColour(hsv, handover, colour) : 0;
    if (n >= cal.held_min_px && n > held_px) {
      held = t.name;
      held_px = n;
    }
  }
  return held;
}

}  // namespace replanbench::vlm
