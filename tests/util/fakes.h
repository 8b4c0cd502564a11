// Small fakes of core's outside-world interfaces (robot.h), for session tests.
// They record what the session asked of them so tests can check it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "pbd/core/robot.h"

namespace pbd::test {

class FakeRobot : public Robot {
 public:
  std::array<Pose, 2> ee_pose = {makePose(0.5, -0.3, 0.9), makePose(0.5, 0.3, 0.9)};
  std::array<std::vector<double>, 2> joints = {std::vector<double>(7, 0.1), std::vector<double>(7, -0.1)};
  std::array<bool, 2> stiff = {true, true};
  std::array<GripperState, 2> gripper = {GripperState::kOpen, GripperState::kOpen};
  std::string fail_stiffness;  // when non-empty, setArmStiff fails with this reason
  std::vector<GazeGesture> gestures;

  Pose endEffectorPose(Arm arm) const override { return ee_pose[idx(arm)]; }
  std::vector<double> armJointPositions(Arm arm) const override { return joints[idx(arm)]; }
  bool isArmStiff(Arm arm) const override { return stiff[idx(arm)]; }
  Status setArmStiff(Arm arm, bool s) override {
    if (!fail_stiffness.empty()) return Status::Error(fail_stiffness);
    stiff[idx(arm)] = s;
    return Status::Ok();
  }
  GripperState gripperState(Arm arm) const override { return gripper[idx(arm)]; }
  Status setGripper(Arm arm, GripperState target) override {
    gripper[idx(arm)] = target;
    return Status::Ok();
  }
  bool gripperIdle(Arm) const override { return true; }
  Status followTrajectory(const TwoArmTrajectory& t) override {
    trajectories.push_back(t);
    return Status::Ok();
  }
  void stopMotion() override { ++stop_calls; }
  bool isMoving() const override { return false; }
  void gesture(GazeGesture g) override { gestures.push_back(g); }

  std::vector<TwoArmTrajectory> trajectories;
  int stop_calls = 0;

 private:
  static std::size_t idx(Arm arm) { return static_cast<std::size_t>(arm); }
};

class FakeLandmarkSource : public LandmarkSource {
 public:
  std::vector<Landmark> landmarks;
  std::string fail;  // when non-empty, perceive fails with this reason
  int calls = 0;
  Status perceive(std::vector<Landmark>* out) override {
    ++calls;
    if (!fail.empty()) return Status::Error(fail);
    *out = landmarks;
    return Status::Ok();
  }
};

// Starts unless `refuse` is set; finishes only when the test calls finish() (or at
// once when `finish_immediately`), like an executor whose motion takes time.
class FakeExecutor : public Executor {
 public:
  std::string refuse;
  bool finish_immediately = false;
  int starts = 0;
  int stops = 0;
  // EXECUTE WITH OTHER ARM: false (default) refuses as an executor without arm switching
  // does; true starts as start() does and counts it in other_arm_starts.
  bool switches_arms = false;
  int other_arm_starts = 0;
  Action last_action;
  std::vector<Landmark> last_seen;

  Status start(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished) override {
    if (!refuse.empty()) return Status::Error(refuse);
    ++starts;
    last_action = action;
    last_seen = seen;
    callback_ = std::move(on_finished);
    if (finish_immediately) finish(ExecutionReport::Outcome::kCompleted);
    return Status::Ok();
  }
  Status startWithOtherArm(const Action& action, const std::vector<Landmark>& seen,
                           FinishedCallback on_finished) override {
    if (!switches_arms) return Executor::startWithOtherArm(action, seen, std::move(on_finished));
    const Status s = start(action, seen, std::move(on_finished));
    if (s) ++other_arm_starts;
    return s;
  }
  void stop() override { ++stops; }
  void finish(ExecutionReport::Outcome outcome, std::string message = "") {
    if (callback_) {
      auto cb = std::move(callback_);
      callback_ = nullptr;
      ExecutionReport report;
      report.outcome = outcome;
      report.message = std::move(message);
      cb(report);
    }
  }

 private:
  FinishedCallback callback_;
};

class FakeVoice : public Voice {
 public:
  std::vector<std::string> said;
  void say(const std::string& sentence) override { said.push_back(sentence); }
};

}  // namespace pbd::test
