// World and Sim: errors, lookups, warnings, state, determinism.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "replanbench/common/error.h"
#include "sim_test_util.h"

namespace replanbench::sim {
namespace {

using testing::Cell;

class SimTest : public testing::NoWarningsTest {};

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST_F(SimTest, MalformedModelFileIsAnInputErrorNamingTheFile) {
  const std::string path = std::string(RB_BINARY_DIR) + "/malformed_model.xml";
  std::ofstream(path) << "<mujoco><worldbody><body name='a'><geom type='sphere' size='0.1'/>"
                         "</worldbody></mujoco>";
  EXPECT_THROW(World::Load(path), InputError);
  const std::string msg = ErrorOf([&] { World::Load(path); });
  EXPECT_NE(msg.find("malformed_model.xml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("MuJoCo could not load the model"), std::string::npos) << msg;
}

TEST_F(SimTest, UnknownAttributeIsAnInputError) {
  const std::string msg = ErrorOf([] {
    World::LoadXmlString("<mujoco><worldbody><geom type='sphere' sizee='1'/></worldbody></mujoco>",
                         "bad_attr.xml");
  });
  EXPECT_NE(msg.find("bad_attr.xml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("sizee"), std::string::npos) << msg;
}

TEST_F(SimTest, MissingFileIsAnInputError) {
  const std::string msg = ErrorOf([] { World::Load("/nonexistent/cell.xml"); });
  EXPECT_NE(msg.find("/nonexistent/cell.xml"), std::string::npos) << msg;
}

TEST_F(SimTest, MissingNamesAreInputErrorsNamingNameAndKind) {
  auto w = Cell();
  EXPECT_THROW(w->BodyId("no_such_body"), InputError);
  const std::string msg = ErrorOf([&] { w->BodyId("no_such_body"); });
  EXPECT_NE(msg.find("body"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'no_such_body'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cell.xml"), std::string::npos) << msg;
  EXPECT_NE(ErrorOf([&] { w->JointId("LARM_JOINT9"); }).find("no joint named 'LARM_JOINT9'"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { w->CameraId("nope"); }).find("camera"), std::string::npos);
  Sim& sim = MakeSim();
  EXPECT_NE(ErrorOf([&] { sim.ResetToKeyframe("lunch"); }).find("no keyframe named 'lunch'"),
            std::string::npos);
}

// A MuJoCo error inside mj_step (here: the stack overflows) becomes a SimError, not an exit;
// the data is reset and usable afterwards.
TEST_F(SimTest, MujocoErrorDuringStepIsASimError) {
  auto w = World::LoadXmlString(R"(
    <mujoco><size nstack="500"/>
      <worldbody>
        <body pos="0 0 0.5"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
        <body pos="0 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
        <geom type="plane" size="1 1 0.1"/>
      </worldbody>
    </mujoco>)",
                                "tiny_stack.xml");
  Sim sim(w);
  // the boxes land after about 0.29 s; their contacts overflow the 500-number stack
  const std::string msg = ErrorOf([&] { sim.Step(1000); });
  EXPECT_NE(msg.find("Sim::Step: MuJoCo error"), std::string::npos) << msg;
  EXPECT_EQ(sim.data()->time, 0.0) << "data reset after the error";
  TakeThreadWarnings();
}

TEST_F(SimTest, PhysicsWarningsAreReported) {
  auto w = World::LoadXmlString(R"(
    <mujoco><worldbody><body><joint type="slide"/><geom type="sphere" size="0.1"/></body>
    </worldbody></mujoco>)",
                                "nan.xml");
  Sim sim(w);
  sim.data()->qvel[0] = std::nan("");
  sim.Step(1);
  const std::vector<std::string> warnings = sim.TakeWarnings();
  ASSERT_FALSE(warnings.empty());
  bool bad_qvel = false;
  for (const std::string& s : warnings) bad_qvel |= s.find("mjWARN_BADQVEL") != std::string::npos;
  EXPECT_TRUE(bad_qvel);
  EXPECT_TRUE(sim.TakeWarnings().empty()) << "taken once";
}

// Runs a fixed control sequence from `fixation` and returns qpos.
std::vector<double> RunSequence(Sim& sim) {
  sim.ResetToKeyframe("fixation");
  const int a = sim.world().ActuatorId("RARM_JOINT1");
  const int g = sim.world().ActuatorId("LARM_gripper");
  for (int s = 0; s < 400; ++s) {
    sim.data()->ctrl[a] += 0.0005;
    if (s == 200) sim.data()->ctrl[g] = 0.0;
    sim.Step(1);
  }
  return std::vector<double>(sim.data()->qpos, sim.data()->qpos + sim.model()->nq);
}

TEST_F(SimTest, SameControlsGiveBitIdenticalQpos) {
  Sim& a = MakeSim();
  Sim& b = MakeSim();
  const std::vector<double> qa = RunSequence(a);
  const std::vector<double> qb = RunSequence(b);
  ASSERT_EQ(qa.size(), qb.size());
  EXPECT_EQ(std::memcmp(qa.data(), qb.data(), qa.size() * sizeof(double)), 0);
  const std::vector<double> qa2 = RunSequence(a);
  EXPECT_EQ(std::memcmp(qa.data(), qa2.data(), qa.size() * sizeof(double)), 0);
}

TEST_F(SimTest, RestoreReplaysBitForBit) {
  Sim& sim = MakeSim();
  sim.ResetToKeyframe("tools");
  sim.Step(50);
  const State saved = sim.Save();
  sim.data()->ctrl[sim.world().ActuatorId("RARM_JOINT0")] += 0.1;
  sim.Step(100);
  const std::vector<double> first(sim.data()->qpos, sim.data()->qpos + sim.model()->nq);
  sim.Restore(saved);
  EXPECT_EQ(sim.data()->time, saved.time);
  sim.data()->ctrl[sim.world().ActuatorId("RARM_JOINT0")] += 0.1;
  sim.Step(100);
  double worst = 0;
  int where = -1;
  for (std::size_t i = 0; i < first.size(); ++i) {
    if (std::abs(first[i] - sim.data()->qpos[i]) > worst) {
      worst = std::abs(first[i] - sim.data()->qpos[i]);
      where = int(i);
    }
  }
  EXPECT_EQ(std::memcmp(first.data(), sim.data()->qpos, first.size() * sizeof(double)), 0)
      << "largest difference " << worst << " at qpos[" << where << "]";
}

// Errors are caught on the thread that raised them while other threads keep stepping.
TEST_F(SimTest, ThreadsStepIndependentlyAndErrorsStayOnTheirThread) {
  auto broken = World::LoadXmlString(R"(
    <mujoco><size nstack="500"/>
      <worldbody>
        <body pos="0 0 0.5"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
        <body pos="0 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
        <geom type="plane" size="1 1 0.1"/>
      </worldbody>
    </mujoco>)",
                                     "tiny_stack.xml");
  Sim reference(Cell());
  const std::vector<double> expected = RunSequence(reference);
  std::vector<std::vector<double>> results(2);
  std::vector<std::string> errors(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      Sim sim(Cell());
      results[t] = RunSequence(sim);
      Sim bad(broken);
      errors[t] = ErrorOf([&] { bad.Step(1000); });
      TakeThreadWarnings();
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 2; ++t) {
    EXPECT_EQ(std::memcmp(results[t].data(), expected.data(), expected.size() * sizeof(double)), 0);
    EXPECT_NE(errors[t].find("Sim::Step: MuJoCo error"), std::string::npos) << errors[t];
  }
}

TEST_F(SimTest, SimsAreMovable) {
  Sim a(Cell());
  a.ResetToKeyframe("home");
  Sim b = std::move(a);
  b.Step(2);
  EXPECT_GT(b.data()->time, 0.0);
}

}  // namespace
}  // namespace replanbench::sim
