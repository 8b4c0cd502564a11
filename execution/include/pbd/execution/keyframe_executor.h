// pbd/execution/keyframe_executor.h -- runs a learned action (DESIGN.md "Execution").
//
// 1. The landmarks seen now (L_e) are given by the caller (the session perceived them).
// 2. Register the action's landmarks L_a to L_e (registration/, the matcher a setting).
// 3. Resolve each matched object landmark's yaw to the symmetry-equivalent nearest its
//    demonstration yaw (landmark_symmetry.h: a box's half turn, a square's quarter
//    turns, a round object keeps the demonstration's yaw), then refine it (an
//    ObjectRefiner, e.g. ICP of the demonstration-time points onto the points seen
//    now, starting from the resolved frame).
// 4. Absolute targets T(phi_e) * T(theta_f), IK for each step and arm, seeded by the
//    previous step's solution (the first step by the arm's current configuration).
// 5. Time rest-to-rest segments through the keyframes so both arms reach step k
//    together (trajectory.h); after reaching step k change each gripper to g_k if it
//    differs and wait for it. STOP preempts within one control period.
//
// Steps 2-4 are planExecution(), a pure function: it moves nothing, and when the
// action cannot run its Status names the unmatched landmark or the step and arm with
// no IK solution and why, and its ExecutionFailure (core/robot.h) says which of those
// it was, for callers that count failures by cause.
//
// Collision-aware IK (ExecutorOptions::collision_aware: off in these options, on in every
// pbd command, apps/sim_pipeline.h and apps/serve_stack.h): each step's
// IK must keep the arm `collision_margin` clear of the rest of the robot (the other
// arm at its configuration for that step), the fixed obstacles of the ExecutionWorld
// (the table) and every object landmark seen now as its box, except the object the
// arm holds: from the step whose gripper closes on it (that step's reference frame
// when it is an object, else the seen box nearest the target) until the step that
// opens the gripper, both included.
//
// Intended contact (core/contact_intent.h): per step and arm, what the step may touch,
// derived from the demonstration (a grasp or release: its object; a push: the object and
// the table). With collision-aware IK those are left out of the step's check too, as the
// held object is, mapped to the seen landmarks registered to them ("table": the
// ExecutionWorld obstacle named "table").
//
// Checked paths (ExecutorOptions::check_paths, with collision_aware): after timing, the
// joint-space move into every step is checked, both arms at once, by dense samples
// (planning/path_check.h states the resolution) against the same scene, the body and
// the other arm; a move leaves out what the held object and the intended contacts of
// the steps at its two ends allow. A colliding move into step k is re-planned, first
// through lifted keyframes, for the smallest of path_lifts that clears: the arm that
// touches goes to its step-k pose raised by the lift (the other arm already at its step-k
// configuration) and descends onto step k; failing that, it first rises by the lift
// above where it is (the other arm still), crosses above step k, and descends. Both arms
// rest at each lifted keyframe; every part of the move must be clear. Then
// by another IK solution for step k of that arm (seeded by its demonstration joints,
// then by seeded random configurations), kept only when the moves into and out of
// step k are both clear. Otherwise the action is refused with kPathCollision, the step,
// arm, link and obstacle named (ExecutionPlan::segments says it for each move).
//
// The move from the previous keyframe to a pre-grasp (the step before a grasp) keeps the
// margin from the object about to be grasped: only the moves into and out of the grasp
// step itself may touch it. Letting the approach to a pre-grasp touch it is what swept
// the open fingers through a box in earlier trials; a pre-grasp above the object is
// reached by descending from a lifted keyframe instead.
//
// Recorded motions (core/motion.h, ExecutorOptions::follow_recorded_motions): a step and
// arm with a motion is reached along its path: IK at every sample (its pose in the step's
// frame as located now), the first from the previous step's solution and each next from
// the one before, the step's own configuration the path's last; a sample with no solution
// refuses the action with the IK cause, a jump between two samples larger than
// motion_max_joint_step with kMotionDiscontinuous, the sample named. The path is timed as
// vias of its segment (trajectory.h) and checked piece by piece with check_paths.
//
// IK cache (ik_cache.h): given one, a step whose key is stored is not solved again,
// so showing an action (KeyframeExecutor::plan) and running it solve once.
#pragma once

