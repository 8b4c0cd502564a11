#include "pbd/core/edits.h"

#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

// An action with two objects and three steps: step 1 relative to the sponge (right)
// and absolute (left); step 2 relative to the cup; step 3 absolute.
Action sampleAction() {
  Action a;
  a.name = "pick sponge";
  a.landmarks = {makeObjectLandmark("sponge", makePose(0.6, -0.2, 0.75, 0, 0, 0.3), {0.1, 0.07, 0.03}),
                 makeObjectLandmark("cup", makePose(0.6, 0.3, 0.8, 0, 0, -1.0), {0.08, 0.08, 0.1})};
  auto arm = [](const Pose& p, const char* frame, GripperState g) {
    ArmState s;
    s.pose = p;
    s.frame = frame;
    s.gripper = g;
    return s;
  };
  Step s1;
  s1.arm(Arm::kRight) = arm(makePose(0, 0, 0.1, 0, M_PI / 2, 0), "sponge", GripperState::kOpen);
  s1.arm(Arm::kLeft) = arm(makePose(0.3, 0.5, 0.9), "base", GripperState::kOpen);
  Step s2;
  s2.arm(Arm::kRight) = arm(makePose(0.02, 0, 0.05, 0.1, 0.2, 0.3), "cup", GripperState::kClosed);
  s2.arm(Arm::kLeft) = arm(makePose(0.3, 0.5, 0.9), "base", GripperState::kOpen);
  Step s3;
  s3.arm(Arm::kRight) = arm(makePose(0.5, 0, 1.0), "base", GripperState::kClosed);
  s3.arm(Arm::kLeft) = arm(makePose(0.62, 0.32, 0.85), "base", GripperState::kOpen);
  a.steps = {s1, s2, s3};
  return a;
}

std::vector<Pose> allAbsolute(const Action& a) {
  std::vector<Pose> out;
  for (const auto& s : a.steps)
    for (const auto& arm : s.arms) out.push_back(*absolutePose(a, arm));
  return out;
}

TEST(Edits, SampleIsValid) { EXPECT_THAT(validateAction(sampleAction()), IsOk()); }

TEST(Edits, ChangeReferenceFrameKeepsAbsolutePose) {
  Action a = sampleAction();
  const auto before = allAbsolute(a);
  for (const char* frame : {"cup", "base", "sponge", "sponge"}) {
    ASSERT_THAT(changeReferenceFrame(a, 0, Arm::kRight, frame), IsOk());
    EXPECT_EQ(a.steps[0].arm(Arm::kRight).frame, frame);
    const auto after = allAbsolute(a);
    for (std::size_t i = 0; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i], 1e-12, 1e-12);
  }
  EXPECT_THAT(validateAction(a), IsOk());
}

TEST(Edits, ChangeReferenceFramesMovesSeveralStepsOrNone) {
  Action a = sampleAction();
  const auto before = allAbsolute(a);
  EditRequest e;
  e.kind = EditRequest::Kind::kChangeReferenceFrames;
  e.steps = {0, 2};
  e.arm = Arm::kRight;
  e.frame = "cup";
  ASSERT_THAT(applyEdit(a, e), IsOk());
  EXPECT_EQ(a.steps[0].arm(Arm::kRight).frame, "cup");
  EXPECT_EQ(a.steps[2].arm(Arm::kRight).frame, "cup");
  const auto after = allAbsolute(a);
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i], 1e-12, 1e-12);
  EXPECT_EQ(describeEdit(e), "Changed the reference frame of steps 1 and 3, right arm, to cup.");
  const Action copy = a;
  e.steps = {1, 7};
  e.frame = "base";
  EXPECT_THAT(applyEdit(a, e), IsErrorWith(HasSubstr("step 8 does not exist")));
  e.steps = {};
  EXPECT_THAT(applyEdit(a, e), IsErrorWith(HasSubstr("no step given")));
  e.steps = {1};
  e.frame = "banana";
  EXPECT_THAT(applyEdit(a, e), IsErrorWith(HasSubstr("'banana' is not a landmark")));
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).frame, copy.steps[1].arm(Arm::kRight).frame);
}

TEST(Edits, ChangeReferenceFrameRefusesUnknownFrameAndStep) {
  Action a = sampleAction();
  const Action copy = a;
  EXPECT_THAT(changeReferenceFrame(a, 0, Arm::kLeft, "bowl"), IsErrorWith(HasSubstr("'bowl'")));
  EXPECT_THAT(changeReferenceFrame(a, 3, Arm::kLeft, "cup"), IsErrorWith(HasSubstr("step 4 does not exist")));
  EXPECT_EQ(allAbsolute(a).size(), allAbsolute(copy).size());
  EXPECT_EQ(a.steps[0].arm(Arm::kLeft).frame, "base");
}

