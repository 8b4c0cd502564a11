// The MuJoCo contact world: objects fall and rest, grasps hold by friction (and slip
// when they should), releases land, the open hand pushes, the world can be reset and
// rearranged, errors are named.
#include "pbd/sim/mujoco_world.h"

#include <cmath>

#include "pbd/planning/kinematics.h"
#include "sim/hand_moves.h"
#include "util/test_util.h"

namespace pbd::sim {
namespace {

using ::testing::HasSubstr;
constexpr double kDeg = M_PI / 180.0;
constexpr double kTableZ = 0.7;

World tableWith(std::vector<WorldObject> objects) {
  World w;
  w.name = "test";
  w.table.pose = makePose(0.8, 0.0, kTableZ);
  w.table.size = Eigen::Vector2d(0.7, 1.2);
  w.objects = std::move(objects);
  return w;
}

// Resting on the table (plus `lift` m above it).
WorldObject object(const std::string& name, Shape shape, const Eigen::Vector3d& size, double x, double y,
                   double lift = 0.0, const std::string& kind = "") {
  WorldObject o;
  o.body.id = name;
  o.body.kind = kind.empty() ? toString(shape) : kind;
  o.body.shape = shape;
  o.body.size = size;
  o.body.pose = makePose(x, y, kTableZ + 0.5 * size.z() + lift);
  return o;
}

// Angle between the object's z axis and the vertical, rad.
double tilt(const Pose& p) { return std::acos(std::clamp(p.linear()(2, 2), -1.0, 1.0)); }

class MujocoWorldTest : public ::testing::Test {
 protected:
  void SetUp() override { test::makeRobotWithReleasedRightArm(&robot); }

  void make(World w, MujocoWorldOptions options = {}) {
    ASSERT_THAT(MujocoWorld::create(*robot, std::move(w), options, &mw), IsOk());
  }

  // Each of the `n` steps of the motion hook steps the robot's control period (10 ms)
  // of physics.
  void moveTool(const Pose& tool, int n = 100) { test::moveRightToolByHand(*robot, tool, n); }

  static Pose down(double x, double y, double z) { return test::toolDown(x, y, z); }

  Pose poseOf(const std::string& name) const { return mw->world().find(name)->body.pose; }

  // Above the object, down around it (tool `depth` above its centre), close.
  void graspFromAbove(double x, double y, double z_tool) {
    moveTool(down(x, y, z_tool + 0.15));
    moveTool(down(x, y, z_tool));
    ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kClosed), IsOk());
  }

  std::unique_ptr<SimRobot> robot;
  std::unique_ptr<MujocoWorld> mw;
};

TEST_F(MujocoWorldTest, ADroppedObjectFallsAndRestsOnTheTable) {
  // Given 10 cm above the table: it falls at creation and comes to rest on its bottom.
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2, 0.10)}));
  const Pose p = poseOf("box");
  EXPECT_NEAR(p.translation().z(), kTableZ + 0.04, 0.002);
  EXPECT_NEAR(p.translation().x(), 0.62, 0.005);
  EXPECT_NEAR(p.translation().y(), -0.2, 0.005);
  EXPECT_LT(tilt(p), 1.0 * kDeg);
  // And stays there.
  mw->step(1.0);
  EXPECT_NEAR(poseOf("box").translation().z(), kTableZ + 0.04, 0.002);
}

TEST_F(MujocoWorldTest, ACylinderAndACupStandOnTheTable) {
  make(tableWith({object("can", Shape::kCylinder, {0.066, 0.066, 0.12}, 0.62, -0.2, 0.02),
                  object("cup", Shape::kCup, {0.08, 0.08, 0.10}, 0.62, 0.1, 0.02)}));
  EXPECT_NEAR(poseOf("can").translation().z(), kTableZ + 0.06, 0.002);
  EXPECT_NEAR(poseOf("cup").translation().z(), kTableZ + 0.05, 0.002);
  EXPECT_LT(tilt(poseOf("cup")), 1.0 * kDeg);
}

TEST_F(MujocoWorldTest, ABowlAndAPlateStandOnTheTable) {
  // The pick-and-place example's bowl and a plate.
  WorldObject bowl = object("bowl", Shape::kBowl, {0.16, 0.16, 0.07}, 0.90, -0.42);
  bowl.body.wall = 0.005;
  make(tableWith({bowl, object("plate", Shape::kBowl, {0.22, 0.22, 0.025}, 0.62, 0.1, 0.0, "plate")}));
  EXPECT_NEAR(poseOf("bowl").translation().x(), 0.90, 0.002);
  EXPECT_NEAR(poseOf("bowl").translation().y(), -0.42, 0.002);
  EXPECT_NEAR(poseOf("bowl").translation().z(), kTableZ + 0.035, 0.003);
  EXPECT_LT(tilt(poseOf("bowl")), 1.0 * kDeg);
  EXPECT_NEAR(poseOf("plate").translation().z(), kTableZ + 0.0125, 0.003);
  EXPECT_LT(tilt(poseOf("plate")), 1.0 * kDeg);
}

