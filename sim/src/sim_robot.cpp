#include "pbd/sim/sim_robot.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <thread>

#include "pbd/core/option_check.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"

namespace pbd::sim {
namespace {

using Clock = std::chrono::steady_clock;

std::size_t idx(Arm arm) { return static_cast<std::size_t>(arm); }

const char* armName(Arm arm) { return arm == Arm::kRight ? "right" : "left"; }

}  // namespace

bool SimRobotOptions::IsValid(std::string* error) const {
  if (urdf_path.empty()) return optionInvalid(error, "urdf_path is empty");
  if (!(torso_height >= 0.0 && torso_height <= 0.33))
    return optionInvalid(error, "torso_height must be within [0, 0.33] m");
  if (right_start.size() != 7 || left_start.size() != 7)
    return optionInvalid(error, "start configurations need 7 joints per arm");
  if (!right_start.allFinite() || !left_start.allFinite())
    return optionInvalid(error, "start configurations must be finite");
  if (!(real_time_factor >= 0.0) || !std::isfinite(real_time_factor))
    return optionInvalid(error, "real_time_factor must be >= 0");
  if (!(control_period > 0.0 && control_period <= 0.1))
    return optionInvalid(error, "control_period must be in (0, 0.1] s");
  if (!(gripper_motion_time >= 0.0)) return optionInvalid(error, "gripper_motion_time must be >= 0 s");
  return true;
}

struct SimRobot::Impl {
  SimRobotOptions options;
  planning::RobotModel model;
  std::array<planning::ChainModel, 2> chains;
  Pose torso = Pose::Identity();

  mutable std::mutex mutex;
  std::condition_variable wake;
  std::array<Eigen::VectorXd, 2> q;
  std::array<bool, 2> stiff = {true, true};
  std::array<GripperState, 2> gripper = {GripperState::kOpen, GripperState::kOpen};
  std::array<Clock::time_point, 2> gripper_started;
  std::vector<GazeGesture> gestures;
  MotionListener on_motion;
  GripperListener on_gripper;

  // Trajectory follower state.
  TwoArmTrajectory trajectory;
  bool active = false;
  std::uint64_t generation = 0;  // bumped by every new trajectory or stop
  double sim_time = 0.0;
  bool shutdown = false;
  std::thread worker;

  void follow();
  void applySample(double t);
};

void SimRobot::Impl::applySample(double t) {
  const auto& times = trajectory.times;
  std::size_t i = 0;
  while (i + 1 < times.size() && times[i + 1] <= t) ++i;
  for (int arm = 0; arm < 2; ++arm) {
    const auto& pos = trajectory.positions[static_cast<std::size_t>(arm)];
    Eigen::VectorXd value = pos[i];
    if (i + 1 < times.size()) {
      const double u = (t - times[i]) / (times[i + 1] - times[i]);
      value = pos[i] + std::clamp(u, 0.0, 1.0) * (pos[i + 1] - pos[i]);
    }
    // Joint limits are enforced (continuous joints have infinite limits).
    const auto& chain = chains[static_cast<std::size_t>(arm)];
    value = value.cwiseMax(chain.lowerLimits()).cwiseMin(chain.upperLimits());
    q[static_cast<std::size_t>(arm)] = value;
  }
}

void SimRobot::Impl::follow() {
  std::unique_lock<std::mutex> lock(mutex);
  while (!shutdown) {
    wake.wait(lock, [&] { return shutdown || active; });
    if (shutdown) break;
    const std::uint64_t my_generation = generation;
    const Clock::time_point wall_start = Clock::now();
    double t = 0.0;
    while (!shutdown && active && generation == my_generation) {
      t += options.control_period;
      if (options.real_time_factor > 0.0) {
        const auto due = wall_start + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(t / options.real_time_factor));
        // Sleeps with the lock released; a stop or a new trajectory wakes it early.
        wake.wait_until(lock, due, [&] { return shutdown || generation != my_generation; });
        if (shutdown || generation != my_generation) break;
      }
      applySample(t);
      if (on_motion) on_motion(q);
      sim_time += options.control_period;
      if (t >= trajectory.times.back()) active = false;
    }
  }
}

SimRobot::SimRobot(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Status SimRobot::create(const SimRobotOptions& options, std::unique_ptr<SimRobot>* out) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error("simulated robot options: " + error);
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  if (Status s = planning::RobotModel::fromUrdfFile(options.urdf_path, &impl->model); !s) return s;
  for (Arm arm : kArms) {
    const std::string prefix = arm == Arm::kRight ? "r" : "l";
    if (Status s = planning::ChainModel::extract(impl->model, "torso_lift_link", prefix + "_wrist_roll_link",
                                                 &impl->chains[idx(arm)]);
        !s)
      return s;
    if (impl->chains[idx(arm)].numJoints() != 7)
      return Status::Error(options.urdf_path + ": the " + armName(arm) + " arm chain has " +
                           std::to_string(impl->chains[idx(arm)].numJoints()) + " joints, expected 7");
  }
  planning::ChainModel torso_chain;
  if (Status s = planning::ChainModel::extract(impl->model, "base_link", "torso_lift_link", &torso_chain); !s) return s;
  planning::ChainData torso_data(torso_chain);
  Eigen::VectorXd torso_q = Eigen::VectorXd::Constant(torso_chain.numJoints(), options.torso_height);
  planning::forwardKinematics(torso_chain, torso_data, torso_q);
  impl->torso = torso_data.tip;

  impl->q = {options.right_start, options.left_start};
  for (Arm arm : kArms) {
    if (!impl->chains[idx(arm)].withinLimits(impl->q[idx(arm)]))
      return Status::Error(std::string("simulated robot options: the ") + armName(arm) +
                           " start configuration is outside the joint limits");
    impl->gripper_started[idx(arm)] = Clock::now() - std::chrono::hours(1);
  }
  Impl* raw = impl.get();
  impl->worker = std::thread([raw] { raw->follow(); });
  out->reset(new SimRobot(std::move(impl)));
  return Status::Ok();
}