TEST(Edits, SetRelativePoseMovesOnlyThatPose) {
  Action a = sampleAction();
  const auto before = allAbsolute(a);
  const Pose moved = makePose(0.01, 0.02, 0.2, 0, M_PI / 2, 0.1);
  ASSERT_THAT(setRelativePose(a, 0, Arm::kRight, moved), IsOk());
  EXPECT_POSE_NEAR(a.landmarks[0].pose * moved, *absolutePose(a, a.steps[0].arm(Arm::kRight)));
  const auto after = allAbsolute(a);
  for (std::size_t i = 1; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i]);
  Pose bad = moved;
  bad.linear() *= 1.5;
  EXPECT_THAT(setRelativePose(a, 0, Arm::kRight, bad), IsErrorWith(HasSubstr("step 1, right arm")));
  EXPECT_POSE_NEAR(moved, a.steps[0].arm(Arm::kRight).pose);
}

TEST(Edits, SetAbsolutePoseKeepsFrame) {
  Action a = sampleAction();
  const Pose current = makePose(0.55, 0.25, 0.9, 0.2, 0.1, 0.0);
  ASSERT_THAT(setAbsolutePose(a, 1, Arm::kRight, current, {0.1, -0.2, 0.3, -1.0, 0.0, -0.5, 0.0}), IsOk());
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).frame, "cup");
  EXPECT_POSE_NEAR(current, *absolutePose(a, a.steps[1].arm(Arm::kRight)), 1e-12, 1e-12);
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).joints.size(), 7u);
  EXPECT_THAT(setAbsolutePose(a, 1, Arm::kRight, current, {std::nan("")}), IsErrorWith(HasSubstr("NaN")));
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).joints.size(), 7u);
}

TEST(Edits, DeleteStepRemovesBothArms) {
  Action a = sampleAction();
  const auto before = allAbsolute(a);
  ASSERT_THAT(deleteStep(a, 1), IsOk());
  ASSERT_EQ(a.steps.size(), 2u);
  const auto after = allAbsolute(a);
  EXPECT_POSE_NEAR(before[0], after[0]);
  EXPECT_POSE_NEAR(before[1], after[1]);
  EXPECT_POSE_NEAR(before[4], after[2]);
  EXPECT_POSE_NEAR(before[5], after[3]);
  EXPECT_THAT(deleteStep(a, 2), IsErrorWith(HasSubstr("step 3 does not exist")));
}

TEST(Edits, RenameLandmarkRenamesItsFramesAndContactsAndRefusesEmptyOrTakenNames) {
  Action a = sampleAction();
  a.steps[1].arm(Arm::kRight).contacts = std::vector<std::string>{"cup", "table"};
  const auto before = allAbsolute(a);
  ASSERT_THAT(renameLandmark(a, "cup", "blue mug"), IsOk());
  EXPECT_EQ(a.landmarks[1].name, "blue mug");
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).frame, "blue mug");
  EXPECT_EQ(*a.steps[1].arm(Arm::kRight).contacts, (std::vector<std::string>{"blue mug", "table"}));
  const auto after = allAbsolute(a);
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i], 1e-12, 1e-12);
  EXPECT_THAT(validateAction(a), IsOk());
  const Action kept = a;
  EXPECT_THAT(renameLandmark(a, "blue mug", ""), IsErrorWith(HasSubstr("the new name is empty")));
  EXPECT_THAT(renameLandmark(a, "blue mug", " \t"), IsErrorWith(HasSubstr("the new name is empty")));
  EXPECT_THAT(renameLandmark(a, "blue mug", "sponge"), IsErrorWith(HasSubstr("the name sponge is taken")));
  EXPECT_THAT(renameLandmark(a, "blue mug", "base"), IsErrorWith(HasSubstr("is taken")));
  EXPECT_THAT(renameLandmark(a, "blue mug", "table"), IsErrorWith(HasSubstr("is taken")));
  EXPECT_THAT(renameLandmark(a, "blue mug", "blue mug"), IsErrorWith(HasSubstr("has that name already")));
  EXPECT_THAT(renameLandmark(a, "base", "robot"), IsErrorWith(HasSubstr("keeps its name")));
  EXPECT_THAT(renameLandmark(a, "bowl", "x"), IsErrorWith(HasSubstr("'bowl'")));
  EXPECT_EQ(a.landmarks[1].name, kept.landmarks[1].name);
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).frame, "blue mug");
}

TEST(Edits, DeleteLandmarkReExpressesDependantsWithoutMoving) {
  Action a = sampleAction();
  const auto before = allAbsolute(a);
  ASSERT_THAT(deleteLandmark(a, "cup"), IsOk());
  EXPECT_EQ(a.landmarks.size(), 1u);
  EXPECT_EQ(a.steps[1].arm(Arm::kRight).frame, "base");
  const auto after = allAbsolute(a);
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i], 1e-12, 1e-12);
  EXPECT_THAT(validateAction(a), IsOk());
}

