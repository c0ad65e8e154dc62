// Tool-preparation Action Targets: the six hex drivers in the tool stand.
//
// Units: hex size in mm. Pure functions of the model (read only): thread-safe. Errors: a missing
// driver body or stand slot is an InputError naming the model.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

namespace replanbench::grasp {

struct ToolInfo {
  std::string name;       // body name, "driver_2_5"
  double hex_mm = 0.0;    // hex size, mm
  int slot = -1;          // 0..5
  std::string slot_site;  // "slot_3"
  std::string colour;     // handle colour name ("yellow"), from the handle's rgba
  int body = -1;
};

// The drivers driver_2, driver_2_5, driver_3, driver_4, driver_5, driver_6; each one's slot is
// the stand site slot_0..slot_5 nearest to it in the model's default configuration (qpos0).
// Throws InputError naming the model when a driver or slot is missing.
std::vector<ToolInfo> ToolCatalogue(const mjModel* m, const std::string& model_name);
// Nearest colour name of an RGB triple (red, orange, yellow, green, blue, purple, black, white,
// grey, ...).
std::string ColourName(const float* rgb);

}  // namespace replanbench::grasp
