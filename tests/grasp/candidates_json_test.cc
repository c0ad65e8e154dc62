#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "replanbench/common/error.h"
#include "replanbench/grasp/candidates.h"

namespace replanbench::grasp {
namespace {

// A small set by hand: one candidate per stage, the last plannable.
CandidateSet Handmade() {
  CandidateSet set;
  set.arm = "left";
  set.piece = "extrusion_300";
  set.seed = 7;
  set.X_WO = MakePose(Vec3(0.4, 0.1, 0.02), Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())));
  set.X_WT_current = MakePose(Vec3(0.4, 0.12, 0.05), Quat::Identity());
  set.p_I_current = Vec3(0.12, 0.05, 0.0);
  set.q_start = robot::VecX::Constant(6, 0.1);
  set.q_retreat = robot::VecX::Constant(6, -0.2);
  set.funnel.sampled = 4;
  set.funnel.collision_free = 3;
  set.funnel.reachable = 2;
  set.funnel.plannable = 1;
  const Stage stages[] = {Stage::kSampled, Stage::kCollisionFree, Stage::kReachable,
                          Stage::kPlannable};
  for (int id = 0; id < 4; ++id) {
    GraspCandidate c;
    c.id = id;
    c.stage = stages[id];
    c.rejection = id == 3 ? "" : "rejected at stage " + std::to_string(id + 1);
    c.s = 0.01 * id;
    c.face = id % 4;
    c.flip = id % 2;
    c.tilt = -0.05 + 0.03 * id;
    c.X_WT = MakePose(Vec3(0.4, 0.1 + 0.01 * id, 0.05), Quat(Eigen::AngleAxisd(id, Vec3::UnitX())));
    c.X_WT_pre = c.X_WT;
    c.X_WT_pre.translation() += Vec3(0, 0, 0.1);
    c.p_I = Vec3(0.1 + 0.01 * id, 0.05, 0);
    c.q_I = Quat(Eigen::AngleAxisd(0.5 * id, Vec3::UnitY()));
    if (id >= 2) c.q_grasp = c.q_pregrasp = robot::VecX::Constant(6, 0.01 * id);
    c.plan_time = 0.001 * id;
    set.all.push_back(c);
  }
  return set;
}

TEST(CandidatesJsonTest, RoundTripKeepsEveryField) {
  const CandidateSet set = Handmade();
  const auto file = std::filesystem::temp_directory_path() / "rb_candidates_json_test.json";
  SaveCandidateSet(set, file);
  const CandidateSet back = LoadCandidateSet(file);
  std::filesystem::remove(file);
  EXPECT_EQ(back.arm, set.arm);
  EXPECT_EQ(back.piece, set.piece);
  EXPECT_EQ(back.seed, set.seed);
  EXPECT_EQ(back.q_retreat, set.q_retreat);
  EXPECT_EQ(back.funnel.reachable, set.funnel.reachable);
  ASSERT_EQ(back.all.size(), set.all.size());
  for (std::size_t i = 0; i < set.all.size(); ++i) {
    const GraspCandidate &a = set.all[i], &b = back.all[i];
    EXPECT_EQ(b.id, a.id);
    EXPECT_EQ(b.stage, a.stage);
    EXPECT_EQ(b.rejection, a.rejection);
    EXPECT_EQ(b.q_grasp, a.q_grasp);
    EXPECT_NEAR((b.X_WT.translation() - a.X_WT.translation()).norm(), 0, 1e-12);
    EXPECT_NEAR(AngleBetween(Quat(b.X_WT.linear()), Quat(a.X_WT.linear())), 0, 1e-9);
    EXPECT_NEAR(AngleBetween(b.q_I, a.q_I), 0, 1e-9);
  }
  ASSERT_EQ(back.Feasible().size(), 1u);
  EXPECT_EQ(back.Feasible().front()->id, 3);
}

TEST(CandidatesJsonTest, FeasibleOnlyKeepsThePlannable) {
  const CandidateSet back = ParseCandidateSet(CandidateSetToJson(Handmade(), true), "o.json");
  ASSERT_EQ(back.all.size(), 1u);
  EXPECT_EQ(back.all.front().id, 3);
}

TEST(CandidatesJsonTest, StrictLoadingNamesTheFileAndThePath) {
  const CandidateSet set = Handmade();
  // an unknown key is an error naming the file and the path
  std::string text = CandidateSetToJson(set);
  text.insert(text.find("\"arm\""), "\"colour\": \"red\", ");
  try {
    ParseCandidateSet(text, "frozen.json");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("frozen.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find("colour"), std::string::npos) << msg;
  }
  std::string bad = CandidateSetToJson(set);
  bad.replace(bad.find("\"left\""), 6, "\"middle\"");
  EXPECT_THROW(ParseCandidateSet(bad, "frozen.json"), InputError);
  std::string twice = CandidateSetToJson(set);
  twice.replace(twice.find("\"id\": 1"), 7, "\"id\": 0");
  EXPECT_THROW(ParseCandidateSet(twice, "frozen.json"), InputError);
}

}  // namespace
}  // namespace replanbench::grasp