// MuJoCo resets its state after a step with a NaN, Inf or huge value; the world names
// that instead of going on with the reset arrangement as if the hands had made it.
// Provoked by an absurd finger gain: 1e12 N/m (limit 1e12 N) on a 50 g finger, so
// kp dt^2 / m = 8e7 and the first steps diverge (the fingers are driven from creation on);
// the same scene and close with the default gain is stable.
TEST_F(MujocoWorldTest, AnUnstableStepIsReportedAsAnEvent) {
  const World w = tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)});
  auto closeInTheAir = [&](const MujocoWorldOptions& o) {
    make(w, o);
    moveTool(down(0.62, 0.1, 0.90), 20);
    ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kClosed), IsOk());
  };
  closeInTheAir({});
  EXPECT_EQ(firstInstability(mw->events()), std::nullopt);

  MujocoWorldOptions absurd;
  absurd.finger_gain = 1e12;
  absurd.grip_force = 1e12;
  ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kOpen), IsOk());
  mw.reset();
  closeInTheAir(absurd);
  const std::optional<std::string> why = firstInstability(mw->events());
  ASSERT_TRUE(why.has_value());
  EXPECT_THAT(*why, HasSubstr("MuJoCo reset the simulation"));
  EXPECT_THAT(*why, ::testing::ContainsRegex("value in Q(POS|VEL|ACC) at DOF [0-9]+ \\(body '[a-z_0-9]+'\\)"));
  const auto& ev = mw->events();
  const auto it = std::find_if(ev.begin(), ev.end(),
                               [](const WorldEvent& e) { return e.kind == WorldEvent::Kind::kPhysicsUnstable; });
  EXPECT_STREQ(toString(it->kind), "physics unstable");
  // Nothing is held after the reset.
  EXPECT_EQ(mw->held(Arm::kRight), std::nullopt);
}

TEST_F(MujocoWorldTest, ACentredGraspLiftsABoxAndItStaysInHandWhileMoving) {
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)}));
  graspFromAbove(0.62, -0.2, 0.755);
  EXPECT_EQ(mw->held(Arm::kRight), "box");
  ASSERT_FALSE(mw->events().empty());
  EXPECT_EQ(mw->events().back().kind, WorldEvent::Kind::kGrasped);
  // The fingers stopped on the box's 45 mm, not closed.
  EXPECT_NEAR(mw->fingerOpening(Arm::kRight), 0.045, 0.003);
  // Lift and carry 25 cm to the side.
  moveTool(down(0.62, -0.2, 0.90));
  moveTool(down(0.62, 0.05, 0.90));
  EXPECT_EQ(mw->held(Arm::kRight), "box");
  const Pose p = poseOf("box");
  // The box hangs where it was grasped: its centre 15 mm below the tool point.
  EXPECT_NEAR(p.translation().x(), 0.62, 0.01);
  EXPECT_NEAR(p.translation().y(), 0.05, 0.01);
  EXPECT_NEAR(p.translation().z(), 0.90 - 0.015, 0.01);
  EXPECT_LT(tilt(p), 5.0 * kDeg);
}

TEST_F(MujocoWorldTest, ClosingOnNothingIsAMissedGrasp) {
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)}));
  graspFromAbove(0.62, -0.05, 0.755);  // 15 cm beside it
  EXPECT_FALSE(mw->held(Arm::kRight).has_value());
  ASSERT_FALSE(mw->events().empty());
  EXPECT_EQ(mw->events().back().kind, WorldEvent::Kind::kGraspMissed);
  EXPECT_LT(mw->fingerOpening(Arm::kRight), 0.002);
  // Closed on nothing, the pads meet and stop: the squeeze does not drive them through
  // each other (12.7 mm with MuJoCo's default limit softness, 1.9 mm with the stiff stop).
  EXPECT_GT(mw->fingerOpening(Arm::kRight), -0.003);
}

// A 30 cm bar (4 x 4 cm section) held with a light squeeze: by its middle it stays
// level; 12 cm off its middle the same squeeze cannot hold the torque and it turns.
class LongObjectGrasp : public MujocoWorldTest {
 protected:
  double tiltAfterLifting(double offset_along_bar) {
    MujocoWorldOptions o;
    o.grip_force = 5.0;
    make(tableWith({object("bar", Shape::kBox, {0.30, 0.04, 0.04}, 0.52, -0.2)}), o);
    graspFromAbove(0.52 + offset_along_bar, -0.2, kTableZ + 0.02);
    EXPECT_EQ(mw->held(Arm::kRight), "bar");
    moveTool(down(0.52 + offset_along_bar, -0.2, 0.92));
    mw->step(0.5);
    return tilt(poseOf("bar"));
  }
};

TEST_F(LongObjectGrasp, HeldByItsMiddleItStaysLevel) { EXPECT_LT(tiltAfterLifting(0.0), 3.0 * kDeg); }

