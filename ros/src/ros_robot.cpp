#include "pbd/ros/ros_robot.h"

#include <actionlib/client/simple_action_client.h>
#include <pr2_controllers_msgs/JointTrajectoryAction.h>
#include <pr2_controllers_msgs/PointHeadAction.h>
#include <pr2_controllers_msgs/Pr2GripperCommandAction.h>
#include <pr2_mechanism_msgs/SwitchController.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sound_play/SoundRequest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "pbd/core/option_check.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"

namespace pbd::ros {
namespace {

using Clock = std::chrono::steady_clock;
using TrajectoryClient = actionlib::SimpleActionClient<pr2_controllers_msgs::JointTrajectoryAction>;
using GripperClient = actionlib::SimpleActionClient<pr2_controllers_msgs::Pr2GripperCommandAction>;
using HeadClient = actionlib::SimpleActionClient<pr2_controllers_msgs::PointHeadAction>;
using GoalState = actionlib::SimpleClientGoalState;

std::size_t idx(Arm arm) { return static_cast<std::size_t>(arm); }
const char* armName(Arm arm) { return arm == Arm::kRight ? "right" : "left"; }
std::string prefix(Arm arm) { return arm == Arm::kRight ? "r" : "l"; }

std::string seconds(double s) {
  std::ostringstream out;
  out.precision(2);
  out << std::fixed << s << " s";
  return out.str();
}

bool isDone(const GoalState& state) {
  return state.isDone();
}

// Polls `done` every 10 ms for at most `timeout` seconds.
template <typename F>
bool waitFor(double timeout, F done) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout);
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

}  // namespace

bool RosRobotOptions::IsValid(std::string* error) const {
  if (urdf_path.empty()) return optionInvalid(error, "urdf_path is empty");
  if (node_name.empty()) return optionInvalid(error, "node_name is empty");
  if (!(default_torso_height >= 0.0 && default_torso_height <= 0.33))
    return optionInvalid(error, "default_torso_height must be within [0, 0.33] m");
  for (auto [name, v] : {std::pair<const char*, double>{"connect_timeout", connect_timeout},
                         {"answer_timeout", answer_timeout},
                         {"finish_slack", finish_slack},
                         {"joint_state_timeout", joint_state_timeout}})
    if (!(v > 0.0 && std::isfinite(v))) return optionInvalid(error, std::string(name) + " must be > 0 s");
  if (!(start_delay >= 0.0 && std::isfinite(start_delay))) return optionInvalid(error, "start_delay must be >= 0 s");
  if (joint_states_topic.empty() || controller_manager.empty() || head_action.empty() || sound_topic.empty())
    return optionInvalid(error, "topic, action and service names must not be empty");
  if (!(gripper_open_position > gripper_closed_position))
    return optionInvalid(error, "gripper_open_position must exceed gripper_closed_position");
  if (!(gripper_open_threshold > gripper_closed_position && gripper_open_threshold < gripper_open_position))
    return optionInvalid(error, "gripper_open_threshold must lie between the closed and the open position");
  return true;
}

struct RosRobot::Impl {
  RosRobotOptions options;
  planning::RobotModel model;
  std::array<planning::ChainModel, 2> chains;
  planning::ChainModel torso_chain;

  std::unique_ptr<::ros::NodeHandle> nh;
  std::unique_ptr<::ros::AsyncSpinner> spinner;
  ::ros::Subscriber joint_sub;
  ::ros::Publisher sound_pub;
  ::ros::ServiceClient switch_client;
  std::array<std::unique_ptr<TrajectoryClient>, 2> arm_clients;
  std::array<std::unique_ptr<GripperClient>, 2> gripper_clients;
  std::unique_ptr<HeadClient> head_client;

  mutable std::mutex mutex;
  // Latest joint state.
  std::array<Eigen::VectorXd, 2> q;
  std::array<bool, 2> have_arm{false, false};
  double torso_height = 0.15;
  std::array<double, 2> gripper_opening{-1.0, -1.0};
  Clock::time_point last_joint_state{};
  bool have_joint_state = false;

