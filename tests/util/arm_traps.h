// Pieces of the seeded searches for motion traps (two right-arm keyframes whose straight
// joint-space move passes through an obstacle), shared by the path-check tests of the
// executor (tests/execution/path_traps_test.cpp) and the MuJoCo trap tests
// (tests/apps/safety_traps_mujoco_test.cpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "pbd/core/action.h"
#include "pbd/planning/kinematics.h"

namespace pbd::test {

// A configuration of `chain` drawn uniformly within its limits (continuous joints: one turn).
inline Eigen::VectorXd randomConfiguration(const planning::ChainModel& chain, std::mt19937_64& rng) {
  Eigen::VectorXd q(chain.numJoints());
  for (int j = 0; j < chain.numJoints(); ++j) {
    const double lo = std::max(chain.lowerLimits()[j], -M_PI), hi = std::min(chain.upperLimits()[j], M_PI);
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// An action `name` of two right-arm keyframes at joint configurations qa and qb of `right`
// (the tool poses from forward kinematics, in the base frame through `torso_pose`), the left
// hand held at `left_pose` in both.
inline Action rightArmMoveBetween(const std::string& name, const planning::ChainModel& right,
                                  const Pose& torso_pose, const Pose& left_pose,
                                  const Eigen::VectorXd& qa, const Eigen::VectorXd& qb) {
  Action action;
  action.name = name;
  for (const Eigen::VectorXd* q : {&qa, &qb}) {
    planning::ChainData data(right);
    planning::forwardKinematics(right, data, *q);
    Step s;
    s.arm(Arm::kRight).pose = torso_pose * data.tip;
    s.arm(Arm::kRight).joints.assign(q->data(), q->data() + q->size());
    s.arm(Arm::kLeft).pose = left_pose;
    action.steps.push_back(s);
  }
  return action;
}

}  // namespace pbd::test