#include <Eigen/Core>
#include <array>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/contact_intent.h"
#include "pbd/core/robot.h"
#include "pbd/core/repeat.h"
#include "pbd/core/stopwatch.h"
#include "pbd/execution/consumed_objects.h"
#include "pbd/execution/ik_cache.h"
#include "pbd/execution/landmark_symmetry.h"
#include "pbd/execution/trajectory.h"
#include "pbd/planning/ik.h"
#include "pbd/planning/relaxed_ik.h"
#include "pbd/registration/registration.h"

namespace pbd {

// Aligns a landmark recorded at demonstration to its match seen now, so the landmark
// origin sits on the same place of the object (DESIGN.md Execution step 3).
class ObjectRefiner {
 public:
  virtual ~ObjectRefiner() = default;
  // Returns the refined pose of `seen` (base frame), or an error saying why no
  // refinement was possible; the executor then keeps the seen pose.
  virtual Status refine(const Landmark& demonstrated, const Landmark& seen, Pose* refined) = 0;
};

// The kinematics of one arm as the executor needs them.
struct ArmKinematics {
  // Chain from its base (e.g. torso_lift_link) to the end-effector frame arm states
  // are recorded in (e.g. r_wrist_roll_link). Must outlive the executor.
  const planning::ChainModel* chain = nullptr;
  // T_base_link_chainbase: where the chain's base is in the landmarks' base frame.
  Pose chain_base = Pose::Identity();
};

// A box obstacle of the collision scene, in the landmarks' base frame.
struct ObstacleBox {
  std::string name;
  Pose pose = Pose::Identity();  // the box centre
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

// What collision-aware IK checks the arms against besides the seen landmarks.
struct ExecutionWorld {
  // The full robot (body, both arms) the arm chains come from: the checker finds the
  // chains' links in it by name. Must outlive the executor.
  const planning::RobotModel* robot = nullptr;
  // Positions of the joints outside the arms (e.g. "torso_lift_joint"); the arms are
  // placed per step. Unnamed joints stay at 0 (clamped into limits).
  std::map<std::string, double> joint_positions;
  // The robot model's link the landmarks' base frame is. Default "base_link".
  std::string base_frame = "base_link";
  // Obstacles that are not landmarks, e.g. the table, in the base frame.
  std::vector<ObstacleBox> obstacles;
};

struct ExecutorOptions {
  // Registration of the action's landmarks to the seen ones. Default matcher:
  // registration::kDefaultMatcher, the best of `pbd bench registration`.
  registration::MatcherOptions matching;
  // Refine matched object landmarks when a refiner is given. Default true.
  bool refine_objects = true;
  // IK per step. Defaults: the planning defaults with a 50 ms budget: execution is
  // not a benchmark, and a step that needs a few restarts must not fail for time.
  planning::IkOptions ik = [] {
    planning::IkOptions o;
    o.time_budget = 0.05;
    return o;
  }();
  TimingOptions timing;
  // Joint acceleration limit, rad/s^2, for every joint (the URDF gives none). Default 3.
  double max_joint_acceleration = 3.0;
  // Sample period of the trajectories sent to the robot and of the stop check, s. Default 0.01.
  double control_period = 0.01;
  // Longest wait for a gripper to finish, s. Default 5.
  double gripper_timeout = 5.0;
  // Farthest a joint may be from a keyframe once the robot says its motion ended, rad;
  // farther fails the execution (kMotionAborted): a backend whose controller died or
  // aborted the trajectory stops moving without an error through Robot. Default 0.05
  // (about 3 degrees; the simulated PR2 arrives exactly; not yet measured on the real
  // PR2's arm controllers).
  double arrival_tolerance = 0.05;
  // Collision-aware IK per step (see above); needs an ExecutionWorld. Default false here
  // (callers without a scene); pbd's commands turn it on.
  bool collision_aware = false;
  // Clearance the arms keep from everything else, m. Default 0.01.
  double collision_margin = 0.01;
  // Clearance the two arms keep from each other, m (at most collision_margin is used).
  // Default 0.005: the arms are placed by the same encoders and model, with no perception
  // between them (planning::CollisionOptions::arm_margin says why this figure).
  double collision_arm_margin = 0.005;
  // Collision-aware only: clear IK solutions compared per step, the one nearest the
  // previous step's kept (IkOptions::solutions_to_compare, at least ik's own). Only the
  // keyframes are checked, not the joint-space move between them, so a clear solution
  // found by a random restart far from the previous step makes a long sweep, and in
  // pick_place trials that sweep pushed the box aside before the grasp: seeds 1, 7,
  // 100, 1000 x 10 gave 34/40 with the first clear solution (1), 40/40 with 8 (and
  // 40/40 with collision-aware IK off). Default 8.
  int collision_solutions_to_compare = 8;
  // Collision-aware only: check the move between keyframes and re-plan or refuse a
  // colliding one (see above). Default true.
  bool check_paths = true;
  // Largest distance (m) a point of an arm shape moves between two checked samples of a
  // move (planning/path_check.h). Default 0.01; at most twice collision_margin, so a move
  // found clear cannot intersect anything between its samples.
  double path_step = 0.01;
  // Other IK solutions tried for a step whose incoming move collides. Default 6 (the
  // demonstration joints, then five seeded random configurations).
  int path_replan_attempts = 6;
  // Lifts (m, along the base frame's z, ascending, each > 0) tried for the lifted keyframe
  // of a colliding move, smallest first; empty: no lifted keyframes. Default 5, 10, 15,
  // 20 cm: the objects of the tabletop tasks stand 3-12 cm tall (datasets/tasks), and a
  // pre-grasp stops a few cm above its object, so 20 cm clears any of them from above.
  std::vector<double> path_lifts = {0.05, 0.10, 0.15, 0.20};
  // How the intended contacts are derived from the demonstration.
  ContactIntentOptions contacts;