TEST(Edits, DeleteLandmarkPutsDependantsInTheBaseNotTheNearestOtherAndSaysWhich) {
  // A plate 10 cm from the sponge's dependants: the nearest remaining landmark within
  // d_max. They were demonstrated on the sponge, not the plate: they go to the base.
  Action a = sampleAction();
  a.landmarks.push_back(makeObjectLandmark("plate", makePose(0.6, -0.1, 0.74), {0.25, 0.25, 0.02}));
  const std::vector<Landmark> others(a.landmarks.begin() + 1, a.landmarks.end());
  ASSERT_EQ(assignFrame(absolutePose(a, a.steps[0].arm(Arm::kRight))->translation(), others, {}), "plate");
  const auto before = allAbsolute(a);
  std::vector<ArmStateRef> moved;
  ASSERT_THAT(deleteLandmark(a, "sponge", &moved), IsOk());
  EXPECT_EQ(a.steps[0].arm(Arm::kRight).frame, "base");
  const auto after = allAbsolute(a);
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i], 1e-12, 1e-12);
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_EQ(moved[0].step, 0u);
  EXPECT_EQ(moved[0].arm, Arm::kRight);
  EXPECT_EQ(describeReassigned({{0, Arm::kRight}}, "base"), "Step 1 (right arm) is now relative to base.");
  EXPECT_EQ(describeReassigned({{0, Arm::kRight}, {2, Arm::kRight}, {3, Arm::kLeft}, {4, Arm::kRight}}, "base"),
            "Steps 1, 3 and 5 (right arm) are now relative to base. Step 4 (left arm) is now relative to base.");
}

TEST(Edits, BaseCanNeverBeDeleted) {
  Action a = sampleAction();
  EXPECT_THAT(deleteLandmark(a, "base"), IsErrorWith(HasSubstr("never be deleted")));
  EXPECT_THAT(deleteLandmark(a, "bowl"), IsErrorWith(HasSubstr("'bowl'")));
  EXPECT_EQ(a.landmarks.size(), 2u);
}

TEST(Edits, MergeLandmarksNeverMovesUsedOnes) {
  Action a = sampleAction();
  a.steps.erase(a.steps.begin() + 1);  // nothing uses the cup any more
  const auto before = allAbsolute(a);
  const Pose sponge_before = a.landmarks[0].pose;
  ASSERT_THAT(mergeLandmarks(a, {makeObjectLandmark("sponge", makePose(0.7, 0, 0.75), {0.1, 0.07, 0.03}),
                                 makeObjectLandmark("cup", makePose(0.5, 0.4, 0.8), {0.08, 0.08, 0.1}),
                                 makeObjectLandmark("bowl", makePose(0.5, 0.0, 0.8), {0.15, 0.15, 0.06})}),
              IsOk());
  EXPECT_EQ(a.landmarks.size(), 3u);
  EXPECT_POSE_NEAR(sponge_before, a.landmarks[0].pose);          // used: kept
  EXPECT_POSE_NEAR(makePose(0.5, 0.4, 0.8), a.landmarks[1].pose);  // unused: updated
  const auto after = allAbsolute(a);
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_POSE_NEAR(before[i], after[i]);
  Landmark bad = makeObjectLandmark("flat", makePose(0, 0, 0), {0.1, 0.1, 0.0});
  EXPECT_THAT(mergeLandmarks(a, {bad}), IsErrorWith(HasSubstr("'flat'")));
  EXPECT_EQ(a.landmarks.size(), 3u);
}

TEST(Edits, ApplyEditDispatchesAndDescribes) {
  Action a = sampleAction();
  EditRequest e;
  e.kind = EditRequest::Kind::kChangeReferenceFrame;
  e.step = 2;
  e.arm = Arm::kLeft;
  e.frame = "cup";
  ASSERT_THAT(applyEdit(a, e), IsOk());
  EXPECT_EQ(a.steps[2].arm(Arm::kLeft).frame, "cup");
  EXPECT_EQ(describeEdit(e), "Changed the reference frame of step 3, left arm, to cup.");
  e.kind = EditRequest::Kind::kSetGripper;
  e.gripper = GripperState::kClosed;
  ASSERT_THAT(applyEdit(a, e), IsOk());
  EXPECT_EQ(a.steps[2].arm(Arm::kLeft).gripper, GripperState::kClosed);
}

TEST(Edits, ValidateActionNamesTheElement) {
  Action a = sampleAction();
  a.steps[1].arm(Arm::kLeft).frame = "bowl";
  EXPECT_THAT(validateAction(a), IsErrorWith(HasSubstr("step 2, left arm: frame 'bowl'")));
  a = sampleAction();
  a.landmarks.push_back(a.landmarks[0]);
  EXPECT_THAT(validateAction(a), IsErrorWith(HasSubstr("'sponge' is defined twice")));
  a = sampleAction();
  a.landmarks.push_back(baseLandmark());
  EXPECT_THAT(validateAction(a), IsErrorWith(HasSubstr("implied")));
}

}  // namespace
}  // namespace pbd