TEST_F(LongObjectGrasp, HeldOffCentreItTiltsOrSlips) {
  const double t = tiltAfterLifting(0.12);
  const Pose p = poseOf("bar");
  const bool dropped = p.translation().z() < 0.8;
  EXPECT_TRUE(t > 10.0 * kDeg || dropped) << "tilt " << t / kDeg << " deg, z " << p.translation().z();
}

TEST_F(MujocoWorldTest, AReleaseOverAPlateLandsOnThePlate) {
  make(tableWith({object("box", Shape::kBox, {0.06, 0.045, 0.06}, 0.62, -0.2),
                  object("plate", Shape::kBowl, {0.22, 0.22, 0.025}, 0.62, 0.1, 0.0, "plate")}));
  const double plate_z = poseOf("plate").translation().z();
  graspFromAbove(0.62, -0.2, kTableZ + 0.03 + 0.01);
  ASSERT_EQ(mw->held(Arm::kRight), "box");
  moveTool(down(0.62, -0.2, 0.90));
  moveTool(down(0.62, 0.1, 0.90));
  // Let go 6 cm above the plate's rim.
  moveTool(down(0.62, 0.1, kTableZ + 0.025 + 0.06 + 0.04));
  ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kOpen), IsOk());
  EXPECT_FALSE(mw->held(Arm::kRight).has_value());
  const auto events = mw->events();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().kind, WorldEvent::Kind::kReleased);
  EXPECT_THAT(events.back().detail, HasSubstr("plate"));
  const Pose box = poseOf("box");
  // On the plate's bottom (4 mm thick), not on the table, and over the plate.
  EXPECT_GT(box.translation().z(), kTableZ + 0.03 + 0.002);
  EXPECT_LT(std::hypot(box.translation().x() - 0.62, box.translation().y() - 0.1), 0.05);
  // The plate stays where it was.
  EXPECT_NEAR(poseOf("plate").translation().z(), plate_z, 0.003);
}

TEST_F(MujocoWorldTest, AReleasedObjectFallsToTheTable) {
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)}));
  graspFromAbove(0.62, -0.2, 0.755);
  moveTool(down(0.62, -0.05, 0.90));
  const Pose in_hand = poseOf("box");
  ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kOpen), IsOk());
  ASSERT_FALSE(mw->events().empty());
  EXPECT_EQ(mw->events().back().detail, "table");
  const Pose p = poseOf("box");
  EXPECT_NEAR(p.translation().z(), kTableZ + 0.04, 0.003);
  // Dropped from 14.5 cm onto its bottom: it lands near below where it was let go.
  EXPECT_NEAR(p.translation().y(), in_hand.translation().y(), 0.02)
      << "in hand " << formatPose(in_hand) << ", at rest " << formatPose(p);
  EXPECT_NEAR(p.translation().x(), in_hand.translation().x(), 0.02);
}

TEST_F(MujocoWorldTest, TheOpenGripperPushesAnObject) {
  // Paper Task 3: the open gripper, low over the table, sweeps along +y into a box.
  make(tableWith({object("box", Shape::kBox, {0.10, 0.06, 0.08}, 0.62, -0.15)}));
  moveTool(down(0.62, -0.32, 0.95));
  moveTool(down(0.62, -0.32, 0.74));
  EXPECT_TRUE(mw->events().empty());  // not touched on the way
  EXPECT_NEAR(poseOf("box").translation().y(), -0.15, 1e-3);
  moveTool(down(0.62, -0.02, 0.74), 200);
  const Pose box = poseOf("box");
  // The leading finger's outer face is 45 + 15 mm ahead of the tool point.
  EXPECT_GT(box.translation().y(), -0.15 + 0.05);
  EXPECT_NEAR(box.translation().z(), kTableZ + 0.04, 0.005);
  bool pushed = false;
  for (const auto& e : mw->events())
    if (e.kind == WorldEvent::Kind::kPushed && e.object == "box") pushed = true;
  EXPECT_TRUE(pushed);
}

TEST_F(MujocoWorldTest, OpenFingersStraddleANarrowObjectWithoutMovingIt) {
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)}));
  const Pose before = poseOf("box");
  moveTool(down(0.62, -0.2, 0.90));
  moveTool(down(0.62, -0.2, 0.755));
  EXPECT_LT((poseOf("box").translation() - before.translation()).norm(), 1e-3);
}

