#include "pbd/core/frame_warnings.h"

#include <stdexcept>

#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

ArmState armState(const Pose& p, const char* frame, GripperState g) {
  ArmState s;
  s.pose = p;
  s.frame = frame;
  s.gripper = g;
  return s;
}

// A pick and place as demonstrated and corrected: above the sponge, grasp, lift (relative
// to the sponge), carry to a spot 0.35 m away, release, retreat (absolute). The left arm
// rests far from every object. A cup stands 0.18 m from the approach and 0.48 m from the spot.
Action pickAndPlace() {
  Action a;
  a.name = "pick and place";
  a.landmarks = {makeObjectLandmark("sponge", makePose(0.62, -0.2, 0.715), {0.1, 0.07, 0.03}),
                 makeObjectLandmark("bowl", makePose(0.92, -0.38, 0.735), {0.16, 0.16, 0.07}),
                 makeObjectLandmark("cup", makePose(0.72, -0.32, 0.75), {0.08, 0.08, 0.1})};
  const double down = M_PI / 2;
  const auto open = GripperState::kOpen, closed = GripperState::kClosed;
  const std::vector<ArmState> right = {
      armState(makePose(0, 0, 0.12, 0, down, 0), "sponge", open),
      armState(makePose(0, 0, 0.005, 0, down, 0), "sponge", closed),
      armState(makePose(0, 0, 0.15, 0, down, 0), "sponge", closed),
      armState(makePose(0.62, 0.15, 0.85, 0, down, 0), "base", closed),
      armState(makePose(0.62, 0.15, 0.72, 0, down, 0), "base", open),
      armState(makePose(0.62, 0.15, 0.85, 0, down, 0), "base", open),
  };
  for (const auto& r : right) {
    Step s;
    s.arm(Arm::kRight) = r;
    s.arm(Arm::kLeft) = armState(makePose(0.3, 0.6, 0.95), "base", open);
    a.steps.push_back(s);
  }
  return a;
}

void reframe(Action& a, std::initializer_list<std::size_t> steps, const char* frame) {
  for (std::size_t k : steps) ASSERT_THAT(changeReferenceFrame(a, k, Arm::kRight, frame), IsOk());
}

const FrameWarning* warningAt(const std::vector<FrameWarning>& ws, std::size_t step, FrameWarningKind kind) {
  for (const auto& w : ws)
    if (w.step == step && w.kind == kind) return &w;
  return nullptr;
}

TEST(FrameWarnings, CorrectPickAndPlaceHasNone) {
  const Action a = pickAndPlace();
  ASSERT_THAT(validateAction(a), IsOk());
  EXPECT_TRUE(frameWarnings(a).empty());
}

TEST(FrameWarnings, PlaceRelativeToTheCarriedObjectIsWarnedAndFixedAbsolute) {
  Action a = pickAndPlace();
  reframe(a, {3, 4, 5}, "sponge");  // what demonstration assigns: the spot is within d_max of the sponge
  const auto ws = frameWarnings(a);
  ASSERT_EQ(ws.size(), 1u);
  const FrameWarning& w = ws[0];
  EXPECT_EQ(w.kind, FrameWarningKind::kRelativeToCarried);
  EXPECT_EQ(w.step, 4u);  // shown on the release
  EXPECT_EQ(w.arm, Arm::kRight);
  EXPECT_EQ(w.fix.kind, EditRequest::Kind::kChangeReferenceFrames);
  EXPECT_EQ(w.fix.steps, (std::vector<std::size_t>{3, 4, 5}));
  EXPECT_EQ(w.fix.arm, Arm::kRight);
  EXPECT_EQ(w.fix.frame, "base");
  EXPECT_EQ(w.fix_label, "make absolute");
  EXPECT_THAT(w.sentence, HasSubstr("Step 5, right arm: the place (steps 4, 5 and 6) is relative to sponge, the object "
                                    "this gripper carries from step 2"));
  EXPECT_THAT(w.sentence, HasSubstr("35 cm from where it was grasped"));
  EXPECT_EQ(describeEdit(w.fix), "Changed the reference frame of steps 4, 5 and 6, right arm, to base.");
  // The fix is an ordinary edit (one change, one undo): applied, nothing is left to warn about.
  const auto before = a;
  ASSERT_THAT(applyEdit(a, w.fix), IsOk());
  EXPECT_TRUE(frameWarnings(a).empty());
  for (std::size_t k = 0; k < a.steps.size(); ++k)
    EXPECT_POSE_NEAR(*absolutePose(before, before.steps[k].arm(Arm::kRight)),
                     *absolutePose(a, a.steps[k].arm(Arm::kRight)), 1e-12, 1e-12);
}

TEST(FrameWarnings, LiftRelativeToTheGraspedObjectIsNotWarned) {
  // The lift (step 3) is relative to the sponge it carries, 0.145 m above the grasp:
  // within motion_radius, part of the grasp's motion. A smaller radius flags it.
  const Action a = pickAndPlace();
  EXPECT_TRUE(frameWarnings(a).empty());
  FrameWarningOptions tight;
  tight.motion_radius = 0.1;
  const auto ws = frameWarnings(a, tight);
  ASSERT_EQ(ws.size(), 1u);
  EXPECT_EQ(ws[0].step, 2u);
  EXPECT_EQ(ws[0].kind, FrameWarningKind::kRelativeToCarried);
  EXPECT_THAT(ws[0].sentence, HasSubstr("the carry (step 3) is relative to sponge"));
}

