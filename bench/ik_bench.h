// bench/ik_bench.h -- `pbd bench ik`: pbd's IK beside KDL on TRAC-IK's published protocol,
// then collision-aware IK in generated cluttered tabletop scenes.
//
// Protocol (as TRAC-IK's benchmark, so the numbers compare with its published table):
// chain torso_lift_link -> r_wrist_roll_link of the PR2; N joint configurations sampled
// uniformly within limits (continuous joints in [-pi, pi]) with a fixed seed; FK gives the
// target; the seed is midway between the joint limits (0 for continuous joints); full 6-D
// pose to 1e-5; 5 ms timeout per query. Times are wall-clock per query, over all queries
// (failures count with the time they took).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>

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
  std::uint64_t seed = 42;
  // Measure the timeout on each query's thread CPU time instead of the wall clock (for
  // loaded machines: both solvers get the same work budget, preemption does not count).
  bool cpu_budget = false;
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
  // Successes whose pose, recomputed with pbd's FK, is not within tolerance (should be 0).
  int unverified = 0;
};

struct IkBenchReport {
  SolverStats pbd;
  SolverStats kdl;
  bool has_collision = false;
  SolverStats collision;
  int colliding_solutions = 0;   // returned solutions that collide (must be 0)
  int scenes = 0;
  double octomap_build_ms = 0.0;  // one 640x480 cloud
  int octomap_points = 0;
  double octomap_resolution = 0.0;
  // 1-minute load average when the run ended (/proc/loadavg), to read the times by.
  double load_average = 0.0;
  int cpus = 0;
};

// Runs the benchmark; progress lines go to `progress` (may be null).
Status runIkBench(const IkBenchOptions& options, IkBenchReport* report, std::ostream* progress);

std::string formatTable(const IkBenchOptions& options, const IkBenchReport& report);
std::string formatJson(const IkBenchOptions& options, const IkBenchReport& report);

}  // namespace pbd::bench
