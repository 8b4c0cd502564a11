#include "pbd/execution/keyframe_executor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "pbd/core/option_check.h"
#include "pbd/planning/config.h"
#if PBD_WITH_COLLISION
#include "pbd/planning/collision.h"
#endif

namespace pbd {
namespace {

std::size_t idx(Arm arm) { return static_cast<std::size_t>(arm); }

std::string where(std::size_t step, Arm arm) {
  return "step " + std::to_string(step + 1) + ", " + toString(arm) + " arm";
}

Eigen::VectorXd toVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

#if PBD_WITH_COLLISION
void appendPose(const Pose& p, std::vector<double>* out) {
  const Eigen::Matrix4d m = p.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out->push_back(m(r, c));
}

// The seen object an arm holds at each step (see the header): "" when its gripper is
// open at both ends of the motion to the step. `matched` maps an action landmark name
// to the seen landmark registered to it.
std::vector<std::string> heldObjects(const Action& action, Arm arm, const std::vector<Landmark>& seen,
                                     const std::map<std::string, std::string>& matched,
                                     const std::vector<std::array<Pose, 2>>& targets, GripperState initial) {
  std::vector<std::string> held(action.steps.size());
  auto nearestSeen = [&](const Eigen::Vector3d& p) {
    std::string best;
    double best_d = std::numeric_limits<double>::infinity();
    for (const auto& l : seen) {
      if (l.type != LandmarkType::kObject) continue;
      // Distance from p to the box (0 inside), in the box frame.
      const Eigen::Vector3d local = l.pose.inverse(Eigen::Isometry) * p;
      const Eigen::Vector3d out = (local.cwiseAbs() - 0.5 * l.dimensions).cwiseMax(0.0);
      const double d = out.norm();
      // Within 5 cm of the box: the wrist frame sits a finger length from the grasp.
      if (d < best_d && d <= 0.05) best_d = d, best = l.name;
    }
    return best;
  };
  GripperState before = initial;
  std::string holding;
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    const ArmState& state = action.steps[k].arm(arm);
    if (before == GripperState::kOpen && state.gripper == GripperState::kClosed) {
      auto m = matched.find(state.frame);
      holding = m != matched.end() ? m->second : nearestSeen(targets[k][idx(arm)].translation());
    } else if (before == GripperState::kClosed && holding.empty()) {
      holding = nearestSeen(targets[k][idx(arm)].translation());  // closed from the start
    }
    if (before == GripperState::kClosed || state.gripper == GripperState::kClosed) held[k] = holding;
    if (state.gripper == GripperState::kOpen) holding.clear();
    before = state.gripper;
  }
  return held;
}
#endif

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
  std::string why;
  if (!matching.IsValid(&why)) return optionInvalid(error, "matching: " + why);
  if (!ik.IsValid(&why)) return optionInvalid(error, "ik: " + why);
  if (!timing.IsValid(&why)) return optionInvalid(error, "timing: " + why);
  if (!(max_joint_acceleration > 0.0) || !std::isfinite(max_joint_acceleration))
    return optionInvalid(error, "max_joint_acceleration must be positive and finite");
  if (!(control_period > 0.0 && control_period <= 0.1))
    return optionInvalid(error, "control_period must be in (0, 0.1] s");
  if (!(gripper_timeout > 0.0)) return optionInvalid(error, "gripper_timeout must be positive");
  if (!(collision_margin >= 0.0 && collision_margin < 0.2))
    return optionInvalid(error, "collision_margin must be in [0, 0.2) m");
  if (collision_solutions_to_compare < 1)
    return optionInvalid(error, "collision_solutions_to_compare must be at least 1");
  if (!symmetry.IsValid(&why)) return optionInvalid(error, "symmetry: " + why);
#if !PBD_WITH_COLLISION
  if (collision_aware)
    return optionInvalid(error, "collision_aware: pbd was built without the collision world (PBD_WITH_COLLISION=OFF)");
#endif
  return true;
}

Status planExecution(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                     const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                     ExecutionPlan* plan) {
  return planExecution(action, seen, start, arms, refiner, options, PlanningContext{}, plan);
}

