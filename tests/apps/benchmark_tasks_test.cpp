// The 12-task benchmark: the shipped task directories, their demonstrations,
// and the benchmark on a few tasks and situations.
#include "benchmark_tasks.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "pbd/planning/config.h"
#include "pbd/planning/robot_model.h"
#if PBD_WITH_COLLISION
#include <random>

#include "pbd/planning/collision.h"
#endif
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd::apps {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using nlohmann::json;

const std::string kTasks = std::string(PBD_SOURCE_DIR) + "/datasets/tasks";

// The benchmark as it was measured before the realism options (docs/results.md, the
// narrow protocol): the scenes' "vary" ranges, no clutter, no Kinect artifacts, the
// MuJoCo world's own thread capture. The claims below that cite those measurements use it.
TaskBenchmarkOptions narrowCleanOptions() {
  TaskBenchmarkOptions o;
  o.setup.protocol = Protocol::kNarrow;
  o.setup.clutter.min_objects = o.setup.clutter.max_objects = 0;
  EXPECT_THAT(parseArtifacts("none", &o.artifacts), IsOk());
  o.thread_capture = 0.004;
  return o;
}

TEST(BenchmarkTasksTest, AllTwelveTasksLoadInNumberOrder) {
  std::vector<BenchmarkTask> tasks;
  ASSERT_THAT(loadBenchmarkTasks(kTasks, {}, &tasks), IsOk());
  ASSERT_EQ(tasks.size(), 12u);
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_EQ(tasks[i].number, static_cast<int>(i) + 1) << tasks[i].name;
    EXPECT_TRUE(tasks[i].world.success.has_value()) << tasks[i].name;
    EXPECT_FALSE(tasks[i].demo.empty()) << tasks[i].name;
  }
  // The ones the kinematic world cannot do say so (and why).
  std::set<int> physics;
  for (const auto& t : tasks)
    if (!t.world.needs_physics.empty()) physics.insert(t.number);
  EXPECT_EQ(physics, (std::set<int>{4, 5, 8, 10, 12}));
}

TEST(BenchmarkTasksTest, SelectionByNumberOrNameAndClearErrors) {
  std::vector<BenchmarkTask> tasks;
  ASSERT_THAT(loadBenchmarkTasks(kTasks, {"03", "06_stack_cups", "3"}, &tasks), IsOk());
  ASSERT_EQ(tasks.size(), 2u);  // 3 asked twice counts once
  EXPECT_EQ(tasks[0].name, "03_push_sponge");
  EXPECT_EQ(tasks[1].name, "06_stack_cups");
  EXPECT_THAT(loadBenchmarkTasks(kTasks, {"13"}, &tasks), IsErrorWith(HasSubstr("task '13' is not in")));
  EXPECT_THAT(loadBenchmarkTasks(kTasks, {"pick"}, &tasks), IsErrorWith(HasSubstr("01_pick_sponge_top")));
  EXPECT_THAT(loadBenchmarkTasks("/no/such/dir", {}, &tasks),
              IsErrorWith(HasSubstr("task directory '/no/such/dir' does not exist")));
  test::TempDir empty;
  EXPECT_THAT(loadBenchmarkTasks(empty.path(), {}, &tasks), IsErrorWith(HasSubstr("holds no task")));
}

// Every task's demonstration runs in a fresh rig of the kinematic world and records an
// action whose steps use the scene's objects as landmarks.
TEST(BenchmarkTasksTest, EveryDemonstrationRuns) {
  std::vector<BenchmarkTask> tasks;
  ASSERT_THAT(loadBenchmarkTasks(kTasks, {}, &tasks), IsOk());
  for (const auto& task : tasks) {
    SCOPED_TRACE(task.name);
    std::unique_ptr<SimRig> rig;
    ASSERT_THAT(SimRig::create(task.world, SimRigOptions{}, &rig), IsOk());
    test::TempDir dir;
    ActionLibrary library = ActionLibrary::open(dir.file("actions.db"));
    test::FakeVoice voice;
    Session session(rig->robot(), rig->landmarks(), rig->executor(), &voice, library);
    ASSERT_THAT(runDemoScript(task.demo, task.name + "/demo.txt", session, *rig), IsOk());
    const auto snap = session.snapshot();
    ASSERT_TRUE(snap.current_action.has_value());
    EXPECT_GE(snap.current_action->steps.size(), 3u);
    bool relative = false;
    for (const auto& step : snap.current_action->steps)
      for (Arm arm : kArms)
        if (step.arm(arm).frame != kBaseLandmarkName) relative = true;
    EXPECT_TRUE(relative) << "no step is relative to an object";
  }
}

