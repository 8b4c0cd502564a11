#include "pbd/execution/keyframe_executor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "arm_steps.h"
#include "pbd/core/format.h"
#include "pbd/core/option_check.h"
#include "pbd/planning/config.h"

namespace pbd {
using execution_detail::idx;
using execution_detail::toVector;
using execution_detail::where;

const char* toString(ExecutionProgress::Phase phase) {
  switch (phase) {
    case ExecutionProgress::Phase::kMoving: return "moving";
    case ExecutionProgress::Phase::kGripper: return "gripper";
    case ExecutionProgress::Phase::kFinished: return "finished";
  }
  return "unknown";
}

int stepKeyframe(const ExecutionPlan& plan, int k) {
  int keyframe = k + 1;
  for (int i = 0; i <= k && i < static_cast<int>(plan.lifted.size()); ++i)
    keyframe += static_cast<int>(plan.lifted[static_cast<std::size_t>(i)].size());
  return keyframe;
}

const char* toString(SegmentCheck::Outcome outcome) {
  switch (outcome) {
    case SegmentCheck::Outcome::kNotChecked: return "not_checked";
    case SegmentCheck::Outcome::kClear: return "clear";
    case SegmentCheck::Outcome::kReplanned: return "replanned";
    case SegmentCheck::Outcome::kCollides: return "collides";
  }
  return "unknown";
}

bool ExecutorOptions::IsValid(std::string* error) const {
  std::string why;
  if (!matching.IsValid(&why)) return optionInvalid(error, "matching: " + why);
  if (!ik.IsValid(&why)) return optionInvalid(error, "ik: " + why);
  if (!timing.IsValid(&why)) return optionInvalid(error, "timing: " + why);
  if (!(max_joint_acceleration > 0.0) || !std::isfinite(max_joint_acceleration))
    return optionInvalid(error, "max_joint_acceleration must be positive and finite");
  if (!(control_period > 0.0 && control_period <= 0.1))
    return optionInvalid(error, "control_period must be in (0, 0.1] s");
  if (!(gripper_timeout > 0.0)) return optionInvalid(error, "gripper_timeout must be positive");
  if (!(arrival_tolerance > 0.0) || !std::isfinite(arrival_tolerance))
    return optionInvalid(error, "arrival_tolerance must be positive and finite");
  if (!(collision_margin >= 0.0 && collision_margin < 0.2))
    return optionInvalid(error, "collision_margin must be in [0, 0.2) m");
  if (!(collision_arm_margin >= 0.0 && collision_arm_margin < 0.2))
    return optionInvalid(error, "collision_arm_margin must be in [0, 0.2) m");
  if (collision_solutions_to_compare < 1)
    return optionInvalid(error, "collision_solutions_to_compare must be at least 1");
  if (!(path_step > 0.0) || !std::isfinite(path_step) || (collision_margin > 0 && path_step > 2.0 * collision_margin + 1e-12))
    return optionInvalid(error, "path_step must be positive and at most 2 collision_margin (m)");
  if (path_replan_attempts < 0) return optionInvalid(error, "path_replan_attempts must be >= 0");
  for (std::size_t i = 0; i < path_lifts.size(); ++i)
    if (!(path_lifts[i] > 0.0 && path_lifts[i] < 1.0) || (i > 0 && !(path_lifts[i] > path_lifts[i - 1])))
      return optionInvalid(error, "path_lifts must be ascending, each in (0, 1) m");
  if (!contacts.IsValid(&why)) return optionInvalid(error, "contacts: " + why);
  if (!symmetry.IsValid(&why)) return optionInvalid(error, "symmetry: " + why);
  if (!relaxed_ik.IsValid(&why)) return optionInvalid(error, "relaxed_ik: " + why);
  for (double sign : mirror_joint_signs)
    if (sign != 1.0 && sign != -1.0) return optionInvalid(error, "mirror_joint_signs must each be +1 or -1");
  if (!(motion_max_joint_step > 0.0) || !std::isfinite(motion_max_joint_step))
    return optionInvalid(error, "motion_max_joint_step must be a positive number of radians");
#if !PBD_WITH_COLLISION
  if (collision_aware)
    return optionInvalid(error, "collision_aware: pbd was built without the collision world (PBD_WITH_COLLISION=OFF)");
#endif
  return true;
}

KeyframeExecutor::KeyframeExecutor(Robot& robot, std::array<ArmKinematics, 2> arms, ObjectRefiner* refiner,
                                   ExecutorOptions options)
    : robot_(robot), arms_(arms), refiner_(refiner), options_(std::move(options)) {}

KeyframeExecutor::~KeyframeExecutor() {
  stop();
  if (thread_.joinable()) thread_.join();
}

void KeyframeExecutor::setProgressListener(std::function<void(const ExecutionProgress&)> listener) {
  std::lock_guard<std::mutex> lock(mutex_);
  listener_ = std::move(listener);
}

void KeyframeExecutor::progress(const ExecutionProgress& p) {
  std::function<void(const ExecutionProgress&)> listener;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    listener = listener_;
  }
  if (listener) listener(p);
}