Status planExecution(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                     const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                     const PlanningContext& context, ExecutionPlan* plan) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("executor options: " + why);
  if (Status s = validateAction(action); !s) return Status::Error("action '" + action.name + "': " + s.message());
  if (action.steps.empty()) return Status::Error("action '" + action.name + "' has no steps");
  if (options.collision_aware && (!context.world || !context.world->robot))
    return Status::Error("collision-aware IK needs the robot model and the scene (ExecutionWorld); none was given");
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
  if (!out.registration.complete() && !(context.partial && out.registration.status.ok()))
    return out.registration.toStatus();
  // A partial plan goes on without the unmatched landmarks: the steps relative to one are unreachable.
  std::map<std::string, std::string> not_found;
  for (const auto& u : out.registration.unmatched) not_found[u.name] = "cannot register " + u.text;

  // Step 3: locate each used landmark now, refined where possible.
  for (std::size_t i = 0; i < used.size(); ++i) {
    const registration::LandmarkPair* pair = out.registration.pairFor(used[i].name);
    if (!pair) continue;  // unmatched (a partial plan only)
    Landmark located = used[i];
    // The seen frame turned to the symmetry-equivalent yaw nearest the demonstration's
    // (landmark_symmetry.h), once, for execution and preview alike, before refinement:
    // the refiner starts from it, and it is what stays when refinement is not kept.
    YawResolution yaw;
    const Landmark now = options.resolve_symmetric_yaw
                             ? resolveSymmetricYaw(used[i], seen.at(pair->seen_index),
                                                   pairSymmetry(used[i], seen.at(pair->seen_index), options.symmetry),
                                                   &yaw)
                             : seen.at(pair->seen_index);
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
          // A round object's refined yaw is as arbitrary as its footprint's (ICP's
          // hypotheses and its fit cannot tell turns of a round object apart): keep the
          // demonstration's yaw and the refined position.
          if (yaw.symmetry == YawSymmetry::kContinuous) {
            const double again = yawBetween(refined, used[i].pose);
            located.pose = turnLandmark(located, again).pose;
            yaw.turn += again;
          }
        } else {
          note = "not refined: " + r.message();
        }
      }
    }
    out.located.push_back(std::move(located));
    out.refinement_notes.push_back(std::move(note));
    out.yaw_resolutions.push_back(yaw);
  }
  auto framePose = [&](const std::string& frame) -> Pose {
    for (const auto& l : out.located)
      if (l.name == frame) return l.pose;
    return Pose::Identity();  // the base (validateAction guarantees the frame exists)
  };

  // Step 4: absolute targets, then IK seeded by the previous step's solution.
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    std::array<Pose, 2> targets;
    for (Arm arm : kArms) {
      const ArmState& state = action.steps[k].arm(arm);
      targets[idx(arm)] = framePose(state.frame) * state.pose;
    }
    out.targets.push_back(targets);
  }
  std::map<std::string, std::string> matched;  // action landmark -> seen landmark
  for (const auto& p : out.registration.pairs) matched[p.action_name] = p.seen_name;

#if PBD_WITH_COLLISION
  // The collision scene: the world's obstacles and every seen object as its box.
  std::unique_ptr<planning::CollisionWorld> world;
  std::array<std::unique_ptr<planning::ArmCollisionChecker>, 2> checkers;
  std::array<std::vector<std::string>, 2> held;
  std::vector<double> scene_values;
  if (options.collision_aware) {
    const ExecutionWorld& w = *context.world;
    planning::CollisionOptions co;
    co.margin = options.collision_margin;
    world = std::make_unique<planning::CollisionWorld>(*w.robot, co);
    if (Status s = world->setJointPositions(w.joint_positions); !s) return Status::Error("collision scene: " + s.message());
    if (!w.robot->findLink(w.base_frame))
      return Status::Error("collision scene: the robot model has no link '" + w.base_frame + "'");
    const Pose root_base = world->linkPose(w.base_frame);
    for (const auto& [joint, q] : w.joint_positions) scene_values.push_back(q);
    for (const auto& o : w.obstacles) {
      if (Status s = world->addBox("obstacle " + o.name, root_base * o.pose, o.size); !s)
        return Status::Error("collision scene: obstacle '" + o.name + "': " + s.message());
      appendPose(o.pose, &scene_values);
      for (int i = 0; i < 3; ++i) scene_values.push_back(o.size[i]);
    }
    for (const auto& l : seen) {
      if (l.type != LandmarkType::kObject) continue;
      if (Status s = world->addBox(l.name, root_base * l.pose, l.dimensions); !s)
        return Status::Error("collision scene: landmark '" + l.name + "': " + s.message());
      appendPose(l.pose, &scene_values);
      for (int i = 0; i < 3; ++i) scene_values.push_back(l.dimensions[i]);
    }
    scene_values.push_back(options.collision_margin);
    for (Arm arm : kArms) {
      checkers[idx(arm)] = std::make_unique<planning::ArmCollisionChecker>(*world, *arms[idx(arm)].chain);
      // The gripper is taken to start open unless the first step's arm state says it
      // already holds something (closed before and at step 1).
      held[idx(arm)] = heldObjects(action, arm, seen, matched, out.targets, action.steps.front().arm(arm).gripper);
    }
  }
  // Places an arm's joints in the collision world (the other arm is an obstacle).
  auto placeArm = [&](Arm arm, const Eigen::VectorXd& q) -> Status {
    std::map<std::string, double> joints;
    const auto& names = arms[idx(arm)].chain->jointNames();
    for (std::size_t j = 0; j < names.size(); ++j) joints[names[j]] = q[static_cast<Eigen::Index>(j)];
    return world->setJointPositions(joints);
  };
