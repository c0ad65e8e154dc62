#include "replanbench/env/registry.h"

#include <array>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/common/error.h"
#include "replanbench/env/kinematic_environment.h"
#include "replanbench/env/memo.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/sim/world.h"

namespace replanbench::env {
namespace {

// the one table of environment names
constexpr auto kEnvKindNames = std::to_array<EnumName<EnvKind>>(
    {{EnvKind::kMujoco, "mujoco"}, {EnvKind::kKinematic, "kinematic"}});
static_assert(CoversEnum(kEnvKindNames));

}  // namespace

const char* EnvKindName(EnvKind kind) { return NameOf(kEnvKindNames, kind); }

std::optional<EnvKind> ParseEnvKind(std::string_view name) {
  return ParseName(kEnvKindNames, name);
}

EnvKind ParseEnvKindOrThrow(std::string_view name, std::string_view where) {
  return ParseNameOrThrow(kEnvKindNames, name, where);
}

std::vector<std::string> EnvKindNames() { return AllNames(kEnvKindNames); }

skills::PhysicsMode ParsePhysicsOrThrow(std::string_view name, std::string_view where) {
  if (const auto mode = skills::ParsePhysicsMode(name)) return *mode;
  throw InputError(std::string(where) + ": expected \"hybrid\" or \"full\", found \"" +
                   std::string(name) + "\"");
}

std::unique_ptr<loop::EnvironmentFactory> MakeEnvironmentFactory(const EnvironmentOptions& o) {
  switch (o.kind) {
    case EnvKind::kKinematic:
      return std::make_unique<KinematicEnvironmentFactory>();
    case EnvKind::kMujoco: {
      MujocoEnvironmentOptions mo;
      mo.physics = o.physics;
      mo.high_quality = o.high_quality;
      mo.num_samples = o.funnel_samples;
      auto cell = std::make_unique<MujocoEnvironmentFactory>(sim::World::LoadCell(), mo);
      if (!o.reuse) return cell;
      return std::make_unique<MemoEnvironmentFactory>(std::move(cell));
    }
  }
  RB_CHECK(false);
  return nullptr;
}

}  // namespace replanbench::env