Status KeyframeExecutor::start(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished) {
  return start(action, seen, std::move(on_finished), nullptr);
}

Status KeyframeExecutor::start(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished,
                               ExecutionFailure* refused) {
  ExecutionFailure failure = ExecutionFailure::kNone;
  Status s = startRun(action, seen, std::move(on_finished), &failure);
  if (refused) *refused = failure;
  return s;
}

Status KeyframeExecutor::startWithOtherArm(const Action& action, const std::vector<Landmark>& seen,
                                           FinishedCallback on_finished) {
  ExecutionFailure failure = ExecutionFailure::kNone;
  return startRun(action, seen, std::move(on_finished), &failure, ExecutorOptions::ArmSwitching::kAlways);
}

Status KeyframeExecutor::startRun(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished,
                                  ExecutionFailure* failure, std::optional<ExecutorOptions::ArmSwitching> switching) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (running_) {
      *failure = ExecutionFailure::kBusy;
      return Status::Error("an action is already executing");
    }
  }
  if (thread_.joinable()) thread_.join();  // the previous run has ended

  ExecutionPlan plan;
  if (Status s = planFromHere(action, seen, false, &plan, failure, nullptr, switching); !s) return s;
  if (Status s = holdArms(failure); !s) return s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    running_ = true;
    callback_pending_ = true;
    stop_requested_ = false;
    last_plan_ = plan;
  }
  // A plan of the mirrored action runs the mirrored action's grippers.
  Action executed = executedAction(action, plan, options_);
  thread_ = std::thread([this, plan = std::move(plan), action = std::move(executed), cb = std::move(on_finished)]() mutable {
    run(std::move(plan), std::move(action), std::move(cb));
  });
  return Status::Ok();
}

Status KeyframeExecutor::holdArms(ExecutionFailure* failure) {
  // The arms must be stiff to follow a trajectory (the person may have left one released).
  for (Arm arm : kArms)
    if (!robot_.isArmStiff(arm))
      if (Status s = robot_.setArmStiff(arm, true); !s) {
        *failure = ExecutionFailure::kArmNotHeld;
        return Status::Error(std::string("cannot hold the ") + toString(arm) + " arm: " + s.message());
      }
  return Status::Ok();
}

Status KeyframeExecutor::startRepeated(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                                       FinishedCallback on_finished) {
  return startRepeated(action, source, options, std::move(on_finished), nullptr);
}

Status KeyframeExecutor::startRepeated(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                                       FinishedCallback on_finished, ExecutionFailure* refused) {
  ExecutionFailure failure = ExecutionFailure::kNone;
  Status s = startRepeatedRun(action, source, options, std::move(on_finished), &failure);
  if (refused) *refused = failure;
  return s;
}

