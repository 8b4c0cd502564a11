// The executor with real parts: the kinematic simulated PR2, NLopt IK on pbd's PR2
// URDF, the registration matchers, and the session engine on a real SQLite library.
#include "pbd/execution/keyframe_executor.h"

#include "pbd/execution/icp_refiner.h"
#include "pbd/execution/look_alikes.h"

#include <chrono>
#include <mutex>
#include <random>
#include <thread>

#include "pbd/core/action_library.h"
#include "pbd/core/frame_assignment.h"
#include "pbd/core/mirror.h"
#include "pbd/core/motion.h"
#include "pbd/core/session.h"
#include "pbd/planning/collision.h"
#include "pbd/planning/kinematics.h"
#include "pbd/sim/sim_robot.h"
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// Forwards to the simulated robot and keeps every trajectory it was sent.
class RecordingRobot : public Robot {
 public:
  explicit RecordingRobot(sim::SimRobot& r) : robot(r) {}
  Pose endEffectorPose(Arm a) const override { return robot.endEffectorPose(a); }
  std::vector<double> armJointPositions(Arm a) const override { return robot.armJointPositions(a); }
  bool isArmStiff(Arm a) const override { return robot.isArmStiff(a); }
  Status setArmStiff(Arm a, bool s) override { return robot.setArmStiff(a, s); }
  GripperState gripperState(Arm a) const override { return robot.gripperState(a); }
  Status setGripper(Arm a, GripperState g) override { return robot.setGripper(a, g); }
  bool gripperIdle(Arm a) const override { return robot.gripperIdle(a); }
  Status followTrajectory(const TwoArmTrajectory& t) override {
    {
      std::lock_guard<std::mutex> lock(mutex);
      sent.push_back(t);
    }
    return robot.followTrajectory(t);
  }
  void stopMotion() override { robot.stopMotion(); }
  bool isMoving() const override { return robot.isMoving(); }
  void gesture(GazeGesture g) override { robot.gesture(g); }

  sim::SimRobot& robot;
  std::mutex mutex;
  std::vector<TwoArmTrajectory> sent;
};

Eigen::VectorXd joints(const Robot& robot, Arm arm) {
  const auto q = robot.armJointPositions(arm);
  return Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
}

class ExecutorTest : public ::testing::Test {
 public:
  void SetUp() override {
    sim::SimRobotOptions o;
    o.real_time_factor = 0.0;  // as fast as possible
    o.gripper_motion_time = 0.0;
    ASSERT_TRUE(sim::SimRobot::create(o, &sim).ok());
    robot = std::make_unique<RecordingRobot>(*sim);
    for (Arm arm : kArms) kinematics[static_cast<std::size_t>(arm)] = {&sim->armChain(arm), sim->torsoPose()};
  }

  // The end-effector pose (base frame) of the right arm at configuration q.
  Pose rightPoseAt(const Eigen::VectorXd& q) const {
    planning::ChainData data(sim->armChain(Arm::kRight));
    planning::forwardKinematics(sim->armChain(Arm::kRight), data, q);
    return sim->torsoPose() * data.tip;
  }

  Pose leftPoseAt(const Eigen::VectorXd& q) const {
    planning::ChainData data(sim->armChain(Arm::kLeft));
    planning::forwardKinematics(sim->armChain(Arm::kLeft), data, q);
    return sim->torsoPose() * data.tip;
  }

  // The sponge as seen now (another name, where it was demonstrated).
  static Landmark now(const Action& a) {
    Landmark l = a.landmarks[0];
    l.name = "object 1";
    return l;
  }

 public:
  // A pick demonstrated relative to a sponge on the table: approach, grasp (close),
  // lift. The left arm stays where it is (absolute).
  Action pickAction() {
    Action a;
    a.name = "pick sponge";
    Landmark sponge = makeObjectLandmark("sponge", makePose(0.6, -0.25, 0.72, 0, 0, 0.3), {0.09, 0.14, 0.045},
                                         {Eigen::Vector3f(0.01f, 0.02f, 0.02f)});
    a.landmarks = {sponge};
    Eigen::VectorXd q(7);
    const Pose left = sim->endEffectorPose(Arm::kLeft);
    const std::vector<Eigen::VectorXd> demo = {
        (Eigen::VectorXd(7) << -0.4, 0.3, -0.6, -1.3, 0.2, -0.9, 0.1).finished(),
        (Eigen::VectorXd(7) << -0.35, 0.4, -0.6, -1.2, 0.2, -1.0, 0.1).finished(),
        (Eigen::VectorXd(7) << -0.35, 0.2, -0.6, -1.4, 0.2, -0.8, 0.1).finished()};
    const GripperState grips[] = {GripperState::kOpen, GripperState::kClosed, GripperState::kClosed};
    for (std::size_t k = 0; k < demo.size(); ++k) {
      Step s;
      s.arm(Arm::kRight).frame = "sponge";
      s.arm(Arm::kRight).pose = expressInFrame(rightPoseAt(demo[k]), sponge.pose);
      s.arm(Arm::kRight).gripper = grips[k];
      s.arm(Arm::kLeft).pose = left;
      a.steps.push_back(s);
    }
    return a;
  }

  std::unique_ptr<sim::SimRobot> sim;
  std::unique_ptr<RecordingRobot> robot;
  std::array<ArmKinematics, 2> kinematics;
};


TEST_F(ExecutorTest, RunsAnActionRelativeToAMovedLandmark) {
  const Action action = pickAction();
  // The sponge moved 6 cm and turned 20 degrees since the demonstration.
  Landmark now = action.landmarks[0];
  now.name = "object 1";
  now.pose = makePose(0.62, -0.20, 0.72, 0, 0, 0.3 + 20.0 * M_PI / 180.0);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  std::vector<ExecutionProgress> seen_progress;
  std::vector<std::array<Pose, 2>> at_keyframes;
  executor.setProgressListener([&](const ExecutionProgress& p) {
    seen_progress.push_back(p);
    // When the gripper phase or the next move starts, both arms are at the keyframe.
    if (p.phase != ExecutionProgress::Phase::kMoving || p.step > 1)
      at_keyframes.push_back({robot->endEffectorPose(Arm::kRight), robot->endEffectorPose(Arm::kLeft)});
  });
  ASSERT_THAT(executor.start(action, {now}, nullptr), IsOk());
  const ExecutionReport report = executor.wait();
  EXPECT_EQ(report.outcome, ExecutionReport::Outcome::kCompleted) << report.message;
  // Final pose: T(phi_e) * theta_f of the last step, to IK tolerance.
  const Pose expected = now.pose * action.steps.back().arm(Arm::kRight).pose;
  EXPECT_POSE_NEAR(expected, robot->endEffectorPose(Arm::kRight), 2e-5, 2e-4);
  EXPECT_POSE_NEAR(action.steps.back().arm(Arm::kLeft).pose, robot->endEffectorPose(Arm::kLeft), 2e-5, 2e-4);
  EXPECT_EQ(robot->gripperState(Arm::kRight), GripperState::kClosed);
  // Every keyframe reached by both arms before anything else happens.
  ASSERT_GE(at_keyframes.size(), action.steps.size());
  const auto plan = executor.lastPlan();
  ASSERT_TRUE(plan.has_value());
  EXPECT_EQ(plan->registration.pairs.size(), 1u);
  EXPECT_POSE_NEAR(plan->targets[0][0], at_keyframes[0][0], 2e-5, 2e-4);
  EXPECT_POSE_NEAR(plan->targets[0][1], at_keyframes[0][1], 2e-5, 2e-4);
  EXPECT_EQ(seen_progress.back().phase, ExecutionProgress::Phase::kFinished);
}

TEST_F(ExecutorTest, CommandedMotionRespectsVelocityAndAccelerationLimits) {
  const Action action = pickAction();
  ExecutorOptions options;
  KeyframeExecutor executor(*robot, kinematics, nullptr, options);
  ASSERT_THAT(executor.start(action, {action.landmarks[0]}, nullptr), IsOk());
  ASSERT_EQ(executor.wait().outcome, ExecutionReport::Outcome::kCompleted);
  ASSERT_EQ(robot->sent.size(), action.steps.size());
  for (const auto& t : robot->sent) {
    for (int arm = 0; arm < 2; ++arm) {
      const auto& chain = sim->armChain(static_cast<Arm>(arm));
      const Eigen::VectorXd vmax = options.timing.velocity_scale * chain.velocityLimits();
      const double amax = options.timing.acceleration_scale * options.max_joint_acceleration;
      for (std::size_t i = 0; i < t.times.size(); ++i) {
        ASSERT_TRUE((t.velocities[arm][i].cwiseAbs().array() <= vmax.array() + 1e-9).all()) << "sample " << i;
        if (i + 1 < t.times.size()) {
          const double dt = t.times[i + 1] - t.times[i];
          const Eigen::VectorXd a = (t.velocities[arm][i + 1] - t.velocities[arm][i]) / dt;
          ASSERT_LE(a.cwiseAbs().maxCoeff(), amax + 1e-6) << "sample " << i;
        }
      }
    }
  }
}

