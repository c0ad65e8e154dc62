#include <mutex>

#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"
#include "replanbench/vlm/pixel_model.h"

namespace replanbench::vlm {
namespace {

template <std::size_t N>
std::array<double, N> Fixed(JsonReader& r, std::string_view key) {
  const std::vector<double> v = r.Numbers(key);
  if (v.size() != N) {
    r.Fail(key, std::to_string(N) + " numbers", std::to_string(v.size()) + " numbers");
  }
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
  return out;
}

double Positive(JsonReader& r, std::string_view key, double fallback) {
  const double v = r.Number(key, fallback);
  if (!(v > 0)) r.Fail(key, "a positive number", FormatNumber(v));
  return v;
}

}  // namespace

PixelCalibration LoadPixelCalibration(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  JsonReader top(j, file.string());
  PixelCalibration c;
  c.source = file.string();
  if (top.Has("$comment")) top.Raw("$comment");
  {
    JsonReader cam = top.Object("camera");
    cam.String("name");
    c.p_WC = Fixed<3>(cam, "pos");
    c.xyaxes = Fixed<6>(cam, "xyaxes");
    c.fovy_deg = Positive(cam, "fovy_deg", c.fovy_deg);
    cam.Finish();
  }
  c.convention = top.String("convention");
  {
    JsonReader rows = top.Object("instruction_frame_rows");
    c.instruction_rows = {Fixed<3>(rows, "x"), Fixed<3>(rows, "y"), Fixed<3>(rows, "z")};
    rows.Finish();
  }
  c.work_distance_m = Positive(top, "work_distance_m", c.work_distance_m);
  {
    JsonReader f = top.Object("fixation");
    c.min_shift_m = Fixed<3>(f, "min_shift_m");
    c.max_across_px = Positive(f, "max_across_px", c.max_across_px);
    c.min_match = f.Number("min_match", c.min_match);
    if (c.min_match < -1 || c.min_match > 1) {
      f.Fail("min_match", "a number in [-1, 1]", FormatNumber(c.min_match));
    }
    c.change_threshold = Positive(f, "change_threshold", c.change_threshold);
    c.min_change_px = static_cast<int>(f.Int("min_change_px", c.min_change_px));
    for (JsonReader& pr : f.Objects("pieces")) {
      PixelPiece piece;
      piece.name = pr.String("name");
      piece.axis = static_cast<int>(std::string("xyz").find(pr.Enum("axis", {"x", "y", "z"})));
      piece.from_W = Fixed<3>(pr, "from");
      piece.to_W = Fixed<3>(pr, "to");
      piece.read_from_end = pr.Enum("read", {"centre", "from_end"}, "centre") == "from_end";
      pr.Finish();
      c.pieces.push_back(piece);
    }
    c.max_piece_change = Positive(f, "max_piece_change", c.max_piece_change);
    c.min_grip_kept = Positive(f, "min_grip_kept", c.min_grip_kept);
    f.Finish();
  }
  {
    JsonReader t = top.Object("tools");
    for (JsonReader& d : t.Objects("drivers")) {
      PixelTool tool;
      tool.name = d.String("name");
      tool.size_mm = Positive(d, "size_mm", 1);
      tool.rgb = Fixed<3>(d, "handle_rgb");
      tool.p_W_handle = Fixed<3>(d, "handle_pos");
      d.Finish();
      c.tools.push_back(tool);
    }
    c.handover_min_W = Fixed<3>(t, "handover_box_min");
    c.handover_max_W = Fixed<3>(t, "handover_box_max");
    c.slot_full_fraction = Positive(t, "slot_full_fraction", c.slot_full_fraction);
    c.held_min_px = static_cast<int>(t.Int("held_min_px", c.held_min_px));
    t.Finish();
  }
  top.Finish();
  if (c.tools.empty()) top.Fail("tools", "at least one driver", "none");
  return c;
}

const PixelCalibration& DefaultPixelCalibration() {
  static std::once_flag once;
  static PixelCalibration calibration;
  std::call_once(
      once, [] { calibration = LoadPixelCalibration(DataPath("configs/pixel_checker.json")); });
  return calibration;
}

}  // namespace replanbench::vlm
