// Contact intent from the demonstration (core/contact_intent.h).
#include "pbd/core/contact_intent.h"

#include "pbd/core/landmark_extent.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using Names = std::vector<std::string>;

// The right gripper pointing down (wrist x along -z), its tool point at p (base frame).
ArmState down(const Eigen::Vector3d& p, GripperState g = GripperState::kOpen) {
  ArmState s;
  s.pose = makePose(p.x(), p.y(), p.z() + 0.18, 0, M_PI / 2, 0);
  s.gripper = g;
  return s;
}

Action withSteps(const std::vector<ArmState>& right) {
  Action a;
  a.name = "a";
  // A 9 x 14 x 4.5 cm sponge on a table whose top is at 0.7225 m.
  a.landmarks = {makeObjectLandmark("sponge", makePose(0.6, -0.3, 0.745), {0.09, 0.14, 0.045}),
                 makeObjectLandmark("cup", makePose(0.6, 0.3, 0.77), {0.08, 0.08, 0.1})};
  for (const auto& r : right) {
    Step s;
    s.arm(Arm::kRight) = r;
    a.steps.push_back(s);
  }
  return a;
}

// The box's vertical extent, which decides what stands on the table (contact intent) and
// what a grasped object stands on now (the executor), turns with the box: a 20 x 10 x 5 cm
// box tipped 90 degrees about x stands 10 cm tall; tipped 30 degrees about y it reaches
// 0.5 (0.2 sin 30 + 0.05 cos 30) = 7.165 cm above and below its centre.
TEST(ContactIntent, ABoxsVerticalExtentTurnsWithTheBox) {
  const Eigen::Vector3d size(0.2, 0.1, 0.05);
  const VerticalExtent upright = verticalExtent(makeObjectLandmark("b", makePose(0.5, 0.0, 0.8), size));
  EXPECT_NEAR(upright.bottom, 0.775, 1e-12);
  EXPECT_NEAR(upright.top, 0.825, 1e-12);
  const VerticalExtent on_side = verticalExtent(makeObjectLandmark("b", makePose(0.5, 0.0, 0.8, M_PI / 2, 0, 0), size));
  EXPECT_NEAR(on_side.bottom, 0.75, 1e-12);
  EXPECT_NEAR(on_side.top, 0.85, 1e-12);
  const double half = 0.5 * (0.2 * std::sin(M_PI / 6) + 0.05 * std::cos(M_PI / 6));
  const VerticalExtent tipped = verticalExtent(makeObjectLandmark("b", makePose(0.5, 0.0, 0.8, 0, M_PI / 6, 0), size));
  EXPECT_NEAR(tipped.bottom, 0.8 - half, 1e-12);
  EXPECT_NEAR(tipped.top, 0.8 + half, 1e-12);
  Landmark marker = makeMarkerLandmark("m", makePose(0.5, 0.0, 0.8), 3);
  EXPECT_DOUBLE_EQ(verticalExtent(marker).bottom, verticalExtent(marker).top);
}

TEST(ContactIntent, AGraspMayTouchItsObjectAndNothingElseDoes) {
  const GripperState closed = GripperState::kClosed;
  const Action a = withSteps({down({0.6, -0.3, 0.88}), down({0.6, -0.3, 0.75}, closed), down({0.6, -0.3, 0.9}, closed),
                              down({0.6, 0.0, 0.9}, closed), down({0.6, 0.0, 0.76}), down({0.6, 0.0, 0.9})});
  const StepContacts c = deriveIntendedContacts(a);
  ASSERT_EQ(c.size(), 6u);
  EXPECT_EQ(c[0][0], Names{});          // the approach keeps the margin
  // The grasp: the object under the fingers, and the table it stands on (the fingertips
  // of a grasp low on it reach the table top).
  EXPECT_EQ(c[1][0], (Names{"sponge", "table"}));
  EXPECT_EQ(c[2][0], Names{});          // carrying: the held object is the executor's to ignore
  // The release: the sponge put down (tool point 4 cm above the table, the sponge
  // 4.5 cm tall), where no object was recorded: the sponge and the table.
  EXPECT_EQ(c[4][0], (Names{"sponge", "table"}));
  EXPECT_EQ(c[1][1], Names{});          // the left arm does nothing
}