TEST_F(ExecutorTest, UnmatchedLandmarkIsNamedAndNothingMoves) {
  const Action action = pickAction();
  const Eigen::VectorXd before = joints(*robot, Arm::kRight);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  Landmark marker = makeMarkerLandmark("marker 3", makePose(0.7, 0, 0.72), 3);
  ExecutionFailure refused = ExecutionFailure::kNone;
  EXPECT_THAT(executor.start(action, {marker}, nullptr, &refused), IsErrorWith(HasSubstr("sponge")));
  EXPECT_EQ(refused, ExecutionFailure::kNotRegistered) << toString(refused);
  EXPECT_TRUE(robot->sent.empty());
  EXPECT_TRUE(joints(*robot, Arm::kRight).isApprox(before, 0.0));
}

TEST_F(ExecutorTest, UnreachableStepIsNamedAndNothingMoves) {
  const Action action = pickAction();
  Landmark far = action.landmarks[0];
  far.pose = makePose(2.5, -0.25, 0.72, 0, 0, 0.3);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  ExecutionFailure refused = ExecutionFailure::kNone;
  EXPECT_THAT(executor.start(action, {far}, nullptr, &refused),
              IsErrorWith(HasSubstr("step 1, right arm: no IK solution")));
  EXPECT_EQ(refused, ExecutionFailure::kIkOutOfReach) << toString(refused);
  EXPECT_TRUE(robot->sent.empty());
  // Where it is reachable the same executor starts, and the cause is cleared.
  EXPECT_THAT(executor.start(action, {action.landmarks[0]}, nullptr, &refused), IsOk());
  EXPECT_EQ(refused, ExecutionFailure::kNone) << toString(refused);
  const ExecutionReport report = executor.wait();
  EXPECT_EQ(report.outcome, ExecutionReport::Outcome::kCompleted) << report.message;
  EXPECT_EQ(report.failure, ExecutionFailure::kNone) << toString(report.failure);
}

TEST_F(ExecutorTest, StopPreemptsAndTheArmsStayStill) {
  sim::SimRobotOptions o;
  o.real_time_factor = 1.0;
  std::unique_ptr<sim::SimRobot> slow;
  ASSERT_TRUE(sim::SimRobot::create(o, &slow).ok());
  robot = std::make_unique<RecordingRobot>(*slow);
  sim = std::move(slow);
  for (Arm arm : kArms) kinematics[static_cast<std::size_t>(arm)] = {&sim->armChain(arm), sim->torsoPose()};
  const Action action = pickAction();
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  ExecutionReport finished;
  bool called = false;
  ASSERT_THAT(executor.start(action, {action.landmarks[0]},
                             [&](const ExecutionReport& r) {
                               finished = r;
                               called = true;
                             }),
              IsOk());
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  const auto t0 = std::chrono::steady_clock::now();
  executor.stop();
  const ExecutionReport report = executor.wait();
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(report.outcome, ExecutionReport::Outcome::kStopped);
  EXPECT_EQ(report.failure, ExecutionFailure::kStopped) << toString(report.failure);
  EXPECT_FALSE(robot->isMoving());
  const Eigen::VectorXd held = joints(*robot, Arm::kRight);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(joints(*robot, Arm::kRight).isApprox(held, 0.0));
  EXPECT_LT(latency, 0.5);  // generous: a loaded CI machine; the design bound is one control period
  for (int i = 0; i < 100 && !called; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(called);
  EXPECT_EQ(finished.outcome, ExecutionReport::Outcome::kStopped);
}

TEST_F(ExecutorTest, ARefinementThatCannotBeTrustedKeepsTheSeenPoseAndSaysWhy) {
  // The demonstration kept one point of the sponge: ICP has nothing to align, so the
  // executor goes on with the box seen now, and the plan says why.
  const Action action = pickAction();
  Landmark seen = now(action);
  seen.pose = makePose(0.02, 0.01, 0) * seen.pose;
  seen.points = {Eigen::Vector3f(0.01f, 0.0f, 0.02f), Eigen::Vector3f(-0.01f, 0.0f, 0.02f)};
  IcpObjectRefiner refiner;
  ExecutionPlan plan;
  ASSERT_THAT(planExecution(action, {seen}, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)}, kinematics,
                            &refiner, ExecutorOptions{}, &plan),
              IsOk());
  ASSERT_EQ(plan.located.size(), 1u);
  EXPECT_POSE_NEAR(seen.pose, plan.located[0].pose);
  EXPECT_THAT(plan.refinement_notes[0], HasSubstr("not refined"));
  EXPECT_THAT(plan.refinement_notes[0], HasSubstr("sponge"));
  EXPECT_POSE_NEAR(seen.pose * action.steps[0].arm(Arm::kRight).pose, plan.targets[0][0]);
}

TEST_F(ExecutorTest, OptionsAreChecked) {
  pbd::test::expectOptionChecked(ExecutorOptions{}, [](ExecutorOptions& o) { o.control_period = 0.0; },
                                 "control_period");
  pbd::test::expectOptionChecked(ExecutorOptions{}, [](ExecutorOptions& o) { o.matching.matcher = "telepathy"; },
                                 "telepathy");
  pbd::test::expectOptionChecked(ExecutorOptions{}, [](ExecutorOptions& o) { o.collision_solutions_to_compare = 0; },
                                 "collision_solutions_to_compare");
}

// The right arm of pickAction() and a left arm that moves as well (the PR2's arms
// mirror each other: pan, upper-arm roll, forearm roll and wrist roll change sign).
Action twoArmAction(ExecutorTest& t) {
  Action a = t.pickAction();
  const std::vector<Eigen::VectorXd> left = {
      (Eigen::VectorXd(7) << 0.5, 0.2, 0.7, -1.5, -0.3, -0.7, 0.2).finished(),
      (Eigen::VectorXd(7) << 0.3, 0.3, 0.5, -1.1, -0.1, -0.9, -0.4).finished(),
      (Eigen::VectorXd(7) << 0.6, 0.1, 0.9, -1.7, -0.4, -0.5, 0.6).finished()};
  for (std::size_t k = 0; k < a.steps.size(); ++k) a.steps[k].arm(Arm::kLeft).pose = t.leftPoseAt(left[k]);
  return a;
}

TEST_F(ExecutorTest, BothArmsReachEveryKeyframeWithinOneControlPeriod) {
  const Action action = twoArmAction(*this);
  ExecutorOptions options;
  KeyframeExecutor executor(*robot, kinematics, nullptr, options);
  ASSERT_THAT(executor.start(action, {action.landmarks[0]}, nullptr), IsOk());
  ASSERT_EQ(executor.wait().outcome, ExecutionReport::Outcome::kCompleted);
  ASSERT_EQ(robot->sent.size(), action.steps.size());
  int moving_segments = 0;
  for (const auto& t : robot->sent) {
    // When each arm arrives: the first sample from which it stays at the segment's end
    // (1e-9 rad). An arm that does not move in a segment arrives at its start.
    std::array<double, 2> arrival{};
    std::array<bool, 2> moved{};
    for (int arm = 0; arm < 2; ++arm) {
      const auto& q = t.positions[arm];
      const Eigen::VectorXd end = q.back();
      std::size_t i = q.size() - 1;
      while (i > 0 && (q[i - 1] - end).cwiseAbs().maxCoeff() <= 1e-9) --i;
      arrival[arm] = t.times[i];
      moved[arm] = (q.front() - end).cwiseAbs().maxCoeff() > 1e-6;
    }
    if (moved[0] && moved[1]) {
      ++moving_segments;
      EXPECT_LE(std::abs(arrival[0] - arrival[1]), options.control_period + 1e-9);
    }
  }
  EXPECT_GE(moving_segments, 2);  // the test has both arms moving to most keyframes
  // And the robot is where the plan says, both arms.
  const auto plan = executor.lastPlan();
  ASSERT_TRUE(plan.has_value());
  EXPECT_POSE_NEAR(plan->targets.back()[0], robot->endEffectorPose(Arm::kRight), 2e-5, 2e-4);
  EXPECT_POSE_NEAR(plan->targets.back()[1], robot->endEffectorPose(Arm::kLeft), 2e-5, 2e-4);
}

