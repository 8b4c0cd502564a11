#include "pbd/core/se3.h"

#include <random>

#include "util/test_util.h"

namespace pbd {
namespace {

Pose randomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  return poseFromPositionQuaternion(Eigen::Vector3d(u(rng), u(rng), u(rng)), q);
}

TEST(Se3, PositionQuaternionRoundTrip) {
  std::mt19937 rng(7);
  for (int i = 0; i < 1000; ++i) {
    const Pose p = randomPose(rng);
    const PositionQuaternion pq = toPositionQuaternion(p);
    EXPECT_GE(pq.orientation.w(), 0.0);
    EXPECT_NEAR(pq.orientation.norm(), 1.0, 1e-12);
    EXPECT_POSE_NEAR(p, poseFromPositionQuaternion(pq.position, pq.orientation), 1e-12, 1e-9);
  }
}

TEST(Se3, PoseFromQuaternionNormalizes) {
  const Pose p = poseFromPositionQuaternion(Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(2, 0, 0, 0));
  EXPECT_TRUE(isRigidTransform(p));
  EXPECT_POSE_NEAR(makePose(1, 2, 3), p);
}

TEST(Se3, MakePoseFollowsRpyConvention) {
  // yaw of 90 deg maps x onto y.
  const Pose p = makePose(0, 0, 0, 0, 0, M_PI / 2);
  EXPECT_TRUE((p.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  // roll then pitch then yaw (extrinsic x, y, z) == Rz * Ry * Rx.
  const Pose q = makePose(0, 0, 0, 0.3, -0.2, 1.1);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_TRUE(q.linear().isApprox(expected, 1e-12));
}

TEST(Se3, PoseDistanceSeparatesTranslationAndRotation) {
  const Pose a = makePose(0, 0, 0);
  const Pose b = makePose(0.3, 0.4, 0, 0, 0, 0.5);
  const PoseDistance d = poseDistance(a, b);
  EXPECT_NEAR(d.translation, 0.5, 1e-12);
  EXPECT_NEAR(d.rotation, 0.5, 1e-12);
  // Near pi the angle is still exact.
  EXPECT_NEAR(poseDistance(a, makePose(0, 0, 0, M_PI - 1e-7, 0, 0)).rotation, M_PI - 1e-7, 1e-9);
  EXPECT_NEAR(poseDistance(a, makePose(0, 0, 0, 0, 0, -0.2)).rotation, 0.2, 1e-12);
}

TEST(Se3, RigidTransformCheckNamesTheProblem) {
  std::string why;
  Pose scaled = makePose(0, 0, 0);
  scaled.linear() *= 2.0;
  EXPECT_FALSE(isRigidTransform(scaled, 1e-6, &why));
  EXPECT_THAT(why, ::testing::HasSubstr("orthonormal"));
  Pose reflected = makePose(0, 0, 0);
  reflected.linear()(2, 2) = -1.0;
  EXPECT_FALSE(isRigidTransform(reflected, 1e-6, &why));
  EXPECT_THAT(why, ::testing::HasSubstr("reflection"));
  Pose nan = makePose(0, 0, 0);
  nan.translation().x() = std::nan("");
  EXPECT_FALSE(isRigidTransform(nan, 1e-6, &why));
  EXPECT_THAT(why, ::testing::HasSubstr("NaN"));
  EXPECT_FALSE(isFinite(nan));
}

TEST(Se3, QuaternionValidity) {
  EXPECT_TRUE(isValidQuaternion(Eigen::Quaterniond(1, 0, 0, 0)));
  EXPECT_FALSE(isValidQuaternion(Eigen::Quaterniond(0, 0, 0, 0)));
  EXPECT_FALSE(isValidQuaternion(Eigen::Quaterniond(1.1, 0, 0, 0)));
  EXPECT_FALSE(isValidQuaternion(Eigen::Quaterniond(std::nan(""), 0, 0, 0)));
}

TEST(Se3, FormatPoseAtGimbalLockPutsTheTurnInYaw) {
  // A gripper pointing straight down, turned 30 deg about the vertical.
  EXPECT_EQ(formatPose(makePose(0, 0, 0, 0, M_PI / 2, M_PI / 6)), "xyz=(0.000, 0.000, 0.000) rpy=(0.0, 90.0, 30.0) deg");
}

TEST(Se3, FormatPoseIsReadable) {
  EXPECT_EQ(formatPose(makePose(0.5, -0.1, 0.8, 0.2, -0.3, -M_PI / 2)),
            "xyz=(0.500, -0.100, 0.800) rpy=(11.5, -17.2, -90.0) deg");
  EXPECT_EQ(formatPose(makePose(0, 0, 0, 0, 0, M_PI / 2)), "xyz=(0.000, 0.000, 0.000) rpy=(0.0, 0.0, 90.0) deg");
}

}  // namespace
}  // namespace pbd
