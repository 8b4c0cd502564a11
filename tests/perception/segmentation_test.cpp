// Tabletop segmentation on small synthetic clouds the test builds, and on the shared
// recorded clouds (what a person sees: the supporting plane, the objects on it).
#include <cmath>
#include <limits>
#include <random>

#include "pbd/perception/segmentation.h"
#include "pbd/perception/svg.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

using ::testing::HasSubstr;

// A 1.0 x 1.2 m table top at height h (base frame) sampled every 5 mm, with boxes on it
// (their top and four sides sampled every 4 mm), with a little noise.
struct BoxSpec {
  double x, y, yaw, sx, sy, sz;
};
PointCloud tableScene(const std::vector<BoxSpec>& boxes, double h = 0.75, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  PointCloud c;
  for (double x = 0.4; x <= 1.4; x += 0.005)
    for (double y = -0.6; y <= 0.6; y += 0.005) c.points.emplace_back(float(x), float(y), float(h) + noise(rng));
  for (const auto& b : boxes) {
    const Pose P = makePose(b.x, b.y, h + b.sz / 2, 0, 0, b.yaw);
    auto add = [&](double u, double v, double w) {
      const Eigen::Vector3d p = P * Eigen::Vector3d(u, v, w);
      c.points.emplace_back(float(p.x()) + noise(rng), float(p.y()) + noise(rng), float(p.z()) + noise(rng));
    };
    for (double u = -b.sx / 2; u <= b.sx / 2; u += 0.004)
      for (double v = -b.sy / 2; v <= b.sy / 2; v += 0.004) add(u, v, b.sz / 2);
    for (double w = -b.sz / 2; w <= b.sz / 2; w += 0.004) {
      for (double u = -b.sx / 2; u <= b.sx / 2; u += 0.004) add(u, -b.sy / 2, w), add(u, b.sy / 2, w);
      for (double v = -b.sy / 2; v <= b.sy / 2; v += 0.004) add(-b.sx / 2, v, w), add(b.sx / 2, v, w);
    }
  }
  c.width = static_cast<int>(c.points.size());
  return c;
}