TEST_F(ExecutorTest, ContinuousJointsNeverTurnMoreThanHalfARevolutionPerSegment) {
  // The right wrist starts near +pi; step 1's wrist roll is just past -pi. The short
  // way round is a small turn through pi, not almost a full turn back.
  Action action = pickAction();
  Eigen::VectorXd start = joints(*robot, Arm::kRight);
  start[6] = 3.0;
  sim->setArmStiff(Arm::kRight, false);
  ASSERT_THAT(sim->moveArmByHand(Arm::kRight, start), IsOk());
  Eigen::VectorXd q1 = (Eigen::VectorXd(7) << -0.4, 0.3, -0.6, -1.3, 0.2, -0.9, -3.0).finished();
  action.steps.resize(1);
  action.steps[0].arm(Arm::kRight).frame = "sponge";
  action.steps[0].arm(Arm::kRight).pose = expressInFrame(rightPoseAt(q1), action.landmarks[0].pose);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  ASSERT_THAT(executor.start(action, {action.landmarks[0]}, nullptr), IsOk());
  ASSERT_EQ(executor.wait().outcome, ExecutionReport::Outcome::kCompleted);
  const auto& chain = sim->armChain(Arm::kRight);
  int continuous = 0;
  for (const auto& t : robot->sent)
    for (int j = 0; j < chain.numJoints(); ++j) {
      if (!chain.isContinuous(j)) continue;
      ++continuous;
      double travel = 0;
      const auto& q = t.positions[0];
      for (std::size_t i = 1; i < q.size(); ++i) travel += std::abs(q[i][j] - q[i - 1][j]);
      EXPECT_LE(travel, M_PI + 1e-9) << chain.jointNames()[static_cast<std::size_t>(j)];
    }
  EXPECT_GE(continuous, 2);  // forearm and wrist roll
  EXPECT_POSE_NEAR(now(action).pose * action.steps[0].arm(Arm::kRight).pose, robot->endEffectorPose(Arm::kRight), 2e-5,
                   2e-4);
}

TEST_F(ExecutorTest, ShowingThenRunningSolvesIkOnceAndMovedLandmarksSolveAgain) {
  const Action action = twoArmAction(*this);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  const std::size_t solves = 2 * action.steps.size();
  ExecutionPlan shown;
  ASSERT_THAT(executor.plan(action, {action.landmarks[0]}, &shown), IsOk());
  EXPECT_EQ(executor.ikCacheStats().misses, solves);
  EXPECT_EQ(executor.ikCacheStats().hits, 0u);
  EXPECT_TRUE(robot->sent.empty());  // showing moves nothing
  ASSERT_THAT(executor.start(action, {action.landmarks[0]}, nullptr), IsOk());
  ASSERT_EQ(executor.wait().outcome, ExecutionReport::Outcome::kCompleted);
  EXPECT_EQ(executor.ikCacheStats().hits, solves);
  const auto ran = executor.lastPlan();
  ASSERT_TRUE(ran.has_value());
  for (std::size_t k = 0; k < action.steps.size(); ++k)
    for (int arm = 0; arm < 2; ++arm) {
      EXPECT_TRUE(ran->ik_from_cache[k][static_cast<std::size_t>(arm)]);
      EXPECT_TRUE(ran->configurations[k][static_cast<std::size_t>(arm)].isApprox(
          shown.configurations[k][static_cast<std::size_t>(arm)], 0.0));
    }
  // The sponge moved 2 cm: the right arm's steps (relative to it) are solved again, the
  // left arm's absolute steps are still valid.
  Landmark moved = action.landmarks[0];
  moved.pose = makePose(0.02, 0, 0) * moved.pose;
  ExecutionPlan again;
  ASSERT_THAT(executor.plan(action, {moved}, &again), IsOk());
  EXPECT_EQ(executor.ikCacheStats().misses, solves + action.steps.size());
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    EXPECT_FALSE(again.ik_from_cache[k][0]);
    EXPECT_TRUE(again.ik_from_cache[k][1]);
  }
  EXPECT_POSE_NEAR(moved.pose * action.steps[0].arm(Arm::kRight).pose, again.targets[0][0]);
}

TEST_F(ExecutorTest, APlanRecordsWhatEachStageCostAndTheStagesFitInItsTotal) {
  const Action action = twoArmAction(*this);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  EXPECT_FALSE(executor.lastPlanTimings().has_value());
  ExecutionPlan plan;
  ASSERT_THAT(executor.plan(action, {action.landmarks[0]}, &plan), IsOk());
  const PlanTimings& t = plan.timings;
  ASSERT_EQ(t.ik.size(), action.steps.size());
  EXPECT_EQ(t.refinement.size(), plan.located.size());
  EXPECT_EQ(t.ik_solved, static_cast<int>(2 * action.steps.size()));
  EXPECT_EQ(t.ik_cached, 0);
  StageTime sum = t.registration;
  for (const auto& r : t.refinement) sum += r;
  for (const auto& step : t.ik)
    for (const auto& arm : step) {
      EXPECT_GT(arm.wall_ms, 0.0);  // every arm was solved
      sum += arm;
    }
  sum += t.trajectory;
  EXPECT_GT(t.trajectory.wall_ms, 0.0);
  EXPECT_LE(sum.wall_ms, t.total.wall_ms);
  EXPECT_LE(sum.cpu_ms, t.total.cpu_ms);
  // The executor keeps the last planning's times; the same plan again comes from the cache.
  ASSERT_TRUE(executor.lastPlanTimings().has_value());
  EXPECT_DOUBLE_EQ(executor.lastPlanTimings()->total.wall_ms, t.total.wall_ms);
  ASSERT_THAT(executor.preview(action, {action.landmarks[0]}, &plan), IsOk());
  EXPECT_EQ(plan.timings.ik_cached, static_cast<int>(2 * action.steps.size()));
  EXPECT_EQ(executor.lastPlanTimings()->ik_cached, plan.timings.ik_cached);
}

TEST_F(ExecutorTest, PreviewPlansEveryStepAndSaysWhyAStepCannotRun) {
  const Action action = pickAction();  // right arm relative to the sponge, left arm absolute
  const std::size_t n = action.steps.size();
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  // Everything reachable: the preview is the plan, and its solutions are cached for it.
  ExecutionPlan preview;
  ASSERT_THAT(executor.preview(action, {now(action)}, &preview), IsOk());
  ASSERT_EQ(preview.unreachable.size(), n);
  ExecutionPlan planned;
  ASSERT_THAT(executor.plan(action, {now(action)}, &planned), IsOk());
  EXPECT_GT(preview.trajectory.numKeyframes(), 0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t arm = 0; arm < 2; ++arm) {
      EXPECT_EQ(preview.unreachable[k][arm], "");
      EXPECT_TRUE(planned.ik_from_cache[k][arm]);
      EXPECT_TRUE(preview.configurations[k][arm].isApprox(planned.configurations[k][arm], 0.0));
    }
  EXPECT_POSE_NEAR(now(action).pose * action.steps[1].arm(Arm::kRight).pose,
                   rightPoseAt(preview.configurations[1][0]), 2e-5, 2e-4);

  // The sponge 0.7 m further away: the plan fails at the first step, the preview goes on
  // and says why for every right-arm step; the absolute left arm still has its solutions.
  Landmark far = now(action);
  far.pose = makePose(0.7, 0, 0) * far.pose;
  EXPECT_THAT(executor.plan(action, {far}, &planned), IsErrorWith(HasSubstr("step 1, right arm: no IK solution")));
  ASSERT_THAT(executor.preview(action, {far}, &preview), IsOk());
  ASSERT_EQ(preview.unreachable.size(), n);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_THAT(preview.unreachable[k][0], HasSubstr("no IK solution")) << "step " << k + 1;
    EXPECT_EQ(preview.configurations[k][0].size(), 0);
    EXPECT_FALSE(preview.ik[k][0].success);
    EXPECT_EQ(preview.unreachable[k][1], "");
    EXPECT_POSE_NEAR(action.steps[k].arm(Arm::kLeft).pose, leftPoseAt(preview.configurations[k][1]), 2e-5, 2e-4);
  }
  EXPECT_EQ(preview.trajectory.numKeyframes(), 0);  // nothing to run

  // The sponge not seen at all: its steps are unreachable with the registration's reason.
  EXPECT_THAT(executor.plan(action, {}, &planned), IsErrorWith(HasSubstr("sponge")));
  ASSERT_THAT(executor.preview(action, {}, &preview), IsOk());
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_THAT(preview.unreachable[k][0], HasSubstr("cannot register landmark 'sponge'"));
    EXPECT_EQ(preview.unreachable[k][1], "");
  }
  EXPECT_TRUE(preview.located.empty());
  EXPECT_TRUE(robot->sent.empty());  // previews move nothing
}

