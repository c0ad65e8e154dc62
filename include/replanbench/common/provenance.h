// Provenance recorded with every result.
//
// Owns: the project's source root (SourceRoot, DataPath) and the facts every run records: git
// revision (with "-dirty"), compiler, host, build type and library versions. Thread-safe:
// library versions are registered and read under a lock. Errors: none; a fact that cannot be
// found is recorded as "unknown".
#pragma once

#include <filesystem>
#include <map>
#include <string>

namespace replanbench {

// The project's data root, where models/, prompts/, configs/, scenarios/ and grids/ are found
// by default: $REPLANBENCH_ROOT when set; else, for an installed binary (cmake --install), the
// data installed beside it (<prefix>/share/replanbench when the binary is <prefix>/bin/...,
// found through /proc/self/exe, so a moved prefix still works); else the source tree this
// binary was built from (the build tree's binary and the tests).
std::filesystem::path SourceRoot();
// SourceRoot() / relative.
std::filesystem::path DataPath(const std::filesystem::path& relative);

struct Provenance {
  std::string git_revision;  // "abc123...", with "-dirty" when the tree had changes
  std::string compiler;      // "GCC 12.2.0"
  std::string host;          // hostname
  std::string build_type;    // "Release"
  std::map<std::string, std::string> library_versions;  // name -> version
};

// Gathers the build-time and run-time facts. Modules add their libraries' versions with
// RegisterLibraryVersion at start-up (e.g. sim adds MuJoCo's mj_versionString()).
Provenance CollectProvenance();
void RegisterLibraryVersion(const std::string& name, const std::string& version);

}  // namespace replanbench