  // Commands.
  std::array<bool, 2> stiff{true, true};
  std::array<bool, 2> gripper_commanded{false, false};
  std::array<GripperState, 2> gripper_target{GripperState::kOpen, GripperState::kOpen};
  std::array<Clock::time_point, 2> gripper_deadline{};
  mutable std::array<bool, 2> gripper_busy{false, false};
  mutable bool moving = false;
  mutable Clock::time_point motion_deadline{};
  mutable std::string last_error;

  // Head gestures run one after the other on their own thread (gesture() returns at once).
  std::thread gesture_worker;
  std::condition_variable gesture_wake;
  std::deque<GazeGesture> gestures;
  bool shutdown = false;

  void onJointState(const sensor_msgs::JointState::ConstPtr& msg);
  bool jointStateFresh() const {
    return have_joint_state &&
           std::chrono::duration<double>(Clock::now() - last_joint_state).count() <= options.joint_state_timeout;
  }
  std::string armAction(Arm arm) const { return "/" + prefix(arm) + "_arm_controller/joint_trajectory_action"; }
  std::string gripperAction(Arm arm) const { return "/" + prefix(arm) + "_gripper_controller/gripper_action"; }
  std::string switchService() const { return options.controller_manager + "/switch_controller"; }
  Pose torsoPose(double height) const;
  void runGestures();
  void pointHead(double x, double y, double z, double duration);
};

void RosRobot::Impl::onJointState(const sensor_msgs::JointState::ConstPtr& msg) {
  if (msg->position.size() != msg->name.size()) return;  // malformed: ignored, stays stale
  std::map<std::string, double> by_name;
  for (std::size_t i = 0; i < msg->name.size(); ++i) by_name[msg->name[i]] = msg->position[i];
  std::lock_guard<std::mutex> lock(mutex);
  for (Arm arm : kArms) {
    const auto& names = chains[idx(arm)].jointNames();
    Eigen::VectorXd arm_q(static_cast<Eigen::Index>(names.size()));
    bool all = true;
    for (std::size_t j = 0; j < names.size() && all; ++j) {
      auto it = by_name.find(names[j]);
      if (it == by_name.end()) all = false;
      else arm_q[static_cast<Eigen::Index>(j)] = it->second;
    }
    if (all) {
      q[idx(arm)] = arm_q;
      have_arm[idx(arm)] = true;
    }
    // r_gripper_joint is the PR2's gap joint: its position is the finger opening in m.
    if (auto it = by_name.find(prefix(arm) + "_gripper_joint"); it != by_name.end()) gripper_opening[idx(arm)] = it->second;
  }
  if (auto it = by_name.find("torso_lift_joint"); it != by_name.end()) torso_height = it->second;
  if (have_arm[0] && have_arm[1]) {
    last_joint_state = Clock::now();
    have_joint_state = true;
  }
}

Pose RosRobot::Impl::torsoPose(double height) const {
  planning::ChainData data(torso_chain);
  Eigen::VectorXd tq = Eigen::VectorXd::Constant(torso_chain.numJoints(), height);
  planning::forwardKinematics(torso_chain, data, tq);
  return data.tip;
}

void RosRobot::Impl::pointHead(double x, double y, double z, double duration) {
  pr2_controllers_msgs::PointHeadGoal goal;
  goal.target.header.frame_id = "base_link";
  goal.target.point.x = x;
  goal.target.point.y = y;
  goal.target.point.z = z;
  // The Kinect's optical axis (+z of the optical frame) points at the target, as pr2_pbd did.
  goal.pointing_frame = "head_mount_kinect_rgb_optical_frame";
  goal.pointing_axis.z = 1.0;
  goal.min_duration = ::ros::Duration(duration);
  goal.max_velocity = 1.0;
  head_client->sendGoal(goal);
  if (!head_client->waitForResult(::ros::Duration(duration + options.answer_timeout))) {
    head_client->cancelGoal();
    std::lock_guard<std::mutex> lock(mutex);
    last_error = "the head (" + options.head_action + ") did not finish a gesture within " +
                 seconds(duration + options.answer_timeout);
  }
}

