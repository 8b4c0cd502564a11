#include "pbd/core/mirror.h"

#include <array>
#include <utility>
#include <vector>

namespace pbd {

Pose mirrorPose(const Pose& pose) {
  const Eigen::Matrix3d S = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  Pose out = Pose::Identity();
  out.linear() = S * pose.linear() * S;
  out.translation() = S * pose.translation();
  return out;
}

Arm otherArm(Arm arm) { return arm == Arm::kRight ? Arm::kLeft : Arm::kRight; }

namespace {

Landmark mirrorLandmark(Landmark landmark) {
  landmark.pose = mirrorPose(landmark.pose);
  for (auto& p : landmark.points) p.y() = -p.y();
  return landmark;
}

// Whether `frame` names one of the action's landmarks other than the base.
bool onLandmark(const Action& action, const std::string& frame) {
  for (const Landmark& l : action.landmarks)
    if (l.name == frame) return l.type != LandmarkType::kBase;
  return false;
}

// Per step, whether `arm`'s state there is a place in the world for what it grasped: a
// base-frame step after the arm closed its gripper at a landmark (a grasp), up to its next
// step at a landmark with the gripper open (the carry, the put-down and the way off it).
std::vector<bool> placesAfterGrasp(const Action& action, Arm arm) {
  std::vector<bool> out(action.steps.size(), false);
  bool grasped = false;
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    const ArmState& s = action.steps[k].arm(arm);
    if (onLandmark(action, s.frame)) {
      const bool closes =
          s.gripper == GripperState::kClosed && (k == 0 || action.steps[k - 1].arm(arm).gripper == GripperState::kOpen);
      if (closes) grasped = true;
      else if (s.gripper == GripperState::kOpen) grasped = false;
    } else if (s.frame == kBaseLandmarkName) {
      out[k] = grasped;
    }
  }
  return out;
}

ArmState mirrorArmState(ArmState state, const MirrorOptions& options) {
  state.pose = mirrorPose(state.pose);
  // The reflection is a homomorphism (S (A B) S = (S A S)(S B S)), so samples relative to
  // the step's pose mirror on their own.
  for (Pose& m : state.motion) m = mirrorPose(m);
  if (options.joint_signs.size() == state.joints.size()) {
    for (std::size_t j = 0; j < state.joints.size(); ++j) state.joints[j] *= options.joint_signs[j];
  } else {
    state.joints.clear();  // no mapping for this arm's joints: they only seeded IK
  }
  return state;
}

}  // namespace

Action mirrorAction(const Action& action, const MirrorOptions& options) {
  Action out = action;
  for (auto& l : out.landmarks) l = mirrorLandmark(std::move(l));
  const std::array<std::vector<bool>, 2> places = {placesAfterGrasp(action, Arm::kRight),
                                                   placesAfterGrasp(action, Arm::kLeft)};
  for (std::size_t k = 0; k < out.steps.size(); ++k) {
    Step& step = out.steps[k];
    const Step& given = action.steps[k];
    for (Arm from : {Arm::kRight, Arm::kLeft}) {
      ArmState& to = step.arm(otherArm(from));
      if (places[static_cast<std::size_t>(from)][k]) {
        // Where the object goes stays where it was shown: the other arm puts it there. Its
        // joints were the demonstrated arm's for this pose, no seed for the other one.
        to = given.arm(from);
        to.joints.clear();
      } else {
        to = mirrorArmState(given.arm(from), options);
      }
    }
  }
  return out;
}

}  // namespace pbd
