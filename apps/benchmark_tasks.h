// apps/benchmark_tasks.h -- the paper's 12-task benchmark in simulation (Alexandrova et
// al. 2014, Sec. IV-A and Table III): every task of datasets/tasks/ is demonstrated once
// by its script, then executed in changed situations drawn from its scene's variation
// ranges, with perception in the loop (the simulated head Kinect, FrameLandmarkSource),
// and judged by its success criterion. `pbd benchmark tasks` prints the result.
//
// Situations (benchmark_situations.h): --protocol wide (default) moves the objects within
// each scene's "vary_wide" ranges, narrow within its "vary" ones; draws the action cannot
// reach are excluded and counted; 2-4 clutter objects (one a look-alike) are added. The
// Kinect renders with its structured-light artifacts (projector shadow, mixed pixels),
// the head looks at the task's objects in each execution (at the table centre in the
// demonstration) and the camera's pose carries one constant calibration error (SensorArtifacts).
//
// Failures are attributed from the executor's and the judge's structured outcomes
// (TaskFailure::cause, never from message text):
//   kNeedsPhysics      "needs physics": the scene says the kinematic world cannot do the
//                      task ("needs_physics"): not run, counted as failed;
//   kDemonstration     "demonstration": the task's demo script did not run;
//   kUnreachable       "unreachable": no draw of the situation was reachable (not run);
//   kPerception        "perception": no landmarks could be perceived;
//   kRegistration      "registration": an action landmark was left unmatched, or matched
//                      to a landmark that lies on another object than in the
//                      demonstration (a look-alike, another block);
//   kIk                "IK": a step had no IK solution (execution_failure says why);
//   kPerceptionOffset  "perception offset": the action ran but missed its goal, and some
//                      landmark sat on its object more than `offset_tolerance` away from
//                      where it sat during the demonstration (the paper's failure: all 10
//                      of its failed executions were landmark offsets);
//   kGraspMissed       "grasp missed": the demonstration grasped the goal's object, this
//                      run did not;
//   kPlacedOffTarget   "placed off target": grasped (or pushed) but ended off its goal;
//   kPhysicsUnstable   "physics unstable": the physics world met a NaN/Inf and reset
//                      itself during the demonstration or the execution;
//   kExecution         "execution": anything else that stopped the motion.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/status.h"
#include "pbd/registration/registration.h"
#include "benchmark_situations.h"
#include "pbd/sim/world.h"
#include "sim_pipeline.h"

namespace pbd::planning {
class ChainModel;
}