void RosRobot::Impl::runGestures() {
  for (;;) {
    GazeGesture g;
    {
      std::unique_lock<std::mutex> lock(mutex);
      gesture_wake.wait(lock, [this] { return shutdown || !gestures.empty(); });
      if (shutdown) return;
      g = gestures.front();
      gestures.pop_front();
    }
    // Targets in base_link, m: "forward" is 1 m ahead at about the head's height; the table
    // is the height of the tabletop scenes (0.7 m) 0.7 m ahead (paper Sec. III-B gestures).
    switch (g) {
      case GazeGesture::kNone: break;
      case GazeGesture::kNod:
        pointHead(1.0, 0.0, 0.7, 0.3);
        pointHead(1.0, 0.0, 1.2, 0.3);
        break;
      case GazeGesture::kShake:
        pointHead(1.0, 0.4, 1.1, 0.3);
        pointHead(1.0, -0.4, 1.1, 0.3);
        pointHead(1.0, 0.0, 1.1, 0.3);
        break;
      case GazeGesture::kGlanceRightHand:
      case GazeGesture::kGlanceLeftHand: {
        Arm arm = g == GazeGesture::kGlanceRightHand ? Arm::kRight : Arm::kLeft;
        Eigen::VectorXd arm_q;
        double height;
        {
          std::lock_guard<std::mutex> lock(mutex);
          arm_q = q[idx(arm)];
          height = torso_height;
        }
        planning::ChainData data(chains[idx(arm)]);
        planning::forwardKinematics(chains[idx(arm)], data, arm_q);
        Eigen::Vector3d p = (torsoPose(height) * data.tip).translation();
        pointHead(p.x(), p.y(), p.z(), 0.5);
        break;
      }
      case GazeGesture::kLookAtTable: pointHead(0.7, 0.0, 0.7, 0.5); break;
      case GazeGesture::kLookForward: pointHead(1.0, 0.0, 1.2, 0.5); break;
    }
  }
}

