// Helpers shared by the ablate tests: per-process temporary run directories and the canonical
// database dump without the runs table (its provenance names threads and shards).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "replanbench/store/store.h"

namespace replanbench::ablate::testing {

// An empty directory <tmp>/rb_<prefix>_<name>_<pid>.
inline std::filesystem::path TempDir(const std::string& prefix, const std::string& name) {
  std::filesystem::path p = std::filesystem::temp_directory_path() /
                            ("rb_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p;
}

// store::CanonicalDump (volatile columns ignored) from the configs table on.
inline std::string DumpWithoutRuns(const std::filesystem::path& dir) {
  store::Store s = store::Store::OpenReadOnly(dir);
  auto dump = store::CanonicalDump(s.db(), /*ignore_volatile=*/true);
  EXPECT_TRUE(dump.has_value());
  std::string text = dump.value_or("");
  const auto configs = text.find("## configs");
  return configs == std::string::npos ? text : text.substr(configs);
}

}  // namespace replanbench::ablate::testing