namespace pbd::apps {

// kBox: the boxes perception finds now (the paper's landmarks: a box's centre);
// kIcp: each matched object landmark refined by ICP (SimRigOptions::refine_objects).
enum class LandmarkMode { kBox, kIcp };
const char* toString(LandmarkMode mode);  // "box", "icp"

// The Kinect artifacts of the benchmark, each switchable (`--artifacts`). Defaults: all on.
struct SensorArtifacts {
  bool projector_shadow = true;  // sim::KinectNoise::projector_shadow
  bool mixed_pixels = true;      // sim::KinectNoise::mixed_pixels
  // Each execution's head aimed at the centre of the task's objects (a person points the
  // head at what the robot should see); the demonstration's at the table centre.
  bool head_viewpoint = true;
  // The camera-to-base error of this one robot, the same in every perception of a run
  // (SimRigOptions::camera_extrinsic_error = extrinsic_error_pose). A calibrated PR2
  // (Pradeep, Konolige & Berger, "Calibrating a multi-arm multi-sensor robot: a bundle
  // adjustment approach", ISER 2010, the PR2's calibration) still carries a residual; the
  // magnitude, 5 mm and 0.5 deg, is pbd's choice, not a figure from that paper.
  bool extrinsic_error = true;
  Pose extrinsic_error_pose = [] {
    Pose p = Pose::Identity();
    p.translation() = Eigen::Vector3d(0.003, -0.003, 0.0025);  // 4.6 mm, optical frame
    p.linear() = Eigen::AngleAxisd(0.5 * 3.14159265358979323846 / 180.0, Eigen::Vector3d(1, 1, 0).normalized())
                     .toRotationMatrix();
    return p;
  }();
};
// Parses "all", "none" or a comma list of shadow, mixed, head, extrinsic (the ones on).
Status parseArtifacts(const std::string& text, SensorArtifacts* artifacts);
std::string toString(const SensorArtifacts& artifacts);  // "shadow,mixed,head,extrinsic" or "none"

enum class TaskFailureCause {
  kNone,
  kNeedsPhysics,
  kDemonstration,
  kUnreachable,
  kPerception,
  kRegistration,
  kIk,
  kPerceptionOffset,
  kGraspMissed,
  kPlacedOffTarget,
  kPhysicsUnstable,
  kExecution
};
// The words at the top of this file ("perception offset", ...); "" for kNone.
const char* toString(TaskFailureCause cause);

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
  // The simulated rig (physics backend, noise, executor); refine_objects is set per mode,
  // the Kinect artifacts, head target and extrinsic error from `artifacts`. Collision
  // checking (rig.executor.collision_aware) is off here, unlike SimRigOptions' default:
  // checked, the 12 tasks of variation seeds 1-2 gave 11/24 against 20/24 unchecked in one
  // run (docs/safety.md, "The 12 tasks", fourth round; only 8 of those unchecked successes
  // kept the arm links off the table and the objects and the arms out of each other, 10 of
  // the checked), so the benchmark would lose them;
  // `pbd benchmark tasks --collision-check` runs it checked.
  SimRigOptions rig = [] {
    SimRigOptions r;
    r.executor.collision_aware = false;
    return r;
  }();
  // Protocol (wide), clutter (2-4 objects) and reach (benchmark_situations.h).
  SituationOptions setup;
  SensorArtifacts artifacts;
  // How far off the thread's axis a lid set down on its bottle or jar still catches the
  // thread (MuJoCo world, sim::MujocoWorldOptions::thread_capture), m. Default 0.0012:
  // the thread depth (T - E) / 2 of a GPI/SPI 400-series 28 mm neck finish (T 1.068-1.088
  // in, E 0.974-0.994 in: 0.047 in at the middles; the SPI standard neck finish table,
  // e.g. custombottle.com/knowledge/specs.shtml). A cap further off-centre than the depth
  // of the thread sits on the neck's thread crest instead of dropping over it. (The MuJoCo
  // world's own default, 4 mm, also counts a chamfer's centring.)
  double thread_capture = 0.0012;
  // Whether the arm links touch the world (MuJoCo world, sim::MujocoWorldOptions::
  // arm_contact): a forearm sweeping through an object knocks it over. Default true.
  bool arm_contact = true;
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
  TaskFailureCause cause = TaskFailureCause::kNone;  // see the top of this file
  // The executor's cause (SimExecution::execution_failure): what "registration", "IK"
  // and "execution" are counted from; kNone for the reasons judged after the run.
  ExecutionFailure execution_failure = ExecutionFailure::kNone;
  std::string message;  // what happened, in words
  // The largest landmark offset on its object (m); NaN when unknown (not executed).
  double landmark_offset = std::numeric_limits<double>::quiet_NaN();
  // What the execution pushed (pushesOf): what knocked an object over, for the reader;
  // the cause above does not use it.
  std::vector<std::string> pushes;
  // Whether the plan that ran was the action mirrored (ExecutionPlan::arms_switched: the
  // left arm did the right arm's part, ExecutorOptions::arm_switching); unset when no plan
  // was made (refused before or at planning). A push "by the left hand" in a one-arm task
  // is the working hand when this is true.
  std::optional<bool> arms_switched;
};

// How far a landmark's placement on its object moved between the demonstration (rel_d,
// the landmark in the object's frame then) and now (rel_e): the largest displacement of
// the object's bounding-box corners, minimised over the turns about the vertical that map
// the object onto itself; for a round object the change of the landmark's distance from
// its axis and of its height. The benchmark's "landmark offset" (perception offset cause).
double placementOffset(const sim::SceneObject& body, const Pose& rel_d, const Pose& rel_e);

struct LandmarkCheck {
  double max_offset = std::numeric_limits<double>::quiet_NaN();  // the largest placementOffset
  std::string wrong_object;  // a located landmark lies on another object than at the demonstration
};

// Compares the located landmarks of an execution in `situation` with the demonstration's
// in `demo_world` (each landmark judged on the object nearest it). `mirrored`: the plan
// ran the action mirrored (ExecutionPlan::arms_switched), so its landmarks are to sit
// where the mirrored demonstration's sit on their objects.
LandmarkCheck checkLandmarks(const Action& action, const sim::World& demo_world, const std::vector<Landmark>& located,
                             const sim::World& situation, bool mirrored);

// The seen landmarks `action`'s landmarks are paired with by `matching` (the benchmark
// runs no repetitions, so no consumed objects are excluded), each renamed to its action
// landmark, unrefined. A plan refused for IK keeps no located landmarks: the judge then
// checks these for a landmark paired with another object than at the demonstration
// (a look-alike), which is the registration's failure, not the reach's.
std::vector<Landmark> pairedSeen(const Action& action, const std::vector<Landmark>& seen,
                                 const registration::MatcherOptions& matching);