  // Resolve each matched object landmark's yaw to the symmetry-equivalent nearest its
  // demonstration yaw before refinement (landmark_symmetry.h). Default true: without it
  // a step relative to a round or symmetric object turns with the arbitrary frame
  // perception gives it (execution/README.md has the measurements).
  bool resolve_symmetric_yaw = true;
  // How symmetry is judged (its defaults).
  SymmetryOptions symmetry;

  // Relaxed relativity: a step and arm with free dimensions (ArmState::free) is solved
  // by relaxed IK (planning/relaxed_ik.h), which chooses the reachable free coordinates
  // nearest the demonstrated ones (collision-free when collision_aware); the plan's
  // target is then the chosen pose. false: every step at its demonstrated pose, the
  // paper's representation. Default true.
  bool relax_free_dimensions = true;
  planning::RelaxedIkOptions relaxed_ik;
  // Which demonstrated value the free coordinates stay nearest. kDemonstratedPose: the
  // step's own demonstrated coordinates. kDemonstratedMotion (default): the pose the
  // demonstrated motion from the previous step leads to from where the previous step is
  // executed now (the first step: its demonstrated pose). A push whose last step leaves x
  // free then goes on straight from wherever the push started, rather than back to the x
  // of the demonstration.
  enum class RelaxedPreference { kDemonstratedPose, kDemonstratedMotion };
  RelaxedPreference relaxed_preference = RelaxedPreference::kDemonstratedMotion;

