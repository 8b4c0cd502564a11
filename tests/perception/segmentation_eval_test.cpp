// Scoring a segmentation against per-point labels (segmentation_eval.h), on a small
// labelled cloud and a segmentation the test writes by hand.
#include "pbd/perception/segmentation_eval.h"

#include "util/test_util.h"

namespace pbd::perception {
namespace {

// Table points (label 1) at z = 0; object 20, 10 cm tall; object 30, 2 cm tall (under
// the 3 cm at which objects are scored). Clusters: object 20's points split 70 / 30 over
// clusters 0 and 1, object 30 in cluster 2, and cluster 3 of table points only.
TEST(SegmentationScore, ListsWhereEachObjectWentAndTellsFalseFromShortClusters) {
  PointCloud cloud;
  SegmentationResult r;
  r.table.normal = Eigen::Vector3d::UnitZ();
  r.table.offset = 0;
  r.objects.resize(4);
  auto add = [&](float x, float z, std::uint32_t label, int cls) {
    cloud.points.emplace_back(x, 0.f, z);
    cloud.labels.push_back(label);
    r.point_class.push_back(cls);
  };
  for (int k = 0; k < 100; ++k) add(0.001f * k, 0.001f * k, 20, k < 70 ? 0 : 1);
  for (int k = 0; k < 50; ++k) add(0.5f + 0.001f * k, 0.0004f * k, 30, 2);
  for (int k = 0; k < 40; ++k) add(1.0f + 0.001f * k, 0.f, 1, 3);
  for (int k = 0; k < 40; ++k) add(1.5f + 0.001f * k, 0.f, 1, SegmentationResult::kTablePoint);
  cloud.width = static_cast<int>(cloud.points.size());
  SceneScore s;
  ASSERT_THAT(scoreSegmentation(cloud, r, "hand", {}, &s), IsOk());
  ASSERT_EQ(s.objects.size(), 2u);
  const ObjectScore& tall = s.objects[0];
  EXPECT_EQ(tall.label, 20u);
  EXPECT_TRUE(tall.eligible);
  EXPECT_TRUE(tall.found);
  EXPECT_TRUE(tall.over_segmented);
  ASSERT_EQ(tall.clusters.size(), 2u);
  EXPECT_EQ(tall.clusters[0].cluster, 0);
  EXPECT_EQ(tall.clusters[0].points, 70u);
  EXPECT_EQ(tall.clusters[1].cluster, 1);
  EXPECT_EQ(tall.clusters[1].points, 30u);
  EXPECT_FALSE(s.objects[1].eligible);  // 2 cm tall
  EXPECT_EQ(s.objects_present, 1);
  EXPECT_EQ(s.objects_found, 1);
  EXPECT_EQ(s.objects_found_once, 0);
  EXPECT_EQ(s.over_segmented, 1);
  ASSERT_EQ(s.cluster_scores.size(), 4u);
  EXPECT_EQ(s.cluster_scores[2].label, 30u);
  EXPECT_TRUE(s.cluster_scores[2].short_object);
  EXPECT_FALSE(s.cluster_scores[2].false_cluster);
  EXPECT_TRUE(s.cluster_scores[3].false_cluster);
  EXPECT_EQ(s.cluster_scores[3].table_points, 40u);
  EXPECT_EQ(s.false_clusters, 1);
  EXPECT_EQ(s.short_object_clusters, 1);
}

}  // namespace
}  // namespace pbd::perception
