#include "pbd/planning/kinematics.h"

#include <cmath>

namespace pbd::planning {

ChainData::ChainData(const ChainModel& model)
    : frames(static_cast<std::size_t>(model.numJoints()), Pose::Identity()),
      jacobian(6, model.numJoints()) {
  jacobian.setZero();
}

namespace {

// Rotation by angle q about unit axis a (Rodrigues), without Eigen's AngleAxis detour.
inline Eigen::Matrix3d axisRotation(const Eigen::Vector3d& a, double q) {
  const double s = std::sin(q), c = std::cos(q), t = 1.0 - c;
  Eigen::Matrix3d R;
  R << t * a.x() * a.x() + c, t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
      t * a.x() * a.y() + s * a.z(), t * a.y() * a.y() + c, t * a.y() * a.z() - s * a.x(),
      t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), t * a.z() * a.z() + c;
  return R;
}

}  // namespace

void forwardKinematics(const ChainModel& model, ChainData& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const auto& segs = model.segments();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const auto& s = segs[i];
    // Fixed part, then the joint motion.
    p = p + R * s.fixed.translation();
    R = R * s.fixed.linear();
    const double qi = q[static_cast<Eigen::Index>(i)];
    if (s.type == JointType::kPrismatic) {
      p = p + R * (qi * s.axis);
    } else {
      R = R * axisRotation(s.axis, qi);
    }
    data.frames[i].linear() = R;
    data.frames[i].translation() = p;
  }
  const Pose& t = model.tipOffset();
  data.tip.translation() = p + R * t.translation();
  data.tip.linear() = R * t.linear();
}

void computeJacobian(const ChainModel& model, ChainData& data) {
  const auto& segs = model.segments();
  const Eigen::Vector3d tip = data.tip.translation();
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const auto col = static_cast<Eigen::Index>(i);
    const Eigen::Vector3d axis = data.frames[i].linear() * segs[i].axis;
    if (segs[i].type == JointType::kPrismatic) {
      data.jacobian.block<3, 1>(0, col) = axis;
      data.jacobian.block<3, 1>(3, col).setZero();
    } else {
      data.jacobian.block<3, 1>(0, col) = axis.cross(tip - data.frames[i].translation());
      data.jacobian.block<3, 1>(3, col) = axis;
    }
  }
}

void computeJacobian(const ChainModel& model, ChainData& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  forwardKinematics(model, data, q);
  computeJacobian(model, data);
}

void pointJacobian(const ChainModel& model, const ChainData& data, int frame, const Eigen::Vector3d& point_in_base,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> out) {
  const auto& segs = model.segments();
  out.setZero();
  for (int i = 0; i <= frame && i < model.numJoints(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector3d axis = data.frames[k].linear() * segs[k].axis;
    if (segs[k].type == JointType::kPrismatic)
      out.col(i) = axis;
    else
      out.col(i) = axis.cross(point_in_base - data.frames[k].translation());
  }
}

}  // namespace pbd::planning