  // Arm switching (core/mirror.h): when to run the action mirrored through the robot's
  // sagittal plane, the arms' roles swapped. kNever: the paper's behaviour. kWhenUnreachable
  // (default): when planning the action as demonstrated fails for IK (out of reach, joint
  // limits, collision, budget) and the mirrored action plans, the mirrored one runs.
  // kAlways: the mirrored action only (on request).
  //
  // Each action stores its own setting (Action::arm_switching): one set to never or always
  // runs so; arm_switching is what an action set to auto does.
  // arm_switching_override, when set, applies to every action whatever it stores: an
  // explicit `--arm-switching` on the command line, or EXECUTE WITH OTHER ARM (kAlways).
  enum class ArmSwitching { kNever, kWhenUnreachable, kAlways };
  ArmSwitching arm_switching = ArmSwitching::kWhenUnreachable;
  std::optional<ArmSwitching> arm_switching_override;
  // Per arm joint, the factor mapping one arm's demonstrated joints to the mirrored
  // other arm's (they only seed IK). Default the PR2's: shoulder pan, upper-arm roll,
  // forearm roll and wrist roll change sign (the left arm's limits of those joints are
  // the right's negated in the PR2 URDF), lift and flex joints keep it.
  std::vector<double> mirror_joint_signs = {-1, 1, -1, 1, -1, 1, -1};

  // Look-alikes (look_alikes.h): when the plan fails for IK and a matched object's seen
  // landmark has look-alikes in view (as similar to the demonstrated object within
  // matching.geometric.descriptor_tolerance, perception's size noise), plan again pairing
  // the landmark among the others, and keep the first plan that pairs it with a look-alike.
  // false: the first pairing only (the paper's). Default true.
  bool try_look_alikes = true;

  // Recorded motions: follow a step's recorded path (see above). false: every step is a
  // keyframe reached by the straight joint-space move, its path ignored (the paper's
  // representation of the same demonstration). Default true.
  bool follow_recorded_motions = true;
  // Largest change of any joint between two consecutive samples of a recorded path, rad.
  // Default 0.35 (20 degrees): samples a few mm apart move the PR2's joints by hundredths
  // of a radian; more means IK left for another configuration of the arm (an elbow or
  // wrist flip), which would swing the arm between two samples.
  double motion_max_joint_step = 0.35;