// The objects moved by contact in `events` (WorldEvent::kPushed), as "OBJECT by LINK" for
// an arm link (MuJoCo with arm contact) and "OBJECT by the right|left hand" for a hand, in
// the order they first happened, each pair once.
std::vector<std::string> pushesOf(const std::vector<sim::WorldEvent>& events);

// What an arm link (shoulder to wrist, not the hand) touched in `events` (MuJoCo with arm
// contact): "table by LINK" for a link that reached into the table top (kArmInTable),
// "OBJECT by LINK" for an object a link pushed, each pair once in the order it first
// happened. The hand's contacts are left out: a grasp or a push intends them. This is
// what checked motion is to prevent (docs/safety.md), counted in successes too.
std::vector<std::string> armContactsOf(const std::vector<sim::WorldEvent>& events);

// The first instant at which the two arms' real collision shapes (robots/pr2/pr2.urdf's
// capsules and boxes, no margin) intersect along `plan`'s timed trajectory, sampled every
// `step` s: "r_forearm_link and l_gripper_palm_link at 12.34 s", or "" when they never do
// (or pbd is built without the collision world). MuJoCo makes no contact between the arms
// (sim/mujoco_world.h), so a run whose arms pass through each other can still succeed
// there; this says which did, for an unchecked run, where nothing kept the arms apart.
std::string armsIntersectionOf(const ExecutionPlan& plan, const planning::RobotModel& model,
                               const std::array<const planning::ChainModel*, 2>& chains, double step = 0.002);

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
  // Per executed situation, in the same order: whether it ran mirrored (TaskFailure::
  // arms_switched; unset: no plan).
  std::vector<std::optional<bool>> arms_switched;
  double wall_seconds = 0.0;
  // Draws excluded as unreachable by the action before the situations kept (the same in
  // every mode), and the clutter objects added over all situations.
  int unreachable_draws = 0;
  int clutter_objects = 0;
  int paper_successes = 0;  // Table III's count for the task (of 5); -1 unknown
  // Executed situations in which an arm link touched the table or an object
  // (armContactsOf), successes included, and those contacts, each once per task.
  int arm_contact_trials = 0;
  std::vector<std::string> arm_contacts;
  // Executed situations whose trajectory put one arm into the other (armsIntersectionOf),
  // successes included, and the first such instant of each.
  int arms_intersect_trials = 0;
  std::vector<std::string> arms_intersections;
  // Successes in which no arm link touched the table or an object and the arms did not
  // pass through each other: what a real PR2 could have done without a collision.
  int clean_successes = 0;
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
  std::string protocol;   // "wide", "narrow"
  std::string artifacts;  // toString(SensorArtifacts)
  int clutter_max = 0;    // SituationOptions::clutter.max_objects
  std::uint64_t seed = 0;
  int situations = 0;
  double wall_seconds = 0.0;
};

// Runs the benchmark. `progress` (optional) hears one line per demonstration and per
// situation. Not OK only when the options are invalid or the tasks cannot be loaded; a
// task that fails is a result.
Status runTaskBenchmark(const TaskBenchmarkOptions& options, const std::function<void(const std::string&)>& progress,
                        TaskBenchmarkResult* result);

// The paper's Table III column: successes of 5 on the PR2 for tasks 1-12 (Alexandrova et
// al. 2014, Table III), total 50 of 60. -1 for a task number outside 1-12.
int paperSuccesses(int task_number);
inline constexpr int kPaperTotalSuccesses = 50;
inline constexpr int kPaperTotalTrials = 60;
inline constexpr int kPaperTrialsPerTask = 5;

// Table III as text: per task k/n per mode, the paper's column, failure reasons.
std::string formatTaskTable(const TaskBenchmarkResult& result);
// JSON: {seed, situations, physics, wall_seconds, paper: {...}, modes: [{landmarks,
// total_successes, total_trials, failures_by_reason: {reason: count}, tasks: [{name, successes, trials, runnable, failures:
// [{situation, seed, reason, message, landmark_offset_m, pushes, arms_switched}],
// landmark_offsets_m, arms_switched (per executed situation; null: no plan)}]}]}; the fields of the refined
// (icp) mode, or of the only mode run, are also at the top level.
std::string taskBenchmarkJson(const TaskBenchmarkResult& result);
// A bar plot: successes per task, one bar per mode.
std::string taskBenchmarkSvg(const TaskBenchmarkResult& result);

}  // namespace pbd::apps
