#include "replanbench/sim/mujoco_guard.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <string>
#include <thread>

#include "replanbench/common/error.h"

namespace replanbench::sim {
namespace {

TEST(MujocoGuardTest, AnErrorLandsInTheGuardWithMujocosMessage) {
  InstallMujocoHooks();
  EXPECT_EQ(GuardedCall([] {}), "");
  const std::string msg = GuardedCall([] { mju_error_s("guard test: %s", "broken"); });
  EXPECT_NE(msg.find("guard test: broken"), std::string::npos) << msg;
  // the guard is reusable after an error
  EXPECT_EQ(GuardedCall([] {}), "");
}

TEST(MujocoGuardTest, OrThrowRaisesASimErrorNamingTheCall) {
  InstallMujocoHooks();
  try {
    GuardedCallOrThrow("Thing::Do", [] { mju_error("guard test"); });
    FAIL() << "expected a SimError";
  } catch (const SimError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("Thing::Do: MuJoCo error"), std::string::npos) << what;
    EXPECT_NE(what.find("guard test"), std::string::npos) << what;
  }
}

TEST(MujocoGuardTest, WarningsAreRecordedPerThread) {
  InstallMujocoHooks();
  TakeThreadWarnings();
  mju_warning("guard test warning");
  std::vector<std::string> other;
  std::thread([&other] { other = TakeThreadWarnings(); }).join();
  EXPECT_TRUE(other.empty());
  const std::vector<std::string> mine = TakeThreadWarnings();
  ASSERT_EQ(mine.size(), 1u);
  EXPECT_NE(mine[0].find("guard test warning"), std::string::npos) << mine[0];
  EXPECT_TRUE(TakeThreadWarnings().empty());
}

}  // namespace
}  // namespace replanbench::sim