  bool IsValid(std::string* error) const;
};

// What each part of planExecution cost (wall and the planning thread's CPU time), for
// the latency benchmark (`pbd bench pipeline`, bench/pipeline_bench.h).
struct PlanTimings {
  StageTime registration;  // step 2
  // Step 3 per located landmark (ExecutionPlan::located order): the symmetric-yaw
  // resolution and the refiner (ICP) together.
  std::vector<StageTime> refinement;
  // Step 4 per step and arm (arm 0 = right): IK, or the IK cache's answer (next to
  // nothing when the arm's landmark was not found: nothing is solved).
  std::vector<std::array<StageTime, 2>> ik;
  // Of those, the arms solved and the arms answered by the IK cache.
  int ik_solved = 0;
  int ik_cached = 0;
  StageTime trajectory;  // step 5's timing (zero in a partial plan with an unreachable step)
  StageTime paths;       // the path check and its re-plans (zero when not checked)
  StageTime total;       // the whole of planExecution
};

// The check of one move between keyframes (ExecutorOptions::check_paths).
struct SegmentCheck {
  enum class Outcome {
    kNotChecked,  // paths not checked (check_paths or collision_aware off, or no trajectory)
    kClear,       // every sample clear
    kReplanned,   // collided with the first IK solution of its step; another one is clear
    kCollides,    // collides and no re-plan cleared it (a partial plan keeps it; else refused)
  };
  Outcome outcome = Outcome::kNotChecked;
  int step = 0;           // 0-based step the move reaches (the move from the start: step 0)
  int arm = -1;           // 0 right, 1 left: the arm that touches (kCollides, kReplanned)
  std::string link;       // its link
  std::string obstacle;   // what it touches: a seen landmark, "obstacle table", "octomap", a robot link
  double fraction = 0.0;  // where along the move (0..1) the first touching sample is
  int samples = 0;        // samples checked
  // kReplanned through a lifted keyframe: the lift (m), else 0.
  double lift = 0.0;
  // Per arm: what the move may touch (held object, intended contacts), seen names.
  std::array<std::vector<std::string>, 2> allowed;
};
// "not_checked", "clear", "replanned", "collides".
const char* toString(SegmentCheck::Outcome outcome);

struct ExecutionPlan {
  registration::RegistrationResult registration;
  // The action's landmarks as found now (pose = refined where refined), by L_a order
  // (a partial plan leaves out the unmatched ones).
  std::vector<Landmark> located;
  // Per located landmark: whether refinement changed its pose, and why not otherwise.
  std::vector<std::string> refinement_notes;
  // Per located landmark: its symmetry and the turn applied to the seen frame
  // (ExecutorOptions::resolve_symmetric_yaw), before and, for a round one, after
  // refinement.
  std::vector<YawResolution> yaw_resolutions;
  // Per step: absolute end-effector targets and joint configurations (arm 0 = right).
  std::vector<std::array<Pose, 2>> targets;
  std::vector<std::array<Eigen::VectorXd, 2>> configurations;
  // Per step and arm: the configurations along its recorded motion before the step's own
  // (empty for a keyframe, and for every step when motions are not followed).
  std::vector<std::array<std::vector<Eigen::VectorXd>, 2>> motion_configurations;
  std::vector<std::array<planning::IkResult, 2>> ik;
  // Per step and arm: whether the solution came from the IK cache.
  std::vector<std::array<bool, 2>> ik_from_cache;
  // Collision-aware only: per step and arm, the seen object ignored as held ("" none).
  std::vector<std::array<std::string, 2>> held_objects;
  // Per step and arm: why it has no configuration, "" when it has one. Only a partial
  // plan (PlanningContext::partial) has non-empty entries; such a step and arm has an
  // empty configuration and its failed IkResult (a default one when its landmark was
  // not found, so IK did not run).
  std::vector<std::array<std::string, 2>> unreachable;
  // Start (current configuration) then one keyframe per step; empty in a partial plan
  // with an unreachable step.
  SynchronizedTrajectory trajectory;
  // Per step: the lifted keyframes both arms stop at before it (a move re-planned over an
  // obstacle), none for most. Each is a keyframe of `trajectory` too (stepKeyframe).
  std::vector<std::vector<std::array<Eigen::VectorXd, 2>>> lifted;
  // Per move into step k (k = 0..steps-1): its path check.
  std::vector<SegmentCheck> segments;
  // Per step and arm: the intended contacts (action landmark names, "table").
  StepContacts contacts;
  PlanTimings timings;
  // Arm switching: true when this plan is of the action mirrored (mirrorAction with
  // ExecutorOptions::mirror_joint_signs), so its steps' arms are swapped; why in the note.
  bool arms_switched = false;
  std::string arm_switch_note;
  // Look-alikes (ExecutorOptions::try_look_alikes): which landmark's first pairing was out
  // of reach and which look-alike this plan uses; "" when the first pairing planned.
  std::string look_alike_note;
  // Relaxed relativity, per step and arm: whether the target is a relaxed choice (free
  // dimensions solved away from the demonstrated values), and how far it moved (m, rad).
  std::vector<std::array<bool, 2>> relaxed;
  std::vector<std::array<double, 2>> relaxed_shift_m;
  std::vector<std::array<double, 2>> relaxed_turn_rad;
};

// The index of `trajectory`'s keyframe at which step k (0-based; -1: the start) is
// reached: k + 1 plus the lifted keyframes up to and including step k's.
int stepKeyframe(const ExecutionPlan& plan, int k);

// ArmSwitching as text: "never", "when-unreachable", "always"; and back.
const char* toString(ExecutorOptions::ArmSwitching mode);
std::optional<ExecutorOptions::ArmSwitching> armSwitchingFromString(std::string_view text);
// The arm switching `action` runs with under `options`: the override when set, else the
// action's own never or always, else (auto) options.arm_switching.
ExecutorOptions::ArmSwitching effectiveArmSwitching(const Action& action, const ExecutorOptions& options);
// The action a plan runs: `action`, or its mirror when plan.arms_switched.
Action executedAction(const Action& action, const ExecutionPlan& plan, const ExecutorOptions& options);

// Steps 2-4 (and the timing of step 5). `start` holds each arm's current joints.
// Not OK when the action cannot run: the message names the landmark or step and arm.
Status planExecution(const Action& action, const std::vector<Landmark>& seen,
                     const std::array<Eigen::VectorXd, 2>& start, const std::array<ArmKinematics, 2>& arms,
                     ObjectRefiner* refiner, const ExecutorOptions& options, ExecutionPlan* plan);

// Optional parts of planning. Both may be null (no cache; no collision scene, which
// options.collision_aware then refuses).
struct PlanningContext {
  IkCache* cache = nullptr;
  const ExecutionWorld* world = nullptr;
  // Plan every step even when some cannot run (the GUI's per-step reachability and arm
  // preview): an unmatched landmark, or a step and arm with no IK solution, is
  // noted in ExecutionPlan::unreachable instead of ending planning, and the arm's later
  // steps are seeded by its last solution. The Status is then OK unless the input is
  // invalid. Default false (what execution needs: every step or nothing).
  bool partial = false;
  // A repetition of a repeated action (core/repeat.h): what earlier repetitions put down,
  // which the action's grasped landmarks may not be registered to
  // (registerExcludingConsumed). Default null: plain registration.
  const ConsumedObjects* consumed = nullptr;
  // Seen landmarks (by name) registration may pair with no action landmark; they are
  // still seen (and obstacles when collision_aware). The look-alike retry sets it
  // (look_alikes.h). Default none.
  std::vector<std::string> unpairable;
};
// `failure` (optional) is set to kNone when OK, else to the cause of the refusal.
Status planExecution(const Action& action, const std::vector<Landmark>& seen,
                     const std::array<Eigen::VectorXd, 2>& start, const std::array<ArmKinematics, 2>& arms,
                     ObjectRefiner* refiner, const ExecutorOptions& options, const PlanningContext& context,
                     ExecutionPlan* plan, ExecutionFailure* failure = nullptr);

struct ExecutionProgress {
  enum class Phase { kMoving, kGripper, kFinished };
  int step = 0;       // 1-based step being reached (or whose gripper changes)
  int num_steps = 0;
  Phase phase = Phase::kMoving;
  std::string detail;  // "right gripper closing", ...
};
const char* toString(ExecutionProgress::Phase phase);

class KeyframeExecutor : public Executor {
 public:
  // `robot` and `refiner` (may be null) must outlive the executor.
  KeyframeExecutor(Robot& robot, std::array<ArmKinematics, 2> arms, ObjectRefiner* refiner, ExecutorOptions options);
  ~KeyframeExecutor() override;

