// replanbench info: what the cell model contains, and the library versions.
#include <cstdio>
#include <string>

#include "commands.h"
#include "replanbench/common/provenance.h"
#include "replanbench/sim/world.h"

namespace replanbench::cli {

namespace {

struct InfoOptions {
  std::string model;
};

const char* JointType(int t) {
  switch (t) {
    case mjJNT_FREE:
      return "free";
    case mjJNT_BALL:
      return "ball";
    case mjJNT_SLIDE:
      return "slide";
    default:
      return "hinge";
  }
}

Exit RunInfo(const InfoOptions& o) {
  const std::string model = o.model.empty() ? DataPath("models/cell.xml").string() : o.model;
  auto world = sim::World::Load(model);
  const mjModel* m = world->model();
  std::printf("model %s (loaded in %.1f ms)\n", model.c_str(), 1e3 * world->load_seconds());
  std::printf("nq %d  nv %d  nu %d  timestep %g s  integrator %d  cone %s\n\n", m->nq, m->nv, m->nu,
              m->opt.timestep, m->opt.integrator,
              m->opt.cone == mjCONE_ELLIPTIC ? "elliptic" : "pyramidal");
  std::printf("bodies (%d): name, mass kg, parent\n", m->nbody);
  for (int b = 0; b < m->nbody; ++b) {
    std::printf("  %-26s %8.3f  %s\n", world->Name(mjOBJ_BODY, b).c_str(), m->body_mass[b],
                world->Name(mjOBJ_BODY, m->body_parentid[b]).c_str());
  }
  std::printf("\njoints (%d): name, type, range\n", m->njnt);
  for (int j = 0; j < m->njnt; ++j) {
    std::printf("  %-26s %-5s", world->Name(mjOBJ_JOINT, j).c_str(), JointType(m->jnt_type[j]));
    if (m->jnt_limited[j]) std::printf("  [%g, %g]", m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
    std::printf("\n");
  }
  std::printf("\nactuators (%d): name, kp, ctrl range, force range\n", m->nu);
  for (int a = 0; a < m->nu; ++a) {
    std::printf("  %-26s kp %-6g ctrl [%g, %g]  force [%g, %g]\n",
                world->Name(mjOBJ_ACTUATOR, a).c_str(), m->actuator_gainprm[a * mjNGAIN],
                m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1],
                m->actuator_forcerange[2 * a], m->actuator_forcerange[2 * a + 1]);
  }
  std::printf("\ncameras (%d): name, fovy deg\n", m->ncam);
  for (int c = 0; c < m->ncam; ++c) {
    std::printf("  %-26s %g\n", world->Name(mjOBJ_CAMERA, c).c_str(), m->cam_fovy[c]);
  }
  std::printf("\nsites (%d):", m->nsite);
  for (int s = 0; s < m->nsite; ++s) std::printf(" %s", world->Name(mjOBJ_SITE, s).c_str());
  std::printf("\nkeyframes (%d):", m->nkey);
  for (int k = 0; k < m->nkey; ++k) std::printf(" %s", world->Name(mjOBJ_KEY, k).c_str());
  std::printf("\n\nlibraries\n");
  const Provenance p = CollectProvenance();
  for (const auto& [name, version] : p.library_versions) {
    std::printf("  %-14s %s\n", name.c_str(), version.c_str());
  }
  std::printf("  mj_versionString() %s\n", mj_versionString());
  return Exit::kDone;
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  auto opts = std::make_shared<InfoOptions>();
  auto* sub = app.add_subcommand(
      "info", "List the cell's bodies (masses), joints, actuators, cameras and library versions");
  sub->add_option("--model", opts->model, "MJCF scene (default: models/cell.xml)");
  sub->callback([opts] { CommandExit() = RunInfo(*opts); });
}

}  // namespace replanbench::cli
