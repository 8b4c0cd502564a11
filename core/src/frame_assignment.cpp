#include "pbd/core/frame_assignment.h"

#include <cmath>
#include <limits>
#include <utility>

namespace pbd {

bool FrameAssignmentOptions::IsValid(std::string* error) const {
  if (!std::isfinite(d_max) || d_max < 0.0) {
    if (error) *error = "d_max must be a finite distance >= 0 m (got " + std::to_string(d_max) + ")";
    return false;
  }
  return true;
}

std::string assignFrame(const Eigen::Vector3d& end_effector_position, const std::vector<Landmark>& candidates,
                        const FrameAssignmentOptions& options) {
  const Landmark* best = nullptr;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const auto& l : candidates) {
    if (l.type == LandmarkType::kBase) continue;
    const double d = (l.pose.translation() - end_effector_position).norm();
    // Strict < keeps the earlier candidate on ties; <= d_max includes the boundary.
    if (d <= options.d_max && d < best_distance) {
      best = &l;
      best_distance = d;
    }
  }
  return best ? best->name : std::string(kBaseLandmarkName);
}

Pose expressInFrame(const Pose& absolute, const Pose& frame_pose) { return frame_pose.inverse(Eigen::Isometry) * absolute; }

ArmState makeArmState(const Pose& absolute, GripperState gripper, const std::vector<Landmark>& candidates,
                      const FrameAssignmentOptions& options, std::vector<double> joints) {
  ArmState s;
  s.frame = assignFrame(absolute.translation(), candidates, options);
  Pose frame_pose = Pose::Identity();
  for (const auto& l : candidates)
    if (l.name == s.frame) frame_pose = l.pose;
  s.pose = expressInFrame(absolute, frame_pose);
  s.gripper = gripper;
  s.joints = std::move(joints);
  return s;
}

}  // namespace pbd