// One task demonstrated by its script in a simulated rig, with the session kept for more lines.
class DemonstratedTask {
 public:
  void demonstrate(const std::string& number) {
    std::vector<BenchmarkTask> tasks;
    ASSERT_THAT(loadBenchmarkTasks(kTasks, {number}, &tasks), IsOk());
    ASSERT_THAT(SimRig::create(tasks[0].world, SimRigOptions{}, &rig), IsOk());
    library = std::make_unique<ActionLibrary>(ActionLibrary::open(dir.file("actions.db")));
    session = std::make_unique<Session>(rig->robot(), rig->landmarks(), rig->executor(), nullptr, *library);
    ASSERT_THAT(runDemoScript(tasks[0].demo, "demo.txt", *session, *rig), IsOk());
    action = *session->snapshot().current_action;
  }

  test::TempDir dir;
  std::unique_ptr<SimRig> rig;
  std::unique_ptr<ActionLibrary> library;
  std::unique_ptr<Session> session;
  Action action;
};

TEST(BenchmarkTasksTest, FrameEditsOfTheScriptAreApplied) {
  DemonstratedTask t;
  ASSERT_NO_FATAL_FAILURE(t.demonstrate("1"));
  Session& session = *t.session;
  SimRig& rig = *t.rig;
  const Action& a = t.action;
  ASSERT_EQ(a.steps.size(), 6u);
  EXPECT_NE(a.steps[1].arm(Arm::kRight).frame, kBaseLandmarkName);  // the grasp: on the sponge
  for (std::size_t s = 3; s < 6; ++s) EXPECT_EQ(a.steps[s].arm(Arm::kRight).frame, kBaseLandmarkName) << s;
  // Bad edit lines name the line and the reason.
  EXPECT_THAT(runDemoScript("edit frame 99 right base\n", "x.txt", session, rig),
              IsErrorWith(HasSubstr("x.txt:1: 'edit frame 99 right base' was refused")));
  EXPECT_THAT(runDemoScript("edit frame two right base\n", "x.txt", session, rig),
              IsErrorWith(HasSubstr("x.txt:1: step 'two' is not a step number")));
  EXPECT_THAT(runDemoScript("edit frame 1 right banana\n", "x.txt", session, rig),
              IsErrorWith(HasSubstr("frame 'banana' is neither 'base', a landmark of the action nor an object")));
  EXPECT_THAT(runDemoScript("edit pose 1\n", "x.txt", session, rig), IsErrorWith(HasSubstr("'edit' needs 'frame")));
}

// Task 12's step 1 is the arm's pose before the demonstration began (saved when the hand
// closed), 0.37 m from the lunchbox: within the 0.4 m frame radius, so demonstration ties it
// to the box and it would swing with the box's yaw. Its script makes it absolute, as the
// approach point of step 2; the push steps stay on the lid.
TEST(BenchmarkTasksTest, TheLunchboxActionsStartPoseIsAbsolute) {
  DemonstratedTask t;
  ASSERT_NO_FATAL_FAILURE(t.demonstrate("12"));
  const Action& a = t.action;
  ASSERT_EQ(a.steps.size(), 8u);
  EXPECT_EQ(a.steps[0].arm(Arm::kRight).frame, kBaseLandmarkName);
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).frame, kBaseLandmarkName);
  for (std::size_t s = 2; s < 8; ++s) EXPECT_NE(a.steps[s].arm(Arm::kRight).frame, kBaseLandmarkName) << s;
}

TEST(BenchmarkTasksTest, OptionsAreChecked) {
  TaskBenchmarkOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.situations = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("situations"));
  o = TaskBenchmarkOptions{};
  o.modes.clear();
  EXPECT_FALSE(o.IsValid(&why));
  TaskBenchmarkResult r;
  EXPECT_THAT(runTaskBenchmark(o, nullptr, &r), IsErrorWith(HasSubstr("landmark mode")));
  o = narrowCleanOptions();
  o.rig.physics = Physics::kMujoco;
  o.tasks = {"1"};
  o.situations = 1;
  ASSERT_THAT(runTaskBenchmark(o, nullptr, &r), IsOk());
  ASSERT_EQ(r.modes.size(), 2u);
