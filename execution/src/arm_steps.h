// Small helpers shared by the planning (plan_execution.cpp) and running
// (keyframe_executor.cpp) halves of the executor.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "pbd/core/action.h"

namespace pbd::execution_detail {

// The arm's index in per-arm arrays (0 = right).
inline std::size_t idx(Arm arm) { return static_cast<std::size_t>(arm); }

// "step 3, left arm" (steps counted from 1), as every message about a step says it.
inline std::string where(std::size_t step, Arm arm) {
  return "step " + std::to_string(step + 1) + ", " + toString(arm) + " arm";
}

inline Eigen::VectorXd toVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace pbd::execution_detail
