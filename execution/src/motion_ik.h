// IK along a recorded motion (core/motion.h) for one arm: every sample solved from the
// previous sample's solution, and the path refused where a sample has no solution or the
// solution jumps (another IK branch: the arm would swing between two samples a few mm
// apart). Used by planExecution (plan_execution.cpp) for each step and arm with a motion.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/planning/ik.h"

namespace pbd::execution_detail {

struct MotionIkResult {
  enum class Outcome { kSolved, kUnreachable, kDiscontinuous };
  Outcome outcome = Outcome::kSolved;
  // One configuration per target (all of them when kSolved; those before the failing one otherwise).
  std::vector<Eigen::VectorXd> configurations;
  // The failing target (0-based) and, for kUnreachable, its IK result.
  std::size_t failed = 0;
  planning::IkResult ik;
  double jump = 0.0;  // kDiscontinuous: the largest joint change at the failing target, rad
};

// Solves `targets` (chain frame) in order, the first from `seed`, each next from the one
// before. `continuous[j]`: joint j wraps (its change is taken the short way).
MotionIkResult solveMotionPath(const std::vector<Pose>& targets, const Eigen::VectorXd& seed,
                               const std::function<planning::IkResult(const Pose&, const Eigen::VectorXd&)>& solve_at,
                               const std::vector<bool>& continuous, double max_joint_step);

// The largest change of any joint from a to b, rad (continuous joints the short way).
double largestJointChange(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const std::vector<bool>& continuous);

// `path` resampled to `count` configurations evenly by index (linear in joint space between
// neighbours), so both arms can share one set of vias; an empty path gives `count` copies
// of the straight move from `from` to `to` (an arm without a motion during another's).
// Continuous joints are interpolated the short way.
std::vector<Eigen::VectorXd> resampleConfigurations(const std::vector<Eigen::VectorXd>& path, std::size_t count,
                                                    const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                                                    const std::vector<bool>& continuous);

}  // namespace pbd::execution_detail