#if PBD_WITH_MUJOCO
  // With contact physics the task runs: demonstrated and executed, judged by the contacts.
  EXPECT_TRUE(r.modes[0].tasks[0].runnable) << r.modes[0].tasks[0].not_runnable;
  // Task 1 succeeded in every MuJoCo situation measured (variation seeds 1-15, both
  // landmark modes: docs/results.md), so this one situation must too.
  for (const auto& m : r.modes) EXPECT_EQ(m.total_successes, 1) << toString(m.mode);
#else
  // Without the backend the demonstration cannot run: reported, not faked.
  EXPECT_FALSE(r.modes[0].tasks[0].runnable);
  EXPECT_THAT(r.modes[0].tasks[0].not_runnable, HasSubstr("built without MuJoCo"));
  EXPECT_EQ(r.modes[0].total_successes, 0);
#endif
}

// Two tasks, two situations each, both landmark modes: the JSON has the fields of the
// issue, successes never exceed trials, every failure has a known reason, and the task
// that needs physics is reported so, not run.
TEST(BenchmarkTasksTest, SmallRunGivesPlausibleJson) {
  TaskBenchmarkOptions o;
  o.tasks = {"1", "4"};
  o.situations = 2;
  o.seed = 3;
  std::vector<std::string> progress;
  TaskBenchmarkResult r;
  ASSERT_THAT(runTaskBenchmark(o, [&](const std::string& l) { progress.push_back(l); }, &r), IsOk());
  EXPECT_FALSE(progress.empty());
  const json j = json::parse(taskBenchmarkJson(r));
  ASSERT_TRUE(j.contains("modes"));
  ASSERT_EQ(j["modes"].size(), 2u);
  const std::set<std::string> reasons = {"needs physics",    "demonstration", "perception",        "registration", "IK",
                                         "perception offset", "grasp missed",  "placed off target", "execution",
                                         "physics unstable",  "unreachable"};
  for (const auto& m : j["modes"]) {
    EXPECT_TRUE(m["landmarks"] == "box" || m["landmarks"] == "icp");
    EXPECT_EQ(m["total_trials"], 4);
    EXPECT_LE(m["total_successes"].get<int>(), m["total_trials"].get<int>());
    ASSERT_EQ(m["tasks"].size(), 2u);
    int sum = 0;
    for (const auto& t : m["tasks"]) {
      EXPECT_LE(t["successes"].get<int>(), t["trials"].get<int>());
      EXPECT_EQ(t["successes"].get<int>() + static_cast<int>(t["failures"].size()), t["trials"].get<int>());
      // One entry per executed situation, like the offsets.
      EXPECT_EQ(t["arms_switched"].size(), t["landmark_offsets_m"].size());
      for (const auto& f : t["failures"]) {
        EXPECT_TRUE(reasons.count(f["reason"].get<std::string>())) << f.dump();
        EXPECT_FALSE(f["message"].get<std::string>().empty());
      }
      sum += t["successes"].get<int>();
    }
    EXPECT_EQ(sum, m["total_successes"].get<int>());
    const auto& tray = m["tasks"][1];
    EXPECT_EQ(tray["name"], "04_lift_tray_two_arms");
    EXPECT_FALSE(tray["runnable"].get<bool>());
    ASSERT_EQ(tray["failures"].size(), 2u);
    EXPECT_EQ(tray["failures"][0]["reason"], "needs physics");
  }
  EXPECT_EQ(j["paper"]["total_successes"], 50);
  // Table III's column, per task.
  EXPECT_EQ(j["paper"]["per_task"], json::parse("[4, 4, 5, 3, 5, 5, 4, 3, 4, 5, 4, 4]"));
  EXPECT_EQ(j["modes"][0]["tasks"][0]["paper_successes"], 4);
  EXPECT_EQ(j["protocol"], "wide");
  EXPECT_EQ(j["artifacts"], "shadow,mixed,head,extrinsic");
  // Both modes: the top level carries the refined (ICP) mode's totals and tasks.
  ASSERT_EQ(j["modes"][1]["landmarks"], "icp");
  EXPECT_EQ(j["landmarks"], "icp");
  EXPECT_EQ(j["total_successes"], j["modes"][1]["total_successes"]);
  EXPECT_EQ(j["total_trials"], j["modes"][1]["total_trials"]);
  EXPECT_EQ(j["tasks"], j["modes"][1]["tasks"]);
  const std::string table = formatTaskTable(r);
  EXPECT_THAT(table, HasSubstr("01_pick_sponge_top"));
  EXPECT_THAT(table, HasSubstr("50/60"));
  const std::string svg = taskBenchmarkSvg(r);
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("04_lift_tray_two_arms (physics)"));

  // One mode: its totals are at the top level too.
  o.modes = {LandmarkMode::kBox};
  o.tasks = {"4"};
  ASSERT_THAT(runTaskBenchmark(o, nullptr, &r), IsOk());
  const json one = json::parse(taskBenchmarkJson(r));
  EXPECT_EQ(one["total_trials"], 2);
  EXPECT_EQ(one["total_successes"], 0);
  EXPECT_EQ(one["tasks"][0]["name"], "04_lift_tray_two_arms");
}