// A plate (round: its points fill a disc) and the pick action's steps demonstrated
// relative to it, a few cm off its centre.
Action plateAction(const Action& pick, Landmark* plate_out) {
  std::vector<Eigen::Vector3f> disc;
  for (double x = -0.11; x <= 0.11; x += 0.004)
    for (double y = -0.11; y <= 0.11; y += 0.004)
      if (std::hypot(x, y) <= 0.11) disc.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.01f);
  const Landmark plate = makeObjectLandmark("plate", makePose(0.62, -0.22, 0.71, 0, 0, 0.4), {0.22, 0.22, 0.025}, disc);
  Action a = pick;
  a.name = "place over plate";
  a.landmarks = {plate};
  const Pose sponge = pick.landmarks[0].pose;
  for (auto& s : a.steps) {
    s.arm(Arm::kRight).frame = "plate";
    s.arm(Arm::kRight).pose = expressInFrame(sponge * s.arm(Arm::kRight).pose, plate.pose);
  }
  *plate_out = plate;
  return a;
}

TEST_F(ExecutorTest, AStepRelativeToARoundPlateStaysPutWhateverYawThePlateIsSeenAt) {
  Landmark plate;
  const Action action = plateAction(pickAction(), &plate);
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  double worst_unresolved = 0.0;
  for (int i = 0; i < 6; ++i) {
    // Seen 1 cm away, its footprint's frame at a random yaw (the points of a disc look the same).
    Landmark seen = plate;
    seen.name = "object 1";
    seen.pose = makePose(0.63, -0.22, 0.71, 0, 0, yaw(rng));
    // Where the demonstration put the steps: the demonstration's yaw at the seen position.
    Pose expected_frame = plate.pose;
    expected_frame.translation() = seen.pose.translation();
    ExecutionPlan preview, planned;
    ASSERT_THAT(executor.preview(action, {seen}, &preview), IsOk());
    ASSERT_THAT(executor.plan(action, {seen}, &planned), IsOk()) << "yaw " << seen.pose.linear()(0, 0);
    ASSERT_EQ(planned.yaw_resolutions.size(), 1u);
    EXPECT_EQ(planned.yaw_resolutions[0].symmetry, YawSymmetry::kContinuous);
    for (std::size_t k = 0; k < action.steps.size(); ++k) {
      const Pose expected = expected_frame * action.steps[k].arm(Arm::kRight).pose;
      EXPECT_POSE_NEAR(expected, planned.targets[k][0], 1e-9, 1e-9);
      EXPECT_POSE_NEAR(expected, preview.targets[k][0], 1e-9, 1e-9);
    }
    // Without the resolution the same steps turn with the seen frame.
    ExecutorOptions off;
    off.resolve_symmetric_yaw = false;
    PlanningContext partial;
    partial.partial = true;
    ExecutionPlan unresolved;
    ASSERT_THAT(planExecution(action, {seen}, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)}, kinematics,
                              nullptr, off, partial, &unresolved),
                IsOk());
    EXPECT_POSE_NEAR(seen.pose * action.steps[0].arm(Arm::kRight).pose, unresolved.targets[0][0], 1e-9, 1e-9);
    worst_unresolved = std::max(worst_unresolved, (unresolved.targets[0][0].translation() -
                                                   (expected_frame * action.steps[0].arm(Arm::kRight).pose).translation())
                                                      .norm());
  }
  EXPECT_GT(worst_unresolved, 0.02) << "the test's yaws must move an unresolved target";
}

TEST_F(ExecutorTest, ARoundPlateRefinedByIcpKeepsTheDemonstrationYaw) {
  Landmark plate;
  const Action action = plateAction(pickAction(), &plate);
  IcpObjectRefiner refiner;
  KeyframeExecutor executor(*robot, kinematics, &refiner, ExecutorOptions{});
  for (double yaw : {-2.5, 1.2}) {
    Landmark seen = plate;
    seen.name = "object 1";
    seen.pose = makePose(0.625, -0.215, 0.71, 0, 0, yaw);
    ExecutionPlan planned;
    ASSERT_THAT(executor.plan(action, {seen}, &planned), IsOk());
    ASSERT_EQ(planned.located.size(), 1u);
    EXPECT_EQ(planned.refinement_notes[0], "refined");
    // Yaw: the demonstration's, whatever ICP's hypotheses chose; position: the seen one
    // (the same disc of points, so ICP has nothing to move).
    EXPECT_TRUE(planned.located[0].pose.linear().isApprox(plate.pose.linear(), 1e-9));
    EXPECT_LT((planned.located[0].pose.translation() - seen.pose.translation()).norm(), 1e-3);
  }
}

TEST_F(ExecutorTest, ABoxSeenHalfTurnedKeepsItsStepsAndOneTurned60DegreesTurnsThem) {
  const Action action = pickAction();  // the sponge: 9 x 14 cm, a half-turn symmetry
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  const Pose demo = action.landmarks[0].pose;
  Landmark seen = now(action);
  seen.pose = demo * makePose(0, 0, 0, 0, 0, M_PI);
  ExecutionPlan planned;
  ASSERT_THAT(executor.plan(action, {seen}, &planned), IsOk());
  EXPECT_EQ(planned.yaw_resolutions[0].symmetry, YawSymmetry::kHalfTurn);
  for (std::size_t k = 0; k < action.steps.size(); ++k)
    EXPECT_POSE_NEAR(demo * action.steps[k].arm(Arm::kRight).pose, planned.targets[k][0], 1e-9, 1e-9);
  // A real turn of 60 deg: the steps turn with the box (previewed: whether the arm
  // reaches them is not the point).
  seen.pose = makePose(0.01, 0, 0) * demo * makePose(0, 0, 0, 0, 0, 60 * M_PI / 180);
  ASSERT_THAT(executor.preview(action, {seen}, &planned), IsOk());
  EXPECT_EQ(planned.yaw_resolutions[0].turn, 0.0);
  for (std::size_t k = 0; k < action.steps.size(); ++k)
    EXPECT_POSE_NEAR(seen.pose * action.steps[k].arm(Arm::kRight).pose, planned.targets[k][0], 1e-9, 1e-9);
}

class CollisionAwareExecutorTest : public ExecutorTest {
 protected:
  void SetUp() override {
    ExecutorTest::SetUp();
    ASSERT_THAT(planning::RobotModel::fromUrdfFile(sim->options().urdf_path, &model), IsOk());
    world.robot = &model;
    world.joint_positions = {{"torso_lift_joint", sim->options().torso_height}};
    // A table whose top is 2 cm below the sponge's bottom (0.72 - 0.0225 - 0.02 m).
    world.obstacles = {{"table", makePose(0.75, 0, 0.6775 - 0.015), Eigen::Vector3d(0.6, 1.2, 0.03)}};
    options.collision_aware = true;
  }
  planning::RobotModel model;
  ExecutionWorld world;
  ExecutorOptions options;
};

TEST_F(CollisionAwareExecutorTest, SolutionsKeepTheMarginExceptFromTheHeldObject) {
  const Action action = pickAction();
  const std::vector<Landmark> seen = {now(action)};
  ExecutionPlan plan;
  ASSERT_THAT(planExecution(action, seen, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)}, kinematics,
                            nullptr, options, PlanningContext{nullptr, &world}, &plan),
              IsOk());
  // Step 1 approaches with the hand open: nothing held. Steps 2 and 3 close on the sponge.
  EXPECT_EQ(plan.held_objects[0][0], "");
  EXPECT_EQ(plan.held_objects[1][0], seen[0].name);
  EXPECT_EQ(plan.held_objects[2][0], seen[0].name);
  // An independent check of every solution in the same scene.
  planning::CollisionWorld cw(model);
  ASSERT_THAT(cw.setJointPositions(world.joint_positions), IsOk());
  const Pose root_base = cw.linkPose("base_link");
  ASSERT_THAT(cw.addBox("table", root_base * world.obstacles[0].pose, world.obstacles[0].size), IsOk());
  ASSERT_THAT(cw.addBox(seen[0].name, root_base * seen[0].pose, seen[0].dimensions), IsOk());
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    std::map<std::string, double> left;
    const auto& names = sim->armChain(Arm::kLeft).jointNames();
    for (std::size_t j = 0; j < names.size(); ++j) left[names[j]] = plan.configurations[k][1][static_cast<Eigen::Index>(j)];
    ASSERT_THAT(cw.setJointPositions(left), IsOk());
    planning::ArmCollisionChecker checker(cw, sim->armChain(Arm::kRight));
    checker.setIgnoredObject(plan.held_objects[k][0]);
    std::string what;
    EXPECT_FALSE(checker.inCollision(plan.configurations[k][0], /*with_margin=*/false, &what))
        << "step " << k + 1 << ": " << what;
  }
}