#endif

  std::array<std::unique_ptr<planning::IkSolver>, 2> solvers;
  planning::IkOptions ik = options.ik;
  if (options.collision_aware)
    ik.solutions_to_compare = std::max(ik.solutions_to_compare, options.collision_solutions_to_compare);
  for (Arm arm : kArms) solvers[idx(arm)] = std::make_unique<planning::IkSolver>(*arms[idx(arm)].chain, ik);
  std::array<Eigen::VectorXd, 2> seed = start;
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    std::array<Eigen::VectorXd, 2> configuration;
    std::array<planning::IkResult, 2> results;
    std::array<bool, 2> from_cache = {false, false};
    std::array<std::string, 2> held_now;
    std::array<std::string, 2> unreachable;
    for (Arm arm : kArms) {
      const ArmState& state = action.steps[k].arm(arm);
      if (auto missing = not_found.find(state.frame); missing != not_found.end()) {
        unreachable[idx(arm)] = missing->second;  // no target: the configuration stays empty
        continue;
      }
      const Pose in_chain = arms[idx(arm)].chain_base.inverse(Eigen::Isometry) * out.targets[k][idx(arm)];
      std::uint64_t signature = 0;
      std::function<planning::IkResult(const Eigen::VectorXd&)> solve = [&](const Eigen::VectorXd& s) {
        return solvers[idx(arm)]->solve(in_chain, s);
      };
#if PBD_WITH_COLLISION
      if (options.collision_aware) {
        const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
        // The other arm where it is during this step: the right arm is solved first, so
        // it sees the left one at its previous keyframe; the left sees the right at k.
        if (Status s = placeArm(other, seed[idx(other)]); !s) return Status::Error("collision scene: " + s.message());
        held_now[idx(arm)] = held[idx(arm)][k];
        checkers[idx(arm)]->setIgnoredObject(held_now[idx(arm)]);
        std::vector<double> v = scene_values;
        for (int j = 0; j < seed[idx(other)].size(); ++j) v.push_back(seed[idx(other)][j]);
        signature = roundedSignature(v) ^ std::hash<std::string>{}(held_now[idx(arm)]);
        solve = [&](const Eigen::VectorXd& s) {
          return planning::solveCollisionFree(*solvers[idx(arm)], *checkers[idx(arm)], in_chain, s);
        };
      }
#endif
      const IkCacheKey key{action.name, k, arm, in_chain, signature};
      planning::IkResult r;
      std::optional<planning::IkResult> cached = context.cache ? context.cache->find(key) : std::nullopt;
      if (cached) {
        r = std::move(*cached);
        from_cache[idx(arm)] = true;
      } else {
        r = solve(seed[idx(arm)]);
        if (!r.success && state.joints.size() == static_cast<std::size_t>(seed[idx(arm)].size())) {
          // The joints recorded at demonstration are a second seed worth one more try.
          planning::IkResult again = solve(toVector(state.joints));
          if (again.success) r = std::move(again);
        }
        if (!r.success) {
          const std::string why =
              "no IK solution (" + std::string(planning::toString(r.reason)) + (r.message.empty() ? "" : ": " + r.message) + ")";
          if (!context.partial) return Status::Error(where(k, arm) + ": " + why);
          unreachable[idx(arm)] = why;  // the seed stays the last solution
          results[idx(arm)] = std::move(r);
          continue;
        }
        if (context.cache) context.cache->store(key, r);
      }
      configuration[idx(arm)] = r.q;
      seed[idx(arm)] = r.q;
      results[idx(arm)] = std::move(r);
    }
    out.configurations.push_back(configuration);
    out.ik.push_back(std::move(results));
    out.ik_from_cache.push_back(from_cache);
    out.held_objects.push_back(held_now);
    out.unreachable.push_back(unreachable);
  }
  for (const auto& u : out.unreachable)
    if (!u[0].empty() || !u[1].empty()) {  // a partial plan with nothing to time
      *plan = std::move(out);
      return Status::Ok();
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

  ExecutionPlan plan;
  if (Status s = planFromHere(action, seen, false, &plan); !s) return s;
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

Status KeyframeExecutor::planFromHere(const Action& action, const std::vector<Landmark>& seen, bool partial,
                                      ExecutionPlan* plan) {
  std::array<Eigen::VectorXd, 2> start;
  for (Arm arm : kArms) start[idx(arm)] = toVector(robot_.armJointPositions(arm));
  PlanningContext context;
  context.cache = &cache_;
  context.partial = partial;
  std::optional<ExecutionWorld> world;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    world = world_;
  }
  if (world) context.world = &*world;
  return planExecution(action, seen, start, arms_, refiner_, options_, context, plan);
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