TEST_F(MujocoWorldTest, MoveObjectPutsItThereAndNamesBadRequests) {
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2),
                  object("can", Shape::kCylinder, {0.066, 0.066, 0.12}, 0.62, 0.2)}));
  ASSERT_THAT(mw->moveObject("can", makePose(0.70, 0.0, kTableZ + 0.06, 0, 0, 30 * kDeg)), IsOk());
  EXPECT_NEAR(poseOf("can").translation().x(), 0.70, 1e-3);
  EXPECT_NEAR(poseOf("can").translation().y(), 0.0, 1e-3);
  EXPECT_NEAR(poseOf("can").translation().z(), kTableZ + 0.06, 2e-3);
  EXPECT_THAT(mw->moveObject("mug", makePose(0.7, 0, 0.8)), IsErrorWith(HasSubstr("no object called 'mug'")));
  graspFromAbove(0.62, -0.2, 0.755);
  ASSERT_EQ(mw->held(Arm::kRight), "box");
  const Pose held = poseOf("box");
  EXPECT_THAT(mw->moveObject("box", makePose(0.7, 0.3, 0.74)), IsErrorWith(HasSubstr("held by the right gripper")));
  EXPECT_LT((poseOf("box").translation() - held.translation()).norm(), 2e-3);
}

TEST_F(MujocoWorldTest, SetWorldReplacesTheObjectsAndClearsTheEvents) {
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)}));
  graspFromAbove(0.62, -0.2, 0.755);
  ASSERT_EQ(mw->held(Arm::kRight), "box");
  ASSERT_THAT(mw->setWorld(tableWith({object("a", Shape::kBox, {0.05, 0.05, 0.05}, 0.7, 0.3),
                                      object("b", Shape::kCup, {0.08, 0.08, 0.1}, 0.7, 0.1)})),
              IsOk());
  EXPECT_FALSE(mw->held(Arm::kRight).has_value());
  EXPECT_TRUE(mw->events().empty());
  const World w = mw->world();
  ASSERT_EQ(w.objects.size(), 2u);
  EXPECT_EQ(w.find("box"), nullptr);
  EXPECT_NEAR(w.find("a")->body.pose.translation().z(), kTableZ + 0.025, 2e-3);
}

TEST_F(MujocoWorldTest, BadOptionsAreNamed) {
  MujocoWorldOptions o;
  o.timestep = 0.0;
  EXPECT_THAT(MujocoWorld::create(*robot, tableWith({}), o, &mw),
              IsErrorWith(HasSubstr("MuJoCo world options: timestep")));
  EXPECT_EQ(mw, nullptr);
}

// ---- joints: a hinged lunchbox lid, a lid on a thread ------------------------------------

// A lunchbox (17 x 24 x 6 cm) and its lid standing open at 90 deg on a hinge along the
// box's back top edge (+x), range 0 (closed) .. 110 deg: task 12's.
World lunchbox() {
  WorldObject box = object("lunchbox", Shape::kBox, {0.17, 0.24, 0.06}, 0.6, -0.1);
  WorldObject lid = object("lunchbox lid", Shape::kBox, {0.17, 0.24, 0.015}, 0.6, -0.1);
  // Closed on the box, then opened 90 deg about the back edge.
  const Pose closed = makePose(0.6, -0.1, kTableZ + 0.06 + 0.0075);
  const Eigen::Vector3d edge(0.685, -0.1, kTableZ + 0.06);
  Pose open = Pose::Identity();
  open.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  open.translation() = edge - open.linear() * edge;
  lid.body.pose = open * closed;
  ObjectJoint hinge;
  hinge.type = ObjectJoint::Type::kHinge;
  hinge.parent = "lunchbox";
  hinge.anchor = Eigen::Vector3d(0.085, 0.0, 0.03);
  hinge.axis = Eigen::Vector3d::UnitY();
  hinge.range = Eigen::Vector2d(0.0, 110.0 * kDeg);
  hinge.at = 90.0 * kDeg;
  lid.joint = hinge;
  return tableWith({box, lid});
}

// A jar (9 cm across, 13 cm high) with a 7 cm lid on a right-hand thread (4 mm per
// turn, 1.5 turns long), the lid turned `angle` onto it.
constexpr double kJarTop = kTableZ + 0.13;
World jarWithLid(double angle) {
  WorldObject jar = object("jar", Shape::kCylinder, {0.09, 0.09, 0.13}, 0.64, -0.12);
  ObjectJoint thread;
  thread.type = ObjectJoint::Type::kScrew;
  thread.parent = "jar";
  thread.anchor = Eigen::Vector3d(0, 0, 0.065 + 0.01);  // the lid's centre when seated
  thread.axis = Eigen::Vector3d::UnitZ();
  thread.range = Eigen::Vector2d(0.0, 3.0 * M_PI);
  thread.pitch = 0.004;
  const double out = thread.pitch * (thread.range[1] - angle) / (2.0 * M_PI);
  WorldObject lid = object("lid", Shape::kCylinder, {0.07, 0.07, 0.02}, 0.64, -0.12, 0.13 + out);
  lid.joint = thread;
  return tableWith({jar, lid});
}

const JointState& jointOf(const World& w, const std::string& name) {
  static const JointState none;
  const WorldObject* o = w.find(name);
  if (!o || !o->joint_state) {
    ADD_FAILURE() << name << " has no joint state";
    return none;
  }
  return *o->joint_state;
}

