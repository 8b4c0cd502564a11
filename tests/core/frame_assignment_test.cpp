#include "pbd/core/frame_assignment.h"

#include <random>

#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

std::vector<Landmark> twoObjects() {
  return {makeObjectLandmark("sponge", makePose(0.6, -0.2, 0.75, 0, 0, 0.3), {0.1, 0.07, 0.03}),
          makeObjectLandmark("cup", makePose(0.6, 0.3, 0.8), {0.08, 0.08, 0.1})};
}

TEST(FrameAssignment, DefaultDmaxIsValid) {
  FrameAssignmentOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));
  EXPECT_DOUBLE_EQ(o.d_max, 0.4);
  o.d_max = -0.1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("d_max"));
  o.d_max = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(FrameAssignment, AtAndAroundDmax) {
  FrameAssignmentOptions o;
  o.d_max = 0.25;  // exactly representable distances below
  const std::vector<Landmark> one = {makeObjectLandmark("box", makePose(0, 0, 0), {0.1, 0.1, 0.1})};
  EXPECT_EQ(assignFrame({0.25, 0, 0}, one, o), "box");            // exactly at d_max: inside
  EXPECT_EQ(assignFrame({0.25 - 1e-9, 0, 0}, one, o), "box");     // just inside
  EXPECT_EQ(assignFrame({0.25 + 1e-9, 0, 0}, one, o), "base");    // just outside
  EXPECT_EQ(assignFrame({0, 0, 0.3}, one, o), "base");            // 3-D distance counts height
  EXPECT_EQ(assignFrame({0.15, 0.0, 0.2}, one, o), "box");        // sqrt(0.0625) = 0.25
}

TEST(FrameAssignment, NearestWinsAndTiesKeepTheFirst) {
  FrameAssignmentOptions o;
  const auto lm = twoObjects();
  EXPECT_EQ(assignFrame({0.6, -0.1, 0.8}, lm, o), "sponge");
  EXPECT_EQ(assignFrame({0.6, 0.2, 0.8}, lm, o), "cup");
  // Equidistant from both (midpoint in y, same height offset): the first candidate.
  const std::vector<Landmark> twins = {makeObjectLandmark("a", makePose(0, -0.1, 0), {0.1, 0.1, 0.1}),
                                       makeObjectLandmark("b", makePose(0, 0.1, 0), {0.1, 0.1, 0.1})};
  EXPECT_EQ(assignFrame({0, 0, 0}, twins, o), "a");
  EXPECT_EQ(assignFrame({5, 5, 5}, lm, o), "base");
  EXPECT_EQ(assignFrame({0, 0, 0}, {}, o), "base");
}

TEST(FrameAssignment, BaseCandidatesAreIgnored) {
  FrameAssignmentOptions o;
  EXPECT_EQ(assignFrame({0, 0, 0}, {baseLandmark()}, o), "base");
}

TEST(FrameAssignment, RelativeAbsoluteRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  FrameAssignmentOptions o;
  const auto lm = twoObjects();
  Action action;
  action.landmarks = lm;
  int relative = 0;
  for (int i = 0; i < 500; ++i) {
    const Pose absolute = makePose(0.6 + u(rng), u(rng), 0.8 + u(rng), u(rng) * 6, u(rng) * 3, u(rng) * 6);
    const ArmState s = makeArmState(absolute, GripperState::kClosed, lm, o, {0.1, 0.2});
    EXPECT_EQ(s.gripper, GripperState::kClosed);
    EXPECT_EQ(s.joints.size(), 2u);
    if (s.frame != kBaseLandmarkName) ++relative;
    const Landmark* f = findLandmark(action, s.frame);
    ASSERT_NE(f, nullptr);
    // theta_f = T(phi_f)^-1 * theta_l0, so T(phi_f) * theta_f gives the absolute pose back.
    EXPECT_POSE_NEAR(absolute, f->pose * s.pose, 1e-12, 1e-12);
    EXPECT_POSE_NEAR(absolute, *absolutePose(action, s), 1e-12, 1e-12);
  }
  EXPECT_GT(relative, 50);  // the sample really exercised relative frames
  EXPECT_LT(relative, 450);
}

}  // namespace
}  // namespace pbd