  Status start(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished) override;
  // The same; when refused, `refused` (if given) is set to the cause (kNone when started).
  Status start(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished,
               ExecutionFailure* refused);
  void stop() override;
  // REPEAT ACTION UNTIL DONE (core/robot.h Executor::startRepeated): on the execution
  // thread, perceives with `source`, plans excluding what earlier repetitions put down
  // (ConsumedObjects, radius options.consumed_radius), runs, until planning fails (kDone),
  // options.max_repetitions ran, a run does not complete, or stop().
  Status startRepeated(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                       FinishedCallback on_finished) override;
  // The same; when refused, `refused` (if given) is set to the cause: kNone when started,
  // and also when perception failed (the message says so).
  Status startRepeated(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                       FinishedCallback on_finished, ExecutionFailure* refused);
  // EXECUTE WITH OTHER ARM (core/robot.h Executor::startWithOtherArm): start() planned with
  // ExecutorOptions::arm_switching kAlways, whatever the executor's own setting.
  Status startWithOtherArm(const Action& action, const std::vector<Landmark>& seen,
                           FinishedCallback on_finished) override;

  // Plans from the robot's current configuration without moving (to show the action):
  // the solutions go to the executor's IK cache, so start() right after does not
  // solve again.
  Status plan(const Action& action, const std::vector<Landmark>& seen, ExecutionPlan* plan);
  // The same as a partial plan (PlanningContext::partial): which steps can run now and
  // each reachable step's configuration, through the registration, refinement, IK and
  // IK cache start() uses, so what is shown is what would run.
  Status preview(const Action& action, const std::vector<Landmark>& seen, ExecutionPlan* plan);
  // The collision scene for options.collision_aware (copied; its robot must outlive
  // the executor). Not while executing.
  Status setWorld(ExecutionWorld world);
  IkCache::Stats ikCacheStats() const { return cache_.stats(); }
  void clearIkCache() { cache_.clear(); }

