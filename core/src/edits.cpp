#include "pbd/core/edits.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace pbd {
namespace {

std::string stepLabel(std::size_t step) { return "step " + std::to_string(step + 1); }

std::string armStateLabel(std::size_t step, Arm arm) { return stepLabel(step) + ", " + toString(arm) + " arm"; }

Status checkStep(const Action& action, std::size_t step) {
  if (step >= action.steps.size())
    return Status::Error(stepLabel(step) + " does not exist: the action '" + action.name + "' has " +
                         std::to_string(action.steps.size()) + " step(s)");
  return Status::Ok();
}

// Absolute pose of an arm state of a valid action (its frame always resolves).
Pose absoluteOf(const Action& action, const ArmState& state) { return *absolutePose(action, state); }

}  // namespace

Status changeReferenceFrame(Action& action, std::size_t step, Arm arm, const std::string& frame) {
  if (Status s = checkStep(action, step); !s) return s;
  const Landmark* target = findLandmark(action, frame);
  if (!target)
    return Status::Error("reference frame '" + frame + "' is not a landmark of the action '" + action.name + "'");
  ArmState& state = action.steps[step].arm(arm);
  const Pose absolute = absoluteOf(action, state);
  state.pose = expressInFrame(absolute, target->pose);
  state.frame = target->name;
  return Status::Ok();
}

Status changeReferenceFrames(Action& action, const std::vector<std::size_t>& steps, Arm arm,
                             const std::string& frame) {
  if (steps.empty()) return Status::Error("change reference frames: no step given");
  for (std::size_t k : steps)
    if (Status s = checkStep(action, k); !s) return s;
  if (!findLandmark(action, frame))
    return Status::Error("reference frame '" + frame + "' is not a landmark of the action '" + action.name + "'");
  for (std::size_t k : steps) (void)changeReferenceFrame(action, k, arm, frame);  // checked above: cannot fail
  return Status::Ok();
}

Status setRelativePose(Action& action, std::size_t step, Arm arm, const Pose& pose) {
  if (Status s = checkStep(action, step); !s) return s;
  std::string why;
  if (!isRigidTransform(pose, 1e-6, &why)) return Status::Error(armStateLabel(step, arm) + ": new pose refused: " + why);
  action.steps[step].arm(arm).pose = pose;
  return Status::Ok();
}

Status setAbsolutePose(Action& action, std::size_t step, Arm arm, const Pose& absolute, std::vector<double> joints) {
  if (Status s = checkStep(action, step); !s) return s;
  std::string why;
  if (!isRigidTransform(absolute, 1e-6, &why))
    return Status::Error(armStateLabel(step, arm) + ": new pose refused: " + why);
  for (double q : joints)
    if (!std::isfinite(q)) return Status::Error(armStateLabel(step, arm) + ": a joint position is NaN or infinite");
  ArmState& state = action.steps[step].arm(arm);
  state.pose = expressInFrame(absolute, findLandmark(action, state.frame)->pose);
  state.joints = std::move(joints);
  return Status::Ok();
}

Status setGripper(Action& action, std::size_t step, Arm arm, GripperState gripper) {
  if (Status s = checkStep(action, step); !s) return s;
  action.steps[step].arm(arm).gripper = gripper;
  return Status::Ok();
}

Status setFreeDimensions(Action& action, std::size_t step, Arm arm, FreeDimensions free) {
  if (Status s = checkStep(action, step); !s) return s;
  if ((free.bits & ~kAllFreeDimensionBits) != 0)
    return Status::Error(armStateLabel(step, arm) + ": free dimensions mask " + std::to_string(free.bits) +
                         " has bits that name no dimension");
  action.steps[step].arm(arm).free = free;
  return Status::Ok();
}

Status setArmSwitching(Action& action, ArmSwitchingSetting setting) {
  // An enum cast from a number (the HTTP API parses text, but not every caller does).
  if (!armSwitchingSettingFromString(toString(setting)))
    return Status::Error("arm switching " + std::to_string(static_cast<int>(setting)) +
                         " is not one of auto, never, always");
  action.arm_switching = setting;
  return Status::Ok();
}

Status deleteStep(Action& action, std::size_t step) {
  if (Status s = checkStep(action, step); !s) return s;
  action.steps.erase(action.steps.begin() + static_cast<std::ptrdiff_t>(step));
  return Status::Ok();
}