TEST(ContactIntent, TheStepBeforeAGraspAtTheObjectMayTouchIt) {
  // The hand saved around the sponge, then closed there (as a GUI demonstration does).
  const GripperState closed = GripperState::kClosed;
  const Action a = withSteps({down({0.6, -0.3, 0.75}), down({0.6, -0.3, 0.75}, closed)});
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[0][0], Names{"sponge"});  // at it, before closing
  EXPECT_EQ(c[1][0], (Names{"sponge", "table"}));
  // Closed 12 cm above the sponge: the step before keeps the margin.
  const Action high = withSteps({down({0.6, -0.3, 0.9}), down({0.6, -0.3, 0.9}, closed)});
  EXPECT_EQ(deriveIntendedContacts(high)[0][0], Names{});
}

TEST(ContactIntent, AHandHeldStillKeepsWhatTheStepBeforeMayTouch) {
  // Task 04's right hand: it closes on the sponge low on the table, then stays (3 mm
  // lower, as a person's hand drifts) while the other hand closes, then lifts.
  const GripperState closed = GripperState::kClosed;
  const Action a = withSteps({down({0.6, -0.3, 0.88}), down({0.6, -0.3, 0.75}, closed),
                              down({0.6, -0.3, 0.747}, closed), down({0.6, -0.3, 0.9}, closed)});
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[1][0], (Names{"sponge", "table"}));
  EXPECT_EQ(c[2][0], (Names{"sponge", "table"}));  // still: as the grasp
  EXPECT_EQ(c[3][0], Names{});                     // lifted 15 cm: the margin again
  // Moved 2 cm along the table instead of staying: not still, the margin.
  const Action moved = withSteps({down({0.6, -0.3, 0.88}), down({0.6, -0.3, 0.75}, closed),
                                  down({0.6, -0.28, 0.75}, closed)});
  EXPECT_EQ(deriveIntendedContacts(moved)[2][0], Names{});
}

TEST(ContactIntent, AFirstStepClosedAtAnObjectIsItsGrasp) {
  // The approach deleted (gui_browser_test deletes step 1): the action starts by closing
  // at the sponge, low on the table.
  const GripperState closed = GripperState::kClosed;
  const Action a = withSteps({down({0.6, -0.3, 0.75}, closed), down({0.6, -0.3, 0.9}, closed)});
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[0][0], (Names{"sponge", "table"}));
  EXPECT_EQ(c[1][0], Names{});
  // Closed at the first step far from every object: nothing.
  EXPECT_EQ(deriveIntendedContacts(withSteps({down({0.6, 0.0, 0.9}, closed)}))[0][0], Names{});
}

// Task 12 closes the hand before its first move, at the start pose, far from the
// lunchbox its step is stored relative to: that is no grasp of the lunchbox (it was taken
// for one, the hand then counted as holding it, and the lid push that follows was never
// found: refused at the push, fingers 15.8 mm into the lid's box).
TEST(ContactIntent, AFirstStepClosedAwayFromItsFrameObjectGraspsNothing) {
  const GripperState closed = GripperState::kClosed;
  Action a = withSteps({down({0.6, -0.3, 1.05}, closed), down({0.6, 0.15, 0.77}, closed),
                        down({0.6, 0.27, 0.77}, closed)});
  const Landmark& sponge = a.landmarks[0];
  ArmState& first = a.steps[0].arm(Arm::kRight);
  first.pose = sponge.pose.inverse(Eigen::Isometry) * first.pose;  // stored relative to the sponge, 30 cm above it
  first.frame = sponge.name;
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[0][0], Names{});
  EXPECT_EQ(c[1][0], (Names{"cup", "table"}));  // where the push of the cup starts
  EXPECT_EQ(c[2][0], (Names{"cup", "table"}));  // the closed hand pushes the cup
}

TEST(ContactIntent, AGraspOfAnObjectStandingOnAnotherMayNotTouchTheTable) {
  const GripperState closed = GripperState::kClosed;
  Action a = withSteps({down({0.6, -0.3, 0.86}), down({0.6, -0.3, 0.80}, closed), down({0.6, -0.3, 0.95}, closed)});
  // A 5 cm block on top of the sponge (its bottom at the sponge's top, 0.7675 m).
  a.landmarks.push_back(makeObjectLandmark("block", makePose(0.6, -0.3, 0.7925), {0.05, 0.05, 0.05}));
  a.steps[1].arm(Arm::kRight).frame = "block";
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[1][0], Names{"block"});
  EXPECT_EQ(c[0][0], Names{});
}

