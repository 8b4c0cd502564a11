#include "pbd/core/motion.h"

#include "pbd/core/edits.h"
#include "pbd/core/mirror.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

std::array<Pose, 2> arms(double right_x, double left_x) {
  return {makePose(right_x, -0.2, 0.8), makePose(left_x, 0.3, 0.9)};
}

TEST(MotionRecorder, KeepsASampleOnlyOnceTheArmMovedTheSpacing) {
  MotionRecordingOptions o;
  o.min_spacing = 0.01;
  MotionRecorder r(o);
  EXPECT_EQ(r.sample(arms(0.5, 0.5)), 0) << "not recording";
  r.start(arms(0.5, 0.5));
  EXPECT_EQ(r.sample(arms(0.505, 0.5)), 0) << "5 mm is under the spacing";
  EXPECT_EQ(r.sample(arms(0.511, 0.5)), 1) << "11 mm from the start: the right arm's sample is kept";
  EXPECT_EQ(r.sample(arms(0.515, 0.5)), 0) << "4 mm from the last kept one";
  // A turn alone is a sample too.
  std::array<Pose, 2> turned = arms(0.515, 0.5);
  turned[1] = makePose(0.5, 0.3, 0.9, 0.0, 0.0, 0.2);
  EXPECT_EQ(r.sample(turned), 1);
  const auto paths = r.stop(arms(0.52, 0.5));
  EXPECT_FALSE(r.recording());
  ASSERT_EQ(paths[0].size(), 3u);  // start, 0.511, end
  EXPECT_NEAR(paths[0][1].translation().x(), 0.511, 1e-12);
  EXPECT_NEAR(paths[0].back().translation().x(), 0.52, 1e-12);
  ASSERT_EQ(paths[1].size(), 3u);  // start, the turn, end
  EXPECT_TRUE(MotionRecorder::moved(paths[0], o));
  EXPECT_FALSE(MotionRecorder::moved(paths[1], o)) << "the left arm only turned in place and came back";
}

TEST(MotionRecorder, StopsGrowingAtMaxSamplesButKeepsTheEnd) {
  MotionRecordingOptions o;
  o.max_samples = 4;
  MotionRecorder r(o);
  r.start(arms(0.0, 0.0));
  for (int i = 1; i <= 10; ++i) r.sample(arms(0.01 * i, 0.0));
  const auto paths = r.stop(arms(0.5, 0.0));
  ASSERT_EQ(paths[0].size(), 4u);
  EXPECT_NEAR(paths[0].back().translation().x(), 0.5, 1e-12);
  std::string why;
  o.max_samples = 1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("max_samples"));
  o = {};
  o.min_spacing = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("min_spacing"));
}

// A small action: one landmark, one step whose right arm ends a three-sample motion.
Action wipeAction() {
  Action a;
  a.name = "wipe";
  a.landmarks.push_back(makeObjectLandmark("spot", makePose(0.6, -0.1, 0.7, 0, 0, 0.4), Eigen::Vector3d(0.1, 0.1, 0.01)));
  Step s;
  s.arm(Arm::kRight).frame = "spot";
  setMotionPath(s.arm(Arm::kRight), {makePose(-0.05, 0, 0.1, 0, 1.2, 0), makePose(0, 0.03, 0.1, 0, 1.2, 0),
                                     makePose(0.05, 0, 0.1, 0, 1.2, 0)});
  a.steps = {s};
  return a;
}

TEST(RecordedMotion, IsRelativeToItsStepAndGoesWithItsFrameAndMirror) {
  Action a = wipeAction();
  const ArmState& s = a.steps[0].arm(Arm::kRight);
  ASSERT_EQ(s.motion.size(), 2u);
  EXPECT_NEAR(s.pose.translation().x(), 0.05, 1e-12);
  const std::vector<Pose> path = motionPathInFrame(s);
  ASSERT_EQ(path.size(), 3u);
  EXPECT_LE((path[0].translation() - Eigen::Vector3d(-0.05, 0, 0.1)).norm(), 1e-12);
  EXPECT_NEAR(pathLength(path), 2 * std::hypot(0.05, 0.03), 1e-12);
  ASSERT_TRUE(validateAction(a).ok());
  // A new reference frame re-expresses the pose; the path stays where it was in the base.
  const Landmark& spot = a.landmarks[0];
  const Pose first_abs = spot.pose * path[0];
  ASSERT_TRUE(changeReferenceFrame(a, 0, Arm::kRight, "base").ok());
  const std::vector<Pose> in_base = motionPathInFrame(a.steps[0].arm(Arm::kRight));
  EXPECT_LE(poseDistance(in_base[0], first_abs).translation, 1e-12);
  // The mirror image of the path is the path of the mirrored step.
  const Action m = mirrorAction(a, MirrorOptions{});
  const std::vector<Pose> mirrored = motionPathInFrame(m.steps[0].arm(Arm::kLeft));
  ASSERT_EQ(mirrored.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LE(poseDistance(mirrored[i], mirrorPose(in_base[i])).translation, 1e-12);
  // A motion with free dimensions is refused; a non-rigid sample names itself.
  Action free = wipeAction();
  free.steps[0].arm(Arm::kRight).free.set(PoseDimension::kX);
  EXPECT_THAT(validateAction(free).message(), HasSubstr("recorded motion cannot leave dimensions free"));
  Action bad = wipeAction();
  bad.steps[0].arm(Arm::kRight).motion[1].linear() *= 2.0;
  EXPECT_THAT(validateAction(bad).message(), HasSubstr("step 1, right arm: recorded motion, sample 2"));
}

}  // namespace
}  // namespace pbd
