#include "replanbench/robot/arm.h"

#include <gtest/gtest.h>

#include <memory>

#include "../robot/tiny_arm_mjcf.h"

namespace replanbench::robot {
namespace {

testing::MjModelPtr LoadTiny() {
  std::string error;
  auto m = testing::LoadMjcfString(testing::kTinyArmsMjcf, &error);
  EXPECT_NE(m, nullptr) << error;
  return m;
}

class ArmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = LoadTiny();
    ASSERT_NE(model_, nullptr);
    arm_ = std::make_unique<ArmModel>(
        ArmModel::Create(model_.get(), NextageArmSpec(Arm::kLeft), "tiny.xml"));
  }
  VecX RandomQ(Rng& rng) const {
    VecX q(arm_->dof());
    for (int i = 0; i < arm_->dof(); ++i) q[i] = rng.Uniform(arm_->lower()[i], arm_->upper()[i]);
    return q;
  }
  testing::MjModelPtr model_;
  std::unique_ptr<ArmModel> arm_;
};

TEST_F(ArmTest, ResolvesNamesAndLimits) {
  EXPECT_EQ(arm_->dof(), 6);
  EXPECT_NEAR(arm_->lower()[2], -2.75, 1e-12);
  EXPECT_EQ(arm_->gripper_bodies().size(), 1u);
  EXPECT_EQ(arm_->subtree_bodies().size(), 7u);
}

TEST_F(ArmTest, UnknownNamesAreInputErrors) {
  ArmSpec spec = NextageArmSpec(Arm::kLeft);
  spec.joints[3] = "NO_SUCH_JOINT";
  try {
    ArmModel::Create(model_.get(), spec, "tiny.xml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("NO_SUCH_JOINT"), std::string::npos) << e.what();
  }
  spec = NextageArmSpec(Arm::kLeft);
  spec.tcp_site = "nowhere";
  EXPECT_THROW(ArmModel::Create(model_.get(), spec, "tiny.xml"), InputError);
}

TEST_F(ArmTest, FkMatchesMujocoSites) {
  Kinematics kin(model_.get(), *arm_);
  Rng rng(1);
  MjDataPtr d(mj_makeData(model_.get()));
  for (int k = 0; k < 20; ++k) {
    const VecX q = RandomQ(rng);
    arm_->Set(q, d->qpos);
    mj_forward(model_.get(), d.get());
    const Pose X = kin.Fk(q);
    const int s = arm_->tcp_site();
    EXPECT_NEAR((X.translation() - Vec3(d->site_xpos + 3 * s)).norm(), 0.0, 1e-12);
  }
}

TEST_F(ArmTest, JacobianMatchesFiniteDifferences) {
  Kinematics kin(model_.get(), *arm_);
  Rng rng(2);
  for (int k = 0; k < 10; ++k) {
    const VecX q = RandomQ(rng);
    const Jacobian6 J = kin.TcpJacobian(q);
    const Pose X0 = kin.Fk(q);
    const double h = 1e-6;
    for (int i = 0; i < arm_->dof(); ++i) {
      VecX q1 = q;
      q1[i] += h;
      const Pose X1 = kin.Fk(q1);
      const Vec3 v = (X1.translation() - X0.translation()) / h;
      const Eigen::AngleAxisd aa(X1.linear() * X0.linear().transpose());
      const Vec3 w = aa.angle() * aa.axis() / h;
      EXPECT_NEAR((J.col(i).head<3>() - v).norm(), 0.0, 1e-4);
      EXPECT_NEAR((J.col(i).tail<3>() - w).norm(), 0.0, 1e-4);
    }
  }
}

TEST_F(ArmTest, IkSolutionsAreCheckedByFk) {
  Kinematics kin(model_.get(), *arm_);
  Rng rng(3);
  int solved = 0;
  for (int k = 0; k < 20; ++k) {
    const VecX q_true = RandomQ(rng);
    const Pose target = kin.Fk(q_true);
    VecX seed = arm_->Clamp(q_true + VecX::Constant(6, 0.3));
    auto sol = SolveIk(kin, target, seed, rng);
    if (!sol) continue;
    ++solved;
    EXPECT_TRUE(arm_->WithinLimits(sol->q));
    const Pose X = kin.Fk(sol->q);
    EXPECT_LE(PositionError(X, target), 2e-3);
    EXPECT_LE(RotationError(X, target), 2.0 * M_PI / 180.0);
  }
  EXPECT_GE(solved, 18);
}

TEST_F(ArmTest, UnreachableTargetHasNoSolution) {
  Kinematics kin(model_.get(), *arm_);
  Rng rng(4);
  Pose far = Pose::Identity();
  far.translation() = Vec3(2.0, 0.0, 0.0);
  IkOptions opt;
  opt.num_seeds = 3;
  auto sol = SolveIk(kin, far, VecX::Zero(6), rng, opt);
  ASSERT_FALSE(sol.has_value());
  EXPECT_EQ(sol.error().code, ErrorCode::kNoSolution);
}

}  // namespace
}  // namespace replanbench::robot
