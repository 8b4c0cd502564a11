// FK and the geometric Jacobian, against finite differences.
#include "pbd/planning/kinematics.h"

#include <random>

#include "util/test_util.h"

namespace pbd::planning {
namespace {

struct Pr2Arm {
  Pr2Arm(const std::string& base, const std::string& tip) {
    EXPECT_THAT(RobotModel::fromUrdfFile(PBD_SOURCE_DIR "/robots/pr2/pr2.urdf", &robot), IsOk());
    EXPECT_THAT(ChainModel::extract(robot, base, tip, &chain), IsOk());
  }
  RobotModel robot;
  ChainModel chain;
};

Eigen::VectorXd randomWithinLimits(const ChainModel& c, std::mt19937& rng) {
  Eigen::VectorXd q(c.numJoints());
  for (int i = 0; i < c.numJoints(); ++i) {
    double lo = c.lowerLimits()[i], hi = c.upperLimits()[i];
    if (c.isContinuous(i)) lo = -M_PI, hi = M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// Rotation vector of R (small angles here).
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

void checkJacobian(const ChainModel& chain) {
  ChainData data(chain), plus(chain), minus(chain);
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q = randomWithinLimits(chain, rng);
    computeJacobian(chain, data, q);
    for (int i = 0; i < chain.numJoints(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      forwardKinematics(chain, plus, qp);
      forwardKinematics(chain, minus, qm);
      Eigen::Vector3d v = (plus.tip.translation() - minus.tip.translation()) / (2 * h);
      Eigen::Vector3d w = rotationVector(plus.tip.linear() * minus.tip.linear().transpose()) / (2 * h);
      EXPECT_LT((v - data.jacobian.block<3, 1>(0, i)).norm(), 1e-7) << "joint " << i;
      EXPECT_LT((w - data.jacobian.block<3, 1>(3, i)).norm(), 1e-7) << "joint " << i;
    }
  }
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferencesArm) {
  Pr2Arm arm("torso_lift_link", "r_gripper_tool_frame");
  ASSERT_EQ(arm.chain.numJoints(), 7);
  checkJacobian(arm.chain);
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferencesWithPrismaticTorso) {
  Pr2Arm arm("base_footprint", "l_gripper_tool_frame");
  ASSERT_EQ(arm.chain.numJoints(), 8);
  checkJacobian(arm.chain);
}

TEST(KinematicsTest, PointJacobianMatchesFiniteDifferences) {
  Pr2Arm arm("torso_lift_link", "r_wrist_roll_link");
  ChainData data(arm.chain), moved(arm.chain);
  std::mt19937 rng(11);
  Eigen::VectorXd q = randomWithinLimits(arm.chain, rng);
  forwardKinematics(arm.chain, data, q);
  const int frame = 3;  // elbow
  const Eigen::Vector3d local(0.1, 0.02, -0.03);
  const Eigen::Vector3d p = data.frames[frame] * local;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, arm.chain.numJoints());
  pointJacobian(arm.chain, data, frame, p, J);
  for (int i = 0; i < arm.chain.numJoints(); ++i) {
    Eigen::VectorXd qp = q;
    qp[i] += 1e-6;
    forwardKinematics(arm.chain, moved, qp);
    Eigen::Vector3d fd = (moved.frames[frame] * local - p) / 1e-6;
    EXPECT_LT((fd - J.col(i)).norm(), 1e-5) << i;
  }
}

TEST(KinematicsTest, ZeroConfigurationOfTheArm) {
  // At q = 0 the PR2 arm points straight forward: wrist 0.1 + 0.4 + 0.321 m in front of the
  // shoulder, which is 0.188 m to the right of the torso (official joint origins).
  Pr2Arm arm("torso_lift_link", "r_wrist_roll_link");
  ChainData data(arm.chain);
  forwardKinematics(arm.chain, data, Eigen::VectorXd::Zero(7));
  EXPECT_POSE_NEAR(makePose(0.821, -0.188, 0.0), data.tip, 1e-12, 1e-12);
}

}  // namespace
}  // namespace pbd::planning
