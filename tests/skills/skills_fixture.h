// The cell, shared by the skills' tests (loaded once per test program).
#pragma once

#include <memory>

#include "replanbench/sim/world.h"

namespace replanbench::skills::testing {

inline std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::LoadCell();
  return world;
}

}  // namespace replanbench::skills::testing
