#include "pbd/core/se3.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pbd {

Pose poseFromPositionQuaternion(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation) {
  Pose pose = Pose::Identity();
  pose.linear() = orientation.normalized().toRotationMatrix();
  pose.translation() = position;
  return pose;
}

PositionQuaternion toPositionQuaternion(const Pose& pose) {
  PositionQuaternion out;
  out.position = pose.translation();
  Eigen::Quaterniond q(pose.rotation());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  out.orientation = q;
  return out;
}

Pose makePose(double x, double y, double z, double roll, double pitch, double yaw) {
  Pose pose = Pose::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

PoseDistance poseDistance(const Pose& a, const Pose& b) {
  PoseDistance d;
  d.translation = (a.translation() - b.translation()).norm();
  // Angle from the quaternion of R_a^T R_b: atan2 form is accurate near 0 and pi,
  // unlike acos((trace - 1) / 2).
  Eigen::Quaterniond q(a.linear().transpose() * b.linear());
  d.rotation = 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
  return d;
}

bool isFinite(const Pose& pose) { return pose.matrix().topRows<3>().allFinite(); }

bool isValidQuaternion(const Eigen::Quaterniond& q, double tolerance) {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) <= tolerance;
}

bool isRigidTransform(const Pose& pose, double tolerance, std::string* why) {
  auto fail = [why](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  if (!pose.matrix().allFinite()) return fail("pose has a NaN or infinite entry");
  const Eigen::Matrix3d r = pose.linear();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tolerance)
    return fail("rotation part is not orthonormal");
  if (r.determinant() < 0.0) return fail("rotation part is a reflection (determinant -1)");
  const Eigen::RowVector4d last = pose.matrix().row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance)
    return fail("last row is not (0 0 0 1)");
  return true;
}

std::string formatPose(const Pose& pose) {
  const Eigen::Vector3d t = pose.translation();
  // R = Rz(yaw) Ry(pitch) Rx(roll): pitch = asin(-r20), yaw = atan2(r10, r00),
  // roll = atan2(r21, r22) (yaw and roll in (-pi, pi], unlike Eigen's eulerAngles).
  const Eigen::Matrix3d r = pose.rotation();
  constexpr double kDeg = 180.0 / M_PI;
  // Values that would print as "-0.0" print as "0.0".
  auto deg = [](double rad) {
    const double d = rad * kDeg;
    return std::abs(d) < 0.05 ? 0.0 : d;
  };
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  double yaw = std::atan2(r(1, 0), r(0, 0));
  double roll = std::atan2(r(2, 1), r(2, 2));
  if (std::abs(r(2, 0)) > 1.0 - 1e-9) {
    // Gimbal lock at pitch +-90 deg: roll and yaw turn about the same axis; put it all in yaw.
    roll = 0.0;
    yaw = std::atan2(-r(0, 1), r(1, 1));
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "xyz=(%.3f, %.3f, %.3f) rpy=(%.1f, %.1f, %.1f) deg", t.x(), t.y(), t.z(), deg(roll),
                deg(pitch), deg(yaw));
  return buf;
}

}  // namespace pbd
