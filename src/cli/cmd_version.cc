#include <cstdio>

#include "commands.h"
#include "replanbench/common/provenance.h"
#include "replanbench/sim/mujoco_guard.h"

namespace replanbench::cli {

void AddVersionCommand(CLI::App& app) {
  auto* sub = app.add_subcommand("version",
                                 "Print the build's provenance: git revision, "
                                 "compiler, library versions");
  sub->callback([] {
    sim::InstallMujocoHooks();  // registers MuJoCo's version, as every run does before it plays
    const Provenance p = CollectProvenance();
    std::printf("replanbench %s\n", p.git_revision.c_str());
    std::printf("compiler    %s (%s)\n", p.compiler.c_str(), p.build_type.c_str());
    std::printf("host        %s\n", p.host.c_str());
    for (const auto& [name, version] : p.library_versions) {
      std::printf("%-14s%s\n", name.c_str(), version.c_str());
    }
    CommandExit() = Exit::kDone;
  });
}

}  // namespace replanbench::cli
