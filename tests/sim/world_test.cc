// World and Sim: errors, lookups, warnings, state, determinism.
#include <gtest/gtest.h>

#include <algorithm>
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

// A box resting on the floor, a pusher on a slide joint (the "robot") and a second free box.
constexpr const char* kFreezeXml = R"(
  <mujoco><option timestep="0.002"/>
    <worldbody>
      <geom name="floor" type="plane" size="2 2 0.1"/>
      <body name="rest" pos="0 0 0.1"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
      <body name="other" pos="1 0 0.1"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
      <body name="pusher" pos="-0.5 0 0.1">
        <joint name="push" type="slide" axis="1 0 0" damping="50"/>
        <geom type="box" size="0.05 0.05 0.05" mass="1"/>
      </body>
    </worldbody>
    <actuator><position name="push" joint="push" kp="500"/></actuator>
  </mujoco>)";

int ContactsOf(const mjModel* m, const mjData* d, int body) {
  int n = 0;
  for (int i = 0; i < d->ncon; ++i) {
    n += m->geom_bodyid[d->contact[i].geom1] == body || m->geom_bodyid[d->contact[i].geom2] == body;
  }
  return n;
}

// A frozen resting body makes no contacts with its support and stays exactly where it was; the
// other bodies keep theirs; the first touch by the robot wakes it, and it is pushed.
TEST_F(SimTest, FrozenBodyStaysWithoutSupportContactsAndWakesOnTouch) {
  auto w = World::LoadXmlString(kFreezeXml, "freeze.xml");
  Sim& sim = MakeSim(w);
  const mjModel* m = w->model();
  const int rest = w->BodyId("rest"), other = w->BodyId("other");
  sim.Step(50);  // settle on the floor
  EXPECT_GT(ContactsOf(m, sim.data(), rest), 0);
  const std::vector<double> before(sim.data()->qpos, sim.data()->qpos + 7);
  sim.Freeze({rest});
  ASSERT_EQ(sim.frozen(), std::vector<int>{rest});
  sim.Step(100);
  EXPECT_EQ(ContactsOf(m, sim.data(), rest), 0);
  EXPECT_GT(ContactsOf(m, sim.data(), other), 0);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(sim.data()->qpos[i], before[i]) << i;
  EXPECT_EQ(sim.wake_count(), 0);
  // the pusher (0.05 half-size, from x = -0.5) reaches the box's face at x = -0.1
  sim.data()->ctrl[w->ActuatorId("push")] = 0.6;
  for (int i = 0; i < 2000 && !sim.frozen().empty(); ++i) sim.Step(1);
  EXPECT_TRUE(sim.frozen().empty());
  EXPECT_EQ(sim.wake_count(), 1);
  sim.Step(200);
  EXPECT_GT(sim.data()->qpos[0] - before[0], 0.01);  // pushed along +x
  EXPECT_GT(ContactsOf(m, sim.data(), rest), 0);
}

// Groups wake on their own: pushing one frozen box wakes its group only, and the other box
// stays frozen where it was, without its floor contacts. A jointed body (the pusher's slide)
// freezes too: its joint stays put against its actuator while frozen.
TEST_F(SimTest, FrozenGroupsWakeOneByOne) {
  auto w = World::LoadXmlString(kFreezeXml, "freeze.xml");
  Sim& sim = MakeSim(w);
  const mjModel* m = w->model();
  const int rest = w->BodyId("rest"), other = w->BodyId("other"), pusher = w->BodyId("pusher");
  sim.Step(50);
  const int push_q = w->JointQposAddress("push");
  const double pusher_at = sim.data()->qpos[push_q];
  sim.data()->ctrl[w->ActuatorId("push")] = 0.6;
  sim.FreezeGroups({{pusher}});
  sim.Step(100);
  EXPECT_EQ(sim.data()->qpos[push_q], pusher_at);
  EXPECT_EQ(sim.frozen(), std::vector<int>{pusher});
  const int other_q = m->jnt_qposadr[m->body_jntadr[other]];
  const std::vector<double> other_at(sim.data()->qpos + other_q, sim.data()->qpos + other_q + 7);
  sim.FreezeGroups({{rest}, {other}});
  ASSERT_EQ(sim.frozen(), (std::vector<int>{rest, other}));
  for (int i = 0; i < 2000 && sim.frozen().size() == 2; ++i) sim.Step(1);
  EXPECT_EQ(sim.frozen(), std::vector<int>{other});
  EXPECT_EQ(sim.wake_count(), 1);
  sim.Step(200);
  EXPECT_EQ(sim.frozen(), std::vector<int>{other});
  EXPECT_EQ(ContactsOf(m, sim.data(), other), 0);
  EXPECT_GT(ContactsOf(m, sim.data(), rest), 0);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(sim.data()->qpos[other_q + i], other_at[i]) << i;
  sim.Wake();
  sim.Step(1);
  EXPECT_GT(ContactsOf(m, sim.data(), other), 0);
}

