// The MuJoCo contact world: objects fall and rest, grasps hold by friction (and slip
// when they should), releases land, the open hand pushes, the world can be reset and
// rearranged, errors are named.
#include "pbd/sim/mujoco_world.h"

#include <cmath>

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

TEST(MujocoWorldOptionsTest, AreChecked) {
  using pbd::test::expectOptionChecked;
  expectOptionChecked(MujocoWorldOptions{}, [](MujocoWorldOptions& o) { o.grip_force = -1.0; }, "grip_force");
  expectOptionChecked(MujocoWorldOptions{}, [](MujocoWorldOptions& o) { o.density = 0.0; }, "density");
  expectOptionChecked(MujocoWorldOptions{}, [](MujocoWorldOptions& o) { o.weld_time_constant = 0.001; },
                      "weld_time_constant");
}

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