Status deleteLandmark(Action& action, const std::string& name, std::vector<ArmStateRef>* reassigned) {
  if (name == kBaseLandmarkName) return Status::Error("the robot base landmark 'base' can never be deleted");
  auto it = std::find_if(action.landmarks.begin(), action.landmarks.end(),
                         [&](const Landmark& l) { return l.name == name; });
  if (it == action.landmarks.end())
    return Status::Error("landmark '" + name + "' is not a landmark of the action '" + action.name + "'");
  const Pose removed_pose = it->pose;
  action.landmarks.erase(it);
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    for (Arm arm : kArms) {
      ArmState& state = action.steps[k].arm(arm);
      if (state.frame != name) continue;
      state.pose = removed_pose * state.pose;
      state.frame = std::string(kBaseLandmarkName);
      if (reassigned) reassigned->push_back({k, arm});
    }
  }
  return Status::Ok();
}

Status renameLandmark(Action& action, const std::string& name, const std::string& new_name) {
  if (name == kBaseLandmarkName) return Status::Error("the robot base landmark 'base' keeps its name");
  auto it = std::find_if(action.landmarks.begin(), action.landmarks.end(),
                         [&](const Landmark& l) { return l.name == name; });
  if (it == action.landmarks.end())
    return Status::Error("landmark '" + name + "' is not a landmark of the action '" + action.name + "'");
  if (new_name.find_first_not_of(" \t\r\n") == std::string::npos) return Status::Error("the new name is empty");
  if (new_name == name) return Status::Error("landmark " + name + " has that name already");
  // "table" is what a step's "may touch" list calls the table (action.h).
  if (new_name == kBaseLandmarkName || new_name == "table")
    return Status::Error("the name " + new_name + " is taken: it means the robot's " +
                         (new_name == "table" ? "table" : "base"));
  if (findLandmark(action, new_name)) return Status::Error("the name " + new_name + " is taken by another landmark");
  it->name = new_name;
  for (Step& step : action.steps) {
    for (Arm arm : kArms) {
      ArmState& state = step.arm(arm);
      if (state.frame == name) state.frame = new_name;
      if (state.contacts) std::replace(state.contacts->begin(), state.contacts->end(), name, new_name);
    }
  }
  return Status::Ok();
}

std::string describeReassigned(const std::vector<ArmStateRef>& states, std::string_view frame) {
  std::string text;
  for (Arm arm : kArms) {
    std::vector<std::size_t> steps;
    for (const ArmStateRef& r : states)
      if (r.arm == arm) steps.push_back(r.step + 1);
    if (steps.empty()) continue;
    std::string list;
    for (std::size_t i = 0; i < steps.size(); ++i)
      list += (i == 0 ? "" : i + 1 == steps.size() ? " and " : ", ") + std::to_string(steps[i]);
    text += (text.empty() ? "" : " ") + std::string(steps.size() == 1 ? "Step " : "Steps ") + list + " (" +
            toString(arm) + " arm) " + (steps.size() == 1 ? "is" : "are") + " now relative to " + std::string(frame) + ".";
  }
  return text;
}

Status appendStep(Action& action, Step step) {
  for (Arm arm : kArms) {
    const ArmState& s = step.arm(arm);
    const std::string where = "new step, " + std::string(toString(arm)) + " arm: ";
    if (!findLandmark(action, s.frame))
      return Status::Error(where + "frame '" + s.frame + "' is not a landmark of the action");
    std::string why;
    if (!isRigidTransform(s.pose, 1e-6, &why)) return Status::Error(where + why);
  }
  action.steps.push_back(std::move(step));
  return Status::Ok();
}

Status mergeLandmarks(Action& action, const std::vector<Landmark>& recorded) {
  for (const auto& l : recorded) {
    std::string why;
    if (l.type == LandmarkType::kBase) continue;  // the base is implied, never stored
    if (!isValidLandmark(l, &why)) return Status::Error("recorded " + why);
  }
  const std::vector<std::string> used = usedLandmarks(action);
  for (const auto& l : recorded) {
    if (l.type == LandmarkType::kBase) continue;
    auto it = std::find_if(action.landmarks.begin(), action.landmarks.end(),
                           [&](const Landmark& x) { return x.name == l.name; });
    if (it == action.landmarks.end()) {
      action.landmarks.push_back(l);
    } else if (std::find(used.begin(), used.end(), l.name) == used.end()) {
      *it = l;
    }
  }
  return Status::Ok();
}