RosRobot::RosRobot(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Status RosRobot::connect(const RosRobotOptions& options, std::unique_ptr<RosRobot>* out) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error("ROS robot options: " + error);
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->torso_height = options.default_torso_height;
  if (Status s = planning::RobotModel::fromUrdfFile(options.urdf_path, &impl->model); !s) return s;
  for (Arm arm : kArms)
    if (Status s = planning::ChainModel::extract(impl->model, "torso_lift_link", prefix(arm) + "_wrist_roll_link",
                                                 &impl->chains[idx(arm)]);
        !s)
      return s;
  if (Status s = planning::ChainModel::extract(impl->model, "base_link", "torso_lift_link", &impl->torso_chain); !s)
    return s;

  // roscpp keeps one node per process: the first connect() names it and fixes its master.
  if (!::ros::isInitialized()) {
    std::map<std::string, std::string> remappings;
    if (!options.master_uri.empty()) remappings["__master"] = options.master_uri;
    ::ros::init(remappings, options.node_name, ::ros::init_options::NoSigintHandler);
  } else if (!options.master_uri.empty() && ::ros::master::getURI() != options.master_uri) {
    return Status::Error("this process already talks to the ROS master at " + ::ros::master::getURI() +
                         "; it cannot switch to " + options.master_uri);
  }
  // Master calls retry for ever by default; a master that goes away must not hang pbd.
  ::ros::master::setRetryTimeout(::ros::WallDuration(options.connect_timeout));
  const std::string master = ::ros::master::getURI();
  if (!waitFor(options.connect_timeout, [] { return ::ros::master::check(); }))
    return Status::Error("no ROS master at " + master + " (ROS_MASTER_URI) within " + seconds(options.connect_timeout) +
                         ": is roscore running?");

  impl->nh = std::make_unique<::ros::NodeHandle>();
  impl->spinner = std::make_unique<::ros::AsyncSpinner>(2);
  impl->spinner->start();
  Impl* raw = impl.get();
  impl->joint_sub = impl->nh->subscribe<sensor_msgs::JointState>(
      options.joint_states_topic, 10, [raw](const sensor_msgs::JointState::ConstPtr& m) { raw->onJointState(m); });
  impl->sound_pub = impl->nh->advertise<sound_play::SoundRequest>(options.sound_topic, 10);
  impl->switch_client = impl->nh->serviceClient<pr2_mechanism_msgs::SwitchController>(impl->switchService());
  for (Arm arm : kArms) {
    impl->arm_clients[idx(arm)] = std::make_unique<TrajectoryClient>(*impl->nh, impl->armAction(arm), false);
    impl->gripper_clients[idx(arm)] = std::make_unique<GripperClient>(*impl->nh, impl->gripperAction(arm), false);
  }
  impl->head_client = std::make_unique<HeadClient>(*impl->nh, options.head_action, false);

  if (!waitFor(options.connect_timeout, [raw] {
        std::lock_guard<std::mutex> lock(raw->mutex);
        return raw->have_joint_state;
      }))
    return Status::Error("no " + options.joint_states_topic + " message with all 14 arm joints within " +
                         seconds(options.connect_timeout) + " (master " + master + ")");
  const ::ros::Duration wait(options.connect_timeout);
  for (Arm arm : kArms) {
    if (!impl->arm_clients[idx(arm)]->waitForServer(wait))
      return Status::Error("the " + std::string(armName(arm)) + " arm's trajectory action " + impl->armAction(arm) +
                           " did not appear within " + seconds(options.connect_timeout));
    if (!impl->gripper_clients[idx(arm)]->waitForServer(wait))
      return Status::Error("the " + std::string(armName(arm)) + " gripper's action " + impl->gripperAction(arm) +
                           " did not appear within " + seconds(options.connect_timeout));
  }
  if (!impl->head_client->waitForServer(wait))
    return Status::Error("the head action " + options.head_action + " did not appear within " +
                         seconds(options.connect_timeout));
  if (!::ros::service::waitForService(impl->switchService(), ::ros::Duration(options.connect_timeout)))
    return Status::Error("the controller manager's service " + impl->switchService() + " did not appear within " +
                         seconds(options.connect_timeout));
  impl->gesture_worker = std::thread([raw] { raw->runGestures(); });
  out->reset(new RosRobot(std::move(impl)));
  return Status::Ok();
}

RosRobot::~RosRobot() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->shutdown = true;
  }
  impl_->gesture_wake.notify_all();
  if (impl_->gesture_worker.joinable()) impl_->gesture_worker.join();
  if (impl_->spinner) impl_->spinner->stop();
}

Pose RosRobot::endEffectorPose(Arm arm) const {
  Eigen::VectorXd arm_q;
  double height;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    arm_q = impl_->q[idx(arm)];
    height = impl_->torso_height;
  }
  planning::ChainData data(impl_->chains[idx(arm)]);
  planning::forwardKinematics(impl_->chains[idx(arm)], data, arm_q);
  return impl_->torsoPose(height) * data.tip;
}

std::vector<double> RosRobot::armJointPositions(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Eigen::VectorXd& v = impl_->q[idx(arm)];
  return std::vector<double>(v.data(), v.data() + v.size());
}

bool RosRobot::isArmStiff(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stiff[idx(arm)];
}