TEST_F(CollisionAwareExecutorTest, AStepInsideAnObstacleIsRefusedNamingStepArmAndCollision) {
  const Action action = pickAction();
  // A box over the whole approach region of step 1 (not held: the hand is open there).
  const Pose approach = now(action).pose * action.steps[0].arm(Arm::kRight).pose;
  world.obstacles.push_back({"crate", approach, Eigen::Vector3d(0.3, 0.3, 0.3)});
  ExecutionPlan refused;
  ExecutionFailure failure = ExecutionFailure::kNone;
  ASSERT_THAT(
      planExecution(action, {now(action)}, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)}, kinematics,
                    nullptr, options, PlanningContext{nullptr, &world}, &refused, &failure),
      IsErrorWith(AllOf(HasSubstr("step 1, right arm"), HasSubstr("collision"))));
  EXPECT_EQ(failure, ExecutionFailure::kIkCollision) << toString(failure);
  // Without collision awareness the same step is reachable.
  options.collision_aware = false;
  ExecutionPlan plan;
  EXPECT_THAT(planExecution(action, {now(action)}, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)},
                            kinematics, nullptr, options, PlanningContext{nullptr, &world}, &plan),
              IsOk());
}

// One absolute step of the right arm: the gripper pointing straight down (wrist x
// along -z) with its tool point (0.18 m ahead of the wrist, the fingertips' centre)
// `tool_height` above the fixture's table top at (0.6, -0.25). The left arm stays.
Action reachDownAction(sim::SimRobot& sim, double tool_height) {
  Action a;
  a.name = "reach down";
  Step s;
  const double table_top = 0.6775;
  s.arm(Arm::kRight).pose = makePose(0.6, -0.25, table_top + tool_height + 0.18, 0, M_PI / 2, 0);
  s.arm(Arm::kLeft).pose = sim.endEffectorPose(Arm::kLeft);
  a.steps.push_back(s);
  return a;
}

TEST_F(CollisionAwareExecutorTest, AnApproachThroughTheTableIsRefusedAndOneAboveItIsNot) {
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  // Fingertips 3 cm into the table top: reachable for the arm, refused with the table
  // in the scene, and the report names the step, the arm and the collision.
  const Action through = reachDownAction(*sim, -0.03);
  ExecutionPlan plan;
  EXPECT_THAT(planExecution(through, {}, start, kinematics, nullptr, options, PlanningContext{nullptr, &world}, &plan),
              IsErrorWith(AllOf(HasSubstr("step 1, right arm"), HasSubstr("collision"))));
  ExecutorOptions blind = options;
  blind.collision_aware = false;
  ASSERT_THAT(planExecution(through, {}, start, kinematics, nullptr, blind, PlanningContext{nullptr, &world}, &plan),
              IsOk());
  // The executor refuses it too, before anything moves.
  KeyframeExecutor executor(*robot, kinematics, nullptr, options);
  ASSERT_THAT(executor.setWorld(world), IsOk());
  EXPECT_THAT(executor.start(through, {}, nullptr), IsErrorWith(HasSubstr("collision")));
  EXPECT_TRUE(robot->sent.empty());
  // 5 cm above the table the same approach is planned, and its solution clears the
  // table by the margin in an independent check.
  const Action above = reachDownAction(*sim, 0.05);
  ASSERT_THAT(planExecution(above, {}, start, kinematics, nullptr, options, PlanningContext{nullptr, &world}, &plan),
              IsOk());
  planning::CollisionWorld cw(model);
  ASSERT_THAT(cw.setJointPositions(world.joint_positions), IsOk());
  ASSERT_THAT(cw.addBox("table", cw.linkPose("base_link") * world.obstacles[0].pose, world.obstacles[0].size), IsOk());
  std::map<std::string, double> left;
  const auto& names = sim->armChain(Arm::kLeft).jointNames();
  for (std::size_t j = 0; j < names.size(); ++j) left[names[j]] = start[1][static_cast<Eigen::Index>(j)];
  ASSERT_THAT(cw.setJointPositions(left), IsOk());
  planning::ArmCollisionChecker checker(cw, sim->armChain(Arm::kRight));
  std::string what;
  EXPECT_FALSE(checker.inCollision(plan.configurations[0][0], /*with_margin=*/true, &what)) << what;
}

// A box demonstrated on the table and grasped low, seen now standing on a plate (one
// repetition put it there, the next takes it again): the grasp's fingertips come within
// the margin of the plate as they came to the table, and the hand may touch the plate
// there as it may the table; the rest of the arm keeps the margin.
TEST_F(CollisionAwareExecutorTest, AGraspLowOnAnObjectMayTouchWhatItStandsOnNowByTheHand) {
  const double top = 0.6775;  // the fixture's table top
  Action action;
  action.name = "pick box";
  const Landmark box = makeObjectLandmark("box", makePose(0.6, -0.25, top + 0.04), {0.05, 0.05, 0.08});
  action.landmarks = {box};
  const Pose left = sim->endEffectorPose(Arm::kLeft);
  for (const auto& [tool_z, grip] : {std::pair{top + 0.16, GripperState::kOpen}, std::pair{top + 0.025, GripperState::kClosed},
                                     std::pair{top + 0.16, GripperState::kClosed}}) {
    Step s;
    s.arm(Arm::kRight).frame = "box";
    s.arm(Arm::kRight).pose = expressInFrame(makePose(0.6, -0.25, tool_z + 0.18, 0, M_PI / 2, 0), box.pose);
    s.arm(Arm::kRight).gripper = grip;
    s.arm(Arm::kLeft).pose = left;
    action.steps.push_back(s);
  }
  Landmark box_now = box;
  box_now.name = "object 1";
  box_now.pose = makePose(0.62, -0.22, top + 0.02 + 0.04);
  const Landmark plate = makeObjectLandmark("object 2", makePose(0.62, -0.22, top + 0.01), {0.22, 0.22, 0.02});
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  ExecutionPlan plan;
  ASSERT_THAT(planExecution(action, {box_now, plate}, start, kinematics, nullptr, options,
                            PlanningContext{nullptr, &world}, &plan),
              IsOk());
  // The grasp does bring the hand within the margin of the plate (so only the rule let it
  // through), and the arm's links before the hand keep the margin.
  planning::CollisionWorld cw(model);
  ASSERT_THAT(cw.setJointPositions(world.joint_positions), IsOk());
  ASSERT_THAT(cw.addBox("plate", cw.linkPose("base_link") * plate.pose, plate.dimensions), IsOk());
  std::map<std::string, double> left_joints;
  const auto& names = sim->armChain(Arm::kLeft).jointNames();
  for (std::size_t j = 0; j < names.size(); ++j) left_joints[names[j]] = start[1][static_cast<Eigen::Index>(j)];
  ASSERT_THAT(cw.setJointPositions(left_joints), IsOk());
  planning::ArmCollisionChecker checker(cw, sim->armChain(Arm::kRight));
  std::string what;
  EXPECT_LT(checker.minimumDistance(plan.configurations[1][0], &what), options.collision_margin) << what;
  checker.setHandOnlyObjects({"plate"});
  EXPECT_FALSE(checker.inCollision(plan.configurations[1][0], /*with_margin=*/true, &what)) << what;
}

TEST_F(CollisionAwareExecutorTest, WithoutAWorldItIsRefusedWithAReason) {
  const Action action = pickAction();
  KeyframeExecutor executor(*robot, kinematics, nullptr, options);
  ExecutionFailure refused = ExecutionFailure::kNone;
  EXPECT_THAT(executor.start(action, {now(action)}, nullptr, &refused), IsErrorWith(HasSubstr("ExecutionWorld")));
  EXPECT_EQ(refused, ExecutionFailure::kInvalidRequest) << toString(refused);
  EXPECT_TRUE(robot->sent.empty());
  ASSERT_THAT(executor.setWorld(world), IsOk());
  ASSERT_THAT(executor.start(action, {now(action)}, nullptr), IsOk());
  EXPECT_EQ(executor.wait().outcome, ExecutionReport::Outcome::kCompleted);
}

