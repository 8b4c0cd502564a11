#include "pbd/core/mirror.h"

#include <random>

#include "util/test_util.h"

namespace pbd {
namespace {

TEST(Mirror, AMirroredPoseIsAProperRigidTransformThroughTheXzPlane) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 100; ++i) {
    const Pose p = makePose(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
    const Pose m = mirrorPose(p);
    std::string why;
    EXPECT_TRUE(isRigidTransform(m, 1e-9, &why)) << why;
    EXPECT_NEAR(m.linear().determinant(), 1.0, 1e-12);
    EXPECT_NEAR(m.translation().x(), p.translation().x(), 1e-15);
    EXPECT_NEAR(m.translation().y(), -p.translation().y(), 1e-15);
    // The gripper's approach (x) and palm-normal (z) axes are the reflected ones: the
    // gripper points at the mirrored place; its y axis (finger closing) is turned back.
    const Eigen::Vector3d Sx = Eigen::Vector3d(1, -1, 1).cwiseProduct(p.linear().col(0));
    const Eigen::Vector3d Sz = Eigen::Vector3d(1, -1, 1).cwiseProduct(p.linear().col(2));
    EXPECT_LE((m.linear().col(0) - Sx).norm(), 1e-12);
    EXPECT_LE((m.linear().col(2) - Sz).norm(), 1e-12);
    EXPECT_LE(poseDistance(mirrorPose(m), p).rotation, 1e-12) << "mirroring twice is the identity";
  }
  // A right-arm grasp from the robot's right (gripper turned 90 deg left) becomes a
  // left-arm grasp from its left (turned 90 deg right).
  const Pose right = makePose(0.5, -0.3, 0.8, 0, 0, M_PI / 2);
  EXPECT_LE(poseDistance(mirrorPose(right), makePose(0.5, 0.3, 0.8, 0, 0, -M_PI / 2)).rotation, 1e-12);
}

Action oneArmPick() {
  Action a;
  a.name = "pick";
  a.landmarks = {makeObjectLandmark("box", makePose(0.6, -0.35, 0.78, 0, 0, 0.4), {0.1, 0.2, 0.06},
                                    {Eigen::Vector3f(0.01f, 0.02f, 0.03f)})};
  Step s;
  s.arm(Arm::kRight).frame = "box";
  s.arm(Arm::kRight).pose = makePose(0, 0.01, 0.15, 0.1, M_PI / 2, 0.2);
  s.arm(Arm::kRight).joints = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
  s.arm(Arm::kRight).free.set(PoseDimension::kYaw);
  s.arm(Arm::kLeft).pose = makePose(0.1, 0.7, 1.0);
  a.steps = {s};
  return a;
}

TEST(Mirror, AnActionMirroredSwapsTheArmsAndMirrorsTheAbsoluteDemonstration) {
  const Action a = oneArmPick();
  MirrorOptions options;
  options.joint_signs = {-1, 1, -1, 1, -1, 1, -1};
  const Action m = mirrorAction(a, options);
  ASSERT_TRUE(validateAction(m).ok()) << validateAction(m).message();
  const ArmState& left = m.steps[0].arm(Arm::kLeft);
  EXPECT_EQ(left.frame, "box");
  EXPECT_EQ(left.free, a.steps[0].arm(Arm::kRight).free);
  EXPECT_EQ(left.joints, (std::vector<double>{-0.1, 0.2, -0.3, 0.4, -0.5, 0.6, -0.7}));
  EXPECT_EQ(m.steps[0].arm(Arm::kRight).frame, "base");
  // The absolute pose of the mirrored step is the mirror of the demonstrated one.
  const Pose demo = *absolutePose(a, a.steps[0].arm(Arm::kRight));
  const Pose now = *absolutePose(m, left);
  EXPECT_LE(poseDistance(now, mirrorPose(demo)).translation, 1e-12);
  EXPECT_LE(poseDistance(now, mirrorPose(demo)).rotation, 1e-12);
  EXPECT_FLOAT_EQ(m.landmarks[0].points[0].y(), -0.02f);
  const Action back = mirrorAction(m, options);
  EXPECT_EQ(back.steps[0].arm(Arm::kRight).joints, a.steps[0].arm(Arm::kRight).joints);
  EXPECT_LE(poseDistance(back.steps[0].arm(Arm::kRight).pose, a.steps[0].arm(Arm::kRight).pose).rotation, 1e-12);
  // Without joint signs the mirrored joints are dropped, not copied.
  EXPECT_TRUE(mirrorAction(a).steps[0].arm(Arm::kLeft).joints.empty());
}


// Task 11's shape: the right arm starts at a pose of its own (base), grasps a lid at its
// landmark, then carries it to a place on the table, lets go and lifts off (base). Run by
// the left arm, the start is mirrored (the left arm's own side) and the grasp is mirrored
// on the lid, but the lid still goes where it was shown, not to the mirror of that place.
TEST(Mirror, TheOtherArmPutsAGraspedObjectWhereItWasShownNotAtTheMirrorOfThatPlace) {
  Action a;
  a.name = "remove lid";
  a.landmarks = {makeObjectLandmark("lid", makePose(0.6, 0.12, 0.77, 0, 0, 0.3), {0.23, 0.23, 0.02}, {})};
  auto state = [](const std::string& frame, const Pose& pose, GripperState g) {
    ArmState s;
    s.frame = frame;
    s.pose = pose;
    s.gripper = g;
    s.joints = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
    return s;
  };
  const Pose down(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  const std::vector<ArmState> right = {
      state("base", makePose(0.4, -0.5, 0.9), GripperState::kOpen),                      // its start
      state("lid", makePose(0.0, 0.01, 0.08) * down, GripperState::kOpen),               // above the knob
      state("lid", makePose(0.0, 0.01, 0.03) * down, GripperState::kClosed),             // the grasp
      state("base", makePose(0.6, -0.26, 0.82) * down, GripperState::kClosed),           // carried
      state("base", makePose(0.6, -0.26, 0.74) * down, GripperState::kOpen),             // put down
      state("base", makePose(0.6, -0.26, 0.82) * down, GripperState::kOpen)};            // lifted off
  for (const ArmState& r : right) {
    Step s;
    s.arm(Arm::kRight) = r;
    s.arm(Arm::kLeft) = state("base", makePose(0.1, 0.7, 1.0), GripperState::kOpen);
    a.steps.push_back(s);
  }
  MirrorOptions options;
  options.joint_signs = {-1, 1, -1, 1, -1, 1, -1};
  const Action m = mirrorAction(a, options);
  ASSERT_TRUE(validateAction(m).ok()) << validateAction(m).message();
  for (std::size_t k = 0; k < right.size(); ++k) {
    const ArmState& left = m.steps[k].arm(Arm::kLeft);
    const Pose shown = *absolutePose(a, right[k]);
    const Pose now = *absolutePose(m, left);
    const Pose expected = k >= 3 ? shown : mirrorPose(shown);
    EXPECT_LE(poseDistance(now, expected).translation, 1e-12) << "step " << k + 1;
    EXPECT_LE(poseDistance(now, expected).rotation, 1e-12) << "step " << k + 1;
    EXPECT_EQ(left.gripper, right[k].gripper) << "step " << k + 1;
    EXPECT_EQ(left.joints.empty(), k >= 3) << "step " << k + 1;
    // The idle left arm's parked pose is no place: it is mirrored to the right's side.
    EXPECT_LE((m.steps[k].arm(Arm::kRight).pose.translation() - Eigen::Vector3d(0.1, -0.7, 1.0)).norm(), 1e-12);
  }
  const Action back = mirrorAction(m, options);
  for (std::size_t k = 0; k < right.size(); ++k)
    EXPECT_LE(poseDistance(back.steps[k].arm(Arm::kRight).pose, right[k].pose).translation, 1e-12) << "step " << k + 1;
}


// Two hands on one tray, both grasped at its landmark, lifted in the base frame: the lift is
// mirrored (each hand keeps its mirrored grip's side of the tray), not kept as a place. With
// the hands on two objects (a jar held, its lid carried off) the lid's place is kept.
TEST(Mirror, ALiftWithBothHandsOnOneObjectStaysMirrored) {
  Action a;
  a.landmarks = {makeObjectLandmark("tray", makePose(0.6, 0.0, 0.75), {0.4, 0.3, 0.03}, {})};
  const Pose down(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  Step grasp;
  grasp.arm(Arm::kRight).frame = "tray";
  grasp.arm(Arm::kRight).pose = makePose(0.0, -0.18, 0.03) * down;
  grasp.arm(Arm::kRight).gripper = GripperState::kClosed;
  grasp.arm(Arm::kLeft) = grasp.arm(Arm::kRight);
  grasp.arm(Arm::kLeft).pose = makePose(0.0, 0.18, 0.03) * down;
  Step lift;
  lift.arm(Arm::kRight).pose = makePose(0.6, -0.18, 0.95) * down;
  lift.arm(Arm::kRight).gripper = GripperState::kClosed;
  lift.arm(Arm::kLeft) = lift.arm(Arm::kRight);
  lift.arm(Arm::kLeft).pose = makePose(0.6, 0.18, 0.95) * down;
  a.steps = {grasp, lift};
  const Action m = mirrorAction(a);
  for (Arm arm : {Arm::kRight, Arm::kLeft}) {
    const Pose shown = *absolutePose(a, a.steps[1].arm(otherArm(arm)));
    EXPECT_LE(poseDistance(*absolutePose(m, m.steps[1].arm(arm)), mirrorPose(shown)).translation, 1e-12);
  }
  // The left hand (the right one's role, mirrored) lifts at y = +0.18, above its own grip.
  EXPECT_NEAR(m.steps[1].arm(Arm::kLeft).pose.translation().y(), 0.18, 1e-12);
  // One hand holding a jar, the other carrying the jar's lid to a place: that place is kept.
  Action jar = a;
  jar.landmarks.push_back(makeObjectLandmark("lid", makePose(0.6, 0.0, 0.85), {0.08, 0.08, 0.02}, {}));
  jar.steps[0].arm(Arm::kRight).frame = "lid";
  const Action mj = mirrorAction(jar);
  EXPECT_LE(poseDistance(*absolutePose(mj, mj.steps[1].arm(Arm::kLeft)), *absolutePose(jar, jar.steps[1].arm(Arm::kRight)))
                .translation, 1e-12);
}

}  // namespace
}  // namespace pbd