TEST_F(MujocoWorldTest, AnOpenHingedLidStaysOpenAndIsReportedAtItsAngle) {
  make(lunchbox());
  mw->step(1.0);
  const World w = mw->world();
  EXPECT_NEAR(jointOf(w, "lunchbox lid").position, 90.0 * kDeg, 2.0 * kDeg);
  // The lid stands up: its z axis horizontal.
  EXPECT_NEAR(w.find("lunchbox lid")->body.pose.linear()(2, 2), 0.0, 0.05);
}

TEST_F(MujocoWorldTest, AHingedLidPushedByTheGripperSwingsClosed) {
  make(lunchbox());
  ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kClosed), IsOk());
  // Behind the open lid's top, then forward and down over the box (task 12's demo).
  moveTool(down(0.725, -0.1, 0.93));
  moveTool(down(0.715, -0.1, 0.88));
  moveTool(down(0.62, -0.1, 0.87), 150);
  moveTool(down(0.54, -0.1, 0.80), 150);
  moveTool(down(0.58, -0.1, 0.78));
  moveTool(down(0.58, -0.1, 0.90));
  mw->step(1.0);
  const World w = mw->world();
  EXPECT_LT(jointOf(w, "lunchbox lid").position, 3.0 * kDeg);
  // Closed: lying on the box, as the task's criterion asks (1 cm, 5 deg).
  SuccessCriterion closed;
  closed.kind = SuccessCriterion::Kind::kPose;
  closed.object = "lunchbox lid";
  closed.objects = {"lunchbox lid"};
  closed.other = "lunchbox";
  closed.target = makePose(0, 0, 0.0375);
  EXPECT_THAT(judgeSuccess(w, closed), IsOk());
}

TEST_F(MujocoWorldTest, ALidOnItsThreadLeftAloneStays) {
  make(jarWithLid(M_PI));
  const World before = mw->world();
  EXPECT_TRUE(jointOf(before, "lid").engaged);
  EXPECT_NEAR(jointOf(before, "lid").position, M_PI, 0.05);
  mw->step(2.0);
  const World after = mw->world();
  EXPECT_TRUE(jointOf(after, "lid").engaged);
  EXPECT_NEAR(jointOf(after, "lid").position, jointOf(before, "lid").position, 1.0 * kDeg);
  EXPECT_NEAR(after.find("lid")->body.pose.translation().z(), before.find("lid")->body.pose.translation().z(), 2e-4);
}

class MujocoThreadTest : public MujocoWorldTest {
 protected:
  void graspLid(double x, double y, double z_tool) {
    moveTool(down(x, y, z_tool + 0.1));
    moveTool(down(x, y, z_tool));
    ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kClosed), IsOk());
    ASSERT_EQ(mw->held(Arm::kRight), "lid");
  }
  // Turns the hand about the vertical by `turn` (> 0: counter-clockwise seen from above)
  // in 30 deg keyframes, its height changing by `rise` on the way.
  void turnHand(double x, double y, double z_tool, double turn, double rise, double from_yaw = 0.0) {
    const int n = static_cast<int>(std::ceil(std::abs(turn) / (30.0 * kDeg)));
    for (int k = 1; k <= n; ++k)
      moveTool(makePose(x, y, z_tool + rise * k / n, 0, M_PI / 2, from_yaw + turn * k / n), 50);
  }
};

TEST_F(MujocoThreadTest, AGrippedLidTurnedByTheHandTurnsOnTheThreadAndAdvances) {
  make(jarWithLid(M_PI));
  const double z_tool = kJarTop + 0.004 * 1.0 + 0.02;  // 1 turn out; fingertips 1 mm above its bottom
  graspLid(0.64, -0.12, z_tool);
  const World start = mw->world();
  // Clockwise seen from above (tightening a right-hand thread) by 120 deg: 1.33 mm in.
  turnHand(0.64, -0.12, z_tool, -120.0 * kDeg, -0.004 / 3.0);
  const World tight = mw->world();
  const double turned = jointOf(tight, "lid").position - jointOf(start, "lid").position;
  EXPECT_NEAR(turned, 120.0 * kDeg, 10.0 * kDeg);
  EXPECT_NEAR(jointOf(tight, "lid").turned - jointOf(start, "lid").turned, turned, 1e-6);
  // It advanced along the axis by the pitch: 4 mm per turn.
  const double dz = tight.find("lid")->body.pose.translation().z() - start.find("lid")->body.pose.translation().z();
  EXPECT_NEAR(dz, -0.004 * turned / (2.0 * M_PI), 2e-4);
  // The jar did not turn.
  EXPECT_LT(std::abs(std::atan2(tight.find("jar")->body.pose.linear()(1, 0), tight.find("jar")->body.pose.linear()(0, 0)) -
                     std::atan2(start.find("jar")->body.pose.linear()(1, 0), start.find("jar")->body.pose.linear()(0, 0))),
            3.0 * kDeg);
  // Back the other way: it loosens.
  turnHand(0.64, -0.12, z_tool - 0.004 / 3.0, 120.0 * kDeg, 0.004 / 3.0, -120.0 * kDeg);
  EXPECT_NEAR(jointOf(mw->world(), "lid").position, jointOf(start, "lid").position, 10.0 * kDeg);
}

