// bench/ik_bench.h -- `pbd bench ik`: pbd's IK beside KDL on TRAC-IK's published protocol,
// then collision-aware IK in generated cluttered tabletop scenes.
//
// Protocol (as TRAC-IK's benchmark, so the numbers compare with its published table):
// chain torso_lift_link -> r_wrist_roll_link of the PR2; N joint configurations sampled
// uniformly within the joint limits TRAC-IK uses (the safety controllers' soft limits where
// a joint has them; --hard-limits for the hard ones), continuous joints in [-pi, pi], with a
// fixed seed; both solvers are bounded by the same limits; FK gives the
// target; the seed is midway between the joint limits (0 for continuous joints); 5 ms
// timeout per query. Times are wall-clock per query, over all queries (failures count
// with the time they took).
//
// Tolerance (1e-5 by default), as each solver checks it: KDL's NR_JL stops when every
// component of the twist between the reached and the target pose (translation in m,
// rotation vector in rad, both in the chain base frame) is within it; pbd's IK stops when
// the translation's norm and the rotation angle are each within it (IkOptions'
// position_tolerance and orientation_tolerance, both set to the tolerance here), which
// implies every twist component is. Every success of either solver is then re-checked
// with pbd's FK, per twist component as KDL checks (withinTwistTolerance); one that
// fails counts as unverified. The collision-aware part has no peer and uses IkOptions'
// defaults (1e-5 m, 1e-4 rad: what execution uses).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd::bench {

struct IkBenchOptions {
  std::string urdf_path;  // the PR2 description (robots/pr2/pr2.urdf)
  std::string base_link = "torso_lift_link";
  std::string tip_link = "r_wrist_roll_link";
  int queries = 10000;
  int collision_queries = 1000;
  double timeout_s = 0.005;
  double tolerance = 1e-5;
  // pbd's rotation-angle tolerance (rad). Default: the tolerance above, as the protocol
  // holds both solvers to it; larger values measure what the strict one costs.
  double pbd_orientation_tolerance = 1e-5;
  std::uint64_t seed = 42;
  // Measure the timeout on each query's thread CPU time instead of the wall clock (for
  // loaded machines: both solvers get the same work budget, preemption does not count).
  bool cpu_budget = false;
  // Joint limits of the chain (for sampling and for both solvers): the soft limits of the
  // safety controllers, as TRAC-IK's benchmark uses them (its solver takes the URDF's soft
  // limits where a joint has them), or the hard limits.
  bool hard_limits = false;
  bool run_kdl = true;
  bool run_collision = true;
};

struct SolverStats {
  int queries = 0;
  int successes = 0;
  double success_rate = 0.0;  // percent
  double mean_ms = 0.0;
  double median_ms = 0.0;
  double p99_ms = 0.0;
  // Thread CPU time per query (the wall-clock figures above include time the benchmark
  // waited for a core on a loaded machine; this does not).
  double cpu_mean_ms = 0.0;
  double cpu_median_ms = 0.0;
  // Failures by reason (pbd only): "budget exhausted", "joint limits", ...
  std::map<std::string, int> failures;
  double mean_evaluations = 0.0;
  // Successes whose pose, recomputed with pbd's FK, has a twist component to the target
  // beyond the tolerance (should be 0).
  int unverified = 0;
};

struct IkBenchReport {
  SolverStats pbd;
  SolverStats kdl;
  bool has_collision = false;
  SolverStats collision;
  int colliding_solutions = 0;   // returned solutions that collide (must be 0)
  int scenes = 0;
  double octomap_build_ms = 0.0;      // one 640x480 cloud, wall clock, mean over scenes
  double octomap_build_cpu_ms = 0.0;  // the same, thread CPU time
  int octomap_points = 0;
  double octomap_resolution = 0.0;
  // 1-minute load average when the run ended (/proc/loadavg), to read the times by.
  double load_average = 0.0;
  int cpus = 0;
};

// KDL's convergence test (KDL::Equal(KDL::diff(reached, target), Twist::Zero(), eps)):
// every component of the translation target - reached (m) and of the rotation vector of
// R_target R_reached^T (rad), both in the base frame, is within eps.
bool withinTwistTolerance(const Pose& reached, const Pose& target, double eps);

// Runs the benchmark; progress lines go to `progress` (may be null).
Status runIkBench(const IkBenchOptions& options, IkBenchReport* report, std::ostream* progress);

std::string formatTable(const IkBenchOptions& options, const IkBenchReport& report);
std::string formatJson(const IkBenchOptions& options, const IkBenchReport& report);

}  // namespace pbd::bench