  // Called from the execution thread at every phase change.
  void setProgressListener(std::function<void(const ExecutionProgress&)> listener);
  // Blocks until the running execution (if any) has ended and its finished callback has
  // returned (so never call it from that callback); returns its report.
  ExecutionReport wait();
  bool running() const;
  // The plan of the last started execution.
  std::optional<ExecutionPlan> lastPlan() const;
  // The stage times of the last planning that succeeded (start, plan or preview).
  std::optional<PlanTimings> lastPlanTimings() const;

 private:
  void run(ExecutionPlan plan, Action action, FinishedCallback on_finished);
  Status startRepeatedRun(const Action& action, LandmarkSource& source, const RepeatOptions& options,
                          FinishedCallback on_finished, ExecutionFailure* failure);
  // The repeat loop of startRepeated after its first plan.
  void runRepeated(ExecutionPlan first, Action action, LandmarkSource* source, RepeatOptions options,
                   FinishedCallback on_finished);
  // Moves through one plan (segments, grippers, stop) and returns what happened.
  ExecutionReport move(const ExecutionPlan& plan, const Action& action);
  // Ends a run: not running, the report kept, the callback called outside the lock.
  void finish(const ExecutionReport& report, const FinishedCallback& on_finished);
  // Holds both arms (they must be stiff to follow a trajectory).
  Status holdArms(ExecutionFailure* failure);
  // `switching`: ExecutorOptions::arm_switching for this run (startWithOtherArm), else the options'.
  Status startRun(const Action& action, const std::vector<Landmark>& seen, FinishedCallback on_finished,
                  ExecutionFailure* failure, std::optional<ExecutorOptions::ArmSwitching> switching = std::nullopt);
  Status planFromHere(const Action& action, const std::vector<Landmark>& seen, bool partial, ExecutionPlan* plan,
                      ExecutionFailure* failure = nullptr, const ConsumedObjects* consumed = nullptr,
                      std::optional<ExecutorOptions::ArmSwitching> switching = std::nullopt);
  // Waits up to `seconds` or until stop; true when stopped.
  bool sleepOrStop(std::unique_lock<std::mutex>& lock, double seconds);
  // Whether both arms are within arrival_tolerance of `keyframe` (per arm, 0 = right);
  // when not, which joint is how far.
  bool arrived(const std::array<Eigen::VectorXd, 2>& keyframe, std::string* why) const;
  void progress(const ExecutionProgress& p);

  Robot& robot_;
  std::array<ArmKinematics, 2> arms_;
  ObjectRefiner* refiner_;
  ExecutorOptions options_;
  IkCache cache_;
  std::optional<ExecutionWorld> world_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool running_ = false;
  // The finished callback of the last run has not returned yet (wait() waits for it, so
  // whoever the callback talks to may be destroyed once wait() returns).
  bool callback_pending_ = false;
  bool stop_requested_ = false;
  ExecutionReport last_report_;
  std::optional<ExecutionPlan> last_plan_;
  std::optional<PlanTimings> last_timings_;
  std::function<void(const ExecutionProgress&)> listener_;
  std::thread thread_;
};

}  // namespace pbd