Status KeyframeExecutor::startRepeatedRun(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                                          FinishedCallback on_finished, ExecutionFailure* failure) {
  std::string why;
  if (!options.IsValid(&why)) {
    *failure = ExecutionFailure::kInvalidRequest;
    return Status::Error("repeat options: " + why);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (running_) {
      *failure = ExecutionFailure::kBusy;
      return Status::Error("an action is already executing");
    }
  }
  if (thread_.joinable()) thread_.join();  // the previous run has ended
  // The first repetition must be able to run, as start() requires of a single run.
  std::vector<Landmark> seen;
  if (!usedLandmarks(action).empty())
    if (Status s = source.perceive(&seen); !s) return Status::Error("cannot perceive: " + s.message());
  ExecutionPlan plan;
  if (Status s = planFromHere(action, seen, false, &plan, failure); !s) return s;
  if (Status s = holdArms(failure); !s) return s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    running_ = true;
    callback_pending_ = true;
    stop_requested_ = false;
    last_plan_ = plan;
  }
  thread_ = std::thread([this, plan = std::move(plan), action, src = &source, options,
                         cb = std::move(on_finished)]() mutable {
    runRepeated(std::move(plan), std::move(action), src, options, std::move(cb));
  });
  return Status::Ok();
}

void KeyframeExecutor::runRepeated(ExecutionPlan first, Action action, LandmarkSource* source, RepeatOptions options,
                                   FinishedCallback on_finished) {
  RepeatSummary summary;
  ConsumedObjects consumed;
  consumed.grasped = graspedLandmarks(action);
  consumed.radius = options.consumed_radius;
  ExecutionPlan plan = std::move(first);
  ExecutionReport report;
  const bool perceives = !usedLandmarks(action).empty();
  for (;;) {
    report = move(plan, action);
    if (report.outcome != ExecutionReport::Outcome::kCompleted) {
      summary.outcome = report.outcome == ExecutionReport::Outcome::kStopped ? RepeatOutcome::kStopped
                                                                              : RepeatOutcome::kFailed;
      summary.reason = "repetition " + std::to_string(summary.completed + 1) + ": " + report.message;
      break;
    }
    ++summary.completed;
    for (const auto& p : placedPositions(action, plan)) consumed.positions.push_back(p);
    if (summary.completed >= options.max_repetitions) {
      summary.outcome = RepeatOutcome::kMaxRepetitions;
      summary.reason = "ran the most repetitions allowed (" + std::to_string(options.max_repetitions) + ")";
      break;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_requested_) {
        summary.outcome = RepeatOutcome::kStopped;
        report = {ExecutionReport::Outcome::kStopped, "", ExecutionFailure::kStopped, std::nullopt};
        break;
      }
    }
    // Re-perceive: the last repetition moved things.
    std::vector<Landmark> seen;
    if (perceives)
      if (Status s = source->perceive(&seen); !s) {
        summary.outcome = RepeatOutcome::kFailed;
        summary.reason = "cannot perceive before repetition " + std::to_string(summary.completed + 1) + ": " + s.message();
        report = {ExecutionReport::Outcome::kFailed, summary.reason, ExecutionFailure::kInvalidRequest, std::nullopt};
        break;
      }
    ExecutionPlan next;
    if (Status s = planFromHere(action, seen, false, &next, nullptr, &consumed); !s) {
      // Not executable any more: the normal end ("repeat while a cup is left").
      summary.outcome = RepeatOutcome::kDone;
      summary.reason = s.message();
      report = {};
      break;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last_plan_ = next;
    }
    plan = std::move(next);
  }
  report.repeat = summary;
  const int n = static_cast<int>(action.steps.size());
  progress({n, n, ExecutionProgress::Phase::kFinished, toString(report.outcome)});
  finish(report, on_finished);
}