// The whole dialog: demonstrate once by moving the released arm and speaking, then
// execute after the sponge moved; the session speaks the outcome.
TEST_F(ExecutorTest, SessionDemonstratesThenExecutesInANewSituation) {
  test::TempDir dir;
  ActionLibrary library = ActionLibrary::open(dir.file("actions.db"));
  test::FakeLandmarkSource source;
  test::FakeVoice voice;
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  Session session(*robot, source, executor, &voice, library);
  const Action reference = pickAction();
  source.landmarks = {reference.landmarks[0]};

  EXPECT_EQ(session.handle(Command::kCreateNewAction).sentence, "Created action 1.");
  EXPECT_EQ(session.handle(Command::kRecordObjectPoses).sentence, "Object poses recorded.");
  EXPECT_EQ(session.handle(Command::kReleaseRightArm).sentence, "Right arm released.");
  const std::vector<Eigen::VectorXd> demo = {
      (Eigen::VectorXd(7) << -0.4, 0.3, -0.6, -1.3, 0.2, -0.9, 0.1).finished(),
      (Eigen::VectorXd(7) << -0.35, 0.4, -0.6, -1.2, 0.2, -1.0, 0.1).finished()};
  ASSERT_THAT(sim->moveArmByHand(Arm::kRight, demo[0]), IsOk());
  EXPECT_EQ(session.handle(Command::kSavePose).sentence, "Saved pose 1.");
  ASSERT_THAT(sim->moveArmByHand(Arm::kRight, demo[1]), IsOk());
  EXPECT_EQ(session.handle(Command::kCloseRightHand).sentence, "Right hand closing.");  // saves pose 2
  const Action demonstrated = *session.snapshot().current_action;
  ASSERT_EQ(demonstrated.steps.size(), 2u);
  EXPECT_EQ(demonstrated.steps[0].arm(Arm::kRight).frame, "sponge");

  // New situation: the sponge moved and turned; the right hand is open again.
  sim->setGripper(Arm::kRight, GripperState::kOpen);
  source.landmarks[0].pose = makePose(0.58, -0.30, 0.72, 0, 0, 0.1);
  EXPECT_EQ(session.handle(Command::kExecuteAction).sentence, "Starting execution.");
  executor.wait();
  for (int i = 0; i < 200 && session.executing(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_FALSE(session.executing());
  EXPECT_EQ(voice.said.back(), "Execution ended.");
  const Pose expected = source.landmarks[0].pose * demonstrated.steps[1].arm(Arm::kRight).pose;
  EXPECT_POSE_NEAR(expected, robot->endEffectorPose(Arm::kRight), 2e-5, 2e-4);
  EXPECT_EQ(robot->gripperState(Arm::kRight), GripperState::kClosed);

  // The sponge is gone: the session says why it cannot execute.
  source.landmarks.clear();
  const Response r = session.handle(Command::kExecuteAction);
  EXPECT_EQ(r.outcome, Response::Outcome::kRefused);
  EXPECT_THAT(r.sentence, HasSubstr("EXECUTE ACTION refused: "));
  EXPECT_THAT(r.sentence, HasSubstr("sponge"));
}

}  // namespace
}  // namespace pbd

namespace pbd {
namespace {

// Relaxed relativity: the pick's lift (step 3) moved 0.5 m farther from the robot is out
// of reach; with x left free the executor lifts where the arm can, at the demonstrated
// height and orientation, and refuses as before with the extension off.
TEST_F(ExecutorTest, AStepWithAFreeCoordinateIsSolvedNearestItsDemonstration) {
  Action action = pickAction();
  ArmState& lift = action.steps[2].arm(Arm::kRight);
  const Pose demonstrated = *absolutePose(action, lift);
  Pose far = demonstrated;
  far.translation().x() += 0.5;
  lift.frame = std::string(kBaseLandmarkName);
  lift.pose = far;
  lift.free.set(PoseDimension::kX);
  ExecutorOptions off;
  off.relax_free_dimensions = false;
  off.arm_switching = ExecutorOptions::ArmSwitching::kNever;
  ExecutionPlan plan;
  ExecutionFailure failure = ExecutionFailure::kNone;
  EXPECT_THAT(planExecution(action, {now(action)}, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)}, kinematics,
                            nullptr, off, PlanningContext{}, &plan, &failure),
              IsErrorWith(HasSubstr("step 3, right arm")));
  EXPECT_TRUE(isIkFailure(failure)) << toString(failure);

  ExecutorOptions on = off;
  on.relax_free_dimensions = true;
  ASSERT_THAT(planExecution(action, {now(action)}, {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)},
                            kinematics, nullptr, on, PlanningContext{}, &plan, &failure),
              IsOk());
  ASSERT_TRUE(plan.relaxed[2][0]);
  EXPECT_FALSE(plan.relaxed[1][0]) << "steps without free dimensions are solved as before";
  const Pose reached = rightPoseAt(plan.configurations[2][0]);
  EXPECT_LE(poseDistance(reached, plan.targets[2][0]).translation, 1e-4) << "the plan's target is the chosen pose";
  EXPECT_NEAR(reached.translation().y(), far.translation().y(), 1e-3) << "y is fixed";
  EXPECT_NEAR(reached.translation().z(), far.translation().z(), 1e-3) << "z is fixed";
  EXPECT_LE(poseDistance(reached, far).rotation, 2e-3) << "the orientation is fixed";
  EXPECT_LT(reached.translation().x(), far.translation().x() - 0.05) << "x came back within reach";
  EXPECT_GT(plan.relaxed_shift_m[2][0], 0.05);
}

// Arm switching: the pick demonstrated with the right arm on an object the right arm
// cannot reach on the robot's far left runs mirrored, with the left arm; never switching
// refuses it as the paper's executor does.
TEST_F(ExecutorTest, AnActionOutOfTheDemonstratedArmsReachRunsWithTheOtherArm) {
  const Action action = pickAction();
  Landmark left_side = now(action);
  left_side.pose = makePose(0.6, 0.55, 0.72, 0, 0, -0.3);  // the demonstration's pose mirrored, 30 cm farther left
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  ExecutorOptions never;
  never.arm_switching = ExecutorOptions::ArmSwitching::kNever;
  ExecutionPlan plan;
  ExecutionFailure failure = ExecutionFailure::kNone;
  EXPECT_FALSE(planExecution(action, {left_side}, start, kinematics, nullptr, never, PlanningContext{}, &plan, &failure).ok());
  EXPECT_TRUE(isIkFailure(failure)) << toString(failure);

  ExecutorOptions automatic;  // the default
  ASSERT_EQ(automatic.arm_switching, ExecutorOptions::ArmSwitching::kWhenUnreachable);
  ASSERT_THAT(planExecution(action, {left_side}, start, kinematics, nullptr, automatic, PlanningContext{}, &plan, &failure),
              IsOk());
  EXPECT_TRUE(plan.arms_switched);
  EXPECT_THAT(plan.arm_switch_note, HasSubstr("arms switched"));
  // The left arm does the grasp: at step 2 its tool is where the mirrored demonstration puts it.
  const Action mirrored = executedAction(action, plan, automatic);
  EXPECT_EQ(mirrored.steps[1].arm(Arm::kLeft).gripper, GripperState::kClosed);
  const Pose grasp = leftPoseAt(plan.configurations[1][1]);
  Landmark located = plan.located.at(0);
  EXPECT_LE(poseDistance(grasp, located.pose * mirrored.steps[1].arm(Arm::kLeft).pose).translation, 1e-4);
  EXPECT_GT(grasp.translation().y(), 0.3) << "the grasp is on the robot's left";

  // Where the right arm reaches, the action runs as demonstrated.
  ASSERT_THAT(planExecution(action, {now(action)}, start, kinematics, nullptr, automatic, PlanningContext{}, &plan),
              IsOk());
  EXPECT_FALSE(plan.arms_switched);
  // On request it runs mirrored there too (the box mirrored into the left arm's side).
  ExecutorOptions always;
  always.arm_switching = ExecutorOptions::ArmSwitching::kAlways;
  Landmark mirrored_place = now(action);
  mirrored_place.pose = makePose(0.6, 0.25, 0.72, 0, 0, -0.3);
  ASSERT_THAT(planExecution(action, {mirrored_place}, start, kinematics, nullptr, always, PlanningContext{}, &plan),
              IsOk());
  EXPECT_TRUE(plan.arms_switched);
  EXPECT_EQ(armSwitchingFromString("when-unreachable"), ExecutorOptions::ArmSwitching::kWhenUnreachable);
  EXPECT_FALSE(armSwitchingFromString("sometimes"));
}

