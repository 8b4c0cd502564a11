// apps/sim_pipeline.h -- the simulated PR2, its world and the real perception wired
// together (apps/ may use every module; sim/ may not use perception/, so the head
// Kinect of the simulation meets the segmentation here).
//
// Used by `pbd demo-script`, `pbd execute`, `pbd trial` and their tests:
//   - SimRig: SimRobot + a world simulation (the kinematic SimWorld or, with
//     SimRigOptions::physics = kMujoco, the MuJoCo contact world) + a FrameLandmarkSource that renders the world with
//     the head Kinect (sim/depth_camera.h, Kinect noise model) + a KeyframeExecutor.
//   - runDemoScript: a demonstration as a text file of dialog commands and arm moves.
//   - executeInSim / runTrials: execute an action in a scene and judge the result.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/repeat.h"
#include "pbd/core/session.h"
#include "pbd/execution/icp_refiner.h"
#include "pbd/execution/refinement_reuse.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/perception/frame_landmark_source.h"
#include "pbd/planning/config.h"
#include "pbd/sim/config.h"
#include "pbd/sim/sim_robot.h"
#include "pbd/sim/sim_world.h"
#include "pbd/sim/world.h"
#include "pbd/sim/world_simulation.h"
#if PBD_WITH_MUJOCO
#include "pbd/sim/mujoco_world.h"
#endif

namespace pbd::planning {
class RobotModel;
}

namespace pbd::apps {

// How the simulated world responds to the grippers (sim/world_simulation.h).
enum class Physics {
  kKinematic,  // sim::SimWorld: documented rules, no physics engine
  kMujoco,     // sim::MujocoWorld: contact physics (only when built with PBD_WITH_MUJOCO)
};
// "kinematic", "mujoco".
const char* toString(Physics physics);
// Parses "kinematic" / "mujoco"; an error naming the word otherwise.
Status parsePhysics(const std::string& word, Physics* physics);
// kMujoco when this pbd was built with MuJoCo (PBD_WITH_MUJOCO), else kKinematic: the
// default world of `pbd benchmark tasks`, whose tasks need contacts.
Physics contactPhysicsIfBuilt();

struct SimRigOptions {
  // Defaults: as fast as possible (real_time_factor 0), grippers instantaneous.
  sim::SimRobotOptions robot = [] {
    sim::SimRobotOptions o;
    o.real_time_factor = 0.0;
    o.gripper_motion_time = 0.0;
    return o;
  }();
  // The world simulation. Default kKinematic (what every measurement before the MuJoCo world
  // used); kMujoco is an error when pbd was built without MuJoCo.
  Physics physics = Physics::kKinematic;
  // Options of the kinematic world (physics kKinematic); its tool_offset is also the
  // one the demo scripts use.
  sim::SimWorldOptions world;
#if PBD_WITH_MUJOCO
  // Options of the MuJoCo world (physics kMujoco).
  sim::MujocoWorldOptions mujoco;
#endif
  // The executor. When executor.collision_aware is set (`--collision-check`: collision-aware
  // IK and the checked moves between keyframes), SimRig gives it the collision scene
  // (ExecutionWorld): the PR2 model of `robot.urdf_path` with the torso at
  // robot.torso_height, and the table top as a box named "table" (the scene's table, its
  // thickness); the executor adds every object landmark seen now. On by default here
  // whenever the collision world is built (ExecutorOptions' own default is off, for
  // callers without a scene): docs/safety.md has the examples and the 12 tasks with it
  // on against off.
  ExecutorOptions executor = [] {
    ExecutorOptions e;
    e.collision_aware = PBD_WITH_COLLISION != 0;
    return e;
  }();
  // Refine matched object landmarks with ICP (execution/icp_refiner.h, DESIGN.md
  // Execution step 3). Default true, because it measured at least as well as the boxes
  // perception finds now (the paper's behaviour): `pbd trial` of
  // datasets/examples/pick_place, 10 variations each for seeds 1, 7, 100, 1000: 40/40
  // with and without ICP; with the simulated squeeze off (--grasp-align-deg 0
  // --no-grasp-centering) also 40/40 both, final error median 0.96 mm, max 2.10 mm,
  // max 1.9 deg with ICP against median 1.76 mm, max 4.13 mm, max 3.57 deg without.
  // (Before the refiner's fix, perception/refinement.h agreement_tolerance, ICP lost 5
  // of those 40: it took the plain box's half turn.)
  bool refine_objects = true;
  IcpRefinerOptions refiner;
  // Answer a refinement of a view refined before from the kept answer
  // (execution/refinement_reuse.h; `reuse` says whether a new view of an unmoved object
  // counts too, by default not): what `pbd serve` does, whose previews refine the same
  // views again and again (apps/serve_preview.h). Default false: every refinement runs ICP,
  // as the task benchmarks and trials always did.
  bool reuse_refinements = false;
  RefinementReuseOptions reuse;
  perception::SegmentationOptions segmentation;
  // Kinect noise on (default) and the seed of the first rendered frame; each later
  // frame uses the next seed, so two perceptions are two different noisy frames.
  bool camera_noise = true;
  std::uint64_t camera_seed = 1;
  // The rest of the Kinect's sensor model (sim::KinectNoise; its `enabled` is
  // camera_noise): the structured-light artifacts projector_shadow and mixed_pixels are
  // off by default, as every measurement before them; `pbd benchmark tasks` turns them on.
  sim::KinectNoise kinect;
  // Where the head looks (base_link). Default none: the table's centre. A person points
  // the head at what the robot should see, not at one fixed spot, so the viewpoint of an
  // execution may differ from the demonstration's (`pbd benchmark tasks`: at the task's
  // objects).
  std::optional<Eigen::Vector3d> head_target;
  // The head camera's true pose is the pose perception is told times this error: a
  // camera-to-base calibration error, constant for one robot. Default identity.
  Pose camera_extrinsic_error = Pose::Identity();
  // Repeated actions (SequenceItem::repeat): their bound and consumed radius (core/repeat.h defaults).
  RepeatOptions repeat;

