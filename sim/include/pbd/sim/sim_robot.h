// pbd/sim/sim_robot.h -- a kinematic simulated PR2 behind core's Robot interface.
//
// What it simulates: both 7-DoF arms (joint positions integrated along commanded
// trajectories, clamped to the URDF's position limits), the torso at a fixed height,
// the grippers (open/close taking a set time), arm stiffness, head gestures. What it
// does not: dynamics, contacts, objects (sim_world.h couples a world of objects to it
// through the motion and gripper hooks below). Kinesthetic teaching has no arms to
// push here: a script or the GUI moves a released arm with moveArmByHand(), which the
// session then reads like an arm a person moved.
//
// End-effector frame: {r,l}_wrist_roll_link in base_link, the frame pr2_pbd stored
// its arm states in and the tip of the TRAC-IK benchmark chain.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pbd/core/robot.h"
#include "pbd/core/status.h"

namespace pbd::planning {
class ChainModel;
// planning/robot_model.h: the shipped pr2/pr2.urdf, found by pbd::dataDir() (core/data_dir.h).
std::string defaultPr2UrdfPath();
}  // namespace pbd::planning

namespace pbd::sim {

using planning::defaultPr2UrdfPath;

struct SimRobotOptions {
  // The robot description. Default: defaultPr2UrdfPath().
  std::string urdf_path = defaultPr2UrdfPath();
  // torso_lift_joint position, m (URDF range [0, 0.33]). Default 0.15.
  double torso_height = 0.15;
  // Start configurations (7 joints each, URDF order shoulder pan .. wrist roll).
  // Defaults: both arms raised to the sides, elbows bent, clear of a table in front.
  Eigen::VectorXd right_start = (Eigen::VectorXd(7) << -1.0, 0.4, -1.2, -1.6, 0.0, -0.8, 0.0).finished();
  Eigen::VectorXd left_start = (Eigen::VectorXd(7) << 1.0, 0.4, 1.2, -1.6, 0.0, -0.8, 0.0).finished();
  // Simulated seconds per wall-clock second; 0 runs as fast as possible. Default 1.
  double real_time_factor = 1.0;
  // Integration step of the trajectory follower, simulated seconds. Default 0.01 s.
  double control_period = 0.01;
  // Time a gripper takes to open or close, simulated seconds. Default 0.5 s.
  double gripper_motion_time = 0.5;

  bool IsValid(std::string* error) const;
};

class SimRobot : public Robot {
 public:
  // Loads the URDF and builds both arm chains (torso_lift_link -> *_wrist_roll_link).
  static Status create(const SimRobotOptions& options, std::unique_ptr<SimRobot>* out);
  ~SimRobot() override;

  // Robot interface.
  Pose endEffectorPose(Arm arm) const override;
  std::vector<double> armJointPositions(Arm arm) const override;
  bool isArmStiff(Arm arm) const override;
  Status setArmStiff(Arm arm, bool stiff) override;
  GripperState gripperState(Arm arm) const override;
  Status setGripper(Arm arm, GripperState target) override;
  bool gripperIdle(Arm arm) const override;
  Status followTrajectory(const TwoArmTrajectory& trajectory) override;
  void stopMotion() override;
  bool isMoving() const override;
  void gesture(GazeGesture gesture) override;

  // Moves a released arm as a person would (instantly). Refused when the arm is
  // stiff, moving, or q is not within the joint limits.
  Status moveArmByHand(Arm arm, const Eigen::VectorXd& q);

  // Hooks for the world simulation (sim/sim_world.h). Both are called with the robot's
  // lock held, so they must not call back into this SimRobot; they get what they need
  // as arguments. One listener of each kind (a new one replaces the old; empty = none).
  // Motion: after every change of the arm joints (each integration step of a
  // trajectory, each moveArmByHand), with both arms' joints (arm 0 = right).
  using MotionListener = std::function<void(const std::array<Eigen::VectorXd, 2>& q)>;
  void setMotionListener(MotionListener listener);
  // Gripper: when a gripper command changes the target state (not on a repeat), with
  // the arm, the new state and both arms' joints. The grasp is decided at the command.
  using GripperListener = std::function<void(Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q)>;
  void setGripperListener(GripperListener listener);

  const planning::ChainModel& armChain(Arm arm) const;
  // T_base_torso: the arm chains' base (torso_lift_link) in base_link.
  Pose torsoPose() const;
  // Simulated time since creation, s (advances while trajectories run).
  double simTime() const;
  // Every gesture so far, in order.
  std::vector<GazeGesture> gestures() const;
  const SimRobotOptions& options() const;

 private:
  struct Impl;
  explicit SimRobot(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::sim