Status KeyframeExecutor::planFromHere(const Action& action, const std::vector<Landmark>& seen, bool partial,
                                      ExecutionPlan* plan, ExecutionFailure* failure, const ConsumedObjects* consumed,
                                      std::optional<ExecutorOptions::ArmSwitching> switching) {
  std::array<Eigen::VectorXd, 2> start;
  for (Arm arm : kArms) start[idx(arm)] = toVector(robot_.armJointPositions(arm));
  PlanningContext context;
  context.cache = &cache_;
  context.partial = partial;
  context.consumed = consumed;
  std::optional<ExecutionWorld> world;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    world = world_;
  }
  if (world) context.world = &*world;
  ExecutorOptions options = options_;
  // A run's own setting (EXECUTE WITH OTHER ARM) wins over the action's stored one too.
  if (switching) options.arm_switching_override = *switching;
  if (Status s = planExecution(action, seen, start, arms_, refiner_, options, context, plan, failure); !s) return s;
  std::lock_guard<std::mutex> lock(mutex_);
  last_timings_ = plan->timings;
  return Status::Ok();
}

Status KeyframeExecutor::plan(const Action& action, const std::vector<Landmark>& seen, ExecutionPlan* plan) {
  ExecutionPlan p;
  if (Status s = planFromHere(action, seen, false, &p); !s) return s;
  *plan = std::move(p);
  return Status::Ok();
}

Status KeyframeExecutor::preview(const Action& action, const std::vector<Landmark>& seen, ExecutionPlan* plan) {
  return planFromHere(action, seen, true, plan);  // planExecution writes *plan only when OK
}

Status KeyframeExecutor::setWorld(ExecutionWorld world) {
  if (!world.robot) return Status::Error("the collision scene needs the robot model");
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_) return Status::Error("cannot change the collision scene while an action is executing");
  world_ = std::move(world);
  return Status::Ok();
}

void KeyframeExecutor::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!running_) return;
    stop_requested_ = true;
  }
  cv_.notify_all();
}

bool KeyframeExecutor::running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

ExecutionReport KeyframeExecutor::wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return !running_ && !callback_pending_; });
  return last_report_;
}

std::optional<ExecutionPlan> KeyframeExecutor::lastPlan() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_plan_;
}

std::optional<PlanTimings> KeyframeExecutor::lastPlanTimings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_timings_;
}

bool KeyframeExecutor::sleepOrStop(std::unique_lock<std::mutex>& lock, double seconds) {
  return cv_.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return stop_requested_; });
}

namespace {

// "; <backend's reason>" when the robot knows why its motion ended short (Robot::motionError).
std::string backendSays(const Robot& robot) {
  const std::string why = robot.motionError();
  return why.empty() ? why : "; " + why;
}

}  // namespace

bool KeyframeExecutor::arrived(const std::array<Eigen::VectorXd, 2>& keyframe, std::string* why) const {
  for (Arm arm : kArms) {
    const Eigen::VectorXd& target = keyframe[static_cast<std::size_t>(arm)];
    const std::vector<double> now = robot_.armJointPositions(arm);
    if (now.size() != static_cast<std::size_t>(target.size())) continue;  // a robot that does not report them
    Eigen::Index worst = 0;
    double off = 0.0;
    for (Eigen::Index j = 0; j < target.size(); ++j)
      if (const double d = std::abs(now[static_cast<std::size_t>(j)] - target[j]); d > off) off = d, worst = j;
    if (off > options_.arrival_tolerance) {
      *why = std::string("the ") + toString(arm) + " arm's joint " + std::to_string(worst + 1) + " is " + fixed(off, 3) +
             " rad from it (tolerance " + fixed(options_.arrival_tolerance, 3) + " rad)";
      return false;
    }
  }
  return true;
}

void KeyframeExecutor::run(ExecutionPlan plan, Action action, FinishedCallback on_finished) {
  const ExecutionReport report = move(plan, action);
  const int n = static_cast<int>(action.steps.size());
  progress({n, n, ExecutionProgress::Phase::kFinished, toString(report.outcome)});
  finish(report, on_finished);
}