TEST_F(MujocoThreadTest, UnscrewedPastTheThreadTheLidLiftsOff) {
  // A quarter turn from the thread's start.
  make(jarWithLid(0.5 * M_PI));
  const double z_tool = kJarTop + 0.004 * 1.25 + 0.02;
  graspLid(0.64, -0.12, z_tool);
  // Unscrew 120 deg (counter-clockwise seen from above): past the start.
  turnHand(0.64, -0.12, z_tool, 120.0 * kDeg, 0.002);
  EXPECT_FALSE(jointOf(mw->world(), "lid").engaged);
  moveTool(makePose(0.64, -0.12, z_tool + 0.06, 0, M_PI / 2, 120.0 * kDeg));
  const World w = mw->world();
  EXPECT_EQ(mw->held(Arm::kRight), "lid");
  EXPECT_GT(w.find("lid")->body.pose.translation().z(), kJarTop + 0.05);
  // The jar stayed on the table.
  EXPECT_NEAR(w.find("jar")->body.pose.translation().z(), kTableZ + 0.065, 2e-3);
}

TEST_F(MujocoThreadTest, ALidStillOnTheThreadDoesNotLiftOff) {
  // The counter-check: turned only 60 deg back from a full turn on, the lift pulls on
  // the thread: the lid stays on it (the grasp slips or the jar comes along).
  make(jarWithLid(2.0 * M_PI));
  const double z_tool = kJarTop + 0.004 * 0.5 + 0.02;
  graspLid(0.64, -0.12, z_tool);
  turnHand(0.64, -0.12, z_tool, 60.0 * kDeg, 0.0007);
  moveTool(makePose(0.64, -0.12, z_tool + 0.06, 0, M_PI / 2, 60.0 * kDeg));
  const World w = mw->world();
  EXPECT_TRUE(jointOf(w, "lid").engaged);
  const Pose lid_on_jar = w.find("jar")->body.pose.inverse() * w.find("lid")->body.pose;
  EXPECT_LT(lid_on_jar.translation().z(), 0.065 + 0.01 + 0.004 * 1.5 + 1e-3);
}

// The thread holds: a lid lifted and carried off while still on its thread takes the jar
// along (0.33 kg, well within a 30 N grip's friction), the lid staying where the thread
// has it on the jar, engaged all the way. (Task 10's "lid carried 30 cm off by a soft
// weld" was this: the jar came along, hanging from its lid, and fell over at the
// put-down. Measured here: 0.75 mm off with the nut-lid weld's default impedance; a
// harder weld, solimp 0.99 or 0.9999, held it within 0.12 / 0.005 mm but then the jar
// turned with the lid instead of the lid on its thread, UnscrewedPastTheThreadTheLidLiftsOff.)
TEST_F(MujocoThreadTest, ALidStillOnItsThreadCarriedAwayTakesTheJarAlong) {
  make(jarWithLid(2.0 * M_PI));
  const double z_tool = kJarTop + 0.004 * 0.5 + 0.02;
  graspLid(0.64, -0.12, z_tool);
  const World start = mw->world();
  const Pose on_jar_before = start.find("jar")->body.pose.inverse() * start.find("lid")->body.pose;
  double worst = 0.0;
  auto check = [&] {
    const World w = mw->world();
    const Pose on_jar = w.find("jar")->body.pose.inverse() * w.find("lid")->body.pose;
    worst = std::max(worst, (on_jar.translation() - on_jar_before.translation()).norm());
    EXPECT_TRUE(jointOf(w, "lid").engaged);
  };
  // Up 10 cm, across 17 cm, down again, each in 1 s.
  moveTool(down(0.64, -0.12, z_tool + 0.10));
  check();
  moveTool(down(0.64, 0.05, z_tool + 0.10));
  check();
  moveTool(down(0.64, 0.05, z_tool + 0.005));
  check();
  const World end = mw->world();
  EXPECT_EQ(mw->held(Arm::kRight), "lid");
  // The jar came along, upright.
  EXPECT_NEAR(end.find("jar")->body.pose.translation().y(), 0.05, 0.01);
  EXPECT_LT(tilt(end.find("jar")->body.pose), 3.0 * kDeg);
  // The lid stayed on its thread: within 1 mm of where it was on the jar.
  EXPECT_LT(worst, 1e-3);
  RecordProperty("lid_off_its_thread_mm", std::to_string(1e3 * worst));
}

