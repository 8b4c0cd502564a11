// pbd/core/robot.h -- what the session engine needs of the outside world.
//
// The interfaces are declared here, in core, and implemented below it: the simulated
// PR2 in sim/, a ROS bridge in ros/, perception in perception/, the executor in
// execution/. apps/ wires one of each into a Session. Tests drive the session with
// small fakes of these interfaces.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/landmark.h"
#include "pbd/core/repeat.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd {

// Head gestures that accompany the robot's answers (paper Sec. III-B: the robot
// nods when a command succeeds, shakes its head when it cannot, glances at the arm a
// command concerns and looks at the table when it perceives objects).
enum class GazeGesture {
  kNone,
  kNod,
  kShake,
  kGlanceRightHand,
  kGlanceLeftHand,
  kLookAtTable,
  kLookForward,
};
const char* toString(GazeGesture gesture);

// A timed joint-space path for both arms, sampled at the executor's control period:
// the joint positions (and velocities) of each arm at increasing times from the
// start. Both arms share the time stamps, so they reach every keyframe together.
struct TwoArmTrajectory {
  std::vector<double> times;  // seconds from the start; strictly increasing, times[0] = 0
  // positions[arm][i], velocities[arm][i]: the arm's joints at times[i] (arm 0 = right).
  std::array<std::vector<Eigen::VectorXd>, 2> positions;
  std::array<std::vector<Eigen::VectorXd>, 2> velocities;
};

class Robot {
 public:
  virtual ~Robot() = default;

  // The end-effector pose of `arm` in the base frame (base_link), now.
  virtual Pose endEffectorPose(Arm arm) const = 0;
  // The arm's joint positions, radians, in the robot's joint order for that arm.
  virtual std::vector<double> armJointPositions(Arm arm) const = 0;

  // Stiff: the arm holds its pose under position control. Released: gravity
  // compensated, a person can move it (kinesthetic demonstration).
  virtual bool isArmStiff(Arm arm) const = 0;
  virtual Status setArmStiff(Arm arm, bool stiff) = 0;

  virtual GripperState gripperState(Arm arm) const = 0;
  // Starts opening or closing; returns once the command is accepted (not when done).
  virtual Status setGripper(Arm arm, GripperState target) = 0;

  // True once the last setGripper command has finished (reached or stalled on an object).
  virtual bool gripperIdle(Arm arm) const = 0;

  // Starts following `trajectory` with both arms; returns at once (an error when the
  // robot refuses it: wrong joint count, arms released, ...). A new call replaces a
  // running trajectory.
  virtual Status followTrajectory(const TwoArmTrajectory& trajectory) = 0;
  // Stops both arms where they are now and holds them there (preemption).
  virtual void stopMotion() = 0;
  // True while a trajectory is being followed.
  virtual bool isMoving() const = 0;
  // Why the last trajectory ended short, as the backend knows it (its controller gone, the
  // state topic silent, a goal aborted), naming the backend; empty when it knows of nothing.
  // The executor adds it to its own finding (an arm short of its keyframe), which alone
  // would not tell a dead backend from a blocked arm.
  virtual std::string motionError() const { return ""; }

  // Performs a head gesture; returns at once.
  virtual void gesture(GazeGesture gesture) = 0;
};

// Speech output of the robot's answers.
class Voice {
 public:
  virtual ~Voice() = default;
  virtual void say(const std::string& sentence) = 0;
};

// Perceives the landmarks seen now (L_e): objects on the table, fiducial markers.
class LandmarkSource {
 public:
  virtual ~LandmarkSource() = default;
  // Fills `landmarks` (possibly empty: nothing on the table is not an error). An
  // error Status when perception itself failed (no camera frame, no table found),
  // saying why.
  virtual Status perceive(std::vector<Landmark>* landmarks) = 0;
};

