#include "pbd/core/mirror.h"

#include <utility>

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
  for (auto& step : out.steps) {
    const ArmState right = step.arm(Arm::kRight);
    step.arm(Arm::kRight) = mirrorArmState(step.arm(Arm::kLeft), options);
    step.arm(Arm::kLeft) = mirrorArmState(right, options);
  }
  return out;
}

}  // namespace pbd