const char* toString(EditRequest::Kind kind) {
  switch (kind) {
    case EditRequest::Kind::kChangeReferenceFrame: return "change reference frame";
    case EditRequest::Kind::kChangeReferenceFrames: return "change reference frames";
    case EditRequest::Kind::kSetRelativePose: return "set relative pose";
    case EditRequest::Kind::kSetAbsolutePose: return "set absolute pose";
    case EditRequest::Kind::kSetGripper: return "set gripper";
    case EditRequest::Kind::kDeleteStep: return "delete step";
    case EditRequest::Kind::kDeleteLandmark: return "delete landmark";
    case EditRequest::Kind::kSetFreeDimensions: return "set free dimensions";
    case EditRequest::Kind::kRenameLandmark: return "rename landmark";
    case EditRequest::Kind::kSetArmSwitching: return "set arm switching";
  }
  return "unknown edit";
}

Status applyEdit(Action& action, const EditRequest& edit) {
  switch (edit.kind) {
    case EditRequest::Kind::kChangeReferenceFrame: return changeReferenceFrame(action, edit.step, edit.arm, edit.frame);
    case EditRequest::Kind::kChangeReferenceFrames:
      return changeReferenceFrames(action, edit.steps, edit.arm, edit.frame);
    case EditRequest::Kind::kSetRelativePose: return setRelativePose(action, edit.step, edit.arm, edit.pose);
    case EditRequest::Kind::kSetAbsolutePose:
      return setAbsolutePose(action, edit.step, edit.arm, edit.pose, edit.joints);
    case EditRequest::Kind::kSetGripper: return setGripper(action, edit.step, edit.arm, edit.gripper);
    case EditRequest::Kind::kDeleteStep: return deleteStep(action, edit.step);
    case EditRequest::Kind::kDeleteLandmark: return deleteLandmark(action, edit.landmark);
    case EditRequest::Kind::kSetFreeDimensions: return setFreeDimensions(action, edit.step, edit.arm, edit.free);
    case EditRequest::Kind::kRenameLandmark: return renameLandmark(action, edit.landmark, edit.name);
    case EditRequest::Kind::kSetArmSwitching: return setArmSwitching(action, edit.arm_switching);
  }
  return Status::Error("unknown edit kind");
}

std::string describeEdit(const EditRequest& edit) {
  const std::string state = armStateLabel(edit.step, edit.arm);
  switch (edit.kind) {
    case EditRequest::Kind::kChangeReferenceFrame:
      return "Changed the reference frame of " + state + ", to " + edit.frame + ".";
    case EditRequest::Kind::kChangeReferenceFrames: {
      std::string list;
      for (std::size_t i = 0; i < edit.steps.size(); ++i)
        list += (i == 0 ? "" : i + 1 == edit.steps.size() ? " and " : ", ") + std::to_string(edit.steps[i] + 1);
      return "Changed the reference frame of step" + std::string(edit.steps.size() == 1 ? " " : "s ") + list + ", " +
             toString(edit.arm) + " arm, to " + edit.frame + ".";
    }
    case EditRequest::Kind::kSetRelativePose: return "Moved the pose of " + state + ".";
    case EditRequest::Kind::kSetAbsolutePose: return "Set the pose of " + state + " to the arm's configuration.";
    case EditRequest::Kind::kSetGripper:
      return "Set the gripper of " + state + " to " + toString(edit.gripper) + ".";
    case EditRequest::Kind::kDeleteStep: return "Deleted " + stepLabel(edit.step) + ".";
    case EditRequest::Kind::kDeleteLandmark: return "Deleted landmark " + edit.landmark + ".";
    case EditRequest::Kind::kSetFreeDimensions:
      return "Set the free dimensions of " + state + " to " + formatFreeDimensions(edit.free) + ".";
    case EditRequest::Kind::kRenameLandmark: return "Renamed landmark " + edit.landmark + " to " + edit.name + ".";
    case EditRequest::Kind::kSetArmSwitching:
      return std::string("Set the arm switching of the action to ") + toString(edit.arm_switching) + ".";
  }
  return "Edited the action.";
}

}  // namespace pbd