TEST(ContactIntent, APushMayTouchItsObjectAndTheTableUntilTheHandLeaves) {
  // Behind the sponge, down to its mid-height, three pushes of 10 cm, then up and away.
  const Action a = withSteps({down({0.6, -0.42, 0.85}), down({0.6, -0.42, 0.745}), down({0.6, -0.32, 0.745}),
                              down({0.6, -0.22, 0.745}), down({0.6, -0.12, 0.745}), down({0.6, -0.12, 0.9})});
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[0][0], Names{});
  EXPECT_EQ(c[1][0], (Names{"sponge", "table"}));  // where the push starts: against the sponge, at the table
  EXPECT_EQ(c[2][0], (Names{"sponge", "table"}));  // the hand's line meets the sponge's box
  EXPECT_EQ(c[3][0], (Names{"sponge", "table"}));  // the push goes on at its height
  EXPECT_EQ(c[4][0], (Names{"sponge", "table"}));
  EXPECT_EQ(c[5][0], Names{});  // up and away: the push ended
  // The same moves 20 cm above the sponge touch nothing.
  const Action above = withSteps({down({0.6, -0.42, 0.95}), down({0.6, -0.32, 0.95}), down({0.6, -0.22, 0.95})});
  for (const auto& step : deriveIntendedContacts(above)) EXPECT_EQ(step[0], Names{});
}

TEST(ContactIntent, ALowSweepThroughAnObjectIsNotAPush) {
  // Across the cup at its mid-height, on past it by 11 cm: a sweep, not a push.
  const Action sweep = withSteps({down({0.6, 0.15, 0.77}), down({0.6, 0.45, 0.77})});
  for (const auto& step : deriveIntendedContacts(sweep)) EXPECT_EQ(step[0], Names{});
  // The same line stopping at the cup's near face is a push of it.
  const Action push = withSteps({down({0.6, 0.15, 0.77}), down({0.6, 0.255, 0.77})});
  EXPECT_EQ(deriveIntendedContacts(push)[1][0], (Names{"cup", "table"}));
  // The same move with the hand pointing back against it (wrist x along -y, the wrist
  // and forearm leading into the cup): not a push.
  ArmState back_a = down({0.6, 0.15, 0.77}), back_b = down({0.6, 0.255, 0.77});
  back_a.pose = makePose(0.6, 0.15 + 0.18, 0.77, 0, 0, -M_PI / 2);
  back_b.pose = makePose(0.6, 0.255 + 0.18, 0.77, 0, 0, -M_PI / 2);
  EXPECT_EQ(deriveIntendedContacts(withSteps({back_a, back_b}))[1][0], Names{});
}

TEST(ContactIntent, AnEditedListWinsAndDescribesItself) {
  Action a = withSteps({down({0.6, -0.3, 0.88}), down({0.6, -0.3, 0.75}, GripperState::kClosed)});
  a.steps[0].arm(Arm::kRight).contacts = Names{"table"};
  a.steps[1].arm(Arm::kRight).contacts = Names{};
  const StepContacts c = deriveIntendedContacts(a);
  EXPECT_EQ(c[0][0], Names{"table"});
  EXPECT_EQ(c[1][0], Names{});
  // An edited push start keeps its list: the push's own derivation does not add to it.
  Action push = withSteps({down({0.6, -0.42, 0.745}), down({0.6, -0.32, 0.745})});
  push.steps[0].arm(Arm::kRight).contacts = Names{};
  EXPECT_EQ(deriveIntendedContacts(push)[0][0], Names{});
  EXPECT_EQ(deriveIntendedContacts(push)[1][0], (Names{"sponge", "table"}));
  EXPECT_EQ(describeContacts({"sponge", "table"}), "sponge, table");
  EXPECT_EQ(describeContacts({}), "nothing");
  ContactIntentOptions o;
  o.contact_distance = -1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("contact_distance"));
  EXPECT_TRUE(ContactIntentOptions{}.IsValid());
  // validateAction refuses a contact that is neither a landmark nor the table.
  a.steps[0].arm(Arm::kRight).contacts = Names{"plate"};
  EXPECT_THAT(validateAction(a), IsErrorWith(::testing::HasSubstr("may touch 'plate'")));
}

}  // namespace
}  // namespace pbd