TEST_F(MujocoThreadTest, AFreeLidBroughtDownOntoTheThreadCatchesIt) {
  World w = jarWithLid(0.0);
  // The lid starts on the table beside the jar (to the right: the right arm comes from
  // there and does not sweep over the jar; the arm's links pass through objects, its
  // hand does not).
  w.find("lid")->body.pose = makePose(0.62, -0.34, kTableZ + 0.01);
  make(w);
  EXPECT_FALSE(jointOf(mw->world(), "lid").engaged);
  graspLid(0.62, -0.34, kTableZ + 0.02);
  moveTool(down(0.62, -0.34, kTableZ + 0.25));
  moveTool(down(0.64, -0.12, kTableZ + 0.25));
  // Down until the lid is at the thread's start and a little past it (the lid hangs a
  // mm or two low in the grasp).
  const double start_tool = kJarTop + 0.004 * 1.5 + 0.02;
  moveTool(down(0.64, -0.12, start_tool - 0.003));
  EXPECT_TRUE(jointOf(mw->world(), "lid").engaged);
  turnHand(0.64, -0.12, start_tool - 0.003, -90.0 * kDeg, -0.001);
  EXPECT_NEAR(jointOf(mw->world(), "lid").turned, 90.0 * kDeg, 10.0 * kDeg);
}

// The capture is a lead-in, not a funnel: the lid given on its thread but 2.5 mm off the
// thread's axis is not caught with the benchmark's 1.2 mm (a 28 mm SPI 400 finish's thread
// depth, apps/benchmark_tasks.h), and is with the 4 mm default.
TEST_F(MujocoWorldTest, ALidOffTheThreadsAxisIsCaughtOnlyWithinTheCapture) {
  for (const double capture : {0.0012, 0.004}) {
    SCOPED_TRACE("thread capture " + std::to_string(capture) + " m");
    World w = jarWithLid(M_PI);
    w.find("lid")->body.pose.translation().x() += 0.0025;
    MujocoWorldOptions o;
    o.thread_capture = capture;
    mw.reset();  // the old world's destructor would clear the new one's robot listeners
    make(w, o);
    EXPECT_EQ(jointOf(mw->world(), "lid").engaged, capture > 0.0025);
  }
}

TEST(MujocoWorldOptionsTest, AreChecked) {
  using pbd::test::expectOptionChecked;
  expectOptionChecked(MujocoWorldOptions{}, [](MujocoWorldOptions& o) { o.grip_force = -1.0; }, "grip_force");
  expectOptionChecked(MujocoWorldOptions{}, [](MujocoWorldOptions& o) { o.density = 0.0; }, "density");
  expectOptionChecked(MujocoWorldOptions{}, [](MujocoWorldOptions& o) { o.weld_time_constant = 0.001; },
                      "weld_time_constant");
}

// Whole-arm contact: the right arm held level (shoulder lift 0, elbow and wrist nearly
// straight) pans 1 rad through a cup standing where the forearm's capsule passes at
// mid-sweep (pan -0.3), on a table just below the arm. The hand passes 9 cm further out
// than the cup's far side, so only the forearm can touch it. With arm contact the cup
// is knocked over or carried off and the push names the forearm; without, the forearm
// passes through and the cup stays.
class MujocoArmSweep : public MujocoWorldTest, public ::testing::WithParamInterface<bool> {
 protected:
  static Eigen::VectorXd level(double pan) {
    return (Eigen::VectorXd(7) << pan, 0.0, 0.0, -0.15, 0.0, -0.1, 0.0).finished();
  }
  // The centre of the r_forearm_link capsule at joints q, in base_link.
  Eigen::Vector3d forearmAt(const Eigen::VectorXd& q) const {
    const planning::ChainModel& chain = robot->armChain(Arm::kRight);
    planning::ChainData data(chain);
    planning::forwardKinematics(chain, data, q);
    for (const auto& s : chain.attachedShapes())
      if (s.link == "r_forearm_link") return robot->torsoPose() * data.frames[static_cast<std::size_t>(s.frame)] * s.offset.translation();
    ADD_FAILURE() << "no r_forearm_link shape";
    return Eigen::Vector3d::Zero();
  }
};

