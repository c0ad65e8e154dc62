// Shared helpers for the sim tests: the cell, loaded once per test binary, and a fixture that
// fails a test on any MuJoCo warning.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "replanbench/sim/mujoco_guard.h"
#include "replanbench/sim/world.h"

namespace replanbench::sim::testing {

inline std::string CellPath() { return std::string(RB_SOURCE_DIR) + "/models/cell.xml"; }

// The cell, loaded once and shared (a World is constant).
inline std::shared_ptr<const World> Cell() {
  static std::shared_ptr<const World> world = World::Load(CellPath());
  return world;
}

// Fails the test when MuJoCo printed a warning on this thread, or any Sim made by MakeSim()
// reports a physics warning. The fixture owns those Sims so that it can check them at the end.
class NoWarningsTest : public ::testing::Test {
 protected:
  void SetUp() override { TakeThreadWarnings(); }
  void TearDown() override {
    for (const std::string& w : TakeThreadWarnings()) ADD_FAILURE() << "MuJoCo warning: " << w;
    for (auto& sim : sims_) {
      for (const std::string& w : sim->TakeWarnings()) ADD_FAILURE() << "physics warning: " << w;
    }
  }
  Sim& MakeSim(std::shared_ptr<const World> world = Cell()) {
    sims_.push_back(std::make_unique<Sim>(std::move(world)));
    return *sims_.back();
  }

 private:
  std::vector<std::unique_ptr<Sim>> sims_;
};

}  // namespace replanbench::sim::testing
