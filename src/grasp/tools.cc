#include "replanbench/grasp/tools.h"

#include <cmath>
#include <limits>

#include "replanbench/common/error.h"

namespace replanbench::grasp {

namespace {

struct NamedColour {
  const char* name;
  float r, g, b;
};

constexpr NamedColour kPalette[] = {
    {"red", 0.85f, 0.1f, 0.1f},     {"orange", 0.95f, 0.5f, 0.1f},  {"yellow", 0.95f, 0.8f, 0.1f},
    {"green", 0.1f, 0.7f, 0.2f},    {"blue", 0.1f, 0.3f, 0.85f},    {"purple", 0.55f, 0.2f, 0.7f},
    {"black", 0.08f, 0.08f, 0.08f}, {"white", 0.95f, 0.95f, 0.93f}, {"grey", 0.5f, 0.5f, 0.5f},
    {"brown", 0.5f, 0.3f, 0.1f},    {"cyan", 0.1f, 0.75f, 0.8f},    {"pink", 0.95f, 0.5f, 0.7f},
};

struct DriverName {
  const char* body;
  double hex_mm;
};

constexpr DriverName kDrivers[] = {{"driver_2", 2.0}, {"driver_2_5", 2.5}, {"driver_3", 3.0},
                                   {"driver_4", 4.0}, {"driver_5", 5.0},   {"driver_6", 6.0}};

}  // namespace

std::string ColourName(const float* rgb) {
  double best = std::numeric_limits<double>::max();
  const char* name = "grey";
  for (const auto& c : kPalette) {
    const double d =
        std::pow(rgb[0] - c.r, 2) + std::pow(rgb[1] - c.g, 2) + std::pow(rgb[2] - c.b, 2);
    if (d < best) {
      best = d;
      name = c.name;
    }
  }
  return name;
}

std::vector<ToolInfo> ToolCatalogue(const mjModel* m, const std::string& model_name) {
  std::vector<int> slots;
  for (int i = 0; i < 6; ++i) {
    const std::string s = "slot_" + std::to_string(i);
    const int id = mj_name2id(m, mjOBJ_SITE, s.c_str());
    if (id < 0) throw InputError(model_name + ": no site named '" + s + "' (tool stand slot)");
    slots.push_back(id);
  }
  // site positions in the default configuration
  mjData* d = mj_makeData(m);
  mj_kinematics(m, d);
  std::vector<ToolInfo> out;
  for (const auto& dn : kDrivers) {
    ToolInfo t;
    t.name = dn.body;
    t.hex_mm = dn.hex_mm;
    t.body = mj_name2id(m, mjOBJ_BODY, dn.body);
    if (t.body < 0) {
      mj_deleteData(d);
      throw InputError(model_name + ": no body named '" + t.name + "' (hex driver)");
    }
    double best = std::numeric_limits<double>::max();
    for (int i = 0; i < 6; ++i) {
      double dist = 0;
      for (int k = 0; k < 3; ++k) {
        dist += std::pow(d->xpos[3 * t.body + k] - d->site_xpos[3 * slots[i] + k], 2);
      }
      if (dist < best) {
        best = dist;
        t.slot = i;
      }
    }
    t.slot_site = "slot_" + std::to_string(t.slot);
    // handle colour: the largest visual (non-colliding) geom of the body
    int handle = -1;
    double vol = 0;
    for (int g = m->body_geomadr[t.body];
         g >= 0 && g < m->body_geomadr[t.body] + m->body_geomnum[t.body]; ++g) {
      if (m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0) continue;
      const double v = m->geom_rbound[g];
      if (v > vol) {
        vol = v;
        handle = g;
      }
    }
    t.colour = handle >= 0 ? ColourName(m->geom_rgba + 4 * handle) : "grey";
    out.push_back(t);
  }
  mj_deleteData(d);
  return out;
}

}  // namespace replanbench::grasp
