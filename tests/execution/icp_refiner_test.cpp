// The executor's ICP refiner on what the robot would really see: the simulated head
// Kinect (Kinect v1 noise) renders an asymmetric object, tabletop segmentation makes
// the landmarks at the demonstration and now, and the refiner must put the
// demonstration's landmark frame back on the same object-fixed place.
#include "pbd/execution/icp_refiner.h"

#include <cmath>

#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"
#include "pbd/sim/depth_camera.h"
#include "pbd/sim/object_scenes.h"
#include "pbd/sim/pr2_camera.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

// A 0.20 x 0.10 x 0.08 box with a 4 x 4 x 3 cm knob on its top, near one end and off
// the middle line: the footprint's rectangle cannot tell its half turns apart, the
// points can.
sim::Scene knobbedBox(const Pose& object) {
  sim::Scene s;
  s.table.pose = makePose(0.75, 0, 0.75);
  sim::SceneObject body;
  body.id = "body";
  body.kind = "lunchbox";
  body.size = Eigen::Vector3d(0.20, 0.10, 0.08);
  body.pose = object * makePose(0, 0, 0.04);
  sim::SceneObject knob;
  knob.id = "knob";
  knob.kind = "block";
  knob.size = Eigen::Vector3d(0.04, 0.04, 0.03);
  knob.pose = object * makePose(0.06, 0.02, 0.095);
  s.objects = {body, knob};
  return s;
}

// Renders the scene from the PR2 head aimed at `look` and segments it; the one
// object's landmark.
Landmark perceive(const sim::Scene& scene, const Eigen::Vector3d& look, double pan_offset, std::uint64_t seed) {
  sim::HeadState head = sim::aimHead(look, sim::kDefaultTorsoLift);
  head.pan += pan_offset;
  const Pose T_base_camera = sim::pr2HeadKinectPose(head);
  const sim::DepthFrame f = sim::renderDepth(scene, T_base_camera, sim::SimCamera{}, sim::KinectNoise{}, seed);
  perception::PointCloud cloud;
  cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
  // The knob is part of the object (a lunchbox's latch): keep the concave edge where it
  // meets the body from splitting them into two landmarks.
  perception::SegmentationOptions o;
  o.split_concave = false;
  const perception::SegmentationResult r = perception::segmentTabletop(cloud, T_base_camera, o);
  EXPECT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_EQ(r.objects.size(), 1u) << "the knob must join its box in one cluster";
  if (r.objects.empty()) return {};
  return r.objects.front().landmark;
}

struct Turn {
  double dx, dy, yaw_deg;
};

class KnobbedBox : public ::testing::TestWithParam<Turn> {};

// Regression: the half-turned hypothesis must not win over the correct one (it did,
// with fitness 0.965 against 0.543 for a correct hypothesis that had stalled 5 mm off).
TEST_P(KnobbedBox, RefinedLandmarkStaysOnTheSameObjectFixedPlace) {
  const Turn t = GetParam();
  const Pose object_demo = makePose(0.68, 0.05, 0.75, 0, 0, 0.3);
  Landmark demo = perceive(knobbedBox(object_demo), object_demo.translation(), 0.0, 11);
  ASSERT_FALSE(demo.points.empty());
  demo.name = "knobbed box";
  const Pose X = object_demo.inverse() * demo.pose;  // object-fixed landmark

  const Pose object_now = makePose(0.68 + t.dx, 0.05 + t.dy, 0.75, 0, 0, 0.3 + t.yaw_deg * M_PI / 180);
  const Landmark seen = perceive(knobbedBox(object_now), object_now.translation(), 0.0, 12);
  ASSERT_FALSE(seen.points.empty());
  const Pose truth = object_now * X;

  IcpObjectRefiner refiner;
  Pose refined;
  ASSERT_THAT(refiner.refine(demo, seen, &refined), IsOk());
  const perception::RefinementResult r = refiner.lastResult();
  // Errors as pbd eval-localization scores them: landmark origin, and yaw about the
  // table normal (the tilt of each view's table estimate is not the refiner's).
  const Eigen::Vector3d up = seen.pose.linear().col(2);
  auto flat = [&](const Eigen::Vector3d& v) { return (v - v.dot(up) * up).normalized(); };
  const Eigen::Vector3d xt = flat(truth.linear().col(0)), xr = flat(refined.linear().col(0));
  const double yaw_error = std::abs(std::atan2(up.dot(xt.cross(xr)), xt.dot(xr))) * 180 / M_PI;
  const double position_error = (refined.translation() - truth.translation()).norm();
  RecordProperty("yaw_error_deg", std::to_string(yaw_error));
  RecordProperty("position_error_m", std::to_string(position_error));
  // The regression: the half-turned hypothesis won (180 deg off). Bounds: what one
  // partial view of the demonstration allows when the camera now sees the other sides
  // (measured at most 3.2 deg and 6 mm over these turns).
  EXPECT_LT(yaw_error, 4.0) << "hypothesis " << r.best_hypothesis << " of " << r.hypotheses << ", agreement "
                            << r.agreement << ", fitness " << r.fitness;
  EXPECT_LT(position_error, 0.008);
  // Kept refinements are not worse than their start by the refinement's own score.
  EXPECT_GE(r.agreement, r.initial_agreement - refiner.options().refinement.agreement_tolerance);
}
INSTANTIATE_TEST_SUITE_P(Turns, KnobbedBox,
                         ::testing::Values(Turn{0.0, 0.0, 0.0}, Turn{0.05, -0.08, 35.0}, Turn{-0.04, 0.10, 120.0},
                                           Turn{0.02, -0.12, 180.0}, Turn{0.0, 0.06, -150.0}));

TEST(IcpRefiner, KeepsTheSeenPoseWhenThereIsNothingToAlign) {
  IcpObjectRefiner refiner;
  const Landmark demo = makeObjectLandmark("sponge", makePose(0.6, 0, 0.77), {0.09, 0.14, 0.045});
  Landmark seen = demo;
  seen.points = {Eigen::Vector3f::Zero()};
  Pose refined = makePose(1, 2, 3);
  EXPECT_THAT(refiner.refine(demo, seen, &refined), IsErrorWith(HasSubstr("sponge")));
  EXPECT_POSE_NEAR(makePose(1, 2, 3), refined);
}

TEST(IcpRefiner, OptionsAreChecked) {
  pbd::test::expectOptionChecked(IcpRefinerOptions{}, [](IcpRefinerOptions& o) { o.min_fitness = 1.5; },
                                 "min_fitness");
}

}  // namespace
}  // namespace pbd
