#include "replanbench/common/provenance.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace replanbench {
namespace {

TEST(ProvenanceTest, SourceRootIsTheTreeUnlessTheEnvironmentSaysOtherwise) {
  ::unsetenv("REPLANBENCH_ROOT");
  EXPECT_EQ(SourceRoot(), std::filesystem::path(RB_SOURCE_DIR));
  EXPECT_TRUE(std::filesystem::exists(DataPath("models/cell.xml")));
  ::setenv("REPLANBENCH_ROOT", "/tmp/elsewhere", 1);
  EXPECT_EQ(SourceRoot(), std::filesystem::path("/tmp/elsewhere"));
  EXPECT_EQ(DataPath("prompts"), std::filesystem::path("/tmp/elsewhere/prompts"));
  ::setenv("REPLANBENCH_ROOT", "", 1);  // empty counts as unset
  EXPECT_EQ(SourceRoot(), std::filesystem::path(RB_SOURCE_DIR));
  ::unsetenv("REPLANBENCH_ROOT");
}

TEST(ProvenanceTest, CollectsBuildFactsAndRegisteredLibraries) {
  RegisterLibraryVersion("testlib", "1.2.3");
  const Provenance p = CollectProvenance();
  EXPECT_FALSE(p.git_revision.empty());
  EXPECT_FALSE(p.compiler.empty());
  EXPECT_NE(p.compiler, "unknown");
  EXPECT_FALSE(p.build_type.empty());
  EXPECT_EQ(p.library_versions.at("testlib"), "1.2.3");
  for (const char* lib : {"opencv", "nlohmann_json", "openssl"}) {
    EXPECT_FALSE(p.library_versions.at(lib).empty()) << lib;
  }
}

}  // namespace
}  // namespace replanbench
