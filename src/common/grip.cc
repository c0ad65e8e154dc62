#include "replanbench/common/grip.h"

#include <cmath>
#include <cstdio>
#include <regex>

namespace replanbench {
namespace {

std::string Fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.starts_with("-") && std::stod(s) == 0.0) s.erase(s.begin());
  return s;
}

}  // namespace

std::string GripId(const GripSetting& setting) {
  return "width=" + Fixed(setting.width_mm, 1) + "mm,force=" + Fixed(setting.force_n, 1) + "N";
}

std::optional<GripSetting> ParseGripId(const std::string& id) {
  static const std::regex re(R"(width=(-?[0-9]{1,6}\.[0-9])mm,force=(-?[0-9]{1,6}\.[0-9])N)");
  std::smatch m;
  if (!std::regex_match(id, m, re)) return std::nullopt;
  return GripSetting{std::stod(m[1]), std::stod(m[2])};
}

std::string CheckGripSetting(const GripSetting& setting, const GripLimits& limits) {
  const std::string width_range =
      Fixed(limits.width_min_mm, 1) + " to " + Fixed(limits.width_max_mm, 1) + " mm";
  if (!std::isfinite(setting.width_mm) || !std::isfinite(setting.force_n)) {
    return "the grip setting is not a pair of finite numbers";
  }
  if (setting.width_mm < limits.width_min_mm) {
    if (setting.width_mm <= limits.piece_width_mm) {
      return "width " + Fixed(setting.width_mm, 1) + " mm: the piece (" +
             Fixed(limits.piece_width_mm, 1) + " mm wide) does not fit; the opening must be " +
             width_range;
    }
    return "width " + Fixed(setting.width_mm, 1) + " mm is below the gripper's range (" +
           width_range + "): the piece needs clearance to fit between the pads";
  }
  if (setting.width_mm > limits.width_max_mm) {
    return "width " + Fixed(setting.width_mm, 1) + " mm is above the gripper's range (" +
           width_range + ")";
  }
  if (setting.force_n < limits.force_min_n || setting.force_n > limits.force_max_n) {
    return "force " + Fixed(setting.force_n, 1) + " N is outside the gripper's range (" +
           Fixed(limits.force_min_n, 1) + " to " + Fixed(limits.force_max_n, 1) + " N)";
  }
  return "";
}

std::string GripMeasurementText(const GripMeasurement& m) {
  return "Gripper measurements during the worker's action (push " + Fixed(m.push_n, 1) +
         " N along the piece, twist " + Fixed(m.twist_nm, 2) + " N m, " + Fixed(m.duration_s, 1) +
         " s): slip " + Fixed(m.slip_mm, 1) + " mm, peak pad force " + Fixed(m.peak_force_n, 1) +
         " N, piece held: " + (m.held ? "yes" : "no") + ".";
}

}  // namespace replanbench