SimRobot::~SimRobot() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->shutdown = true;
  }
  impl_->wake.notify_all();
  if (impl_->worker.joinable()) impl_->worker.join();
}

Pose SimRobot::endEffectorPose(Arm arm) const {
  Eigen::VectorXd q;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    q = impl_->q[idx(arm)];
  }
  planning::ChainData data(impl_->chains[idx(arm)]);
  planning::forwardKinematics(impl_->chains[idx(arm)], data, q);
  return impl_->torso * data.tip;
}

std::vector<double> SimRobot::armJointPositions(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Eigen::VectorXd& q = impl_->q[idx(arm)];
  return std::vector<double>(q.data(), q.data() + q.size());
}

bool SimRobot::isArmStiff(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stiff[idx(arm)];
}

Status SimRobot::setArmStiff(Arm arm, bool stiff) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!stiff && impl_->active)
    return Status::Error(std::string("the ") + armName(arm) + " arm is moving; stop the motion before releasing it");
  impl_->stiff[idx(arm)] = stiff;
  return Status::Ok();
}

GripperState SimRobot::gripperState(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->gripper[idx(arm)];
}

Status SimRobot::setGripper(Arm arm, GripperState target) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const bool changed = impl_->gripper[idx(arm)] != target;
  if (changed) impl_->gripper_started[idx(arm)] = Clock::now();
  impl_->gripper[idx(arm)] = target;
  if (changed && impl_->on_gripper) impl_->on_gripper(arm, target, impl_->q);
  return Status::Ok();
}

bool SimRobot::gripperIdle(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (impl_->options.real_time_factor == 0.0) return true;
  const double elapsed =
      std::chrono::duration<double>(Clock::now() - impl_->gripper_started[idx(arm)]).count() *
      impl_->options.real_time_factor;
  return elapsed >= impl_->options.gripper_motion_time;
}

Status SimRobot::followTrajectory(const TwoArmTrajectory& trajectory) {
  const auto& times = trajectory.times;
  if (times.empty()) return Status::Error("trajectory has no samples");
  if (times[0] != 0.0) return Status::Error("trajectory must start at time 0");
  for (std::size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1]) || !std::isfinite(times[i]))
      return Status::Error("trajectory times must be finite and strictly increasing (sample " + std::to_string(i) + ")");
  for (Arm arm : kArms) {
    const auto& pos = trajectory.positions[idx(arm)];
    if (pos.size() != times.size())
      return Status::Error(std::string("trajectory: the ") + armName(arm) + " arm has " + std::to_string(pos.size()) +
                           " positions for " + std::to_string(times.size()) + " time stamps");
    for (std::size_t i = 0; i < pos.size(); ++i)
      if (pos[i].size() != 7 || !pos[i].allFinite())
        return Status::Error(std::string("trajectory: the ") + armName(arm) + " arm sample " + std::to_string(i) +
                             " needs 7 finite joint positions");
  }
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (Arm arm : kArms)
      if (!impl_->stiff[idx(arm)])
        return Status::Error(std::string("the ") + armName(arm) + " arm is released; hold it before moving it");
    impl_->trajectory = trajectory;
    impl_->active = true;
    ++impl_->generation;
  }
  impl_->wake.notify_all();
  return Status::Ok();
}

void SimRobot::stopMotion() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->active = false;  // the arms keep the configuration of the last control step
    ++impl_->generation;
  }
  impl_->wake.notify_all();
}

bool SimRobot::isMoving() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->active;
}

void SimRobot::gesture(GazeGesture gesture) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->gestures.push_back(gesture);
}

Status SimRobot::moveArmByHand(Arm arm, const Eigen::VectorXd& q) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (impl_->stiff[idx(arm)])
    return Status::Error(std::string("the ") + armName(arm) + " arm is holding; release it before moving it by hand");
  if (!impl_->chains[idx(arm)].withinLimits(q))
    return Status::Error(std::string("the ") + armName(arm) +
                         " arm configuration needs 7 finite joint positions within the joint limits");
  impl_->q[idx(arm)] = q;
  if (impl_->on_motion) impl_->on_motion(impl_->q);
  return Status::Ok();
}

void SimRobot::setMotionListener(MotionListener listener) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->on_motion = std::move(listener);
}

void SimRobot::setGripperListener(GripperListener listener) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->on_gripper = std::move(listener);
}

const planning::ChainModel& SimRobot::armChain(Arm arm) const { return impl_->chains[idx(arm)]; }

Pose SimRobot::torsoPose() const { return impl_->torso; }

double SimRobot::simTime() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->sim_time;
}

std::vector<GazeGesture> SimRobot::gestures() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->gestures;
}

const SimRobotOptions& SimRobot::options() const { return impl_->options; }

}  // namespace pbd::sim