// Why an action was refused before it moved (Executor::start) or did not complete
// (ExecutionReport). Callers attribute failures from this, never from the message text,
// which says the same in words and names the landmark, step and arm.
enum class ExecutionFailure {
  kNone,               // nothing failed
  kInvalidRequest,     // invalid options, action, arm kinematics or start configuration
  kBusy,               // another action is executing
  kNotRegistered,      // an action landmark has no match among the landmarks seen now
  kIkOutOfReach,       // a step's target is farther than the arm reaches
  kIkJointLimits,      // a step's best IK attempt was held back by joint limits
  kIkCollision,        // a step's target is reached only in collision (collision-aware IK)
  kIkBudgetExhausted,  // no IK solution for a step within the time budget, none of the above
  kCollisionScene,     // the collision scene could not be built
  kPathCollision,      // the move between two keyframes would touch something, and no re-plan cleared it
  kTiming,             // the keyframes could not be timed within the joint limits
  kArmNotHeld,         // an arm could not be made stiff to follow the motion
  kStopped,            // STOP EXECUTION preempted the motion
  kMotionRefused,      // the robot (its backend) refused a trajectory
  kMotionAborted,      // the robot said a motion ended with an arm short of its keyframe (backend died, aborted)
  kGripperFailed,      // the robot refused a gripper command
  kGripperTimeout,     // a gripper did not finish within the executor's timeout
  kMotionDiscontinuous,  // a recorded motion's IK jumps between two samples (another arm configuration)
};
// "none", "invalid_request", "busy", "not_registered", "ik_out_of_reach", "ik_joint_limits",
// "ik_collision", "ik_budget_exhausted", "collision_scene", "path_collision", "timing", "arm_not_held",
// "stopped", "motion_refused", "motion_aborted", "gripper_failed", "gripper_timeout",
// "motion_discontinuous".
const char* toString(ExecutionFailure failure);
// True for the four kIk* values.
bool isIkFailure(ExecutionFailure failure);

struct ExecutionReport {
  enum class Outcome { kCompleted, kStopped, kFailed };
  Outcome outcome = Outcome::kCompleted;
  // Empty for kCompleted; what happened otherwise ("step 3, left arm: gripper did not close").
  std::string message;
  // kNone for kCompleted, kStopped for kStopped, the cause for kFailed.
  ExecutionFailure failure = ExecutionFailure::kNone;
  // Set by Executor::startRepeated only: how many repetitions ran and why they ended.
  // outcome is then kCompleted for RepeatOutcome kDone and kMaxRepetitions.
  std::optional<RepeatSummary> repeat;
};
// "completed", "stopped", "failed".
const char* toString(ExecutionReport::Outcome outcome);

// Runs an action (DESIGN.md "Execution"): registration, refinement, IK, motion.
class Executor {
 public:
  virtual ~Executor() = default;
  using FinishedCallback = std::function<void(const ExecutionReport&)>;

  // Checks that `action` can run against the landmarks seen now and, when it can,
  // starts moving and returns OK. When it cannot (an unmatched landmark, a step with
  // no IK solution), returns the reason, naming the landmark or the step and arm,
  // and nothing moves. After an OK start, `on_finished` is called exactly once, from
  // any thread (possibly before start() returns).
  virtual Status start(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished) = 0;
  // Requests preemption; returns at once and never waits for on_finished (which
  // then follows with kStopped). No effect when nothing runs.
  virtual void stop() = 0;

  // REPEAT ACTION UNTIL DONE (repeat.h): perceives with `source`, runs `action`, and again,
  // until a repetition cannot be planned (RepeatOutcome::kDone), options.max_repetitions
  // ran, one fails or STOP. The first repetition must be able to run: when it cannot,
  // returns the reason as start() does and nothing moves. Later repetitions do not register
  // a landmark the action grasps to an object an earlier one put down. After an OK start,
  // `on_finished` is called once with ExecutionReport::repeat set. `source` must outlive
  // the run. The default refuses: an executor that cannot repeat says so.
  virtual Status startRepeated(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                               FinishedCallback on_finished);
  // EXECUTE WITH OTHER ARM (mirror.h): start() of `action` mirrored through the robot's
  // sagittal plane, the arms' roles swapped, whether or not the arms as demonstrated
  // reach. When the mirrored action cannot run, returns the reason and nothing moves: it
  // never falls back to the arms as demonstrated, which the person asked not to use. The
  // default refuses: an executor that cannot switch arms says so.
  virtual Status startWithOtherArm(const Action& action, const std::vector<Landmark>& seen,
                                   FinishedCallback on_finished);
};

}  // namespace pbd
