// pbd/core/edits.h -- the edits a person makes to a learned action (paper Sec. II-C).
//
// Every edit either succeeds and leaves a valid action, or fails with a Status that
// names the input and the reason and leaves the action exactly as it was.
// Steps are numbered from 0 in this API; messages shown to people number them
// from 1 ("step 1" is steps[0]), as the GUI labels them.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/frame_assignment.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd {

// Re-expresses the arm state in `frame` (a landmark of the action or the base): the
// absolute pose stays where it is, theta_new = T(phi_new)^-1 * T(phi_old) * theta_old.
Status changeReferenceFrame(Action& action, std::size_t step, Arm arm, const std::string& frame);

// Re-expresses several arm states of one arm in `frame` at once, as one change (one
// undo): a whole motion moved to another frame, as a frame warning's fix does. `steps`
// must not be empty; all or nothing (an unknown step or frame changes none).
Status changeReferenceFrames(Action& action, const std::vector<std::size_t>& steps, Arm arm,
                             const std::string& frame);

// Sets theta_f (the pose relative to the arm state's current frame), e.g. after the
// person dragged the gripper's 6-DoF handle. `pose` must be rigid and finite.
Status setRelativePose(Action& action, std::size_t step, Arm arm, const Pose& pose);

// Sets the arm state to an absolute end-effector pose (base frame), re-expressed in
// the arm state's current frame; `joints` (may be empty) replaces the stored joints.
// This is "Move to current arm configuration" with the robot's current pose.
Status setAbsolutePose(Action& action, std::size_t step, Arm arm, const Pose& absolute,
                       std::vector<double> joints);

// Sets the gripper state of one arm state.
Status setGripper(Action& action, std::size_t step, Arm arm, GripperState gripper);

// Relaxed relativity: sets which coordinates of the arm state's pose, in its current
// frame, the executor may choose (free_dimensions.h). The pose itself stays: it is the
// demonstrated value the executor stays nearest to. Changing the frame later keeps the
// set, which then names that frame's coordinates.
Status setFreeDimensions(Action& action, std::size_t step, Arm arm, FreeDimensions free);

// Arm switching: sets when the executor may run the action with the other arm
// (Action::arm_switching). Refused for a value that is none of the settings.
Status setArmSwitching(Action& action, ArmSwitchingSetting setting);

// Deletes a step (both arms).
Status deleteStep(Action& action, std::size_t step);

// One arm state of an action: steps[step].arm(arm).
struct ArmStateRef {
  std::size_t step = 0;
  Arm arm = Arm::kRight;
};

// Deletes a landmark (never the base). The arm states that used it keep their absolute
// pose and are re-expressed in the base: the landmark nearest them now is not the object
// they were demonstrated on, and making them relative to it would invent a relation the
// person never showed (they can choose a frame again in the pose's menu). `reassigned`
// (may be null) receives the arm states that changed frame, in step order.
Status deleteLandmark(Action& action, const std::string& name, std::vector<ArmStateRef>* reassigned = nullptr);

// Renames landmark `name` (never the base) to `new_name`, and with it every arm state's
// frame and "may touch" entry that names it: a name is how a person tells landmarks apart
// ("box" -> "snack box"), so nothing else changes. Refused when `new_name` is empty or
// blank, "base" or "table" (names the action already gives a meaning), or another
// landmark's name; renaming to the same name is a change of nothing and is refused too.
Status renameLandmark(Action& action, const std::string& name, const std::string& new_name);

// "Steps 1 and 3 (right arm) are now relative to base." for people (steps from 1).
std::string describeReassigned(const std::vector<ArmStateRef>& states, std::string_view frame);

// Appends a step; its arm states must reference landmarks of the action.
Status appendStep(Action& action, Step step);

// Adds landmarks recorded during the demonstration to L_d. A landmark whose name is
// new is added. One whose name exists replaces the stored one only when no step uses
// the stored one; otherwise the stored one is kept so that no demonstrated pose moves
// (phi is the pose the steps were recorded against). Invalid landmarks are refused.
Status mergeLandmarks(Action& action, const std::vector<Landmark>& recorded);

// One edit as data: what the GUI and the HTTP API send. `applyEdit` dispatches to
// the functions above.
struct EditRequest {
  enum class Kind {
    kChangeReferenceFrame,  // step, arm, frame
    kChangeReferenceFrames, // steps (step: the one shown, e.g. the warned one), arm, frame
    kSetRelativePose,       // step, arm, pose
    kSetAbsolutePose,       // step, arm, pose (base frame), joints
    kSetGripper,            // step, arm, gripper
    kDeleteStep,            // step
    kDeleteLandmark,        // landmark
    kSetFreeDimensions,     // step, arm, free
    kRenameLandmark,        // landmark, name
    kSetArmSwitching,       // arm_switching (the whole action: no step)
  };
  Kind kind = Kind::kDeleteStep;
  std::size_t step = 0;
  std::vector<std::size_t> steps;  // kChangeReferenceFrames only
  Arm arm = Arm::kRight;
  std::string frame;
  Pose pose = Pose::Identity();
  std::vector<double> joints;
  GripperState gripper = GripperState::kOpen;
  std::string landmark;
  std::string name;     // kRenameLandmark only: the landmark's new name
  FreeDimensions free;  // kSetFreeDimensions only
  ArmSwitchingSetting arm_switching = ArmSwitchingSetting::kAuto;  // kSetArmSwitching only
};

// "change reference frame", "set relative pose", ...
const char* toString(EditRequest::Kind kind);

Status applyEdit(Action& action, const EditRequest& edit);

// A short sentence for people: "Changed the reference frame of step 2, right arm, to cup 1."
std::string describeEdit(const EditRequest& edit);

}  // namespace pbd
