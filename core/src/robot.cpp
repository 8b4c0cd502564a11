#include "pbd/core/robot.h"

namespace pbd {

const char* toString(GazeGesture gesture) {
  switch (gesture) {
    case GazeGesture::kNone: return "none";
    case GazeGesture::kNod: return "nod";
    case GazeGesture::kShake: return "shake";
    case GazeGesture::kGlanceRightHand: return "glance_right_hand";
    case GazeGesture::kGlanceLeftHand: return "glance_left_hand";
    case GazeGesture::kLookAtTable: return "look_at_table";
    case GazeGesture::kLookForward: return "look_forward";
  }
  return "none";
}

const char* toString(ExecutionReport::Outcome outcome) {
  switch (outcome) {
    case ExecutionReport::Outcome::kCompleted: return "completed";
    case ExecutionReport::Outcome::kStopped: return "stopped";
    case ExecutionReport::Outcome::kFailed: return "failed";
  }
  return "failed";
}

const char* toString(ExecutionFailure failure) {
  switch (failure) {
    case ExecutionFailure::kNone: return "none";
    case ExecutionFailure::kInvalidRequest: return "invalid_request";
    case ExecutionFailure::kBusy: return "busy";
    case ExecutionFailure::kNotRegistered: return "not_registered";
    case ExecutionFailure::kIkOutOfReach: return "ik_out_of_reach";
    case ExecutionFailure::kIkJointLimits: return "ik_joint_limits";
    case ExecutionFailure::kIkCollision: return "ik_collision";
    case ExecutionFailure::kIkBudgetExhausted: return "ik_budget_exhausted";
    case ExecutionFailure::kPathCollision: return "path_collision";
    case ExecutionFailure::kCollisionScene: return "collision_scene";
    case ExecutionFailure::kTiming: return "timing";
    case ExecutionFailure::kArmNotHeld: return "arm_not_held";
    case ExecutionFailure::kStopped: return "stopped";
    case ExecutionFailure::kMotionRefused: return "motion_refused";
    case ExecutionFailure::kMotionAborted: return "motion_aborted";
    case ExecutionFailure::kGripperFailed: return "gripper_failed";
    case ExecutionFailure::kGripperTimeout: return "gripper_timeout";
    case ExecutionFailure::kMotionDiscontinuous: return "motion_discontinuous";
  }
  return "none";
}

bool isIkFailure(ExecutionFailure failure) {
  return failure == ExecutionFailure::kIkOutOfReach || failure == ExecutionFailure::kIkJointLimits ||
         failure == ExecutionFailure::kIkCollision || failure == ExecutionFailure::kIkBudgetExhausted;
}

Status Executor::startRepeated(const Action&, LandmarkSource&, const RepeatOptions&, FinishedCallback) {
  return Status::Error("this executor cannot repeat an action");
}

Status Executor::startWithOtherArm(const Action&, const std::vector<Landmark>&, FinishedCallback) {
  return Status::Error("this executor cannot switch arms");
}

}  // namespace pbd