double yawDiffModPi(double a, double b) {
  double d = std::fmod(std::abs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

TEST(MinAreaRectangle, FindsARotatedRectangle) {
  std::vector<Eigen::Vector2d> pts;
  const double yaw = 0.4;
  const Eigen::Rotation2Dd R(yaw);
  for (int i = -10; i <= 10; ++i)
    for (int j = -5; j <= 5; ++j) pts.push_back(Eigen::Vector2d(1, 2) + R * Eigen::Vector2d(0.01 * i, 0.01 * j));
  const Rectangle2d r = minAreaRectangle(pts);
  EXPECT_NEAR(r.extents.x(), 0.2, 1e-9);
  EXPECT_NEAR(r.extents.y(), 0.1, 1e-9);
  EXPECT_NEAR(yawDiffModPi(r.yaw, yaw), 0.0, 1e-9);
  EXPECT_NEAR((r.center - Eigen::Vector2d(1, 2)).norm(), 0.0, 1e-9);
  EXPECT_GT(r.yaw, -M_PI / 2);
  EXPECT_LE(r.yaw, M_PI / 2);
}

TEST(Segmentation, BoxesOnATableBecomeLandmarksInADeterministicOrder) {
  const std::vector<BoxSpec> boxes = {{0.7, -0.3, 0.3, 0.20, 0.10, 0.08}, {0.9, 0.25, -1.0, 0.06, 0.06, 0.15}};
  const PointCloud cloud = tableScene(boxes);
  const SegmentationResult r = segmentTabletop(cloud, Pose::Identity());
  ASSERT_THAT(r.status, IsOk());
  EXPECT_EQ(r.frame, "base_link");
  EXPECT_NEAR(r.table.normal.z(), 1.0, 1e-3);
  EXPECT_NEAR(-r.table.offset, 0.75, 2e-3);
  EXPECT_GE(r.table.polygon.size(), 4u);
  ASSERT_EQ(r.objects.size(), 2u);
  // Left (larger y) first.
  const Landmark& a = r.objects[0].landmark;
  const Landmark& b = r.objects[1].landmark;
  EXPECT_EQ(a.name, "object1");
  EXPECT_EQ(b.name, "object2");
  EXPECT_NEAR(a.pose.translation().x(), 0.9, 0.005);
  EXPECT_NEAR(b.pose.translation().y(), -0.3, 0.005);
  EXPECT_NEAR(b.dimensions.x(), 0.20, 0.01);
  EXPECT_NEAR(b.dimensions.y(), 0.10, 0.01);
  EXPECT_NEAR(b.dimensions.z(), 0.08 - 0.01, 0.01);  // points below 1 cm are table
  const double yaw_b = std::atan2(b.pose.linear()(1, 0), b.pose.linear()(0, 0));
  EXPECT_LT(yawDiffModPi(yaw_b, 0.3), 0.03);
  EXPECT_NEAR(b.pose.linear().col(2).z(), 1.0, 1e-3);  // z along the table normal
  std::string why;
  EXPECT_TRUE(isValidLandmark(a, &why)) << why;
  // Model points are in the landmark frame, inside its box.
  for (const auto& p : b.points) EXPECT_TRUE((p.cast<double>().cwiseAbs().array() <= 0.5 * b.dimensions.array() + 1e-3).all());
  // Same input, same output.
  const SegmentationResult again = segmentTabletop(cloud, Pose::Identity());
  ASSERT_EQ(again.objects.size(), 2u);
  EXPECT_POSE_NEAR(a.pose, again.objects[0].landmark.pose, 0, 0);
  EXPECT_EQ(again.point_class, r.point_class);
  EXPECT_THAT(topViewSvg(r), HasSubstr("object2"));
}

TEST(Segmentation, CameraFrameCloudUsesThePlaneNormalAsUp) {
  const std::vector<BoxSpec> boxes = {{0.7, -0.2, 0.3, 0.20, 0.10, 0.08}, {0.8, 0.2, 1.0, 0.08, 0.05, 0.12}};
  const PointCloud base_cloud = tableScene(boxes);
  // A camera 1.3 m up looking down at the table; the cloud as that camera sees it.
  const Pose T_base_camera = makePose(0.0, 0.0, 1.3, -M_PI / 2 - 0.9, 0, -M_PI / 2);
  const PointCloud cam = transformCloud(base_cloud, T_base_camera.inverse(), "camera");
  const SegmentationResult r = segmentTabletop(cam, std::nullopt);
  ASSERT_THAT(r.status, IsOk());
  EXPECT_EQ(r.frame, "camera");
  // Up = toward the camera.
  EXPECT_GT(r.table.offset, 0.0);
  EXPECT_NEAR((T_base_camera.linear() * r.table.normal).z(), 1.0, 1e-3);
  ASSERT_EQ(r.objects.size(), 2u);
  const SegmentationResult rb = segmentTabletop(base_cloud, Pose::Identity());
  ASSERT_EQ(rb.objects.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const Landmark& lc = r.objects[k].landmark;
    const Landmark& lb = rb.objects[k].landmark;
    EXPECT_NEAR((lc.dimensions - lb.dimensions).norm(), 0.0, 0.01);
    EXPECT_NEAR(((T_base_camera * lc.pose).translation() - lb.pose.translation()).norm(), 0.0, 0.005);
  }
  // The same cloud with the extrinsics gives base-frame landmarks.
  const SegmentationResult re = segmentTabletop(cam, T_base_camera);
  ASSERT_THAT(re.status, IsOk());
  ASSERT_EQ(re.objects.size(), 2u);
  EXPECT_NEAR((re.objects[1].landmark.pose.translation() - rb.objects[1].landmark.pose.translation()).norm(), 0.0, 0.003);
}

TEST(Segmentation, BadInputIsAClearErrorNotACrash) {
  PointCloud empty;
  EXPECT_THAT(segmentTabletop(empty, Pose::Identity(), {}, "e.pcd").status, IsErrorWith(HasSubstr("e.pcd")));
  PointCloud nan;
  const float n = std::numeric_limits<float>::quiet_NaN();
  nan.points.assign(100, Eigen::Vector3f(n, n, n));
  nan.width = 100;
  EXPECT_THAT(segmentTabletop(nan, Pose::Identity(), {}, "nan.pcd").status, IsErrorWith(HasSubstr("all NaN")));
  // Everything behind the robot: nothing in the workspace.
  PointCloud behind = tableScene({});
  for (auto& p : behind.points) p.x() -= 3.0f;
  EXPECT_THAT(segmentTabletop(behind, Pose::Identity(), {}, "b.pcd").status, IsErrorWith(HasSubstr("workspace")));
  // A blob of random points: no plane.
  PointCloud blob;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (int i = 0; i < 5000; ++i) blob.points.emplace_back(0.8f + u(rng), u(rng), 0.9f + u(rng));
  blob.width = 5000;
  EXPECT_THAT(segmentTabletop(blob, Pose::Identity(), {}, "blob.pcd").status, IsErrorWith(HasSubstr("no table plane")));
  // A wall (vertical plane) is not a table when the robot says where up is.
  PointCloud wall;
  for (double y = -0.5; y <= 0.5; y += 0.01)
    for (double z = 0.4; z <= 1.4; z += 0.01) wall.points.emplace_back(1.0f, float(y), float(z));
  wall.width = static_cast<int>(wall.points.size());
  EXPECT_THAT(segmentTabletop(wall, Pose::Identity(), {}, "wall.pcd").status, IsErrorWith(HasSubstr("no table plane")));
  SegmentationOptions bad;
  bad.voxel_size = -1;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_THAT(segmentTabletop(tableScene({}), Pose::Identity(), bad).status, IsErrorWith(HasSubstr("voxel_size")));
  // An empty table is fine: no objects.
  const SegmentationResult none = segmentTabletop(tableScene({}), Pose::Identity());
  ASSERT_THAT(none.status, IsOk());
  EXPECT_TRUE(none.objects.empty());
}

}  // namespace
}  // namespace pbd::perception
