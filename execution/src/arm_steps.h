// Small helpers shared by the planning (plan_execution.cpp) and running
// (keyframe_executor.cpp) halves of the executor.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/execution/keyframe_executor.h"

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

// The registration of planning: of the used landmarks to `seen`, excluding what earlier
// repetitions put down (context.consumed) and pairing none of context.unpairable; the
// pairs' seen indices refer to `seen`.
registration::RegistrationResult registerForPlan(const std::vector<Landmark>& used, const std::vector<Landmark>& seen,
                                                 const ExecutorOptions& options, const PlanningContext& context);

// One planning attempt of the look-alike retry (look_alikes.h): plans under `context`.
using PlanFunction = std::function<Status(const PlanningContext& context, ExecutionPlan* plan, ExecutionFailure* failure)>;

// plan_once under `context`, and when it fails for IK the look-alike retry
// (look_alikes.cpp; ExecutorOptions::try_look_alikes).
Status planWithLookAlikes(const Action& action, const std::vector<Landmark>& seen, const ExecutorOptions& options,
                          const PlanningContext& context, const PlanFunction& plan_once, ExecutionPlan* plan,
                          ExecutionFailure* failure);

// planExecution of the action exactly as given (plan_execution.cpp); planExecution
// adds arm switching around it (arm_switching.cpp).
Status planAsGiven(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                   const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                   const PlanningContext& context, ExecutionPlan* plan, ExecutionFailure* failure);

}  // namespace pbd::execution_detail