TEST_P(MujocoArmSweep, AForearmSweepingThroughACupKnocksItOnlyWithArmContact) {
  const bool arm_contact = GetParam();
  const Eigen::VectorXd from = level(-0.8), to = level(0.2);
  ASSERT_THAT(robot->moveArmByHand(Arm::kRight, from), IsOk());
  const Eigen::Vector3d at = forearmAt(level(-0.3));
  // A 14 cm cup centred at the forearm's height; the table top 9 cm below the forearm's
  // axis (its capsule's radius is 6.2 cm, the upper arm's 8.5 cm).
  const double top = at.z() - 0.09;
  World w;
  w.name = "sweep";
  w.table.pose = makePose(at.x(), at.y(), top);
  w.table.size = Eigen::Vector2d(0.3, 0.3);
  WorldObject cup;
  cup.body.id = "cup";
  cup.body.kind = "cup";
  cup.body.shape = Shape::kCup;
  cup.body.size = Eigen::Vector3d(0.08, 0.08, 0.14);
  cup.body.pose = makePose(at.x(), at.y(), top + 0.07);
  w.objects = {cup};
  MujocoWorldOptions o;
  o.arm_contact = arm_contact;
  make(w, o);
  const Pose before = poseOf("cup");
  for (int i = 1; i <= 200; ++i) ASSERT_THAT(robot->moveArmByHand(Arm::kRight, from + (to - from) * (i / 200.0)), IsOk());
  mw->step(1.0);
  const Pose after = poseOf("cup");
  const double moved = (after.translation() - before.translation()).norm();
  bool forearm_pushed = false, hand_pushed = false;
  for (const WorldEvent& e : mw->events()) {
    if (e.kind != WorldEvent::Kind::kPushed || e.object != "cup") continue;
    forearm_pushed |= e.detail == "r_forearm_link";
    hand_pushed |= e.detail.empty();
  }
  EXPECT_FALSE(hand_pushed);
  if (arm_contact) {
    EXPECT_TRUE(moved > 0.03 || tilt(after) > 30.0 * kDeg) << "moved " << moved << " m, tilt " << tilt(after) / kDeg;
    EXPECT_TRUE(forearm_pushed);
  } else {
    EXPECT_LT(moved, 0.002);
    EXPECT_LT(tilt(after), 1.0 * kDeg);
    EXPECT_FALSE(forearm_pushed);
  }
}

// MuJoCo makes no contact between the kinematic arm links and the fixed table, so the
// same sweep with the table top at the forearm's axis (the capsule 6.2 cm into it) is
// reported by the geometric check, naming the forearm; with the top 15 cm below the axis
// (every arm capsule clear of it) nothing is reported, and without arm contact there are
// no arm links to check.
TEST_P(MujocoArmSweep, AForearmGoingIntoTheTableIsReportedOnlyWithArmContact) {
  const bool arm_contact = GetParam();
  const Eigen::VectorXd from = level(-0.8), to = level(0.2);
  ASSERT_THAT(robot->moveArmByHand(Arm::kRight, from), IsOk());
  const Eigen::Vector3d at = forearmAt(level(-0.3));
  for (const double below : {0.0, 0.15}) {
    SCOPED_TRACE("table top " + std::to_string(below) + " m below the forearm's axis");
    World w;
    w.name = "sweep into the table";
    w.table.pose = makePose(at.x(), at.y(), at.z() - below);
    w.table.size = Eigen::Vector2d(0.3, 0.3);
    MujocoWorldOptions o;
    o.arm_contact = arm_contact;
    ASSERT_THAT(robot->moveArmByHand(Arm::kRight, from), IsOk());
    mw.reset();  // the old world's destructor would clear the new one's robot listeners
    make(w, o);
    for (int i = 1; i <= 100; ++i) ASSERT_THAT(robot->moveArmByHand(Arm::kRight, from + (to - from) * (i / 100.0)), IsOk());
    std::vector<std::string> links;
    for (const WorldEvent& e : mw->events())
      if (e.kind == WorldEvent::Kind::kArmInTable) {
        EXPECT_EQ(e.object, "table");
        EXPECT_EQ(e.arm, Arm::kRight);
        links.push_back(e.detail);
      }
    if (arm_contact && below == 0.0) {
      EXPECT_NE(std::find(links.begin(), links.end(), "r_forearm_link"), links.end());
    } else {
      EXPECT_TRUE(links.empty()) << links.front();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ArmContact, MujocoArmSweep, ::testing::Bool());

// The timestep: the same grasp, lift and release at 1, 2 and 4 ms (the default is 2 ms).
// Measured: at 8 ms the released box lands on its side (tilt 90 deg), so 2 ms leaves a
// factor of two.
class MujocoTimestep : public MujocoWorldTest, public ::testing::WithParamInterface<double> {};

TEST_P(MujocoTimestep, GraspLiftAndReleaseAreStable) {
  MujocoWorldOptions o;
  o.timestep = GetParam();
  o.weld_time_constant = std::max(0.01, 2.0 * GetParam());
  make(tableWith({object("box", Shape::kBox, {0.10, 0.045, 0.08}, 0.62, -0.2)}), o);
  graspFromAbove(0.62, -0.2, 0.755);
  moveTool(down(0.62, 0.0, 0.90));
  EXPECT_EQ(mw->held(Arm::kRight), "box");
  EXPECT_NEAR(poseOf("box").translation().z(), 0.885, 0.01);
  ASSERT_THAT(robot->setGripper(Arm::kRight, GripperState::kOpen), IsOk());
  const Pose p = poseOf("box");
  EXPECT_NEAR(p.translation().z(), kTableZ + 0.04, 0.003);
  EXPECT_LT(tilt(p), 2.0 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(Steps, MujocoTimestep, ::testing::Values(0.001, 0.002, 0.004));

}  // namespace
}  // namespace pbd::sim
