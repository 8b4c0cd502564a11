// pbd/planning/kinematics.h -- forward kinematics and the geometric Jacobian of a chain.
//
// Allocation-free: ChainData is sized once for its ChainModel; forwardKinematics and
// computeJacobian only write into it. One ChainData per thread (the model is shared).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/planning/robot_model.h"

namespace pbd::planning {

struct ChainData {
  explicit ChainData(const ChainModel& model);

  // frames[i] = T_base_child(i): the child frame of movable joint i, in the chain base frame.
  std::vector<Pose, Eigen::aligned_allocator<Pose>> frames;
  // T_base_tip.
  Pose tip = Pose::Identity();
  // Geometric Jacobian of the tip origin, in the chain base frame: rows 0-2 linear
  // velocity of the tip origin, rows 3-5 angular velocity; one column per movable joint.
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
};

// Fills data.frames and data.tip for joint positions q (numJoints() entries; not checked
// against limits).
void forwardKinematics(const ChainModel& model, ChainData& data, const Eigen::Ref<const Eigen::VectorXd>& q);

// Fills data.jacobian from the frames of the last forwardKinematics call.
void computeJacobian(const ChainModel& model, ChainData& data);

// forwardKinematics then computeJacobian.
void computeJacobian(const ChainModel& model, ChainData& data, const Eigen::Ref<const Eigen::VectorXd>& q);

// The linear-velocity Jacobian (3 x numJoints) of a point rigidly attached to the child
// frame of joint `frame` (point given in the base frame), from the last forwardKinematics
// call: columns after `frame` are zero. `out` must be 3 x numJoints.
void pointJacobian(const ChainModel& model, const ChainData& data, int frame, const Eigen::Vector3d& point_in_base,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> out);

}  // namespace pbd::planning