Status RosRobot::setArmStiff(Arm arm, bool stiff) {
  if (!stiff && isMoving())
    return Status::Error(std::string("the ") + armName(arm) + " arm is moving; stop the motion before releasing it");
  if (isArmStiff(arm) == stiff) return Status::Ok();
  const std::string stiff_name = prefix(arm) + "_arm_controller";
  const std::string loose_name = prefix(arm) + "_arm_controller_loose";
  // The call itself has no timeout in roscpp: it runs on its own thread and is abandoned
  // (left to finish or fail on its own) when the controller manager does not answer in time.
  struct Call {
    pr2_mechanism_msgs::SwitchController srv;
    std::atomic<bool> done{false};
    std::atomic<bool> ok{false};
  };
  auto call = std::make_shared<Call>();
  call->srv.request.start_controllers = {stiff ? stiff_name : loose_name};
  call->srv.request.stop_controllers = {stiff ? loose_name : stiff_name};
  call->srv.request.strictness = pr2_mechanism_msgs::SwitchController::Request::STRICT;
  ::ros::ServiceClient client = impl_->switch_client;
  std::thread([call, client]() mutable {
    call->ok = client.call(call->srv);
    call->done = true;
  }).detach();
  const std::string service = impl_->switchService();
  if (!waitFor(impl_->options.answer_timeout, [&] { return call->done.load(); }))
    return Status::Error("the controller manager (" + service + ") did not answer within " +
                         seconds(impl_->options.answer_timeout) + " switching the " + armName(arm) + " arm to " +
                         (stiff ? stiff_name : loose_name));
  if (!call->ok) return Status::Error("calling " + service + " failed (is the controller manager running?)");
  if (!call->srv.response.ok)
    return Status::Error(service + " refused to start " + (stiff ? stiff_name : loose_name) + " and stop " +
                         (stiff ? loose_name : stiff_name));
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->stiff[idx(arm)] = stiff;
  return Status::Ok();
}

GripperState RosRobot::gripperState(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  // The commanded state once pbd commanded one (the fingers may stall on an object); before
  // that what /joint_states reports.
  if (impl_->gripper_commanded[idx(arm)]) return impl_->gripper_target[idx(arm)];
  return impl_->gripper_opening[idx(arm)] > impl_->options.gripper_open_threshold ? GripperState::kOpen
                                                                                   : GripperState::kClosed;
}

Status RosRobot::setGripper(Arm arm, GripperState target) {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (!impl_->jointStateFresh())
      return Status::Error("no fresh " + impl_->options.joint_states_topic + " (none for more than " +
                           seconds(impl_->options.joint_state_timeout) + "): not moving a gripper pbd cannot see");
  }
  pr2_controllers_msgs::Pr2GripperCommandGoal goal;
  goal.command.position = target == GripperState::kOpen ? impl_->options.gripper_open_position
                                                         : impl_->options.gripper_closed_position;
  goal.command.max_effort = impl_->options.gripper_max_effort;
  GripperClient& client = *impl_->gripper_clients[idx(arm)];
  client.sendGoal(goal);
  if (!waitFor(impl_->options.answer_timeout, [&] { return client.getState() != GoalState::PENDING; })) {
    client.cancelGoal();
    return Status::Error("the " + std::string(armName(arm)) + " gripper (" + impl_->gripperAction(arm) +
                         ") did not accept the command within " + seconds(impl_->options.answer_timeout));
  }
  if (client.getState() == GoalState::REJECTED)
    return Status::Error("the " + std::string(armName(arm)) + " gripper (" + impl_->gripperAction(arm) +
                         ") rejected the command: " + client.getState().getText());
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->gripper_commanded[idx(arm)] = true;
  impl_->gripper_target[idx(arm)] = target;
  impl_->gripper_busy[idx(arm)] = true;
  impl_->gripper_deadline[idx(arm)] =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(impl_->options.answer_timeout + impl_->options.finish_slack));
  impl_->last_error.clear();
  return Status::Ok();
}

