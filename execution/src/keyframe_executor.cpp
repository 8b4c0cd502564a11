#include "pbd/execution/keyframe_executor.h"

#include <chrono>
#include <cmath>
#include <utility>

namespace pbd {
namespace {

std::size_t idx(Arm arm) { return static_cast<std::size_t>(arm); }

std::string where(std::size_t step, Arm arm) {
  return "step " + std::to_string(step + 1) + ", " + toString(arm) + " arm";
}

Eigen::VectorXd toVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

const char* toString(ExecutionProgress::Phase phase) {
  switch (phase) {
    case ExecutionProgress::Phase::kMoving: return "moving";
    case ExecutionProgress::Phase::kGripper: return "gripper";
    case ExecutionProgress::Phase::kFinished: return "finished";
  }
  return "unknown";
}

bool ExecutorOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  std::string why;
  if (!matching.IsValid(&why)) return fail("matching: " + why);
  if (!ik.IsValid(&why)) return fail("ik: " + why);
  if (!timing.IsValid(&why)) return fail("timing: " + why);
  if (!(max_joint_acceleration > 0.0) || !std::isfinite(max_joint_acceleration))
    return fail("max_joint_acceleration must be positive and finite");
  if (!(control_period > 0.0 && control_period <= 0.1)) return fail("control_period must be in (0, 0.1] s");
  if (!(gripper_timeout > 0.0)) return fail("gripper_timeout must be positive");
  return true;
}

Status planExecution(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                     const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                     ExecutionPlan* plan) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("executor options: " + why);
  if (Status s = validateAction(action); !s) return Status::Error("action '" + action.name + "': " + s.message());
  if (action.steps.empty()) return Status::Error("action '" + action.name + "' has no steps");
  for (Arm arm : kArms) {
    const ArmKinematics& k = arms[idx(arm)];
    if (!k.chain) return Status::Error(std::string("no kinematic chain for the ") + toString(arm) + " arm");
    if (start[idx(arm)].size() != k.chain->numJoints() || !start[idx(arm)].allFinite())
      return Status::Error(std::string("the ") + toString(arm) + " arm's current configuration has " +
                           std::to_string(start[idx(arm)].size()) + " values for " +
                           std::to_string(k.chain->numJoints()) + " joints");
  }

  ExecutionPlan out;
  // Step 2: register L_a (the landmarks some step uses) to L_e.
  std::vector<Landmark> used;
  for (const auto& name : usedLandmarks(action)) used.push_back(*findLandmark(action, name));
  out.registration = registration::registerLandmarks(used, seen, options.matching);
  if (!out.registration.complete()) return out.registration.toStatus();

  // Step 3: locate each used landmark now, refined where possible.
  for (std::size_t i = 0; i < used.size(); ++i) {
    const registration::LandmarkPair* pair = out.registration.pairFor(used[i].name);
    Landmark located = used[i];
    const Landmark& now = seen.at(pair->seen_index);
    located.pose = now.pose;
    std::string note = "not refined (" + std::string(toString(used[i].type)) + " landmark)";
    if (used[i].type == LandmarkType::kObject) {
      if (!options.refine_objects || !refiner) {
        note = "not refined (refinement off)";
      } else if (used[i].points.empty()) {
        note = "not refined (no demonstration points)";
      } else {
        Pose refined;
        Status r = refiner->refine(used[i], now, &refined);
        if (r.ok()) {
          located.pose = refined;
          note = "refined";
        } else {
          note = "not refined: " + r.message();
        }
      }
    }
    out.located.push_back(std::move(located));
    out.refinement_notes.push_back(std::move(note));
  }
  auto framePose = [&](const std::string& frame) -> Pose {
    for (const auto& l : out.located)
      if (l.name == frame) return l.pose;
    return Pose::Identity();  // the base (validateAction guarantees the frame exists)
  };

