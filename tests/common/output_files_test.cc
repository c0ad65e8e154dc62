// OutputFiles: all or nothing, with the errno text when a file cannot be written.
#include "replanbench/common/output_files.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "replanbench/common/error.h"

namespace replanbench {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rb_output_files_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OutputFilesTest, NothingLandsBeforeCommit) {
  const fs::path dir = FreshDir("commit");
  {
    OutputFiles files(dir);
    files.Add("a.txt", "alpha");
    files.Add("b.txt", "beta");
    EXPECT_FALSE(fs::exists(dir / "a.txt"));
    const std::vector<fs::path> written = files.Commit();
    ASSERT_EQ(written.size(), 2u);
    EXPECT_EQ(written[0], dir / "a.txt");
  }
  EXPECT_EQ(Read(dir / "a.txt"), "alpha");
  EXPECT_EQ(Read(dir / "b.txt"), "beta");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
  fs::remove_all(dir);
}

TEST(OutputFilesTest, AnAbandonedSetLeavesNothingNotEvenItsFolder) {
  const fs::path dir = FreshDir("abandoned");
  {
    OutputFiles files(dir);
    files.Add("a.txt", "alpha");
  }
  EXPECT_FALSE(fs::exists(dir));
}

TEST(OutputFilesTest, AFileTooLargeIsAStoreErrorWithTheErrnoTextAndNoPartialFile) {
  const fs::path dir = FreshDir("full");
  fs::create_directories(dir);
  // a file size limit stands in for a full disk: write() fails with EFBIG
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  {
    OutputFiles files(dir);
    files.Add("small.txt", "fits");
    try {
      files.Add("big.txt", std::string(100000, 'x'));
    } catch (const StoreError& e) {
      message = e.what();
    }
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  EXPECT_NE(message.find((dir / "big.txt").string()), std::string::npos) << message;
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(OutputFilesTest, AFolderThatCannotBeMadeNamesIt) {
  const fs::path dir = FreshDir("blocked");
  fs::create_directories(dir);
  std::ofstream(dir / "file") << "x";
  try {
    OutputFiles files(dir / "file" / "sub");
    files.Add("a.txt", "alpha");
    FAIL() << "expected a StoreError";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "file" / "sub").string()), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace replanbench
