#include "pbd/sim/sim_robot.h"

#include <chrono>
#include <thread>

#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"
#include "util/test_util.h"

namespace pbd::sim {
namespace {

using ::testing::HasSubstr;

std::unique_ptr<SimRobot> makeRobot(double real_time_factor) {
  SimRobotOptions o;
  o.real_time_factor = real_time_factor;
  std::unique_ptr<SimRobot> robot;
  Status s = SimRobot::create(o, &robot);
  EXPECT_TRUE(s.ok()) << s.message();
  return robot;
}

// A straight joint-space line from the current configuration to `goal` over `duration`.
TwoArmTrajectory lineTo(const SimRobot& robot, const Eigen::VectorXd& right_goal, const Eigen::VectorXd& left_goal,
                        double duration) {
  TwoArmTrajectory t;
  const auto r0 = robot.armJointPositions(Arm::kRight), l0 = robot.armJointPositions(Arm::kLeft);
  const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(r0.data(), 7);
  const Eigen::VectorXd l = Eigen::Map<const Eigen::VectorXd>(l0.data(), 7);
  for (int i = 0; i <= 20; ++i) {
    const double u = i / 20.0;
    t.times.push_back(u * duration);
    t.positions[0].push_back(r + u * (right_goal - r));
    t.positions[1].push_back(l + u * (left_goal - l));
  }
  return t;
}

Eigen::VectorXd joints(const SimRobot& robot, Arm arm) {
  const auto q = robot.armJointPositions(arm);
  return Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
}

bool waitUntilStill(const SimRobot& robot, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (robot.isMoving()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(SimRobot, EndEffectorPoseIsForwardKinematicsOfTheUrdf) {
  auto robot = makeRobot(0.0);
  planning::RobotModel model;
  ASSERT_TRUE(planning::RobotModel::fromUrdfFile(defaultPr2UrdfPath(), &model).ok());
  planning::ChainModel chain;
  ASSERT_TRUE(planning::ChainModel::extract(model, "base_link", "r_wrist_roll_link", &chain).ok());
  ASSERT_EQ(chain.numJoints(), 8);  // torso + 7
  Eigen::VectorXd q(8);
  q << 0.15, joints(*robot, Arm::kRight);
  planning::ChainData data(chain);
  planning::forwardKinematics(chain, data, q);
  EXPECT_POSE_NEAR(data.tip, robot->endEffectorPose(Arm::kRight), 1e-12, 1e-12);
  // The arms start apart, in front of the robot and above its base.
  const Pose r = robot->endEffectorPose(Arm::kRight), l = robot->endEffectorPose(Arm::kLeft);
  EXPECT_LT(r.translation().y(), 0.0);
  EXPECT_GT(l.translation().y(), 0.0);
}

TEST(SimRobot, FollowsATrajectoryToItsEnd) {
  auto robot = makeRobot(0.0);
  Eigen::VectorXd r_goal(7), l_goal(7);
  r_goal << -0.5, 0.2, -1.0, -1.0, 1.0, -0.5, 2.0;
  l_goal << 0.5, 0.2, 1.0, -1.0, -1.0, -0.5, -2.0;
  ASSERT_TRUE(robot->followTrajectory(lineTo(*robot, r_goal, l_goal, 1.0)).ok());
  ASSERT_TRUE(waitUntilStill(*robot, 5.0));
  EXPECT_TRUE(joints(*robot, Arm::kRight).isApprox(r_goal, 1e-12));
  EXPECT_TRUE(joints(*robot, Arm::kLeft).isApprox(l_goal, 1e-12));
  EXPECT_NEAR(robot->simTime(), 1.0, 0.011);
}

TEST(SimRobot, StopHoldsTheArmsWhereTheyAre) {
  auto robot = makeRobot(1.0);
  Eigen::VectorXd r_goal = joints(*robot, Arm::kRight), l_goal = joints(*robot, Arm::kLeft);
  r_goal[0] += 0.6;
  ASSERT_TRUE(robot->followTrajectory(lineTo(*robot, r_goal, l_goal, 0.6)).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  robot->stopMotion();
  EXPECT_FALSE(robot->isMoving());
  const Eigen::VectorXd held = joints(*robot, Arm::kRight);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(joints(*robot, Arm::kRight).isApprox(held, 0.0));
  EXPECT_LT(held[0], r_goal[0] - 0.1);  // stopped on the way
  EXPECT_GT(held[0], r_goal[0] - 0.6);
}

TEST(SimRobot, JointLimitsAreEnforced) {
  auto robot = makeRobot(0.0);
  Eigen::VectorXd r_goal = joints(*robot, Arm::kRight);
  r_goal[3] = 1.0;  // elbow flex upper limit is 0
  ASSERT_TRUE(robot->followTrajectory(lineTo(*robot, r_goal, joints(*robot, Arm::kLeft), 0.5)).ok());
  ASSERT_TRUE(waitUntilStill(*robot, 5.0));
  EXPECT_DOUBLE_EQ(joints(*robot, Arm::kRight)[3], 0.0);
}

TEST(SimRobot, KinestheticMovesNeedAReleasedArm) {
  auto robot = makeRobot(0.0);
  Eigen::VectorXd q = joints(*robot, Arm::kLeft);
  q[1] = 0.1;
  EXPECT_THAT(robot->moveArmByHand(Arm::kLeft, q), IsErrorWith(HasSubstr("release it")));
  ASSERT_TRUE(robot->setArmStiff(Arm::kLeft, false).ok());
  EXPECT_THAT(robot->moveArmByHand(Arm::kLeft, q), IsOk());
  EXPECT_DOUBLE_EQ(joints(*robot, Arm::kLeft)[1], 0.1);
  q[1] = 5.0;
  EXPECT_THAT(robot->moveArmByHand(Arm::kLeft, q), IsErrorWith(HasSubstr("within the joint limits")));
  // A released arm cannot follow a trajectory.
  EXPECT_THAT(robot->followTrajectory(lineTo(*robot, joints(*robot, Arm::kRight), q, 0.5)),
              IsErrorWith(HasSubstr("left arm is released")));
}

TEST(SimRobot, BadTrajectoriesAreRefused) {
  auto robot = makeRobot(0.0);
  TwoArmTrajectory t = lineTo(*robot, joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft), 1.0);
  t.times[3] = t.times[2];
  EXPECT_THAT(robot->followTrajectory(t), IsErrorWith(HasSubstr("strictly increasing")));
  t = lineTo(*robot, joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft), 1.0);
  t.positions[1].pop_back();
  EXPECT_THAT(robot->followTrajectory(t), IsErrorWith(HasSubstr("left arm has 20 positions for 21")));
  EXPECT_FALSE(robot->isMoving());
}

TEST(SimRobot, GrippersTakeTimeToMove) {
  SimRobotOptions o;
  o.real_time_factor = 1.0;
  o.gripper_motion_time = 0.2;
  std::unique_ptr<SimRobot> robot;
  ASSERT_TRUE(SimRobot::create(o, &robot).ok());
  EXPECT_TRUE(robot->gripperIdle(Arm::kRight));
  ASSERT_TRUE(robot->setGripper(Arm::kRight, GripperState::kClosed).ok());
  EXPECT_EQ(robot->gripperState(Arm::kRight), GripperState::kClosed);
  EXPECT_FALSE(robot->gripperIdle(Arm::kRight));
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  EXPECT_TRUE(robot->gripperIdle(Arm::kRight));
}

TEST(SimRobot, BadOptionsAndUrdfAreNamed) {
  SimRobotOptions o;
  o.urdf_path = "/nonexistent/pr2.urdf";
  std::unique_ptr<SimRobot> robot;
  EXPECT_THAT(SimRobot::create(o, &robot), IsErrorWith(HasSubstr("/nonexistent/pr2.urdf")));
  o = SimRobotOptions{};
  o.torso_height = 1.0;
  EXPECT_THAT(SimRobot::create(o, &robot), IsErrorWith(HasSubstr("torso_height")));
}

}  // namespace
}  // namespace pbd::sim