TEST(FrameWarnings, StepsRelativeToAnObjectHeldInPlaceAreNotWarned) {
  // A hand that holds the sponge where it lies (released where it grasped it), then
  // moves 0.3 m away relative to it: the sponge never moved, so neither does that pose.
  Action a = pickAndPlace();
  a.steps.resize(2);
  Step release = a.steps[1];
  release.arm(Arm::kRight).gripper = GripperState::kOpen;
  Step away = release;
  away.arm(Arm::kRight).pose = makePose(0, 0.3, 0.1, 0, M_PI / 2, 0);
  a.steps.push_back(release);
  a.steps.push_back(away);
  ASSERT_THAT(validateAction(a), IsOk());
  EXPECT_TRUE(frameWarnings(a).empty()) << frameWarnings(a)[0].sentence;
}

TEST(FrameWarnings, FrameFartherThanDmaxIsWarnedWithTheNearestOtherFrame) {
  Action a = pickAndPlace();
  reframe(a, {4}, "bowl");  // 0.61 m from the release
  const auto ws = frameWarnings(a);
  ASSERT_EQ(ws.size(), 1u);
  EXPECT_EQ(ws[0].kind, FrameWarningKind::kFarFromFrame);
  EXPECT_EQ(ws[0].step, 4u);
  EXPECT_THAT(ws[0].sentence, HasSubstr("relative to bowl, 61 cm from the gripper"));
  // The sponge is within d_max of the spot but is the object carried: never proposed.
  EXPECT_EQ(ws[0].fix.frame, "base");
  // A larger d_max takes the bowl as near.
  FrameWarningOptions wide;
  wide.d_max = 0.7;
  EXPECT_EQ(warningAt(frameWarnings(a, wide), 4, FrameWarningKind::kFarFromFrame), nullptr);
}

TEST(FrameWarnings, ApproachRelativeToAnotherObjectThanTheGraspIsWarned) {
  Action a = pickAndPlace();
  reframe(a, {0}, "cup");  // the approach, 11.5 cm above the grasp, now relative to the cup
  const auto ws = frameWarnings(a);
  ASSERT_EQ(ws.size(), 1u);
  EXPECT_EQ(ws[0].kind, FrameWarningKind::kSplitMotion);
  EXPECT_EQ(ws[0].step, 0u);
  EXPECT_EQ(ws[0].fix.frame, "sponge");
  EXPECT_EQ(ws[0].fix_label, "relative to sponge");
  EXPECT_THAT(ws[0].sentence, HasSubstr("Step 1, right arm: the approach to the grasp in step 2 is relative to cup "
                                        "but the grasp is relative to sponge, "));
  ASSERT_THAT(applyEdit(a, ws[0].fix), IsOk());
  EXPECT_TRUE(frameWarnings(a).empty());
}

TEST(FrameWarnings, GraspRelativeToAnotherObjectThanItsApproachIsWarnedOnTheGrasp) {
  Action a = pickAndPlace();
  reframe(a, {1}, "cup");  // the grasp itself; the sponge is nearer it
  const auto ws = frameWarnings(a);
  ASSERT_FALSE(ws.empty());
  const FrameWarning* w = warningAt(ws, 1, FrameWarningKind::kSplitMotion);
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->fix.frame, "sponge");
  EXPECT_THAT(w->sentence, HasSubstr("the grasp is relative to cup but its approach (step 1) is relative to sponge"));
  for (const auto& x : ws) EXPECT_EQ(x.step, 1u) << x.sentence;  // one arm state, one suggestion
  ASSERT_THAT(applyEdit(a, w->fix), IsOk());
  EXPECT_TRUE(frameWarnings(a).empty());
}

TEST(FrameWarnings, AbsoluteGraspNearAnObjectIsWarned) {
  Action a = pickAndPlace();
  reframe(a, {1}, "base");
  const auto ws = frameWarnings(a);
  ASSERT_EQ(ws.size(), 1u);
  EXPECT_EQ(ws[0].kind, FrameWarningKind::kAbsoluteNearObject);
  EXPECT_EQ(ws[0].step, 1u);
  EXPECT_EQ(ws[0].fix.frame, "sponge");
  EXPECT_THAT(ws[0].sentence, HasSubstr("the grasp is absolute although sponge was "));
  // Absolute steps that do not grasp (the place, the resting left arm) are not warned,
  // even within d_max of an object.
  ASSERT_THAT(applyEdit(a, ws[0].fix), IsOk());
  EXPECT_TRUE(frameWarnings(a).empty());
}

TEST(FrameWarnings, KindsHaveNamesAndOptionsAreChecked) {
  EXPECT_STREQ(toString(FrameWarningKind::kRelativeToCarried), "relative_to_carried");
  EXPECT_STREQ(toString(FrameWarningKind::kFarFromFrame), "far_from_frame");
  EXPECT_STREQ(toString(FrameWarningKind::kSplitMotion), "split_motion");
  EXPECT_STREQ(toString(FrameWarningKind::kAbsoluteNearObject), "absolute_near_object");
  std::string why;
  EXPECT_TRUE(FrameWarningOptions{}.IsValid(&why));
  FrameWarningOptions o;
  o.d_max = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("d_max"));
  o = {};
  o.motion_radius = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("motion_radius"));
  EXPECT_THROW(frameWarnings(pickAndPlace(), o), std::invalid_argument);
}

TEST(FrameWarnings, EmptyActionHasNone) { EXPECT_TRUE(frameWarnings(Action{}).empty()); }

}  // namespace
}  // namespace pbd
