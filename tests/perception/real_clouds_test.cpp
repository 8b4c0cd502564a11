// What a person sees in the shared recorded clouds (camera frame, no robot: the
// dominant plane's normal is up). Skipped where ../shared/data is absent.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"
#include "pbd/perception/segmentation_eval.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

SegmentationResult segmentFile(const std::string& rel, PointCloud* cloud_out = nullptr) {
  PointCloud cloud;
  const std::string path = test::sharedDataDir() + "/" + rel;
  EXPECT_THAT(loadCloud(path, &cloud), IsOk());
  SegmentationResult r = segmentTabletop(cloud, std::nullopt, {}, path);
  EXPECT_THAT(r.status, IsOk());
  if (cloud_out) *cloud_out = std::move(cloud);
  return r;
}

// Objects a person would name: big enough (model points) and within `range` of the camera.
std::vector<const ObjectCluster*> mainObjects(const SegmentationResult& r, std::size_t min_points, double range,
                                              double min_height) {
  std::vector<const ObjectCluster*> out;
  for (const auto& o : r.objects)
    if (o.landmark.points.size() >= min_points && o.landmark.pose.translation().norm() <= range &&
        o.landmark.dimensions.z() >= min_height)
      out.push_back(&o);
  return out;
}

TEST(RealClouds, MugOnATable) {
  PBD_REQUIRE_SHARED_DATA("pcl_test/table_scene_mug_stereo_textured.pcd");
  const SegmentationResult r = segmentFile("pcl_test/table_scene_mug_stereo_textured.pcd");
  EXPECT_GT(r.table.inliers, 50000u);
  ASSERT_EQ(r.objects.size(), 1u);
  const Eigen::Vector3d d = r.objects[0].landmark.dimensions;
  // A mug: ~8-9 cm across (12 cm with the handle), ~10 cm tall.
  EXPECT_GT(d.z(), 0.07);
  EXPECT_LT(d.z(), 0.14);
  EXPECT_LT(d.x(), 0.16);
  EXPECT_GT(d.y(), 0.06);
}

TEST(RealClouds, MilkCartonAndBottlesOnTheFloor) {
  PBD_REQUIRE_SHARED_DATA("pcl_test/milk_cartoon_all_small_clorox.pcd");
  const SegmentationResult r = segmentFile("pcl_test/milk_cartoon_all_small_clorox.pcd");
  EXPECT_GT(r.table.inliers, 100000u);
  // The carton and the two bottles standing in the middle (the cap at the image
  // border is cut off; chairs at the far edge are beyond 1.2 m).
  const auto main = mainObjects(r, 1000, 1.2, 0.10);
  ASSERT_EQ(main.size(), 3u);
  for (const auto* o : main) {
    EXPECT_GT(o->landmark.dimensions.z(), 0.15);
    EXPECT_LT(o->landmark.dimensions.z(), 0.32);
    EXPECT_LT(o->landmark.dimensions.x(), 0.2);
  }
}

TEST(RealClouds, GrabberSequenceLandmarksAreStableAcrossFrames) {
  PBD_REQUIRE_SHARED_DATA("pcl_test/grabber_sequences/pcd");
  const char* frames[] = {"frame_20121214T142255.814212.pcd", "frame_20121214T142256.068683.pcd",
                          "frame_20121214T142256.332395.pcd"};
  std::vector<Eigen::Vector3d> laptop_dims, box_dims;
  std::vector<double> separation;
  for (const char* f : frames) {
    const SegmentationResult r = segmentFile(std::string("pcl_test/grabber_sequences/pcd/") + f);
    // Two objects near the camera: a laptop and a box.
    auto main = mainObjects(r, 2000, 1.1, 0.05);
    ASSERT_EQ(main.size(), 2u) << f;
    std::sort(main.begin(), main.end(),
              [](auto* a, auto* b) { return a->landmark.points.size() > b->landmark.points.size(); });
    laptop_dims.push_back(main[0]->landmark.dimensions);
    box_dims.push_back(main[1]->landmark.dimensions);
    separation.push_back((main[0]->landmark.pose.translation() - main[1]->landmark.pose.translation()).norm());
  }
  // The camera moves a little between frames; what is fixed to the scene (sizes, the
  // distance between the two objects) stays within Kinect noise (~1 cm at ~1 m, box fits).
  for (int k = 1; k < 3; ++k) {
    EXPECT_LT((laptop_dims[k] - laptop_dims[0]).cwiseAbs().maxCoeff(), 0.015);
    EXPECT_LT((box_dims[k] - box_dims[0]).cwiseAbs().maxCoeff(), 0.015);
    EXPECT_NEAR(separation[k], separation[0], 0.01);
  }
  // A box of about 26 x 17 x 8 cm.
  EXPECT_NEAR(box_dims[0].x(), 0.26, 0.03);
  EXPECT_NEAR(box_dims[0].y(), 0.17, 0.03);
}

TEST(RealClouds, MosdBoxesSceneIsSegmentedPerItsLabels) {
  PBD_REQUIRE_SHARED_DATA("pcl_data/segmentation/mOSD/test/test0.pcd");
  PointCloud cloud;
  const SegmentationResult r = segmentFile("pcl_data/segmentation/mOSD/test/test0.pcd", &cloud);
  SceneScore s;
  ASSERT_THAT(scoreSegmentation(cloud, r, "test0", {}, &s), IsOk());
  EXPECT_EQ(s.objects_present, 2);
  EXPECT_EQ(s.objects_found, 2);
  EXPECT_EQ(s.under_segmented, 0);
  EXPECT_GT(s.point_precision, 0.95);
  EXPECT_GT(s.point_recall, 0.95);
}

TEST(RealClouds, EveryCloudIsPerceivedWithoutError) {
  PBD_REQUIRE_SHARED_DATA("pcl_test");
  for (const char* f : {"pcl_test/milk.pcd", "pcl_test/milk_color.pcd", "pcl_data/tutorials/region_growing_rgb_tutorial.pcd"}) {
    if (!std::filesystem::exists(test::sharedDataDir() + "/" + f)) continue;
    PointCloud cloud;
    ASSERT_THAT(loadCloud(test::sharedDataDir() + "/" + f, &cloud), IsOk()) << f;
    const SegmentationResult r = segmentTabletop(cloud, std::nullopt, {}, f);
    EXPECT_THAT(r.status, IsOk()) << f;
  }
}

}  // namespace
}  // namespace pbd::perception