// A moving free body that meets a frozen one wakes it as well (the variant keeps that pair).
TEST_F(SimTest, FrozenBodyWakesWhenAFreeBodyLandsOnIt) {
  auto w = World::LoadXmlString(kFreezeXml, "freeze.xml");
  Sim& sim = MakeSim(w);
  const int rest = w->BodyId("rest"), other = w->BodyId("other");
  sim.Step(50);
  sim.Freeze({rest});
  // drop the other box from above the frozen one
  const int adr = w->model()->jnt_qposadr[w->model()->body_jntadr[other]];
  sim.data()->qpos[adr] = 0.0;
  sim.data()->qpos[adr + 2] = 0.4;
  for (int i = 0; i < 500 && !sim.frozen().empty(); ++i) sim.Step(1);
  EXPECT_TRUE(sim.frozen().empty());
  sim.Step(200);
  EXPECT_GT(sim.data()->qpos[adr + 2], 0.25);  // it rests on the box, not inside it
}

bool Meet(const mjModel* m, int g1, int g2) {
  return (m->geom_contype[g1] & m->geom_conaffinity[g2]) ||
         (m->geom_contype[g2] & m->geom_conaffinity[g1]);
}

// Freezing the other arm with the extrusion it holds (two collision classes: robot geoms meet
// the cell but not each other): a moving geom meets exactly the frozen geoms it met before, so
// the moving arm still does not meet the frozen one, and frozen geoms meet neither each other
// nor the static cell. One shared bit for both classes would let the two arms meet.
TEST_F(SimTest, FrozenVariantKeepsEachCollisionClassItsOwnPartners) {
  auto w = World::LoadCell();
  const mjModel* m = w->model();
  std::vector<int> bodies{w->BodyId("extrusion_200")};
  for (int b = 1; b < m->nbody; ++b) {
    if (std::string(mj_id2name(m, mjOBJ_BODY, b)).rfind("RARM_", 0) == 0) bodies.push_back(b);
  }
  std::sort(bodies.begin(), bodies.end());
  const mjModel* v = w->FrozenVariant(bodies);
  std::vector<char> frozen(m->nbody, 0);
  for (int b : bodies) frozen[b] = 1;
  int moving_frozen = 0, frozen_frozen = 0;
  for (int g1 = 0; g1 < m->ngeom; ++g1) {
    for (int g2 = g1 + 1; g2 < m->ngeom; ++g2) {
      const int b1 = m->geom_bodyid[g1], b2 = m->geom_bodyid[g2];
      const bool f1 = frozen[b1], f2 = frozen[b2];
      const bool s1 = m->body_weldid[b1] == 0, s2 = m->body_weldid[b2] == 0;
      if (f1 && f2) {
        frozen_frozen += Meet(m, g1, g2);
        EXPECT_FALSE(Meet(v, g1, g2)) << g1 << " " << g2;
      } else if ((f1 && s2) || (f2 && s1)) {
        EXPECT_FALSE(Meet(v, g1, g2)) << g1 << " " << g2;
      } else {
        moving_frozen += (f1 || f2) && Meet(m, g1, g2);
        EXPECT_EQ(Meet(v, g1, g2), Meet(m, g1, g2)) << g1 << " " << g2;
      }
    }
  }
  EXPECT_GT(moving_frozen, 0);  // the moving arm still meets the frozen extrusion
  EXPECT_GT(frozen_frozen, 0);  // the frozen fingers met the extrusion they hold
}

// Restore wakes frozen bodies, and the variant model for one set is made once.
TEST_F(SimTest, RestoreWakesAndVariantsAreKept) {
  auto w = World::LoadXmlString(kFreezeXml, "freeze.xml");
  Sim& sim = MakeSim(w);
  const State s = sim.Save();
  const int rest = w->BodyId("rest");
  sim.Freeze({rest});
  EXPECT_EQ(w->FrozenVariant({rest}), w->FrozenVariant({rest}));
  EXPECT_NE(w->FrozenVariant({rest}), w->model());
  sim.Restore(s);
  EXPECT_TRUE(sim.frozen().empty());
}

}  // namespace
}  // namespace replanbench::sim
