// pbd/ros/ros_robot.h -- core's Robot over the PR2's standard ROS 1 interfaces.
//
// What it talks to (the names pr2_pbd used on the robot, all settings below):
//   /joint_states (sensor_msgs/JointState)                       -> arm joints, gripper opening
//   /{r,l}_arm_controller/joint_trajectory_action                -> followTrajectory, stopMotion
//        (pr2_controllers_msgs/JointTrajectoryAction; STOP cancels the goals)
//   /{r,l}_gripper_controller/gripper_action                     -> setGripper
//        (pr2_controllers_msgs/Pr2GripperCommandAction)
//   /pr2_controller_manager/switch_controller                    -> setArmStiff
//        (pr2_mechanism_msgs/SwitchController: stiff = {r,l}_arm_controller running,
//         released = {r,l}_arm_controller_loose running, as pr2_pbd's arm_control did)
//   /head_traj_controller/point_head_action                      -> gesture
//        (pr2_controllers_msgs/PointHeadAction)
//   /robotsound (sound_play/SoundRequest, SAY)                   -> RosVoice::say
//
// Every wait is bounded: connect() fails with a message naming what did not answer (no
// master, a missing action server), a goal a controller does not accept within
// answer_timeout is cancelled and reported, and a trajectory not finished by its duration
// plus finish_slack is cancelled and reported (lastError()). A /joint_states topic that
// stops (nothing for joint_state_timeout) cancels a running trajectory (reported the same
// way) and refuses further trajectory and gripper commands until it comes back. The ROS types stay inside
// ros_robot.cpp: this header speaks Eigen and std like the rest of pbd.
//
// Process-wide: roscpp has one node per process, so there is one RosRobot at a time.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pbd/core/robot.h"
#include "pbd/core/status.h"

namespace pbd::planning {
// planning/robot_model.h: the shipped pr2/pr2.urdf, found by pbd::dataDir() (core/data_dir.h).
std::string defaultPr2UrdfPath();
}  // namespace pbd::planning

namespace pbd::ros {

using planning::defaultPr2UrdfPath;

struct RosRobotOptions {
  // Robot description for the arms' forward kinematics (end-effector poses in base_link).
  // Default: defaultPr2UrdfPath().
  std::string urdf_path = defaultPr2UrdfPath();
  // torso_lift_joint position used when /joint_states does not carry it, m. Default 0.15.
  double default_torso_height = 0.15;
  // The ROS master; empty takes $ROS_MASTER_URI (and roscpp's http://localhost:11311 without it).
  // Default empty.
  std::string master_uri;
  // This node's name. Default "pbd".
  std::string node_name = "pbd";
  // How long connect() waits for the master, the first joint state and every action server
  // and service, s. Default 5.
  double connect_timeout = 5.0;
  // How long a controller may take to accept (or finish, for the head and the switch service)
  // a goal before the command fails, s. Default 2.
  double answer_timeout = 2.0;
  // A trajectory still running this long after its last point is cancelled and reported, s.
  // Default 3.
  double finish_slack = 3.0;
  // Joint states older than this are stale (a topic that stopped): commands fail, s. Default 1.
  double joint_state_timeout = 1.0;
  // Delay between sending trajectory goals and their common start stamp, so both arms start
  // together, s. Default 0.1.
  double start_delay = 0.1;

  std::string joint_states_topic = "/joint_states";
  std::string controller_manager = "/pr2_controller_manager";
  std::string head_action = "/head_traj_controller/point_head_action";
  std::string sound_topic = "/robotsound";
  // Gripper command positions, m (PR2 gripper range 0 .. 0.09). Defaults 0.08 open, 0.0 closed.
  double gripper_open_position = 0.08;
  double gripper_closed_position = 0.0;
  // Largest gripper effort, N (pr2_pbd used 30 to hold objects). Default 30.
  double gripper_max_effort = 30.0;
  // A gripper whose /joint_states opening is above this reads as open, m. Default 0.04.
  double gripper_open_threshold = 0.04;

  bool IsValid(std::string* error) const;
};

class RosRobot : public Robot {
 public:
  // Starts the ROS node (once per process) and waits, each up to connect_timeout, for the
  // master, the first /joint_states with all arm joints, both arms' trajectory actions, both
  // grippers' actions, the head action and the controller manager's switch service.
  // Errors name what did not answer and where it was looked for.
  static Status connect(const RosRobotOptions& options, std::unique_ptr<RosRobot>* out);
  ~RosRobot() override;

  // Robot interface. Poses are the wrist roll links in base_link from the last joint state.
  Pose endEffectorPose(Arm arm) const override;
  std::vector<double> armJointPositions(Arm arm) const override;
  bool isArmStiff(Arm arm) const override;
  // Switches {r,l}_arm_controller <-> {r,l}_arm_controller_loose (STRICT); refused while the
  // arm moves, and when the controller manager answers ok=false or not within answer_timeout.
  Status setArmStiff(Arm arm, bool stiff) override;
  GripperState gripperState(Arm arm) const override;
  Status setGripper(Arm arm, GripperState target) override;
  bool gripperIdle(Arm arm) const override;
  // Sends one JointTrajectory goal per arm (same start stamp); OK once both controllers
  // accepted them. Refused with stale joint states, a released arm, a bad trajectory.
  Status followTrajectory(const TwoArmTrajectory& trajectory) override;
  // Cancels both arms' goals (the controllers then hold where they are).
  void stopMotion() override;
  bool isMoving() const override;
  void gesture(GazeGesture gesture) override;

  // Says `sentence` through sound_play (SoundRequest SAY on sound_topic).
  void say(const std::string& sentence);
  // Why the last trajectory, gripper or head goal failed after it was accepted (aborted by
  // the controller, timed out); empty when none did. Cleared by the next command.
  std::string lastError() const;
  // lastError() as the executor reports it: "ROS bridge (master URI): <why>"; empty when none.
  std::string motionError() const override;
  // Seconds since the last /joint_states message.
  double jointStateAge() const;
  // torso_lift_joint from the last joint state (default_torso_height when it carries none), m.
  double torsoHeight() const;

 private:
  struct Impl;
  explicit RosRobot(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The robot's voice through the same node (sound_play); `robot` must outlive it.
class RosVoice : public Voice {
 public:
  explicit RosVoice(RosRobot* robot) : robot_(robot) {}
  void say(const std::string& sentence) override { robot_->say(sentence); }

 private:
  RosRobot* robot_;
};

}  // namespace pbd::ros