ExecutionReport KeyframeExecutor::move(const ExecutionPlan& plan, const Action& action) {
  ExecutionReport report;
  const int num_steps = static_cast<int>(action.steps.size());
  const double dt = options_.control_period;
  auto stopped = [&] {
    robot_.stopMotion();
    report = {ExecutionReport::Outcome::kStopped, "", ExecutionFailure::kStopped, std::nullopt};
  };
  bool done = false;
  for (int k = 1; k <= num_steps && !done; ++k) {
    progress({k, num_steps, ExecutionProgress::Phase::kMoving, ""});
    // The segment from keyframe k-1 to k, sampled at the control period.
    // Through step k's lifted keyframe, if it has one (the arms stop there too).
    const double t0 = plan.trajectory.keyframeTime(stepKeyframe(plan, k - 2));
    const double t1 = plan.trajectory.keyframeTime(stepKeyframe(plan, k - 1));
    TwoArmTrajectory segment;
    for (double t = 0.0;; t += dt) {
      const bool last = t0 + t >= t1 - 1e-9;
      const double at = last ? t1 : t0 + t;
      const auto s = plan.trajectory.sample(at);
      segment.times.push_back(at - t0);
      for (int arm = 0; arm < 2; ++arm) {
        segment.positions[arm].push_back(s.position[arm]);
        segment.velocities[arm].push_back(s.velocity[arm]);
      }
      if (last) break;
    }
    if (Status s = robot_.followTrajectory(segment); !s) {
      report = {ExecutionReport::Outcome::kFailed, "step " + std::to_string(k) + ": the robot refused the motion: " + s.message(),
                ExecutionFailure::kMotionRefused, std::nullopt};
      break;
    }
    {
      std::unique_lock<std::mutex> lock(mutex_);
      while (robot_.isMoving()) {
        if (sleepOrStop(lock, dt / 2)) {
          lock.unlock();
          stopped();
          done = true;
          break;
        }
      }
    }
    if (done) break;
    if (std::string why; !arrived(plan.trajectory.sample(t1).position, &why)) {
      report = {ExecutionReport::Outcome::kFailed,
                "step " + std::to_string(k) + ": the robot ended the motion before the keyframe: " + why +
                    backendSays(robot_),
                ExecutionFailure::kMotionAborted, std::nullopt};
      break;
    }
    // After reaching step k: change each gripper to g_k if it differs, and wait.
    for (Arm arm : kArms) {
      const GripperState g = action.steps[static_cast<std::size_t>(k - 1)].arm(arm).gripper;
      if (robot_.gripperState(arm) == g) continue;
      progress({k, num_steps, ExecutionProgress::Phase::kGripper,
                std::string(toString(arm)) + " gripper " + (g == GripperState::kOpen ? "opening" : "closing")});
      if (Status s = robot_.setGripper(arm, g); !s) {
        report = {ExecutionReport::Outcome::kFailed, where(static_cast<std::size_t>(k - 1), arm) + ": gripper: " + s.message(),
                  ExecutionFailure::kGripperFailed, std::nullopt};
        done = true;
        break;
      }
      std::unique_lock<std::mutex> lock(mutex_);
      double waited = 0.0;
      while (!robot_.gripperIdle(arm)) {
        if (sleepOrStop(lock, dt / 2)) {
          lock.unlock();
          stopped();
          done = true;
          break;
        }
        waited += dt / 2;
        if (waited > options_.gripper_timeout) {
          report = {ExecutionReport::Outcome::kFailed,
                    where(static_cast<std::size_t>(k - 1), arm) + ": the gripper did not finish within " +
                        std::to_string(options_.gripper_timeout) + " s",
                    ExecutionFailure::kGripperTimeout, std::nullopt};
          done = true;
          break;
        }
      }
      if (done) break;
    }
  }
  return report;
}

void KeyframeExecutor::finish(const ExecutionReport& report, const FinishedCallback& on_finished) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    running_ = false;
    last_report_ = report;
  }
  cv_.notify_all();
  // Outside the lock: the callback may call back into the executor (stop(), running()).
  if (on_finished) on_finished(report);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    callback_pending_ = false;
  }
  cv_.notify_all();
}

}  // namespace pbd