// When neither the action as demonstrated nor mirrored can be planned, the refusal keeps
// the demonstrated plan's cause and says why the mirrored one failed too: an object 1.6 m
// out is beyond the right arm's reach as demonstrated and the left arm's mirrored.
TEST_F(ExecutorTest, ARefusalWithTheArmsSwitchedSaysWhyTheMirroredActionFailedToo) {
  const Action action = pickAction();
  Landmark far = now(action);
  far.pose = makePose(1.6, 0.0, 0.72, 0, 0, -0.3);
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  ExecutorOptions automatic;
  ASSERT_EQ(automatic.arm_switching, ExecutorOptions::ArmSwitching::kWhenUnreachable);
  ExecutionPlan plan;
  ExecutionFailure failure = ExecutionFailure::kNone;
  const Status s = planExecution(action, {far}, start, kinematics, nullptr, automatic, PlanningContext{}, &plan, &failure);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(failure, ExecutionFailure::kIkOutOfReach) << toString(failure);
  EXPECT_THAT(s.message(), HasSubstr("right arm: no IK solution (out of reach"));
  EXPECT_THAT(s.message(), HasSubstr("; with the arms switched: step 1, left arm: no IK solution (out of reach"));
}

// The action's stored setting (Action::arm_switching) decides under the executor's default
// options: never refuses the pick out of the right arm's reach that auto runs mirrored,
// always runs it mirrored where the right arm reaches too; an override (the command line's
// --arm-switching) wins over what the action stores.
TEST_F(ExecutorTest, TheActionsArmSwitchingSettingIsHonouredAndAnOverrideWins) {
  Action action = pickAction();
  Landmark left_side = now(action);
  left_side.pose = makePose(0.6, 0.55, 0.72, 0, 0, -0.3);  // as in the test above: only the left arm reaches
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  const ExecutorOptions defaults;
  ExecutionPlan plan;
  ExecutionFailure failure = ExecutionFailure::kNone;
  ASSERT_EQ(action.arm_switching, ArmSwitchingSetting::kAuto);
  ASSERT_THAT(planExecution(action, {left_side}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan), IsOk());
  ASSERT_TRUE(plan.arms_switched) << "auto mirrors here";

  action.arm_switching = ArmSwitchingSetting::kNever;
  EXPECT_EQ(effectiveArmSwitching(action, defaults), ExecutorOptions::ArmSwitching::kNever);
  EXPECT_FALSE(planExecution(action, {left_side}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan, &failure).ok());
  EXPECT_TRUE(isIkFailure(failure)) << toString(failure);
  ExecutorOptions overridden;
  overridden.arm_switching_override = ExecutorOptions::ArmSwitching::kWhenUnreachable;
  ASSERT_THAT(planExecution(action, {left_side}, start, kinematics, nullptr, overridden, PlanningContext{}, &plan),
              IsOk());
  EXPECT_TRUE(plan.arms_switched) << "the override wins over the stored never";

  action.arm_switching = ArmSwitchingSetting::kAlways;
  Landmark mirrored_place = now(action);
  mirrored_place.pose = makePose(0.6, 0.25, 0.72, 0, 0, -0.3);  // the right arm's place mirrored
  ASSERT_THAT(planExecution(action, {mirrored_place}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan),
              IsOk());
  EXPECT_TRUE(plan.arms_switched) << "always runs mirrored though the right arm could run it";
  overridden.arm_switching_override = ExecutorOptions::ArmSwitching::kNever;
  EXPECT_FALSE(planExecution(action, {left_side}, start, kinematics, nullptr, overridden, PlanningContext{}, &plan).ok())
      << "never overrides the stored always: as demonstrated, the right arm cannot reach the left side";
  ASSERT_THAT(planExecution(action, {left_side}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan), IsOk());
  EXPECT_TRUE(plan.arms_switched) << "without the override the stored always runs it mirrored";
}

// EXECUTE WITH OTHER ARM: the executor's default (switch only when unreachable) is
// overridden for that run. The pick runs with the left arm, on the sponge mirrored into the
// left arm's side, even though the right arm reaches it; on the sponge where it was
// demonstrated (only the right arm's side) it is refused and nothing moves: a request for
// the other arm never falls back to the demonstrated one.
TEST_F(ExecutorTest, OnRequestTheOtherArmRunsTheMirroredActionOrNothing) {
  const Action action = pickAction();
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  Landmark mirrored_place = now(action);
  mirrored_place.pose = makePose(0.6, 0.25, 0.72, 0, 0, -0.3);
  ASSERT_THAT(executor.startWithOtherArm(action, {mirrored_place}, nullptr), IsOk());
  const ExecutionReport report = executor.wait();
  EXPECT_EQ(report.outcome, ExecutionReport::Outcome::kCompleted) << report.message;
  ASSERT_TRUE(executor.lastPlan().has_value());
  EXPECT_TRUE(executor.lastPlan()->arms_switched);
  const Action mirrored = mirrorAction(action);
  const Pose expected = mirrored_place.pose * mirrored.steps.back().arm(Arm::kLeft).pose;
  EXPECT_POSE_NEAR(expected, robot->endEffectorPose(Arm::kLeft), 2e-5, 2e-4);
  EXPECT_EQ(robot->gripperState(Arm::kLeft), GripperState::kClosed);

  const std::array<Eigen::VectorXd, 2> before = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  Landmark far_right = now(action);
  far_right.pose = makePose(0.6, -0.55, 0.72, 0, 0, 0.3);  // mirrored, beyond the left arm's reach
  EXPECT_FALSE(executor.startWithOtherArm(action, {far_right}, nullptr).ok());
  EXPECT_TRUE(joints(*robot, Arm::kRight).isApprox(before[0]) && joints(*robot, Arm::kLeft).isApprox(before[1]))
      << "nothing moved";
  // The plain start of the same would run it with the right arm.
  ExecutionPlan plan;
  EXPECT_THAT(executor.plan(action, {far_right}, &plan), IsOk());
  EXPECT_FALSE(plan.arms_switched);
}

// EXECUTE WITH OTHER ARM on a bimanual action (both arms move, in the base frame, the
// right one closing its gripper, the left one not): the arms' roles are exchanged, each
// ending where the other one's demonstration ends, mirrored, with the other's gripper.
TEST_F(ExecutorTest, OnRequestABimanualActionRunsWithTheArmsRolesSwapped) {
  Action action;
  action.name = "bimanual";
  const std::vector<Eigen::VectorXd> right = {
      (Eigen::VectorXd(7) << -0.4, 0.3, -0.6, -1.3, 0.2, -0.9, 0.1).finished(),
      (Eigen::VectorXd(7) << -0.3, 0.4, -0.5, -1.1, 0.3, -1.0, 0.2).finished()};
  const std::vector<Eigen::VectorXd> left = {
      (Eigen::VectorXd(7) << 0.6, 0.1, 0.9, -1.0, -0.4, -0.6, 0.5).finished(),
      (Eigen::VectorXd(7) << 0.7, 0.0, 1.0, -0.8, -0.5, -0.5, 0.6).finished()};
  for (std::size_t k = 0; k < right.size(); ++k) {
    Step s;
    s.arm(Arm::kRight).pose = rightPoseAt(right[k]);
    s.arm(Arm::kRight).gripper = k == 0 ? GripperState::kOpen : GripperState::kClosed;
    s.arm(Arm::kLeft).pose = leftPoseAt(left[k]);
    s.arm(Arm::kLeft).gripper = GripperState::kOpen;
    action.steps.push_back(s);
  }
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  // As demonstrated it plans without switching: the request is what switches it.
  ExecutionPlan plan;
  ASSERT_THAT(executor.plan(action, {}, &plan), IsOk());
  EXPECT_FALSE(plan.arms_switched);

  ASSERT_THAT(executor.startWithOtherArm(action, {}, nullptr), IsOk());
  const ExecutionReport report = executor.wait();
  EXPECT_EQ(report.outcome, ExecutionReport::Outcome::kCompleted) << report.message;
  ASSERT_TRUE(executor.lastPlan().has_value());
  EXPECT_TRUE(executor.lastPlan()->arms_switched);
  const Step& last = action.steps.back();
  EXPECT_POSE_NEAR(mirrorPose(last.arm(Arm::kLeft).pose), robot->endEffectorPose(Arm::kRight), 2e-5, 2e-4);
  EXPECT_POSE_NEAR(mirrorPose(last.arm(Arm::kRight).pose), robot->endEffectorPose(Arm::kLeft), 2e-5, 2e-4);
  // The two arms' demonstrations are not each other's mirror images, so the poses above
  // tell a swap from a run as demonstrated.
  EXPECT_GT(poseDistance(mirrorPose(last.arm(Arm::kLeft).pose), last.arm(Arm::kRight).pose).translation, 0.05);
  EXPECT_EQ(robot->gripperState(Arm::kLeft), GripperState::kClosed) << "the right arm's grasp, done by the left";
  EXPECT_EQ(robot->gripperState(Arm::kRight), GripperState::kOpen);
}

