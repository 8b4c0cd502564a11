#include "pbd/core/action.h"

#include <cmath>
#include <set>

namespace pbd {

const char* toString(Arm arm) { return arm == Arm::kRight ? "right" : "left"; }

std::optional<Arm> armFromString(std::string_view text) {
  if (text == "right") return Arm::kRight;
  if (text == "left") return Arm::kLeft;
  return std::nullopt;
}

const char* toString(GripperState state) { return state == GripperState::kOpen ? "open" : "closed"; }

std::optional<GripperState> gripperStateFromString(std::string_view text) {
  if (text == "open") return GripperState::kOpen;
  if (text == "closed") return GripperState::kClosed;
  return std::nullopt;
}

const char* toString(ArmSwitchingSetting setting) {
  switch (setting) {
    case ArmSwitchingSetting::kAuto: return "auto";
    case ArmSwitchingSetting::kNever: return "never";
    case ArmSwitchingSetting::kAlways: return "always";
  }
  return "?";
}

std::optional<ArmSwitchingSetting> armSwitchingSettingFromString(std::string_view text) {
  for (auto setting : {ArmSwitchingSetting::kAuto, ArmSwitchingSetting::kNever, ArmSwitchingSetting::kAlways})
    if (text == toString(setting)) return setting;
  return std::nullopt;
}

const Landmark* findLandmark(const Action& action, std::string_view name) {
  static const Landmark kBase = baseLandmark();
  if (name == kBaseLandmarkName) return &kBase;
  for (const auto& l : action.landmarks)
    if (l.name == name) return &l;
  return nullptr;
}

std::optional<Pose> absolutePose(const Action& action, const ArmState& state) {
  const Landmark* frame = findLandmark(action, state.frame);
  if (!frame) return std::nullopt;
  return Pose(frame->pose * state.pose);
}

std::vector<std::string> usedLandmarks(const Action& action) {
  std::set<std::string> used;
  for (const auto& step : action.steps)
    for (const auto& arm : step.arms)
      if (arm.frame != kBaseLandmarkName) used.insert(arm.frame);
  std::vector<std::string> out;
  for (const auto& l : action.landmarks)
    if (used.count(l.name)) out.push_back(l.name);
  return out;
}

Status validateAction(const Action& action) {
  std::set<std::string> names;
  for (const auto& l : action.landmarks) {
    std::string why;
    if (l.type == LandmarkType::kBase || l.name == kBaseLandmarkName)
      return Status::Error("landmark '" + l.name +
                           "': the robot base is implied and must not be stored as a landmark");
    if (!isValidLandmark(l, &why)) return Status::Error(why);
    if (!names.insert(l.name).second) return Status::Error("landmark '" + l.name + "' is defined twice");
  }
  for (std::size_t i = 0; i < action.steps.size(); ++i) {
    for (Arm arm : kArms) {
      const ArmState& s = action.steps[i].arm(arm);
      const std::string where = "step " + std::to_string(i + 1) + ", " + toString(arm) + " arm: ";
      if (!findLandmark(action, s.frame))
        return Status::Error(where + "frame '" + s.frame + "' is not a landmark of the action");
      std::string why;
      if (!isRigidTransform(s.pose, 1e-6, &why)) return Status::Error(where + why);
      for (double q : s.joints)
        if (!std::isfinite(q)) return Status::Error(where + "joint position is NaN or infinite");
      if ((s.free.bits & ~kAllFreeDimensionBits) != 0)
        return Status::Error(where + "free dimensions mask " + std::to_string(s.free.bits) +
                             " has bits that name no dimension");
      for (std::size_t m = 0; m < s.motion.size(); ++m)
        if (!isRigidTransform(s.motion[m], 1e-6, &why))
          return Status::Error(where + "recorded motion, sample " + std::to_string(m + 1) + ": " + why);
      if (!s.motion.empty() && !s.free.none())
        return Status::Error(where + "a recorded motion cannot leave dimensions free (the path fixes them all)");
      if (s.contacts)
        for (const auto& c : *s.contacts)
          if (c != "table" && (c == kBaseLandmarkName || !findLandmark(action, c)))
            return Status::Error(where + "may touch '" + c + "', which is neither a landmark of the action nor 'table'");
    }
  }
  return Status::Ok();
}

}  // namespace pbd
