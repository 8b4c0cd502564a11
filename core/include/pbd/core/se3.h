// pbd/core/se3.h -- rigid transforms (SE(3)) on Eigen.
//
// Every pose in pbd is an Eigen::Isometry3d that maps points of a child frame
// into its parent frame (T_parent_child). Units: metres and radians.
#pragma once

#include <Eigen/Geometry>
#include <string>

namespace pbd {

using Pose = Eigen::Isometry3d;

// A pose as position + unit quaternion, the exchange form (JSON, SQLite, GUI).
struct PositionQuaternion {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

// Builds a pose; the quaternion is normalized. Precondition: its norm is not ~0
// (check with isValidQuaternion first when the input comes from a user).
Pose poseFromPositionQuaternion(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation);
// The canonical exchange form: unit quaternion with w >= 0 (q and -q are the same rotation).
PositionQuaternion toPositionQuaternion(const Pose& pose);

// Translation x, y, z then intrinsic rotation about z (yaw), y (pitch), x (roll):
// R = Rz(yaw) * Ry(pitch) * Rx(roll), the ROS/URDF "rpy" convention.
Pose makePose(double x, double y, double z, double roll = 0.0, double pitch = 0.0, double yaw = 0.0);

// Distance between two poses, kept as its two parts (they have different units).
struct PoseDistance {
  double translation = 0.0;  // metres, Euclidean distance of the origins
  double rotation = 0.0;     // radians in [0, pi], angle of R_a^T R_b
};
PoseDistance poseDistance(const Pose& a, const Pose& b);

// True when all 12 meaningful entries are finite.
bool isFinite(const Pose& pose);
// True when q is finite and its norm is within `tolerance` of 1 (user input that is
// not normalized is refused rather than silently fixed when far from unit length).
bool isValidQuaternion(const Eigen::Quaterniond& q, double tolerance = 1e-3);
// True when the pose is finite, its linear part is a rotation (orthonormal, det +1)
// within `tolerance`, and its last row is (0 0 0 1). On false, `why` says which.
bool isRigidTransform(const Pose& pose, double tolerance = 1e-6, std::string* why = nullptr);

// "xyz=(0.500, -0.100, 0.800) rpy=(0.0, 90.0, 0.0) deg": for messages and `pbd action show`.
std::string formatPose(const Pose& pose);

}  // namespace pbd
