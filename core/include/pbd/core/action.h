// pbd/core/action.h -- arm states, steps and actions, exactly as the paper's Sec. II-A.
//
// An arm state is (theta_f, f, g): the end-effector pose theta_f expressed in the
// reference frame f (a landmark of the action, or the base), and the gripper state g.
// A step holds one arm state per arm, so both arms always have the same number of
// steps. An action is a sequence of steps plus the landmarks L_d recorded for it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/core/free_dimensions.h"
#include "pbd/core/landmark.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd {

enum class Arm { kRight = 0, kLeft = 1 };
inline constexpr std::array<Arm, 2> kArms = {Arm::kRight, Arm::kLeft};
// "right", "left".
const char* toString(Arm arm);
std::optional<Arm> armFromString(std::string_view text);

enum class GripperState { kOpen, kClosed };
// "open", "closed".
const char* toString(GripperState state);
std::optional<GripperState> gripperStateFromString(std::string_view text);

struct ArmState {
  // theta_f: end-effector pose in the frame named by `frame`.
  Pose pose = Pose::Identity();
  // f: the name of a landmark of the action, or kBaseLandmarkName (absolute).
  std::string frame = std::string(kBaseLandmarkName);
  GripperState gripper = GripperState::kOpen;
  // The arm's joint positions when the pose was demonstrated (radians; empty when
  // unknown). Not part of the paper's triple: kept to seed IK at execution.
  std::vector<double> joints;
  // Relaxed relativity (free_dimensions.h): the coordinates of `pose` in `frame` the
  // executor may choose. Default none: the paper's fixed pose.
  FreeDimensions free;
  // What the step may touch (action landmark names and "table", core/contact_intent.h),
  // when edited; unset: derived from the demonstration (deriveIntendedContacts).
  std::optional<std::vector<std::string>> contacts;
  // Recorded motion (core/motion.h): the poses the arm passes through on its way into this
  // step, in order, each relative to `pose` (a sample's pose in `frame` is pose * motion[i]);
  // the end, `pose` itself, is not repeated. Default empty: a keyframe, reached by the
  // straight joint-space move of the paper's representation.
  std::vector<Pose> motion;
};

struct Step {
  std::array<ArmState, 2> arms;

  ArmState& arm(Arm a) { return arms[static_cast<std::size_t>(a)]; }
  const ArmState& arm(Arm a) const { return arms[static_cast<std::size_t>(a)]; }
};

// Automatic arm switching for one action (core/mirror.h; the executor's
// ExecutorOptions::arm_switching). kAuto (default): run the action mirrored, the arms'
// roles swapped, when the demonstrated arm cannot reach and the other can. kNever: only
// as demonstrated, the paper's behaviour (e.g. the left arm holds something the right
// arm's side of the table must not see moved). kAlways: always mirrored (a demonstration
// made with the wrong arm).
enum class ArmSwitchingSetting { kAuto, kNever, kAlways };
// "auto", "never", "always".
const char* toString(ArmSwitchingSetting setting);
std::optional<ArmSwitchingSetting> armSwitchingSettingFromString(std::string_view text);

struct Action {
  // Library id (0 until stored).
  std::int64_t id = 0;
  std::string name;
  std::vector<Step> steps;
  // L_d: the landmarks recorded for this action (never the base, which is implied).
  std::vector<Landmark> landmarks;
  // When the executor may run this action with the other arm (see above).
  ArmSwitchingSetting arm_switching = ArmSwitchingSetting::kAuto;
};

// The landmark called `name`: the base for kBaseLandmarkName, else one of
// action.landmarks; nullptr when there is none.
const Landmark* findLandmark(const Action& action, std::string_view name);

// T(phi_f) * T(theta_f): the arm state's pose in the base frame; nullopt when its
// frame names no landmark of the action.
std::optional<Pose> absolutePose(const Action& action, const ArmState& state);

// L_a: the names of the landmarks some step uses (excluding the base), in the order
// of action.landmarks.
std::vector<std::string> usedLandmarks(const Action& action);

// Checks every invariant: landmark names unique and valid (isValidLandmark), no
// stored landmark named "base", every arm state's frame resolves, every pose rigid
// and finite, joints finite, motion samples rigid and finite, and no arm state both
// with a recorded motion and free dimensions (a path has no coordinates to choose).
// The message names the first offending element, e.g. "step 3, right arm: frame 'cup 2' is not a landmark of the action".
Status validateAction(const Action& action);

}  // namespace pbd