bool RosRobot::gripperIdle(Arm arm) const {
  GripperClient& client = *impl_->gripper_clients[idx(arm)];
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->gripper_busy[idx(arm)]) return true;
  const GoalState state = client.getState();
  if (isDone(state)) {
    impl_->gripper_busy[idx(arm)] = false;
    if (state != GoalState::SUCCEEDED)
      impl_->last_error = "the " + std::string(armName(arm)) + " gripper's goal ended " + state.toString() +
                          (state.getText().empty() ? "" : ": " + state.getText());
    return true;
  }
  if (Clock::now() > impl_->gripper_deadline[idx(arm)]) {
    client.cancelGoal();
    impl_->gripper_busy[idx(arm)] = false;
    impl_->last_error = "the " + std::string(armName(arm)) + " gripper (" + impl_->gripperAction(arm) +
                        ") did not finish within " +
                        seconds(impl_->options.answer_timeout + impl_->options.finish_slack) + "; goal cancelled";
    return true;
  }
  return false;
}

Status RosRobot::followTrajectory(const TwoArmTrajectory& trajectory) {
  const auto& times = trajectory.times;
  if (times.empty()) return Status::Error("trajectory has no samples");
  if (times[0] != 0.0) return Status::Error("trajectory must start at time 0");
  for (std::size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1]) || !std::isfinite(times[i]))
      return Status::Error("trajectory times must be finite and strictly increasing (sample " + std::to_string(i) + ")");
  for (Arm arm : kArms) {
    const auto& pos = trajectory.positions[idx(arm)];
    const auto& vel = trajectory.velocities[idx(arm)];
    const auto n = static_cast<Eigen::Index>(impl_->chains[idx(arm)].numJoints());
    if (pos.size() != times.size())
      return Status::Error(std::string("trajectory: the ") + armName(arm) + " arm has " + std::to_string(pos.size()) +
                           " positions for " + std::to_string(times.size()) + " time stamps");
    if (!vel.empty() && vel.size() != times.size())
      return Status::Error(std::string("trajectory: the ") + armName(arm) + " arm has " + std::to_string(vel.size()) +
                           " velocities for " + std::to_string(times.size()) + " time stamps");
    for (std::size_t i = 0; i < pos.size(); ++i)
      if (pos[i].size() != n || !pos[i].allFinite() || (!vel.empty() && (vel[i].size() != n || !vel[i].allFinite())))
        return Status::Error(std::string("trajectory: the ") + armName(arm) + " arm sample " + std::to_string(i) +
                             " needs " + std::to_string(n) + " finite joint positions (and velocities)");
  }
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (!impl_->jointStateFresh())
      return Status::Error("no fresh " + impl_->options.joint_states_topic + " (none for more than " +
                           seconds(impl_->options.joint_state_timeout) + "): not moving a robot pbd cannot see");
    for (Arm arm : kArms)
      if (!impl_->stiff[idx(arm)])
        return Status::Error(std::string("the ") + armName(arm) + " arm is released; hold it before moving it");
  }
  // One start stamp for both goals: the controllers begin together (keyframes reached together).
  const ::ros::Time start = ::ros::Time::now() + ::ros::Duration(impl_->options.start_delay);
  for (Arm arm : kArms) {
    pr2_controllers_msgs::JointTrajectoryGoal goal;
    goal.trajectory.header.stamp = start;
    goal.trajectory.joint_names = impl_->chains[idx(arm)].jointNames();
    const auto& pos = trajectory.positions[idx(arm)];
    const auto& vel = trajectory.velocities[idx(arm)];
    goal.trajectory.points.resize(times.size());
    for (std::size_t i = 0; i < times.size(); ++i) {
      auto& point = goal.trajectory.points[i];
      point.positions.assign(pos[i].data(), pos[i].data() + pos[i].size());
      if (!vel.empty()) point.velocities.assign(vel[i].data(), vel[i].data() + vel[i].size());
      point.time_from_start = ::ros::Duration(times[i]);
    }
    impl_->arm_clients[idx(arm)]->sendGoal(goal);
  }
  for (Arm arm : kArms) {
    TrajectoryClient& client = *impl_->arm_clients[idx(arm)];
    if (!waitFor(impl_->options.answer_timeout, [&] { return client.getState() != GoalState::PENDING; })) {
      for (auto& c : impl_->arm_clients) c->cancelGoal();
      return Status::Error("the " + std::string(armName(arm)) + " arm's controller (" + impl_->armAction(arm) +
                           ") did not accept the trajectory within " + seconds(impl_->options.answer_timeout) +
                           "; both arms' goals cancelled");
    }
    if (client.getState() == GoalState::REJECTED) {
      for (auto& c : impl_->arm_clients) c->cancelGoal();
      return Status::Error("the " + std::string(armName(arm)) + " arm's controller (" + impl_->armAction(arm) +
                           ") rejected the trajectory: " + client.getState().getText());
    }
  }
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->moving = true;
  impl_->last_error.clear();
  impl_->motion_deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                         times.back() + impl_->options.start_delay + impl_->options.finish_slack));
  return Status::Ok();
}

