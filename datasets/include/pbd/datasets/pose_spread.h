// pbd/datasets/pose_spread.h -- how much one object-fixed landmark moves across views.
//
// The paper's failure (Alexandrova et al. 2014, Sec. IV): the landmark's origin moved
// "relative to the true geometry of the object" with the viewpoint. Express each view's
// landmark in the object's true frame (T_object_landmark = T_camera_object^-1
// T_camera_landmark); a landmark that stays on the object gives the same pose in every
// view. The spread is each pose's distance to the set's median (origins: the
// component-wise median) and its yaw about the table normal from the median yaw; a
// constant error of the ground truth (an offset of the object pose) moves every pose
// alike and does not enter it.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "pbd/core/se3.h"

namespace pbd::datasets {

struct SpreadStats {
  int count = 0, yaw_count = 0;
  double median_position = 0, p90_position = 0;  // m
  double median_yaw_deg = 0, p90_yaw_deg = 0;
};

// Appends each pose's deviation from the median of `poses` (landmarks in the object's
// frame): distance (m) to `position`, and, when yaw_period > 0 (rad: pi for a box, whose x
// axis is defined up to a half turn), |yaw about `up`| (deg, wrapped into half a period)
// to `yaw_deg`. `up`: the table normal in the object's frame.
void appendSpread(const std::vector<Pose>& poses, const Eigen::Vector3d& up, double yaw_period,
                  std::vector<double>* position, std::vector<double>* yaw_deg);

// Median and p90 of deviations appendSpread gave (pooled over several sets).
SpreadStats spreadStats(const std::vector<double>& position, const std::vector<double>& yaw_deg);

}  // namespace pbd::datasets
