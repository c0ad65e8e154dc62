#include "replanbench/common/exit_code.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "replanbench/common/error.h"

namespace replanbench {
namespace {

template <class E>
ExitStatus StatusOf(const E& e) {
  return ExitStatusOf(std::make_exception_ptr(e));
}

TEST(ExitCodeTest, EachWayToEndHasItsDocumentedCode) {
  EXPECT_EQ(ExitCodeOf(Exit::kDone), 0);
  EXPECT_EQ(ExitCodeOf(Exit::kFailed), 1);
  EXPECT_EQ(ExitCodeOf(Exit::kInput), 2);
  EXPECT_EQ(ExitCodeOf(Exit::kInfrastructure), 3);
  EXPECT_EQ(ExitCodeOf(Exit::kStore), 4);
  EXPECT_EQ(ExitCodeOf(Exit::kInterrupted), 130);
}

TEST(ExitCodeTest, EachExceptionKindMapsToItsExit) {
  EXPECT_EQ(StatusOf(InputError("bad")).exit, Exit::kInput);
  EXPECT_EQ(StatusOf(std::filesystem::filesystem_error(
                         "loop", std::make_error_code(std::errc::too_many_symbolic_link_levels)))
                .exit,
            Exit::kInput);
  EXPECT_EQ(StatusOf(SimError("mj")).exit, Exit::kInfrastructure);
  EXPECT_EQ(StatusOf(StoreError("disk")).exit, Exit::kStore);
  EXPECT_EQ(StatusOf(std::logic_error("bug")).exit, Exit::kFailed);
  EXPECT_EQ(ExitStatusOf(std::make_exception_ptr(42)).exit, Exit::kFailed);
}

TEST(ExitCodeTest, TheMessageKeepsTheExceptionsText) {
  const ExitStatus s = StatusOf(StoreError("/r/report.md: No space left on device"));
  EXPECT_EQ(s.message, "error: /r/report.md: No space left on device");
  EXPECT_EQ(StatusOf(InputError("--seed: expected ...")).message, "error: --seed: expected ...");
}

}  // namespace
}  // namespace replanbench