  // Step 4: absolute targets and IK, seeded by the previous step's solution.
  std::array<std::unique_ptr<planning::IkSolver>, 2> solvers;
  for (Arm arm : kArms) solvers[idx(arm)] = std::make_unique<planning::IkSolver>(*arms[idx(arm)].chain, options.ik);
  std::array<Eigen::VectorXd, 2> seed = start;
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    std::array<Pose, 2> targets;
    std::array<Eigen::VectorXd, 2> configuration;
    std::array<planning::IkResult, 2> results;
    for (Arm arm : kArms) {
      const ArmState& state = action.steps[k].arm(arm);
      targets[idx(arm)] = framePose(state.frame) * state.pose;
      const Pose in_chain = arms[idx(arm)].chain_base.inverse(Eigen::Isometry) * targets[idx(arm)];
      planning::IkResult r = solvers[idx(arm)]->solve(in_chain, seed[idx(arm)]);
      if (!r.success && state.joints.size() == static_cast<std::size_t>(seed[idx(arm)].size())) {
        // The joints recorded at demonstration are a second seed worth one more try.
        planning::IkResult again = solvers[idx(arm)]->solve(in_chain, toVector(state.joints));
        if (again.success) r = std::move(again);
      }
      if (!r.success)
        return Status::Error(where(k, arm) + ": no IK solution (" + planning::toString(r.reason) +
                             (r.message.empty() ? "" : ": " + r.message) + ")");
      configuration[idx(arm)] = r.q;
      seed[idx(arm)] = r.q;
      results[idx(arm)] = std::move(r);
    }
    out.targets.push_back(targets);
    out.configurations.push_back(configuration);
    out.ik.push_back(std::move(results));
  }

  // Step 5 timing.
  std::array<std::vector<Eigen::VectorXd>, 2> keyframes;
  std::array<ArmJointLimits, 2> limits;
  for (Arm arm : kArms) {
    const planning::ChainModel& chain = *arms[idx(arm)].chain;
    keyframes[idx(arm)].push_back(start[idx(arm)]);
    for (const auto& c : out.configurations) keyframes[idx(arm)].push_back(c[idx(arm)]);
    ArmJointLimits& l = limits[idx(arm)];
    l.max_velocity = chain.velocityLimits();
    l.max_acceleration = Eigen::VectorXd::Constant(chain.numJoints(), options.max_joint_acceleration);
    for (int j = 0; j < chain.numJoints(); ++j) l.continuous.push_back(chain.isContinuous(j));
  }
  if (!timeTrajectory(keyframes, limits, options.timing, &out.trajectory, &why))
    return Status::Error("trajectory timing: " + why);
  *plan = std::move(out);
  return Status::Ok();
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
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (running_) return Status::Error("an action is already executing");
  }
  if (thread_.joinable()) thread_.join();  // the previous run has ended

  std::array<Eigen::VectorXd, 2> start;
  for (Arm arm : kArms) start[idx(arm)] = toVector(robot_.armJointPositions(arm));
  ExecutionPlan plan;
  if (Status s = planExecution(action, seen, start, arms_, refiner_, options_, &plan); !s) return s;
  // The arms must be stiff to follow a trajectory (the person may have left one released).
  for (Arm arm : kArms)
    if (!robot_.isArmStiff(arm))
      if (Status s = robot_.setArmStiff(arm, true); !s)
        return Status::Error(std::string("cannot hold the ") + toString(arm) + " arm: " + s.message());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    running_ = true;
    callback_pending_ = true;
    stop_requested_ = false;
    last_plan_ = plan;
  }
  thread_ = std::thread([this, plan = std::move(plan), action, cb = std::move(on_finished)]() mutable {
    run(std::move(plan), std::move(action), std::move(cb));
  });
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

bool KeyframeExecutor::sleepOrStop(std::unique_lock<std::mutex>& lock, double seconds) {
  return cv_.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return stop_requested_; });
}

void KeyframeExecutor::run(ExecutionPlan plan, Action action, FinishedCallback on_finished) {
  ExecutionReport report;
  const int num_steps = static_cast<int>(action.steps.size());
  const double dt = options_.control_period;
  auto stopped = [&] {
    robot_.stopMotion();
    report = {ExecutionReport::Outcome::kStopped, ""};
  };
  bool done = false;
  for (int k = 1; k <= num_steps && !done; ++k) {
    progress({k, num_steps, ExecutionProgress::Phase::kMoving, ""});
    // The segment from keyframe k-1 to k, sampled at the control period.
    const double t0 = plan.trajectory.keyframeTime(k - 1), t1 = plan.trajectory.keyframeTime(k);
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
      report = {ExecutionReport::Outcome::kFailed, "step " + std::to_string(k) + ": the robot refused the motion: " + s.message()};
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
    // After reaching step k: change each gripper to g_k if it differs, and wait.
    for (Arm arm : kArms) {
      const GripperState g = action.steps[static_cast<std::size_t>(k - 1)].arm(arm).gripper;
      if (robot_.gripperState(arm) == g) continue;
      progress({k, num_steps, ExecutionProgress::Phase::kGripper,
                std::string(toString(arm)) + " gripper " + (g == GripperState::kOpen ? "opening" : "closing")});
      if (Status s = robot_.setGripper(arm, g); !s) {
        report = {ExecutionReport::Outcome::kFailed, where(static_cast<std::size_t>(k - 1), arm) + ": gripper: " + s.message()};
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
                        std::to_string(options_.gripper_timeout) + " s"};
          done = true;
          break;
        }
      }
      if (done) break;
    }
  }
  progress({num_steps, num_steps, ExecutionProgress::Phase::kFinished, toString(report.outcome)});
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
