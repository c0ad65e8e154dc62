#include "replanbench/sim/data_pool.h"

#include <gtest/gtest.h>

#include <cstring>

#include "sim_test_util.h"

namespace replanbench::sim {
namespace {

using testing::Cell;

constexpr const char* kTwoBoxesXml = R"(
  <mujoco><worldbody>
    <body pos="0 0 0.5"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
    <body pos="0 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody></mujoco>)";

// The pool hands a given-back data to the next model of the same sizes, reset like a new one,
// and never to a model of other sizes.
TEST(DataPoolTest, ReusesResetDataOfTheSameSizesOnly) {
  auto w = World::LoadXmlString(kTwoBoxesXml, "two_boxes.xml");
  const mjModel* m = w->model();
  mjData* d = MakeData(m);
  ASSERT_NE(d, nullptr);
  d->qpos[0] = 42;
  d->time = 3;
  ReleaseData(d);
  mjData* again = MakeData(m);
  EXPECT_EQ(again, d);  // the one given back
  EXPECT_EQ(again->qpos[0], m->qpos0[0]);
  EXPECT_EQ(again->time, 0);
  mjData* fresh = mj_makeData(m);
  EXPECT_EQ(std::memcmp(again->qpos, fresh->qpos, sizeof(mjtNum) * m->nq), 0);
  mj_deleteData(fresh);
  ReleaseData(again);
  auto cell = Cell();
  mjData* other = MakeData(cell->model());  // other sizes: not this model's data
  EXPECT_NE(other, d);
  ReleaseData(other);
}

// A data given back after a MuJoCo error is discarded: the next one for the model is made
// afresh (reset, whatever the discarded one held).
TEST(DataPoolTest, ADiscardedDataIsNotHandedOutAgain) {
  auto w = World::LoadXmlString(kTwoBoxesXml, "two_boxes.xml");
  const mjModel* m = w->model();
  mjData* a = MakeData(m);
  a->time = 7;
  a->qvel[0] = 1.5;
  DiscardData(a);
  mjData* b = MakeData(m);
  EXPECT_EQ(b->time, 0);
  EXPECT_EQ(b->qvel[0], 0);
  ReleaseData(b);
}

}  // namespace
}  // namespace replanbench::sim
