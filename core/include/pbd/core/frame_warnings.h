// pbd/core/frame_warnings.h -- reference frames that are probably not what the person meant.
//
// The most common reason a demonstrated action fails in a new situation is "false
// relativeness" (paper Sec. V): a pose tied to the wrong object, or to none. These
// warnings are computed from the action alone (its steps, frames and the landmarks'
// demonstrated poses), so a front end can show them before the action ever runs. Each
// warning carries a fix that is an ordinary edit (EditRequest, kChangeReferenceFrame):
// applying it goes through the action's history and can be undone like any edit.
//
// Terms: for one arm, a grasp step is a step whose gripper is closed while the step
// before it had it open; a release step the opposite. From a grasp to the next release
// the arm carries the object the grasp was made on (its frame, or for an absolute grasp
// the landmark nearest it within d_max).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/edits.h"

namespace pbd {

struct FrameWarningOptions {
  // d_max, m: as FrameAssignmentOptions::d_max, the distance within which a landmark
  // is "near" the gripper. Default 0.4 m (FrameAssignmentOptions' default).
  double d_max = 0.4;
  // How far apart two poses of one arm may be and still belong to one motion on one
  // object (above an object and down to it, a lift after a grasp), m. Poses of a carry
  // farther than this from where the grasp was are no longer "at" the grasped object.
  // Default 0.2 m: the approaches and lifts of the shipped demonstrations are 0.09-0.15
  // m, their carries to a place 0.3 m and more.
  double motion_radius = 0.2;

  // False (with the option and the reason in *error) when a distance is not finite or
  // is negative, or motion_radius is 0.
  bool IsValid(std::string* error) const;
};

enum class FrameWarningKind {
  // A step that carries (or just released) an object and is relative to that object:
  // the place moves with where the object started.
  kRelativeToCarried,
  // Relative to a landmark farther than d_max from the gripper: demonstration never
  // assigns such a frame, an edit did.
  kFarFromFrame,
  // A grasp or release relative to another object than the step next to it in the
  // same short motion (its approach or retreat).
  kSplitMotion,
  // An absolute grasp within d_max of a landmark: the grasp does not follow the object.
  kAbsoluteNearObject,
};
// "relative_to_carried", "far_from_frame", "split_motion", "absolute_near_object".
const char* toString(FrameWarningKind kind);

struct FrameWarning {
  std::size_t step = 0;  // index into Action::steps (people see step + 1)
  Arm arm = Arm::kRight;
  FrameWarningKind kind = FrameWarningKind::kRelativeToCarried;
  // For people, steps numbered from 1: "Step 5, right arm: ...".
  std::string sentence;
  // The suggested change, an ordinary edit: kChangeReferenceFrame of (step, arm).
  EditRequest fix;
  // The fix as a button says it: "make absolute", "relative to box".
  std::string fix_label;
};

// Every warning of `action`, in step order then arm (right first) then kind; an arm state
// whose frame one warning's fix already changes gets no second warning (the earlier kind
// of the enum wins). An
// action whose frames all resolve is expected (validateAction); arm states whose frame
// does not resolve are skipped. Throws std::invalid_argument when options are invalid.
std::vector<FrameWarning> frameWarnings(const Action& action, const FrameWarningOptions& options = {});

}  // namespace pbd