  bool IsValid(std::string* error) const;
};

// Renders `world` as the PR2's head Kinect sees it, the head aimed at the table centre
// (sim::aimHead) at the robot's torso height. Each call renders with the next seed.
perception::FrameProvider simHeadKinect(const sim::WorldSimulation& world, const sim::SimRobot& robot, bool noise,
                                        std::uint64_t first_seed);

// The head Kinect with the rest of SimRigOptions' camera model: the sensor model
// `kinect` (its `enabled` = noise), the head aimed at `head_target` (none: the table
// centre), the true camera pose T_told * extrinsic_error where T_told is what the
// frame reports.
struct HeadKinectOptions {
  bool noise = true;
  std::uint64_t first_seed = 1;
  sim::KinectNoise kinect;
  std::optional<Eigen::Vector3d> head_target;
  Pose extrinsic_error = Pose::Identity();
};
perception::FrameProvider simHeadKinect(const sim::WorldSimulation& world, const sim::SimRobot& robot,
                                        const HeadKinectOptions& options);

class SimRig {
 public:
  static Status create(const sim::World& world, const SimRigOptions& options, std::unique_ptr<SimRig>* out);
  ~SimRig();

  sim::SimRobot& robot() { return *robot_; }
  sim::WorldSimulation& world() { return *world_; }
  perception::FrameLandmarkSource& landmarks() { return *landmarks_; }
  KeyframeExecutor& executor() { return *executor_; }
  const SimRigOptions& options() const { return options_; }

