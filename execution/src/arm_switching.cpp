// Arm switching (ExecutorOptions::arm_switching, the action's Action::arm_switching and
// the override: effectiveArmSwitching): planExecution plans the action as
// demonstrated and, when that fails for IK and switching is allowed, the action mirrored
// through the sagittal plane (core/mirror.h), keeping the first plan that works.
#include <utility>

#include "arm_steps.h"
#include "pbd/core/mirror.h"
#include "pbd/execution/keyframe_executor.h"

namespace pbd {
namespace {

using execution_detail::planAsGiven;

// A partial plan (the GUI's preview) "fails" when some step and arm has no solution.
bool hasUnreachable(const ExecutionPlan& plan) {
  for (const auto& u : plan.unreachable)
    if (!u[0].empty() || !u[1].empty()) return true;
  return false;
}

MirrorOptions mirrorOptions(const ExecutorOptions& options) {
  MirrorOptions m;
  m.joint_signs = options.mirror_joint_signs;
  return m;
}

}  // namespace

const char* toString(ExecutorOptions::ArmSwitching mode) {
  switch (mode) {
    case ExecutorOptions::ArmSwitching::kNever: return "never";
    case ExecutorOptions::ArmSwitching::kWhenUnreachable: return "when-unreachable";
    case ExecutorOptions::ArmSwitching::kAlways: return "always";
  }
  return "?";
}

std::optional<ExecutorOptions::ArmSwitching> armSwitchingFromString(std::string_view text) {
  for (auto mode : {ExecutorOptions::ArmSwitching::kNever, ExecutorOptions::ArmSwitching::kWhenUnreachable,
                    ExecutorOptions::ArmSwitching::kAlways})
    if (text == toString(mode)) return mode;
  return std::nullopt;
}

ExecutorOptions::ArmSwitching effectiveArmSwitching(const Action& action, const ExecutorOptions& options) {
  if (options.arm_switching_override) return *options.arm_switching_override;
  switch (action.arm_switching) {
    case ArmSwitchingSetting::kNever: return ExecutorOptions::ArmSwitching::kNever;
    case ArmSwitchingSetting::kAlways: return ExecutorOptions::ArmSwitching::kAlways;
    case ArmSwitchingSetting::kAuto: break;
  }
  return options.arm_switching;
}

Action executedAction(const Action& action, const ExecutionPlan& plan, const ExecutorOptions& options) {
  return plan.arms_switched ? mirrorAction(action, mirrorOptions(options)) : action;
}

namespace {

// The action as demonstrated, else (arm switching allowed, IK failed) mirrored.
Status planSwitchingArms(const Action& action, const std::vector<Landmark>& seen,
                         const std::array<Eigen::VectorXd, 2>& start, const std::array<ArmKinematics, 2>& arms,
                         ObjectRefiner* refiner, const ExecutorOptions& options, const PlanningContext& context,
                         ExecutionPlan* plan, ExecutionFailure* failure) {
  using Mode = ExecutorOptions::ArmSwitching;
  auto planMirrored = [&](ExecutionPlan* out, ExecutionFailure* why) {
    return planAsGiven(mirrorAction(action, mirrorOptions(options)), seen, start, arms, refiner, options, context, out,
                       why);
  };
  const Mode mode = effectiveArmSwitching(action, options);
  if (mode == Mode::kAlways) {
    ExecutionPlan mirrored;
    if (Status s = planMirrored(&mirrored, failure); !s) return s;
    mirrored.arms_switched = true;
    mirrored.arm_switch_note = "arms switched on request: the action runs mirrored, arms' roles swapped";
    *plan = std::move(mirrored);
    return Status::Ok();
  }
  ExecutionFailure first = ExecutionFailure::kNone;
  ExecutionPlan given;
  const Status s = planAsGiven(action, seen, start, arms, refiner, options, context, &given, &first);
  // A partial plan (the GUI's per-step view) shows the action as demonstrated: what is
  // unreachable there is what a person may want to fix; execution switches on its own.
  const bool failed = !context.partial && !s.ok() && isIkFailure(first);
  if (mode == Mode::kNever || !failed) {
    if (failure) *failure = first;
    if (s.ok()) *plan = std::move(given);
    return s;
  }
  ExecutionPlan mirrored;
  ExecutionFailure second = ExecutionFailure::kNone;
  const Status m = planMirrored(&mirrored, &second);
  if (m.ok() && !hasUnreachable(mirrored)) {
    mirrored.arms_switched = true;
    mirrored.arm_switch_note = "arms switched: as demonstrated, " + (s.ok() ? std::string("a step is unreachable") : s.message()) +
                               "; mirrored, every step is reachable";
    if (failure) *failure = ExecutionFailure::kNone;
    *plan = std::move(mirrored);
    return Status::Ok();
  }
  // Neither works: refused as demonstrated (its cause), saying why the mirrored action was
  // no better. Checked, the mirrored action may reach every step and still be refused for
  // a move (task 04 of the benchmark: as demonstrated the right arm's pre-grasp is 0.822 m
  // out, 1 mm beyond its reach; mirrored, the forearm's first move runs into a clutter box
  // placed clear of the demonstrated arms' paths), and naming only the first refusal hid it.
  if (failure) *failure = first;
  return Status::Error(s.message() + "; with the arms switched: " +
                       (m.ok() ? std::string("a step is unreachable") : m.message()));
}

}  // namespace

Status planExecution(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                     const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                     const PlanningContext& context, ExecutionPlan* plan, ExecutionFailure* failure) {
  const auto plan_once = [&](const PlanningContext& c, ExecutionPlan* out, ExecutionFailure* why) {
    return planSwitchingArms(action, seen, start, arms, refiner, options, c, out, why);
  };
  return execution_detail::planWithLookAlikes(action, seen, options, context, plan_once, plan, failure);
}

}  // namespace pbd
