// pbd/core/frame_assignment.h -- which landmark a demonstrated pose is relative to.
//
// At demonstration (paper Sec. II-A) each arm state's frame f is the landmark
// nearest the absolute end-effector position if it lies within d_max, else the base
// (absolute), and theta_f = T(phi_f)^-1 * theta_l0.
#pragma once

#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/landmark.h"
#include "pbd/core/se3.h"

namespace pbd {

struct FrameAssignmentOptions {
  // d_max, metres: a landmark farther than this from the end-effector position is
  // never chosen. Default 0.4 m measured in 3-D, the value of the paper's own code
  // (pr2_pbd). We keep 3-D rather than the later forks' 2-D table-plane distance
  // (0.3 / 0.25 m) on purpose: a pre-grasp above a tall object (a bottle, a pan with
  // its lid) sits 0.2-0.3 m above the object's origin and must stay relative to it,
  // while a 2-D distance would also tie poses high above the table (carrying,
  // handing over) to whatever lies below them. The 0.4 m radius still separates
  // objects that stand more than ~0.4 m apart, the spacing of the paper's tasks.
  double d_max = 0.4;

  // False (with the reason in *error) when d_max is not finite or is negative.
  bool IsValid(std::string* error) const;
};

// The name of the landmark nearest `end_effector_position` among `candidates` with
// a distance <= d_max (ties: the earlier candidate), else kBaseLandmarkName. Base-type
// candidates are ignored (the base is the fallback, not a candidate).
std::string assignFrame(const Eigen::Vector3d& end_effector_position,
                        const std::vector<Landmark>& candidates,
                        const FrameAssignmentOptions& options);

// theta_f = T(phi_f)^-1 * absolute.
Pose expressInFrame(const Pose& absolute, const Pose& frame_pose);

// An arm state for an end-effector pose given in the base frame, with its frame
// assigned among `candidates` and its pose expressed in that frame.
ArmState makeArmState(const Pose& absolute, GripperState gripper,
                      const std::vector<Landmark>& candidates,
                      const FrameAssignmentOptions& options,
                      std::vector<double> joints = {});

}  // namespace pbd
