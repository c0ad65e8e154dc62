// The environment registry: names round-trip, unknown names and physics modes are InputErrors
// naming the input, and each factory states the inputs and settings a resume compares.
#include "replanbench/env/registry.h"

#include <gtest/gtest.h>

#include "replanbench/common/error.h"

namespace replanbench::env {
namespace {

TEST(RegistryTest, NamesRoundTrip) {
  for (EnvKind k : {EnvKind::kMujoco, EnvKind::kKinematic}) {
    EXPECT_EQ(ParseEnvKind(EnvKindName(k)), k);
  }
  EXPECT_EQ(EnvKindNames(), (std::vector<std::string>{"mujoco", "kinematic"}));
  EXPECT_FALSE(ParseEnvKind("Mujoco").has_value());
}

TEST(RegistryTest, UnknownNamesNameTheInput) {
  try {
    ParseEnvKindOrThrow("physx", "--env");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--env: expected one of \"mujoco\", \"kinematic\", found \"physx\"");
  }
  EXPECT_EQ(ParsePhysicsOrThrow("full", "--physics"), skills::PhysicsMode::kFull);
  EXPECT_EQ(ParsePhysicsOrThrow("hybrid", "--physics"), skills::PhysicsMode::kHybrid);
  try {
    ParsePhysicsOrThrow("fast", "--physics");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--physics: expected \"hybrid\" or \"full\", found \"fast\"");
  }
}

TEST(RegistryTest, FactoriesStateTheirInputsAndSettings) {
  EnvironmentOptions o;
  o.kind = EnvKind::kKinematic;
  const auto kinematic = MakeEnvironmentFactory(o);
  EXPECT_EQ(kinematic->Backend(), "kinematic");
  EXPECT_TRUE(kinematic->Inputs().empty());
  EXPECT_TRUE(kinematic->Settings().empty());

  o.kind = EnvKind::kMujoco;
  o.physics = skills::PhysicsMode::kFull;
  const auto mujoco = MakeEnvironmentFactory(o);
  EXPECT_EQ(mujoco->Backend(), "mujoco");
  const loop::InputHashes in = mujoco->Inputs();
  EXPECT_EQ(in.count("model:models/cell.xml"), 1u);
  EXPECT_EQ(in.at("physics"), "full");
  EXPECT_EQ(mujoco->Settings(), (std::map<std::string, std::string>{{"physics", "full"}}));
  EXPECT_EQ(mujoco->ExecutionCounts().made, 0);
}

}  // namespace
}  // namespace replanbench::env
