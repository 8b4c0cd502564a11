// The simulated Kinect: geometry is exact without noise, the noise has the published
// size, renders are deterministic, scene plans are reproducible.
#include <cmath>
#include <set>

#include "pbd/sim/depth_camera.h"
#include "pbd/sim/object_scenes.h"
#include "pbd/sim/pr2_camera.h"
#include "util/test_util.h"

namespace pbd::sim {
namespace {

TEST(Pr2Camera, HeadKinectLooksForwardAndDown) {
  const Pose T = pr2HeadKinectPose({0.2, 0.0, 0.8});
  std::string why;
  EXPECT_TRUE(isRigidTransform(T, 1e-9, &why)) << why;
  // 0.74 (torso joint) + 0.2 (lift) + 0.38 (pan) + ~0.29 (head plate to the Kinect) m.
  EXPECT_NEAR(T.translation().z(), 1.62, 0.03);
  const Eigen::Vector3d view = T.linear().col(2);
  EXPECT_GT(view.x(), 0.5);
  EXPECT_LT(view.z(), -0.5);
  EXPECT_NEAR(view.y(), 0.0, 1e-9);
}

TEST(Pr2Camera, AimHeadPointsTheOpticalAxisAtTheTarget) {
  const Eigen::Vector3d target(0.7, 0.2, 0.75);
  const HeadState h = aimHead(target, 0.15);
  const Pose T = pr2HeadKinectPose(h);
  const Eigen::Vector3d local = T.inverse() * target;
  EXPECT_NEAR(local.x() / local.z(), 0.0, 1e-4);
  EXPECT_NEAR(local.y() / local.z(), 0.0, 1e-4);
}

Scene oneBox() {
  Scene s;
  s.table.pose = makePose(0.75, 0, 0.75);
  SceneObject box;
  box.id = "b";
  box.size = Eigen::Vector3d(0.2, 0.1, 0.1);
  box.pose = makePose(0.75, 0, 0.8, 0, 0, 0.3);
  s.objects.push_back(box);
  return s;
}

SimCamera smallCamera() {
  SimCamera c;
  c.width = 160, c.height = 120, c.fx = c.fy = 131.25, c.cx = 79.5, c.cy = 59.5;
  return c;
}

TEST(DepthCamera, NoiseFreeGeometryIsExact) {
  const Scene s = oneBox();
  const Pose cam = makePose(0.75, 0, 1.75, M_PI, 0, -M_PI / 2);  // 1 m above the table, looking down
  KinectNoise off;
  off.enabled = false;
  const DepthFrame f = renderDepth(s, cam, smallCamera(), off, 1);
  int box = 0, table = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    if (f.hit[i] == 0) {
      ++box;
      EXPECT_NEAR((cam * f.points[i].cast<double>()).z(), 0.85, 1e-6);
    } else if (f.hit[i] == -1) {
      ++table;
      EXPECT_NEAR((cam * f.points[i].cast<double>()).z(), 0.75, 1e-6);
    }
  }
  // 0.2 x 0.1 m at 0.9 m with f = 131 px: ~29 x 15 px.
  EXPECT_NEAR(box, 0.2 * 0.1 * std::pow(131.25 / 0.9, 2), 60);
  EXPECT_EQ(f.visible_pixels[0], box);
  EXPECT_GT(table, 1000);
}

TEST(DepthCamera, AxialNoiseHasThePublishedSize) {
  Scene s;
  s.table.pose = makePose(0.75, 0, 0.75);
  s.table.size = Eigen::Vector2d(3, 3);
  const Pose cam = makePose(0.75, 0, 1.75, M_PI, 0, -M_PI / 2);
  const DepthFrame f = renderDepth(s, cam, smallCamera(), KinectNoise{}, 7);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    if (!std::isfinite(f.points[i].z())) continue;
    const double e = f.points[i].z() - 1.0;
    sum += e, sum2 += e * e, ++n;
  }
  ASSERT_GT(n, 15000);
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  // sigma(1 m) = 0.0012 + 0.0019 * 0.36 = 1.88 mm (Nguyen 2012); the 1/8 px disparity
  // step (2.9 mm at 1 m) adds ~0.8 mm of quantization noise.
  EXPECT_GT(sd, 0.0017);
  EXPECT_LT(sd, 0.0026);
  // Quantized: depths take few distinct values.
  std::set<float> values;
  for (const auto& p : f.points)
    if (std::isfinite(p.z())) values.insert(p.z());
  EXPECT_LT(values.size(), 20u);
}

TEST(DepthCamera, SameSeedSameFrame) {
  const Scene s = oneBox();
  const Pose cam = pr2HeadKinectPose(aimHead(Eigen::Vector3d(0.75, 0, 0.8), 0.2));
  const DepthFrame a = renderDepth(s, cam, smallCamera(), KinectNoise{}, 11);
  const DepthFrame b = renderDepth(s, cam, smallCamera(), KinectNoise{}, 11);
  const DepthFrame c = renderDepth(s, cam, smallCamera(), KinectNoise{}, 12);
  int differ = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    const bool fa = std::isfinite(a.points[i].z()), fb = std::isfinite(b.points[i].z());
    ASSERT_EQ(fa, fb);
    if (fa) {
      ASSERT_EQ(a.points[i], b.points[i]);
    }
    if (fa && std::isfinite(c.points[i].z()) && a.points[i] != c.points[i]) ++differ;
  }
  EXPECT_GT(differ, 100);
}

TEST(ObjectScenes, PlansAreReproducibleAndKeepObjectIdsAcrossAGroup) {
  const auto a = planObjectViews(7, 13);
  const auto b = planObjectViews(7, 13);
  ASSERT_EQ(a.size(), 13u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_POSE_NEAR(a[i].T_base_camera, b[i].T_base_camera, 0, 0);
  }
  EXPECT_EQ(a[0].group, 0);
  EXPECT_EQ(a[12].group, 1);
  ASSERT_EQ(a[0].scene.objects.size(), a[5].scene.objects.size());
  for (std::size_t k = 0; k < a[0].scene.objects.size(); ++k) EXPECT_EQ(a[0].scene.objects[k].id, a[5].scene.objects[k].id);
  // Objects rest on the table.
  for (const auto& o : a[3].scene.objects) {
    const Pose in_table = a[3].scene.table.pose.inverse() * o.pose;
    EXPECT_NEAR(in_table.translation().z(), 0.5 * o.size.z(), 1e-9);
  }
}

}  // namespace
}  // namespace pbd::sim
