// pbd/planning/ik.h -- inverse kinematics of a chain by nonlinear optimization (NLopt).
//
// A query is a target pose of the chain tip (in the chain base frame) and a seed
// configuration. The solver minimizes the pose error within joint limits, starting at the
// seed, then from random configurations until the time budget is spent, and returns the
// solution closest to the seed among those it found. An optional constraint (e.g. the
// collision clearance of collision.h) is kept inside the optimization.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

#include "pbd/core/se3.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"

namespace pbd::planning {

struct IkOptions {
  // A solution is within both tolerances of the target: Euclidean distance of the tip
  // origins (m) and the rotation angle between the tip orientations (rad). The position
  // default is the 1e-5 of TRAC-IK's published benchmark; the rotation default is ten
  // times looser than its 1e-5 per twist component (`pbd bench ik` holds pbd to 1e-5 on
  // both and measures what that costs: bench/README.md).
  double position_tolerance = 1e-5;
  double orientation_tolerance = 1e-4;
  // Budget of one solve (s). 5 ms is the timeout of that benchmark.
  double time_budget = 0.005;
  // Which clock the budget is measured on. Wall-clock (default) bounds the latency a
  // caller sees; the calling thread's CPU time bounds the work done, which is what a
  // benchmark on a shared, loaded machine should limit (a preempted solver is not slower).
  enum class BudgetClock { kWallClock, kThreadCpuTime };
  BudgetClock budget_clock = BudgetClock::kWallClock;
  // Stop after this many distinct solutions and return the one closest to the seed.
  // 1 (default) stops at the first: the first attempt starts at the seed, so in the
  // common case the answer is already the nearby one; larger values spend more of the
  // budget to move less between consecutive keyframes.
  int solutions_to_compare = 1;
  // Objective evaluations per attempt before a random restart (an attempt that has not
  // converged by then is usually stuck in a local minimum or against a joint limit).
  int max_evaluations_per_attempt = 80;
  // Weight (m^2 per rad^2) of the orientation term against the position term of the
  // objective. Measured on the PR2 arm: see ik.cpp.
  double orientation_weight = 0.2;
  // Seed of the random restarts (deterministic per solver).
  std::uint64_t random_seed = 5489;

  // True when every field is in range; otherwise `error` (if given) names the field.
  bool IsValid(std::string* error = nullptr) const;
};

// How a solve ended.
enum class IkOutcome {
  kSolved,       // within both tolerances (and the constraint satisfied)
  kApproximate,  // budget spent; q is the best configuration found, not within tolerance
  kFailed,       // refused before or without any usable configuration (see reason)
};

enum class IkFailure {
  kNone,
  kInvalidInput,     // wrong seed size, non-finite values, non-rigid target
  kOutOfReach,       // target farther from the first joint than the chain can reach
  kJointLimits,      // the best attempt was held back by joint limits
  kCollision,        // poses within tolerance were found, but none with the required clearance
  kBudgetExhausted,  // none of the above: the optimizer ran out of time
};
const char* toString(IkOutcome outcome);
const char* toString(IkFailure reason);

struct IkResult {
  bool success = false;
  IkOutcome outcome = IkOutcome::kFailed;
  IkFailure reason = IkFailure::kNone;
  // Human-readable explanation on failure ("target 1.42 m from the shoulder, reach 0.94 m").
  std::string message;
  // The solution (or the best configuration on kApproximate; the seed on kFailed).
  Eigen::VectorXd q;
  double position_error = 0.0;     // m
  double orientation_error = 0.0;  // rad
  int iterations = 0;              // objective evaluations over all attempts
  int restarts = 0;                // attempts after the first
  double time_seconds = 0.0;  // on the budget's clock
};

// A vector of inequality constraints g(q) <= 0 evaluated inside the optimization.
// Implementations read the chain's frames from `data` (forwardKinematics has run for q).
class IkConstraint {
 public:
  virtual ~IkConstraint() = default;
  virtual int size() const = 0;
  // values: size() entries. gradient (may be null): size() x n row-major (d values[k] / d q[j]
  // at gradient[k * n + j]), n = chain.numJoints().
  virtual void evaluate(const ChainModel& chain, const ChainData& data, const Eigen::VectorXd& q, double* values,
                        double* gradient) = 0;
  // Whether q (at a pose within tolerance) is acceptable. Default: every value <= 0. An
  // implementation may answer with a cheaper exact test (e.g. a collision check).
  virtual bool feasible(const ChainModel& chain, const ChainData& data, const Eigen::VectorXd& q);
};

// Holds the optimizer state for one chain: create once, solve many times. Not thread-safe
// (one solver per thread); the ChainModel must outlive it.
class IkSolver {
 public:
  explicit IkSolver(const ChainModel& chain, IkOptions options = {});
  ~IkSolver();
  IkSolver(const IkSolver&) = delete;
  IkSolver& operator=(const IkSolver&) = delete;

  const IkOptions& options() const { return options_; }
  // Precondition: options.IsValid().
  void setOptions(const IkOptions& options) { options_ = options; }

  // How a constraint is used: inside the optimization (NLopt SLSQP with the constraint's
  // values and gradients), or only to accept or refuse the poses the unconstrained
  // optimizer reaches (cheap when the constraint's test is cheap; restarts then explore).
  enum class ConstraintUse { kInOptimization, kAcceptanceOnly };

  // target: T_base_tip in the chain base frame. seed: numJoints() values (clamped into
  // limits). constraint: optional; success requires constraint->feasible().
  IkResult solve(const Pose& target, const Eigen::VectorXd& seed, IkConstraint* constraint = nullptr,
                 ConstraintUse use = ConstraintUse::kInOptimization);

  const ChainModel& chain() const { return chain_; }

 private:
  struct Impl;
  const ChainModel& chain_;
  IkOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::planning
