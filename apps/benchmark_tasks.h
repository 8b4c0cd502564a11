// apps/benchmark_tasks.h -- the paper's 12-task benchmark in simulation (Alexandrova et
// al. 2014, Sec. IV-A and Table III): every task of datasets/tasks/ is demonstrated once
// by its script, then executed in changed situations drawn from its scene's variation
// ranges, with perception in the loop (the simulated head Kinect, FrameLandmarkSource),
// and judged by its success criterion. `pbd benchmark tasks` prints the result.
//
// Failures are attributed (TaskFailure::reason):
//   "needs physics"      the scene says the kinematic world cannot do the task
//                        ("needs_physics"): not run, counted as failed;
//   "demonstration"      the task's demo script did not run;
//   "perception"         no landmarks could be perceived;
//   "registration"       an action landmark was left unmatched, or matched to a
//                        landmark that lies on another object than in the demonstration;
//   "IK"                 a step had no IK solution (execution_failure says why);
//   "perception offset"  the action ran but missed its goal, and some landmark sat on its
//                        object more than `offset_tolerance` away from where it sat during
//                        the demonstration (the paper's failure: all 10 of its failed
//                        executions were landmark offsets);
//   "grasp missed"       the demonstration grasped the goal's object, this run did not;
//   "placed off target"  the object was grasped (or pushed) but ended off its goal;
//   "physics unstable"   the physics world met a NaN/Inf and reset itself (MuJoCo's
//                        "Nan, Inf or huge value in QACC") during the demonstration or
//                        the execution: the outcome says nothing about the task;
//   "execution"          anything else that stopped the motion.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "pbd/core/status.h"
#include "pbd/sim/world.h"
#include "sim_pipeline.h"

namespace pbd::apps {

// kBox: the boxes perception finds now (the paper's landmarks: a box's centre);
// kIcp: each matched object landmark refined by ICP (SimRigOptions::refine_objects).
enum class LandmarkMode { kBox, kIcp };
const char* toString(LandmarkMode mode);  // "box", "icp"

struct TaskBenchmarkOptions {
  // Where the task directories are. Default "": sim::datasetsDir() + "/tasks".
  std::string tasks_dir;
  // Which tasks: numbers ("3", "03") or directory names ("03_push_sponge"); empty = all.
  std::vector<std::string> tasks;
  // The landmark modes run, each on the same demonstrations and situations. Default both.
  std::vector<LandmarkMode> modes = {LandmarkMode::kBox, LandmarkMode::kIcp};
  // Changed situations per task (the paper: 5). Default 5.
  int situations = 5;
  // Situation i of every task uses scene variation seed + i. Default 1.
  std::uint64_t seed = 1;
  // The simulated rig (physics backend, noise, executor); refine_objects is set per mode.
  SimRigOptions rig;
  // A landmark farther than this (m) from where it sat on its object during the
  // demonstration is "offset" (at the object's extent). Default 0.01: the placing
  // tolerance of the tasks.
  double offset_tolerance = 0.01;
  // Which situations are run: unit u of `units`, numbered task by task (u = t *
  // situations + i for situation i + 1 of the t-th selected task). Default empty: all. A
  // shard of `pbd benchmark tasks --shard I/N` keeps its block (apps/shard.h); a task
  // none of whose situations is kept is not demonstrated and has 0 trials.
  std::function<bool(int unit, int units)> keep_situation;

  bool IsValid(std::string* error) const;
};

struct BenchmarkTask {
  std::string name;  // the directory's name, "03_push_sponge"
  int number = 0;    // its leading number, 3
  std::string dir;
  sim::World world;
  std::string demo;  // demo.txt
};

// Loads the task directories of `dir` (each NN_name/ with scene.json and demo.txt) in
// number order, keeping those `selection` names (all when empty). Errors name the
// directory and the file, or the selected task that does not exist.
Status loadBenchmarkTasks(const std::string& dir, const std::vector<std::string>& selection,
                          std::vector<BenchmarkTask>* tasks);

struct TaskFailure {
  int situation = 0;  // 1-based
  std::uint64_t seed = 0;
  std::string reason;   // see the top of this file
  // The executor's cause (SimExecution::execution_failure): what "registration", "IK"
  // and "execution" are counted from; kNone for the reasons judged after the run.
  ExecutionFailure execution_failure = ExecutionFailure::kNone;
  std::string message;  // what happened, in words
  // The largest landmark offset on its object (m); NaN when unknown (not executed).
  double landmark_offset = std::numeric_limits<double>::quiet_NaN();
};

struct TaskOutcome {
  std::string name;
  int number = 0;
  bool runnable = true;       // false: needs physics (or its demonstration failed)
  std::string not_runnable;   // why not
  int successes = 0;
  int trials = 0;  // the situations run (all but those keep_situation left out)
  std::vector<TaskFailure> failures;
  // Per executed situation: the largest landmark offset (m), in situation order.
  std::vector<double> landmark_offsets;
  double wall_seconds = 0.0;
};

struct ModeOutcome {
  LandmarkMode mode = LandmarkMode::kBox;
  int total_successes = 0;
  int total_trials = 0;
  std::vector<TaskOutcome> tasks;
};

struct TaskBenchmarkResult {
  std::vector<ModeOutcome> modes;
  std::string physics;  // the backend's name
  std::uint64_t seed = 0;
  int situations = 0;
  double wall_seconds = 0.0;
};

// Runs the benchmark. `progress` (optional) hears one line per demonstration and per
// situation. Not OK only when the options are invalid or the tasks cannot be loaded; a
// task that fails is a result.
Status runTaskBenchmark(const TaskBenchmarkOptions& options, const std::function<void(const std::string&)>& progress,
                        TaskBenchmarkResult* result);

// The paper's Table III column. Its per-task counts are not reproduced here (they could
// not be looked up): per task "n/a", only the known total, 50 of 60 (Sec. IV-A).
inline constexpr int kPaperTotalSuccesses = 50;
inline constexpr int kPaperTotalTrials = 60;

// Table III as text: per task k/n per mode, the paper's column, failure reasons.
std::string formatTaskTable(const TaskBenchmarkResult& result);
// JSON: {seed, situations, physics, wall_seconds, paper: {...}, modes: [{landmarks,
// total_successes, total_trials, failures_by_reason: {reason: count}, tasks: [{name, successes, trials, runnable, failures:
// [{situation, seed, reason, message, landmark_offset_m}]}]}]}; the fields of the refined
// (icp) mode, or of the only mode run, are also at the top level.
std::string taskBenchmarkJson(const TaskBenchmarkResult& result);
// A bar plot: successes per task, one bar per mode.
std::string taskBenchmarkSvg(const TaskBenchmarkResult& result);

}  // namespace pbd::apps