// Whether a run was mirrored (arm switching: the left arm did the right arm's part) is in
// the JSON per failure and per executed situation, null where no plan was made, and in
// the table's failure lines: a push "by the left hand" in a one-arm task reads differently
// when the left hand was the one working.
TEST(BenchmarkTasksTest, TheJsonAndTableSayWhichRunsRanWithTheArmsSwitched) {
  TaskBenchmarkResult r;
  r.seed = 1;
  r.situations = 3;
  ModeOutcome m;
  m.mode = LandmarkMode::kIcp;
  TaskOutcome t;
  t.name = "07_blocks_into_box";
  t.number = 7;
  t.trials = 3;
  t.successes = 1;
  t.landmark_offsets = {0.002, 0.003, std::numeric_limits<double>::quiet_NaN()};
  t.arms_switched = {false, true, std::nullopt};
  TaskFailure mirrored;
  mirrored.situation = 2;
  mirrored.cause = TaskFailureCause::kPlacedOffTarget;
  mirrored.message = "block 2 is not upright";
  mirrored.arms_switched = true;
  TaskFailure refused;
  refused.situation = 3;
  refused.cause = TaskFailureCause::kRegistration;
  refused.message = "cannot register landmark 'box 1'";
  t.failures = {mirrored, refused};
  m.tasks = {t};
  m.total_successes = 1;
  m.total_trials = 3;
  r.modes = {m};
  const json j = json::parse(taskBenchmarkJson(r));
  const json& task = j["modes"][0]["tasks"][0];
  EXPECT_EQ(task["arms_switched"], json::parse("[false, true, null]"));
  EXPECT_EQ(task["failures"][0]["arms_switched"], true);
  EXPECT_TRUE(task["failures"][1]["arms_switched"].is_null());
  const std::string table = formatTaskTable(r);
  EXPECT_THAT(table, HasSubstr("block 2 is not upright [arms switched]"));
  EXPECT_THAT(table, Not(HasSubstr("'box 1' [arms switched]")));
}

// A failure lists what pushed what: an arm link by its name, a hand by its side, each
// pair once in the order it first happened; grasps and releases are not pushes.
TEST(BenchmarkTasksTest, PushesNameTheArmLinkOrTheHand) {
  using K = sim::WorldEvent::Kind;
  const std::vector<sim::WorldEvent> events = {{K::kGrasped, Arm::kRight, "block 1", ""},
                                               {K::kPushed, Arm::kRight, "block 2", "r_forearm_link"},
                                               {K::kPushed, Arm::kLeft, "box", ""},
                                               {K::kPushed, Arm::kRight, "block 2", "r_forearm_link"},
                                               {K::kReleased, Arm::kRight, "block 1", ""},
                                               {K::kPushed, Arm::kRight, "block 2", "r_upper_arm_link"}};
  EXPECT_EQ(pushesOf(events), (std::vector<std::string>{"block 2 by r_forearm_link", "box by the left hand",
                                                        "block 2 by r_upper_arm_link"}));
  EXPECT_TRUE(pushesOf({}).empty());
}

