// bench/pipeline_bench.h -- `pbd bench pipeline`: where the time of an interaction goes,
// stage by stage, on the simulated PR2 and its head Kinect.
//
// Protocol. The scene (default datasets/scenes/tabletop.json) is loaded into a SimRig
// (apps/sim_pipeline.h) and an action is demonstrated with a demo script (default
// datasets/scenes/tabletop_demo.txt: the snack box onto the plate) through
// apps::runDemoScript, as `pbd demo-script` does. Then, `reps` times:
//   1. RECORD OBJECT POSES: the session command, from the call to its answer. Then the
//      reachability the page asks for when the record's new state arrives (gui/app.js
//      applyState), GET /api/reachability, timed apart ("reachability_after_record"). The
//      previews plan against the landmarks serve::ServeApi keeps for them
//      (apps/serve_preview.h): from the second repetition on the world has not changed since
//      the last preview, so these are the record's own landmarks (no render or segmentation;
//      ICP on the record's views); the first repetition perceives.
//   2. The preview after one edit: POST /api/edit (step 1 of the right arm moved 1 cm up,
//      the next repetition back down) then GET /api/reachability, both through
//      serve::ServeApi::handle, the code `pbd serve` answers with; from the edit's call
//      to the reachability's answer.
//   3. EXECUTE ACTION: the session command, from the call until the executor hands the
//      first trajectory to the robot (Robot::followTrajectory). The motion is then
//      stopped and both arms put back where they started, so every repetition starts
//      from the same configuration.
// Every repetition renders a new noisy frame (the Kinect noise seed moves on).
// Refinements are reused as `pbd serve` reuses them (execution/refinement_reuse.h: a view
// refined before is answered from the kept refinement; with reuse.reuse_new_views also a
// new view of an unmoved object) unless reuse_refinements is off; the report counts the
// refinements ICP ran and those answered from a kept one. The ICP stage's samples are the
// refiner's calls, reused ones included.
//
// Stages, each a sample per repetition (ICP per landmark and IK per step: a sample per
// landmark or step): render (the simulated Kinect: simulation only, not part of a real
// robot's time, reported apart but counted in the totals, which are the interaction as
// run here), segmentation (perception of the rendered frame: segmentation and the
// landmarks made of it), registration, ICP (refinement per located landmark, symmetric
// yaw included), IK (per step, both arms), trajectory timing, the path check of the
// moves between keyframes (when the executor checks paths). The planning stages are
// the executor's own measurements (execution's PlanTimings). The peer: PCL's GICP on the
// same views ICP got in the same run (the demonstration's model points onto the points
// seen now, from the pose ICP started at; 30 iterations, correspondences within 3 cm, as
// bench/perception_bench.cpp runs it), when pbd is built with PCL.
//
// Times: wall clock, and the CPU time of the thread doing the work (CLOCK_THREAD_CPUTIME_ID;
// for EXECUTE ACTION's total the calling thread's, which perceives and plans; the
// executor thread's few samples until the first point are in the wall time only).
// EXECUTE ACTION's "command" (not part of the total, reported beside it) is the session
// command alone, until it returns with the plan handed to the executor thread: its wall
// less its CPU is the calling thread's wait for a core, and the total's wall less the
// command's is the hand-off to the executor thread and its first samples.
// Median and p90 are core/statistics.h's.
#pragma once

#include <array>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "pbd/core/status.h"
#include "pbd/core/stopwatch.h"
#include "pbd/execution/refinement_reuse.h"

namespace pbd::bench {

struct PipelineBenchOptions {
  // Scene file (sim/world.h). Default: sim::defaultScenePath() (datasets/scenes/tabletop.json).
  std::string scene_path;
  // Demo script (apps/sim_pipeline.h). Default: tabletop_demo.txt beside the default scene.
  std::string demo_path;
  int reps = 20;  // repetitions of the three interactions. Default 20.
  // Run PCL's GICP on ICP's views (only when built with PCL). Default true.
  bool run_gicp = true;
  // Reuse kept refinements (execution/refinement_reuse.h) as `pbd serve` does. Default true.
  bool reuse_refinements = true;
  // What counts for reuse (default: the same view only, as `pbd serve`).
  RefinementReuseOptions reuse;
  bool IsValid(std::string* error) const;
};

// One stage of one interaction and its samples.
struct StageSeries {
  // "record_object_poses", "reachability_after_record", "preview_after_edit", "execute_action"
  std::string interaction;
  // "total", "total_without_render" (the total less the simulated render: what a real
  // robot would wait for), "render", "segmentation", "registration", "icp", "ik",
  // "trajectory_timing", "paths", "gicp_peer".
  std::string stage;
  // Whether the stage is a part of its interaction's total (every one except the totals
  // themselves and the GICP peer, which runs outside the interaction).
  bool part_of_total = true;
  std::vector<StageTime> samples;
};

struct PipelineBenchReport {
  std::string scene_path;
  std::string demo_path;
  int reps = 0;
  int landmarks_seen = 0;  // in the first RECORD OBJECT POSES
  int steps = 0;           // of the demonstrated action
  std::vector<StageSeries> stages;
  // Per interaction and repetition: the total and the sum of its stages (both wall and
  // CPU), so a reader can check the stages fit in the total.
  struct RepSums {
    std::string interaction;
    std::vector<StageTime> totals;
    std::vector<StageTime> stage_sums;
  };
  std::vector<RepSums> sums;
  // Per interaction: arms of the steps IK solved and arms the IK cache answered (an arm
  // whose target did not move since an earlier plan, e.g. one left in the base frame).
  std::map<std::string, std::array<int, 2>> ik_solved_cached;
  // Per interaction: refinements ICP ran and those answered from a kept refinement.
  std::map<std::string, std::array<int, 2>> icp_refined_reused;
  bool reuse_refinements = false;
  bool reuse_new_views = false;
  bool has_gicp = false;
  // /proc/loadavg when the run started and when it ended (1, 5, 15 minutes).
  std::array<double, 3> load_before{};
  std::array<double, 3> load_after{};
  int cpus = 0;
};

// Runs the benchmark; progress lines go to `progress` (may be null).
Status runPipelineBench(const PipelineBenchOptions& options, PipelineBenchReport* report, std::ostream* progress);

std::string formatTable(const PipelineBenchReport& report);
std::string formatJson(const PipelineBenchReport& report);

}  // namespace pbd::bench
