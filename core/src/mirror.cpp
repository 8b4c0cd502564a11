#include "pbd/core/mirror.h"

#include <array>
#include <string>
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

// Per step, what `arm` does with a grasp: the landmark it holds (it closed its gripper there
// and has not yet come back to a landmark with the gripper open; empty: none) and whether its
// state is then a place in the world for it (in the base frame): the carry, the put-down and
// the way off it.
struct GraspSpan {
  std::vector<std::string> held;
  std::vector<bool> place;
};

GraspSpan graspSpan(const Action& action, Arm arm) {
  GraspSpan out{std::vector<std::string>(action.steps.size()), std::vector<bool>(action.steps.size(), false)};
  std::string grasped;
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    const ArmState& s = action.steps[k].arm(arm);
    if (onLandmark(action, s.frame)) {
      const bool closes =
          s.gripper == GripperState::kClosed && (k == 0 || action.steps[k - 1].arm(arm).gripper == GripperState::kOpen);
      if (closes) grasped = s.frame;
      else if (s.gripper == GripperState::kOpen) grasped.clear();
    } else if (s.frame == kBaseLandmarkName) {
      out.place[k] = !grasped.empty();
    }
    out.held[k] = grasped;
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
  const std::array<GraspSpan, 2> spans = {graspSpan(action, Arm::kRight), graspSpan(action, Arm::kLeft)};
  for (std::size_t k = 0; k < out.steps.size(); ++k) {
    Step& step = out.steps[k];
    const Step& given = action.steps[k];
    for (Arm from : {Arm::kRight, Arm::kLeft}) {
      ArmState& to = step.arm(otherArm(from));
      const GraspSpan& mine = spans[static_cast<std::size_t>(from)];
      const GraspSpan& other = spans[static_cast<std::size_t>(otherArm(from))];
      // Where the object goes stays where it was shown: the other arm puts it there (its
      // joints were the demonstrated arm's for this pose, no seed for the other one). Not
      // while the other arm holds the same object: two hands on one object (a tray) keep
      // their grip only if both are mirrored; kept places would put each hand at the other's.
      if (mine.place[k] && mine.held[k] != other.held[k]) {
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