// What checked motion is to prevent, counted in successes too: an arm link in the table or
// pushing an object, each pair once; the hands' contacts (grasps, pushes) left out.
TEST(BenchmarkTasksTest, ArmContactsNameTheLinkAndLeaveTheHandOut) {
  using K = sim::WorldEvent::Kind;
  const std::vector<sim::WorldEvent> events = {{K::kArmInTable, Arm::kRight, "table", "r_elbow_flex_link"},
                                               {K::kPushed, Arm::kLeft, "box", ""},
                                               {K::kArmInTable, Arm::kRight, "table", "r_elbow_flex_link"},
                                               {K::kPushed, Arm::kRight, "cup", "r_forearm_link"},
                                               {K::kGrasped, Arm::kRight, "cup", ""}};
  EXPECT_EQ(armContactsOf(events), (std::vector<std::string>{"table by r_elbow_flex_link", "cup by r_forearm_link"}));
  EXPECT_TRUE(armContactsOf({{K::kPushed, Arm::kLeft, "box", ""}}).empty());
}

#if PBD_WITH_COLLISION
// MuJoCo makes no contact between the arms, so the benchmark finds arms passing through
// each other on the executed trajectory itself: from the robot's start (arms apart) to a
// configuration whose arms intersect (found by a seeded search) and back, the first
// instant is named with the pair, within the first move; standing still at the start, none.
TEST(BenchmarkTasksTest, ArmsIntersectionNamesThePairAndTheFirstInstant) {
  const SimRigOptions rig;
  std::unique_ptr<sim::SimRobot> robot;
  ASSERT_THAT(sim::SimRobot::create(rig.robot, &robot), IsOk());
  planning::RobotModel model;
  ASSERT_THAT(planning::RobotModel::fromUrdfFile(rig.robot.urdf_path, &model), IsOk());
  const std::array<const planning::ChainModel*, 2> chains = {&robot->armChain(Arm::kRight),
                                                             &robot->armChain(Arm::kLeft)};
  std::array<Eigen::VectorXd, 2> start;
  for (Arm arm : kArms) {
    const auto q = robot->armJointPositions(arm);
    start[static_cast<std::size_t>(arm)] = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
  }
  planning::CollisionWorld world(model);
  planning::ArmCollisionChecker right(world, *chains[0]), left(world, *chains[1]);
  planning::CollisionPair pair;
  ASSERT_FALSE(right.armsTouch(start[0], left, start[1], false, &pair)) << pair.text();
  std::mt19937 rng(7);
  auto draw = [&](const planning::ChainModel& c) {
    Eigen::VectorXd q(c.numJoints());
    for (int j = 0; j < c.numJoints(); ++j) {
      const double lo = std::max(c.lowerLimits()[j], -M_PI), hi = std::min(c.upperLimits()[j], M_PI);
      q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    return q;
  };
  std::array<Eigen::VectorXd, 2> crossed;
  bool found = false;
  for (int i = 0; i < 20000 && !found; ++i) {
    crossed = {draw(*chains[0]), draw(*chains[1])};
    found = right.armsTouch(crossed[0], left, crossed[1], false, &pair);
  }
  ASSERT_TRUE(found) << "no configuration with the arms in each other in 20000 draws";
  ArmJointLimits limits;
  limits.max_velocity = Eigen::VectorXd::Constant(7, 1.0);
  limits.max_acceleration = Eigen::VectorXd::Constant(7, 2.0);
  limits.continuous.assign(7, false);
  std::string error;
  ExecutionPlan plan;
  ASSERT_TRUE(timeTrajectory({std::vector<Eigen::VectorXd>{start[0], crossed[0], start[0]},
                              std::vector<Eigen::VectorXd>{start[1], crossed[1], start[1]}},
                             {limits, limits}, TimingOptions{}, &plan.trajectory, &error))
      << error;
  const std::string at = armsIntersectionOf(plan, model, chains);
  ASSERT_FALSE(at.empty());
  EXPECT_THAT(at, testing::MatchesRegex("[rl]_[a-z_]+_link and [rl]_[a-z_]+_link at [0-9]+\\.[0-9]{2} s"));
  const double t = std::stod(at.substr(at.rfind(" at ") + 4));
  EXPECT_GT(t, 0.0);
  EXPECT_LE(t, plan.trajectory.keyframeTime(1) + 0.01) << "the first instant is on the way there";

  ExecutionPlan still;
  ASSERT_TRUE(timeTrajectory({std::vector<Eigen::VectorXd>{start[0], start[0]}, std::vector<Eigen::VectorXd>{start[1], start[1]}},
                             {limits, limits}, TimingOptions{}, &still.trajectory, &error))
      << error;
  EXPECT_EQ(armsIntersectionOf(still, model, chains), "");
}
#endif

// A plan refused for IK keeps no landmarks; the judge reads the pairing from pairedSeen:
// each of the action's landmarks under its own name at the seen object it was paired
// with (the 9 cm cup, not the 6 cm one), the base left out.
TEST(BenchmarkTasksTest, ThePairedSeenLandmarksOfARefusedPlanAreNamedAsTheAction) {
  Action action;
  action.landmarks = {makeObjectLandmark("big cup", makePose(0.6, -0.2, 0.75, 0, 0, 0), {0.09, 0.09, 0.10}, {})};
  Step step;
  step.arm(Arm::kRight).frame = "big cup";
  action.steps = {step};
  const std::vector<Landmark> seen = {
      makeObjectLandmark("cup 1", makePose(0.9, 0.3, 0.75, 0, 0, 0), {0.06, 0.06, 0.09}, {}),
      makeObjectLandmark("cup 2", makePose(1.1, -0.3, 0.75, 0, 0, 0), {0.09, 0.09, 0.10}, {})};
  const std::vector<Landmark> paired = pairedSeen(action, seen, registration::MatcherOptions{});
  ASSERT_EQ(paired.size(), 1u);
  EXPECT_EQ(paired[0].name, "big cup");
  EXPECT_LE((paired[0].pose.translation() - seen[1].pose.translation()).norm(), 1e-12);
  EXPECT_TRUE(pairedSeen(action, {}, registration::MatcherOptions{}).empty()) << "nothing seen, nothing paired";
}

// Task 12's lid stands on its edge (pitched 90 deg): a seen box landmark on it is known
// only up to a half turn about the vertical, which for the lid is a turn about its own x
// axis, not its z axis. The same landmark turned so is on the same place of the lid
// (before, the judge tried only the lid's z axis and called it 0.18 m off: the 17.5 cm
// "offsets" of task 12's mirrored runs). A real shift is still measured, and a flat box's
// landmark turned upside down is still off.
TEST(BenchmarkTasksTest, ALandmarkTurnedAboutTheVerticalOnALidStandingOnItsEdgeIsInPlace) {
  sim::SceneObject lid;
  lid.shape = sim::Shape::kBox;
  lid.size = {0.17, 0.24, 0.015};
  lid.pose = makePose(0.69, -0.1, 0.845, 0, M_PI / 2, 0);
  const Pose then = makePose(0.69, -0.1, 0.845, 0, 0, M_PI / 2);
  const Pose turned = makePose(0.69, -0.1, 0.845, 0, 0, -M_PI / 2);
  const Pose shifted = makePose(0.69, -0.08, 0.845, 0, 0, -M_PI / 2);
  const Pose rel_d = lid.pose.inverse() * then;
  EXPECT_LT(placementOffset(lid, rel_d, lid.pose.inverse() * turned), 1e-9);
  EXPECT_NEAR(placementOffset(lid, rel_d, lid.pose.inverse() * shifted), 0.02, 1e-9);

  sim::SceneObject box;
  box.shape = sim::Shape::kBox;
  box.size = {0.17, 0.24, 0.06};
  box.pose = makePose(0.6, -0.1, 0.73, 0, 0, 0.3);
  const Pose on_box = makePose(0.6, -0.1, 0.73, 0, 0, 0.3 + M_PI / 2);
  const Pose rel_box = box.pose.inverse() * on_box;
  EXPECT_LT(placementOffset(box, rel_box, box.pose.inverse() * makePose(0.6, -0.1, 0.73, 0, 0, 0.3 - M_PI / 2)), 1e-9)
      << "a half turn about the vertical is the same box";
  EXPECT_GT(placementOffset(box, rel_box, box.pose.inverse() * (on_box * makePose(0, 0, 0, M_PI, 0, 0))), 0.05)
      << "upside down is not the same placement";
}

// A plan run mirrored (arms switched) locates the mirrored demonstration's landmarks: one
// 2 cm to the left of its box's centre at the demonstration is to be 2 cm to the right of
// it now. Judged against the unmirrored demonstration it would look 4 cm off.
TEST(BenchmarkTasksTest, AMirroredPlansLandmarksAreJudgedAgainstTheMirroredDemonstration) {
  auto worldWithBox = [](const Pose& pose) {
    sim::World w;
    sim::WorldObject o;
    o.body.id = "lunchbox";
    o.body.shape = sim::Shape::kBox;
    o.body.size = {0.17, 0.24, 0.06};
    o.body.pose = pose;
    w.objects.push_back(o);
    return w;
  };
  const sim::World demo = worldWithBox(makePose(0.6, -0.1, 0.73, 0, 0, 0.2));
  const sim::World now = worldWithBox(makePose(0.65, 0.1, 0.73, 0, 0, -0.2));
  Action action;
  action.landmarks = {makeObjectLandmark("box", makePose(0.6, -0.1, 0.73, 0, 0, 0.2) * makePose(0, 0.02, 0), {0.17, 0.24, 0.06}, {})};
  Landmark mirrored_place = action.landmarks[0];
  mirrored_place.pose = makePose(0.65, 0.1, 0.73, 0, 0, -0.2) * makePose(0, -0.02, 0);
  const LandmarkCheck as_mirrored = checkLandmarks(action, demo, {mirrored_place}, now, true);
  EXPECT_LT(as_mirrored.max_offset, 1e-9);
  EXPECT_TRUE(as_mirrored.wrong_object.empty());
  EXPECT_NEAR(checkLandmarks(action, demo, {mirrored_place}, now, false).max_offset, 0.04, 1e-9)
      << "the same landmark is 4 cm off the unmirrored demonstration's place";
  Landmark unmirrored_place = mirrored_place;
  unmirrored_place.pose = makePose(0.65, 0.1, 0.73, 0, 0, -0.2) * makePose(0, 0.02, 0);
  EXPECT_NEAR(checkLandmarks(action, demo, {unmirrored_place}, now, true).max_offset, 0.04, 1e-9);
}

#if PBD_WITH_MUJOCO
// An unstable physics world (an absurd finger gain, 1e12 N/m: see mujoco_world_test.cpp)
// is named, not judged: an execution fails as "physics unstable" (not "placed off
// target"), a demonstration stops with the reason, the benchmark counts it so.
TEST(BenchmarkTasksTest, AnUnstablePhysicsWorldIsNamedNotJudged) {
  std::vector<BenchmarkTask> tasks;
  ASSERT_THAT(loadBenchmarkTasks(kTasks, {"1"}, &tasks), IsOk());
  const BenchmarkTask& task = tasks[0];
  SimRigOptions stable;
  stable.physics = Physics::kMujoco;
  SimRigOptions absurd = stable;
  absurd.mujoco.finger_gain = 1e12;
  absurd.mujoco.grip_force = 1e12;
  test::TempDir dir;
  Action action;
  {
    std::unique_ptr<SimRig> rig;
    ASSERT_THAT(SimRig::create(task.world, stable, &rig), IsOk());
    ActionLibrary library = ActionLibrary::open(dir.file("actions.db"));
    Session session(rig->robot(), rig->landmarks(), rig->executor(), nullptr, library);
    ASSERT_THAT(runDemoScript(task.demo, "demo.txt", session, *rig), IsOk());
    action = *session.snapshot().current_action;
  }
  const SimExecution e = executeInSim(action, task.world, absurd, &*task.world.success);
  EXPECT_EQ(e.reason, FailureReason::kPhysicsUnstable) << toString(e.reason) << ": " << e.message;
  EXPECT_THAT(e.message, HasSubstr("the physics went unstable"));
  EXPECT_THAT(e.message, HasSubstr("MuJoCo reset the simulation"));
  EXPECT_STREQ(toString(e.reason), "physics unstable");

  {
    std::unique_ptr<SimRig> rig;
    ASSERT_THAT(SimRig::create(task.world, absurd, &rig), IsOk());
    ActionLibrary library = ActionLibrary::open(dir.file("unstable.db"));
    Session session(rig->robot(), rig->landmarks(), rig->executor(), nullptr, library);
    EXPECT_THAT(runDemoScript(task.demo, "demo.txt", session, *rig),
                IsErrorWith(HasSubstr("the physics went unstable")));
  }

  TaskBenchmarkOptions o;
  o.rig = absurd;
  o.tasks = {"1"};
  o.modes = {LandmarkMode::kBox};
  o.situations = 1;
  TaskBenchmarkResult r;
  ASSERT_THAT(runTaskBenchmark(o, nullptr, &r), IsOk());
  ASSERT_EQ(r.modes.at(0).tasks.at(0).failures.size(), 1u);
  EXPECT_EQ(r.modes[0].tasks[0].failures[0].cause, TaskFailureCause::kPhysicsUnstable);
  const json j = json::parse(taskBenchmarkJson(r));
  EXPECT_EQ(j["failures_by_reason"]["physics unstable"], 1);
  EXPECT_THAT(formatTaskTable(r), HasSubstr("physics unstable 1;"));
}

// Tasks 3 and 4 in the contact world, ICP landmarks, the first two situations of seed 1:
// the push with the open finger's side ends with the sponge on the spot, and the two
// grasps across the tray's rim lift it (both measured 5/5 on seeds 1 and 2, README). The
// outcome comes from the contacts, so a demonstration that stops working fails here.
TEST(BenchmarkTasksTest, PushAndTwoArmTrayLiftSucceedWithContactPhysics) {
  TaskBenchmarkOptions o = narrowCleanOptions();
  o.rig.physics = Physics::kMujoco;
  o.modes = {LandmarkMode::kIcp};
  o.tasks = {"3", "4"};
  o.situations = 2;
  o.seed = 1;
  TaskBenchmarkResult r;
  ASSERT_THAT(runTaskBenchmark(o, nullptr, &r), IsOk());
  ASSERT_EQ(r.modes.size(), 1u);
  ASSERT_EQ(r.modes[0].tasks.size(), 2u);
  for (const auto& t : r.modes[0].tasks) {
    SCOPED_TRACE(t.name);
    EXPECT_TRUE(t.runnable) << t.not_runnable;
    std::string why;
    for (const auto& f : t.failures) why += "situation " + std::to_string(f.situation) + ": " + f.message + "\n";
    EXPECT_EQ(t.successes, 2) << why;
  }
}

// The two demonstrations that met their container with the arm under whole-arm contact
// (docs/results.md): task 7's elbow pushed the box 8 cm and then off the table, task 12's
// forearm levered the lunchbox upside down and the script failed. Demonstrated in MuJoCo with
// arm contact (the benchmark's world), each runs to its end with its container upright
// (within 5 deg) and near where it stood: task 7's box within 1 cm (the forearm still grazes
// its wall: 4 mm), task 12's lunchbox within 5 cm (the hand closing the hinged lid slides
// the whole box 3.8 cm, with no arm link touching it).
TEST(BenchmarkTasksTest, Tasks7And12AreDemonstratedWithoutTheArmMovingTheirContainer) {
  struct Case {
    std::string number, container;
    double max_shift;  // m
  };
  for (const auto& [number, container, max_shift] : {Case{"7", "box", 0.01}, Case{"12", "lunchbox", 0.05}}) {
    SCOPED_TRACE("task " + number);
    std::vector<BenchmarkTask> tasks;
    ASSERT_THAT(loadBenchmarkTasks(kTasks, {number}, &tasks), IsOk());
    SimRigOptions o;
    o.physics = Physics::kMujoco;
    ASSERT_TRUE(o.mujoco.arm_contact);
    std::unique_ptr<SimRig> rig;
    ASSERT_THAT(SimRig::create(tasks[0].world, o, &rig), IsOk());
    const sim::WorldObject* start = rig->world().world().find(container);
    ASSERT_NE(start, nullptr);
    const Pose before = start->body.pose;
    test::TempDir dir;
    ActionLibrary library = ActionLibrary::open(dir.file("actions.db"));
    Session session(rig->robot(), rig->landmarks(), rig->executor(), nullptr, library);
    ASSERT_THAT(runDemoScript(tasks[0].demo, tasks[0].name + "/demo.txt", session, *rig), IsOk());
    const sim::World end = rig->world().world();
    const Pose after = end.find(container)->body.pose;
    std::string pushes;
    for (const sim::WorldEvent& e : rig->world().events())
      if (e.kind == sim::WorldEvent::Kind::kPushed && e.object == container) pushes += " " + e.detail;
    EXPECT_LT((after.translation() - before.translation()).norm(), max_shift) << "pushed by" << pushes;
    EXPECT_LT(std::acos(std::clamp(after.linear().col(2).dot(before.linear().col(2)), -1.0, 1.0)), 5.0 * M_PI / 180.0)
        << "pushed by" << pushes;
  }
}
#endif

}  // namespace
}  // namespace pbd::apps