 private:
  SimRig();
  SimRigOptions options_;
  std::unique_ptr<sim::SimRobot> robot_;
  std::unique_ptr<sim::WorldSimulation> world_;
  // The full robot model of the collision scene (executor.collision_aware only).
  std::unique_ptr<planning::RobotModel> collision_model_;
  std::unique_ptr<perception::FrameLandmarkSource> landmarks_;
  std::unique_ptr<IcpObjectRefiner> refiner_;
  std::unique_ptr<ReusingRefiner> reuse_;  // over refiner_ (reuse_refinements only)
  std::unique_ptr<KeyframeExecutor> executor_;
};

// A demonstration script, one instruction per line; '#' starts a comment, blank lines
// are skipped. An instruction is either
//   - a dialog command (core/commands.h: a phrase such as "release right arm" or an id
//     such as "save_pose"), handed to the session; a refused command stops the script;
//   - "move right|left gripper X Y Z ROLL PITCH YAW [FRAME]": puts the tool point
//     (fingertip centre, 0.18 m ahead of the wrist) at X Y Z (m) with orientation
//     R = Rz(YAW) Ry(PITCH) Rx(ROLL) (degrees) in FRAME, solved by IK from the arm's
//     current joints. FRAME: "base" (default), an object of the scene by name (its
//     pose as a person looking at the table sees it), or else a landmark of the last
//     RECORD OBJECT POSES ("box 2"). The arm must be released (RELEASE ... ARM first),
//     as a person moves it;
//   - "move right|left joints Q1 .. Q7" (radians);
//   - "edit frame STEP right|left FRAME": the GUI's change of a step's reference frame
//     (DESIGN.md, Edits; the pose stays where it is), STEP counted from 1, FRAME "base",
//     an object of the scene (the action's landmark nearest it, as a person clicks the
//     object they mean) or else a landmark of the action;
//   - "edit free STEP right|left DIMENSIONS": relaxed relativity, the step's free
//     coordinates in its frame (core/free_dimensions.h), DIMENSIONS comma-separated
//     from x, y, z, roll, pitch, yaw, or "none".
// Moves are interpolated in joint space (at most `max_joint_step` rad per sub-step) so
// the hand sweeps through the world like a hand moved by a person (and pushes what it
// meets). Between RECORD MOTION and STOP RECORDING MOTION a "move ... gripper" goes
// straight instead: the tool point on the line to the target (orientation slerped), IK
// every `motion_step` m, as a person guides the gripper along a stroke, and the session
// samples the arms after every sub-step of any move (Session::sampleMotion), as pbd serve
// does with every joint update. Errors name the script and the line: "demo.txt:12: ...".
struct DemoScriptOptions {
  double max_joint_step = 0.02;  // rad per sub-step of a move. Default 0.02.
  // m of the tool point's straight path per sub-step while a motion is recorded. Default
  // 0.002, finer than the recorder's spacing (core/motion.h) so its samples fall as it keeps them.
  double motion_step = 0.002;
  // IK for the moves: position and orientation tolerances as the planning defaults,
  // with a longer time budget (a script is not a benchmark). Default 0.5 s.
  double ik_time_budget = 0.5;
  bool IsValid(std::string* error) const;
};

struct DemoScriptLine {
  int line = 0;
  std::string instruction;
  std::string answer;  // the robot's sentence, or what the move did
};

// Runs `text` (named `name` in messages) against `session`, which must drive `rig`'s
// robot and landmarks. `on_line` (optional) hears every instruction's answer.
Status runDemoScript(const std::string& text, const std::string& name, Session& session, SimRig& rig,
                     const DemoScriptOptions& options = {},
                     const std::function<void(const DemoScriptLine&)>& on_line = nullptr);

// Why an execution or trial did not reach its goal.
// kPhysicsUnstable: the physics world met a NaN/Inf and reset itself (a kPhysicsUnstable
// event); it overrides every other reason, the run saying nothing about the action then.
enum class FailureReason {
  kNone,
  kPerception,
  kRegistration,
  kIk,
  kExecution,
  kGraspMissed,
  kPlacedOffTarget,
  kPhysicsUnstable
};
// "", "perception", "registration", "IK", "execution", "grasp missed", "placed off target",
// "physics unstable".
const char* toString(FailureReason reason);
// The reason an executor's refusal or report is counted under: kNotRegistered is
// registration, the kIk* failures are IK, everything else is execution.
FailureReason failureReasonOf(ExecutionFailure failure);

struct SimExecution {
  // kNone when the action ran to the end (and, for trials, met the criterion).
  FailureReason reason = FailureReason::kNone;
  std::string message;
  std::vector<Landmark> seen;  // L_e, as perceived
  std::optional<ExecutionPlan> plan;
  ExecutionReport report;
  // The executor's cause when it refused the action or the run did not complete
  // (kNone otherwise, also when perception failed before the executor ran).
  ExecutionFailure execution_failure = ExecutionFailure::kNone;
  sim::World final_world;
  std::vector<sim::WorldEvent> events;
  double sim_seconds = 0.0;   // simulated time of the motion
  double wall_seconds = 0.0;  // perception + planning + motion
  // Nothing moved (refused before any motion): the arms' joints are as before.
  bool robot_moved = false;
  // Per item of a sequence that started (executeSequenceInSim), its report; a repeated
  // item's says how many repetitions ran and why they ended (ExecutionReport::repeat).
  std::vector<ExecutionReport> item_reports;
};

// One item of a sequence run in simulation (a program, core/program.h, or one action):
// the action, executed once or repeated until done (REPEAT ACTION UNTIL DONE).
struct SequenceItem {
  Action action;
  bool repeat = false;
};

// Perceives `world` with the head Kinect, registers, plans, runs the action in the
// simulator and reports. When `criterion` is given the final world is judged too
// (kPlacedOffTarget when its object was grasped, or pushed without a grasp that
// missed; kGraspMissed otherwise).
SimExecution executeInSim(const Action& action, const sim::World& world, const SimRigOptions& options,
                          const sim::SuccessCriterion* criterion = nullptr);
// The same for a sequence run in one world, item after item, each perceiving anew (a
// repeated item before each repetition, options.repeat): it stops at the first item that
// is refused or does not complete. A repeated item that ends because it cannot run any
// more (RepeatOutcome::kDone, kMaxRepetitions) has completed. `plan` is the last plan that
// ran and `seen` what it was planned with (empty after a repeated item, whose executor
// perceived itself). An empty sequence is kExecution.
SimExecution executeSequenceInSim(const std::vector<SequenceItem>& items, const sim::World& world,
                                  const SimRigOptions& options, const sim::SuccessCriterion* criterion = nullptr);

struct TrialOutcome {
  int index = 0;            // 0-based
  std::uint64_t seed = 0;   // of the varied scene
  SimExecution execution;
};
struct TrialSummary {
  int trials = 0;
  int successes = 0;
  std::vector<TrialOutcome> outcomes;
};

// The paper's protocol: `variations` scenes drawn from the world's ranges (seeds
// seed, seed+1, ...), the action executed in each, judged by the world's criterion.
// An error when the world has no success criterion or no arrangement can be drawn.
Status runTrials(const Action& action, const sim::World& nominal, int variations, std::uint64_t seed,
                 const SimRigOptions& options, const std::function<void(const TrialOutcome&)>& on_trial,
                 TrialSummary* summary);
// The same protocol for a sequence (executeSequenceInSim in each situation).
Status runTrials(const std::vector<SequenceItem>& items, const sim::World& nominal, int variations,
                 std::uint64_t seed, const SimRigOptions& options,
                 const std::function<void(const TrialOutcome&)>& on_trial, TrialSummary* summary);

}  // namespace pbd::apps