// Recorded motions: the pick's second step reached along a curved path (an S in joint
// space between the demonstrated configurations, its poses by forward kinematics).
TEST_F(ExecutorTest, ARecordedMotionIsFollowedThroughEverySampleRelativeToItsLandmark) {
  Action action = pickAction();
  action.steps.resize(2);
  action.steps[1].arm(Arm::kRight).gripper = GripperState::kOpen;
  const Landmark& sponge = action.landmarks[0];
  const Eigen::VectorXd a = (Eigen::VectorXd(7) << -0.4, 0.3, -0.6, -1.3, 0.2, -0.9, 0.1).finished();
  const Eigen::VectorXd b = (Eigen::VectorXd(7) << -0.35, 0.4, -0.6, -1.2, 0.2, -1.0, 0.1).finished();
  std::vector<Pose> path;
  for (int i = 0; i <= 20; ++i) {
    const double f = i / 20.0;
    Eigen::VectorXd q = a + f * (b - a);
    q[2] += 0.15 * std::sin(2.0 * M_PI * f);  // the upper arm rolls out and back: a curve
    path.push_back(expressInFrame(rightPoseAt(q), sponge.pose));
  }
  setMotionPath(action.steps[1].arm(Arm::kRight), path);
  ASSERT_THAT(validateAction(action), IsOk());
  Landmark now = sponge;
  now.name = "object 1";
  now.pose = makePose(0.63, -0.22, 0.72, 0, 0, 0.3 + 10.0 * M_PI / 180.0);
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};
  ExecutionPlan plan;
  ASSERT_THAT(planExecution(action, {now}, start, kinematics, nullptr, ExecutorOptions{}, &plan), IsOk());
  ASSERT_EQ(plan.motion_configurations.size(), 2u);
  EXPECT_EQ(plan.motion_configurations[1][0].size(), 20u);
  EXPECT_TRUE(plan.motion_configurations[1][1].empty());
  // Run it: the arm's sent trajectory passes within 2 mm of every sample, as located now.
  KeyframeExecutor executor(*robot, kinematics, nullptr, ExecutorOptions{});
  ASSERT_THAT(executor.start(action, {now}, nullptr), IsOk());
  const ExecutionReport report = executor.wait();
  ASSERT_EQ(report.outcome, ExecutionReport::Outcome::kCompleted) << report.message;
  std::vector<double> nearest(path.size(), 1e9);
  for (const auto& t : robot->sent)
    for (const auto& q : t.positions[0]) {
      const Eigen::Vector3d p = rightPoseAt(q).translation();
      for (std::size_t i = 0; i < path.size(); ++i)
        nearest[i] = std::min(nearest[i], (p - (now.pose * path[i]).translation()).norm());
    }
  for (std::size_t i = 0; i < path.size(); ++i) EXPECT_LT(nearest[i], 2e-3) << "sample " << i;
  EXPECT_POSE_NEAR(now.pose * path.back(), robot->endEffectorPose(Arm::kRight), 2e-5, 2e-4);
  // Keyframes only (the paper's representation): no path, the straight move.
  ExecutorOptions keyframes;
  keyframes.follow_recorded_motions = false;
  ASSERT_THAT(planExecution(action, {now}, start, kinematics, nullptr, keyframes, &plan), IsOk());
  EXPECT_TRUE(plan.motion_configurations[1][0].empty());
  EXPECT_EQ(plan.trajectory.numLegs(), 2);
  // A sample out of reach refuses the action naming the sample.
  Action far = action;
  far.steps[1].arm(Arm::kRight).motion[5].translation() += Eigen::Vector3d(0.0, 0.0, 1.5);
  ExecutionFailure failure = ExecutionFailure::kNone;
  EXPECT_THAT(planExecution(far, {now}, start, kinematics, nullptr, ExecutorOptions{}, PlanningContext{}, &plan, &failure),
              IsErrorWith(HasSubstr("step 2, right arm: recorded motion, point 6 of 21: no IK solution")));
  EXPECT_TRUE(isIkFailure(failure));
}

}  // namespace
}  // namespace pbd

namespace pbd {
namespace {

// Look-alikes (look_alikes.h): two sponges of one make are in view, the one whose size
// matches the demonstration's best out of either arm's reach (70 cm beyond it), the other
// 9 cm from the demonstrated place with its size 2 cm off (within the 3 cm look-alike
// tolerance). Registration pairs the far one (neither kept its placement; the size
// outweighs the 61 cm of extra displacement, GeometricOptions::displacement_scale) and the
// plan fails for IK; the retry pairs
// the reachable look-alike. An object of another size (5 cm off, past perception's size
// noise) is not a look-alike: with only that one reachable the action is refused.
TEST_F(ExecutorTest, AnUnreachablePairingIsRetriedWithAReachableLookAlikeOnly) {
  const Action action = pickAction();
  const Landmark& demo = action.landmarks[0];
  Landmark far = now(action);
  far.name = "object 1";
  far.pose.translation() += Eigen::Vector3d(0.7, 0.0, 0.0);
  Landmark alike = now(action);
  alike.name = "object 2";
  alike.pose.translation() += Eigen::Vector3d(0.0, 0.09, 0.0);
  alike.dimensions = demo.dimensions + Eigen::Vector3d(0.02, 0.0, 0.0);
  Landmark other = alike;
  other.name = "object 3";
  other.dimensions = demo.dimensions + Eigen::Vector3d(0.05, 0.0, 0.0);
  const std::array<Eigen::VectorXd, 2> start = {joints(*robot, Arm::kRight), joints(*robot, Arm::kLeft)};

  ExecutorOptions first_only;
  first_only.try_look_alikes = false;
  ExecutionPlan plan;
  ExecutionFailure failure = ExecutionFailure::kNone;
  EXPECT_FALSE(planExecution(action, {far, alike}, start, kinematics, nullptr, first_only, PlanningContext{}, &plan,
                             &failure)
                   .ok());
  EXPECT_TRUE(isIkFailure(failure)) << toString(failure);

  ExecutorOptions defaults;
  ASSERT_TRUE(defaults.try_look_alikes);
  ASSERT_THAT(planExecution(action, {far, alike}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan, &failure),
              IsOk());
  EXPECT_EQ(failure, ExecutionFailure::kNone);
  ASSERT_NE(plan.registration.pairFor("sponge"), nullptr);
  EXPECT_EQ(plan.registration.pairFor("sponge")->seen_name, "object 2");
  EXPECT_THAT(plan.look_alike_note, AllOf(HasSubstr("'object 1' paired first"), HasSubstr("'object 2' is used")));
  EXPECT_LE((plan.located.at(0).pose.translation() - alike.pose.translation()).norm(), 1e-9);

  // Two look-alikes out of reach (the second 4 mm off, preferred to the reachable one):
  // both are passed over in turn.
  Landmark far_too = far;
  far_too.name = "object 4";
  far_too.pose.translation() += Eigen::Vector3d(0.0, -0.3, 0.0);
  far_too.dimensions = demo.dimensions + Eigen::Vector3d(0.004, 0.0, 0.0);
  ASSERT_THAT(planExecution(action, {far, far_too, alike}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan,
                            &failure),
              IsOk());
  EXPECT_EQ(plan.registration.pairFor("sponge")->seen_name, "object 2");
  EXPECT_THAT(plan.look_alike_note, HasSubstr("'object 1', 'object 4' paired first"));

  // Not a look-alike: refused as before, with the first failure's message.
  EXPECT_FALSE(planExecution(action, {far, other}, start, kinematics, nullptr, defaults, PlanningContext{}, &plan,
                             &failure)
                   .ok());
  EXPECT_TRUE(isIkFailure(failure)) << toString(failure);
  EXPECT_TRUE(lookAlikes(demo, {far, other}, 0, defaults.matching.similarity,
                         defaults.matching.geometric.descriptor_tolerance)
                  .empty());
  EXPECT_EQ(lookAlikes(demo, {far, alike, other}, 0, defaults.matching.similarity,
                       defaults.matching.geometric.descriptor_tolerance),
            std::vector<std::size_t>{1});
}

}  // namespace
}  // namespace pbd