void RosRobot::stopMotion() {
  for (auto& c : impl_->arm_clients)
    if (!isDone(c->getState())) c->cancelGoal();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->moving = false;
}

bool RosRobot::isMoving() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->moving) return false;
  bool all_done = true;
  for (Arm arm : kArms) {
    const GoalState state = impl_->arm_clients[idx(arm)]->getState();
    if (!isDone(state)) {
      all_done = false;
    } else if (state != GoalState::SUCCEEDED && impl_->last_error.empty()) {
      impl_->last_error = "the " + std::string(armName(arm)) + " arm's trajectory ended " + state.toString() +
                          (state.getText().empty() ? "" : ": " + state.getText());
    }
  }
  if (all_done) {
    impl_->moving = false;
    return false;
  }
  if (!impl_->jointStateFresh()) {
    // The topic stopped mid-motion: pbd no longer sees where the arms are, so it does not
    // let them go on (the controllers hold where they are once their goals are cancelled).
    for (auto& c : impl_->arm_clients)
      if (!isDone(c->getState())) c->cancelGoal();
    impl_->moving = false;
    impl_->last_error = "no " + impl_->options.joint_states_topic + " for more than " +
                        seconds(impl_->options.joint_state_timeout) + " during the motion; goals cancelled";
    return false;
  }
  if (Clock::now() > impl_->motion_deadline) {
    for (auto& c : impl_->arm_clients)
      if (!isDone(c->getState())) c->cancelGoal();
    impl_->moving = false;
    impl_->last_error = "the arm controllers did not finish the trajectory " + seconds(impl_->options.finish_slack) +
                        " after its end; goals cancelled";
    return false;
  }
  return true;
}

void RosRobot::gesture(GazeGesture gesture) {
  if (gesture == GazeGesture::kNone) return;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->gestures.push_back(gesture);
  }
  impl_->gesture_wake.notify_all();
}

void RosRobot::say(const std::string& sentence) {
  sound_play::SoundRequest request;
  request.sound = sound_play::SoundRequest::SAY;
  request.command = sound_play::SoundRequest::PLAY_ONCE;
  request.volume = 1.0f;
  request.arg = sentence;
  impl_->sound_pub.publish(request);
}

std::string RosRobot::lastError() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->last_error;
}

std::string RosRobot::motionError() const {
  const std::string why = lastError();
  return why.empty() ? why : "ROS bridge (master " + ::ros::master::getURI() + "): " + why;
}

double RosRobot::torsoHeight() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->torso_height;
}

double RosRobot::jointStateAge() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->have_joint_state) return std::numeric_limits<double>::infinity();
  return std::chrono::duration<double>(Clock::now() - impl_->last_joint_state).count();
}

}  // namespace pbd::ros
