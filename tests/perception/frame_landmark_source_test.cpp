// The LandmarkSource adaptor: any frame provider -> segmentation -> object landmarks.
#include "pbd/perception/frame_landmark_source.h"

#include <stdexcept>

#include "util/test_util.h"

namespace pbd::perception {
namespace {

using ::testing::HasSubstr;

// An unorganized cloud already in base_link: a 0.6 x 0.8 m table top at z = 0.7 sampled
// every 5 mm and one 6 x 6 x 6 cm block on it (its top and two sides).
PointCloud tableWithBlock() {
  PointCloud c;
  for (double x = 0.5; x <= 1.1; x += 0.005)
    for (double y = -0.4; y <= 0.4; y += 0.005) c.points.emplace_back(float(x), float(y), 0.7f);
  for (double u = -0.03; u <= 0.03; u += 0.003)
    for (double v = -0.03; v <= 0.03; v += 0.003) {
      c.points.emplace_back(float(0.8 + u), float(0.1 + v), 0.76f);                // top
      c.points.emplace_back(float(0.77), float(0.1 + u), float(0.73 + v));         // front
      c.points.emplace_back(float(0.8 + u), float(0.07), float(0.73 + v));         // right side
    }
  c.width = static_cast<int>(c.points.size());
  c.height = 1;
  c.frame = "base_link";
  return c;
}

TEST(FrameLandmarkSourceTest, SegmentsTheProvidersFrameIntoObjectLandmarks) {
  int calls = 0;
  FrameLandmarkSource source([&](PointCloud* cloud, Pose* T) {
    ++calls;
    *cloud = tableWithBlock();
    *T = Pose::Identity();  // the cloud is in base_link already
    return Status::Ok();
  });
  std::vector<Landmark> seen;
  ASSERT_THAT(source.perceive(&seen), IsOk());
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NEAR(seen[0].pose.translation().x(), 0.785, 0.02);  // box of the visible points
  EXPECT_NEAR(seen[0].pose.translation().y(), 0.1, 0.02);
  EXPECT_FALSE(seen[0].points.empty());
  EXPECT_EQ(source.framesPerceived(), 1);
  EXPECT_EQ(source.lastSegmentation().objects.size(), 1u);
}

TEST(FrameLandmarkSourceTest, NoFrameOrNoTableIsAnErrorNamingTheCamera) {
  FrameLandmarkSourceOptions o;
  o.camera_name = "head kinect";
  FrameLandmarkSource broken([](PointCloud*, Pose*) { return Status::Error("driver not running"); }, o);
  std::vector<Landmark> seen = {baseLandmark()};
  EXPECT_THAT(broken.perceive(&seen), IsErrorWith(HasSubstr("head kinect: no frame: driver not running")));
  FrameLandmarkSource empty([](PointCloud* c, Pose* T) {
    c->points.assign(100, Eigen::Vector3f(0.8f, 0.f, 0.7f));
    c->width = 100;
    *T = Pose::Identity();
    return Status::Ok();
  }, o);
  EXPECT_THAT(empty.perceive(&seen), IsErrorWith(HasSubstr("head kinect")));
  EXPECT_EQ(seen.size(), 1u);  // untouched on error
}

TEST(FrameLandmarkSourceTest, BadOptionsAndNoProviderThrowAtConstruction) {
  FrameLandmarkSourceOptions o;
  o.segmentation.voxel_size = -1.0;
  EXPECT_THROW(FrameLandmarkSource([](PointCloud*, Pose*) { return Status::Ok(); }, o), std::invalid_argument);
  EXPECT_THROW(FrameLandmarkSource(FrameProvider{}), std::invalid_argument);
}

}  // namespace
}  // namespace pbd::perception
