// The ground-truth box (datasets/ground_truth_box.h): pbd's box definition applied to a
// posed model, on a case where the answer is known exactly.
#include "pbd/datasets/ground_truth_box.h"

#include <gtest/gtest.h>

#include "datasets/synthetic_bop.h"
#include "util/test_util.h"

namespace pbd::datasets {
namespace {

class GroundTruthBoxTest : public ::testing::Test {
 protected:
  void SetUp() override {
    test::writeBoxPly(dir_.file("box.ply"), size_);
    ASSERT_THAT(readBopModel(dir_.file("box.ply"), 1, &mesh_), IsOk());
    points_ = mesh_;
    points_.triangles.clear();
  }
  test::TempDir dir_;
  Eigen::Vector3d size_{0.12, 0.06, 0.05};
  BopModel mesh_, points_;
};

// A box standing on the table, seen through a camera-like frame: the box keeps the part
// above min_object_height (1 cm), so it is 4 cm tall, centred 3 cm above the table, and
// its footprint is the model's, at the model's yaw.
TEST_F(GroundTruthBoxTest, BoxOnTheTableIsItsPartAboveTheCut) {
  const Pose camera_table = makePose(0.1, -0.2, 1.1, 2.0, 0.3, -0.4);  // any frame the table is given in
  const double yaw = 0.7;
  const Pose table_object = makePose(0.05, 0.02, 0.025, 0, 0, yaw);
  perception::SegmentationOptions seg;
  const GroundTruthBox g = groundTruthBox({{&mesh_, camera_table * table_object}}, camera_table, seg);
  ASSERT_TRUE(g.valid);
  EXPECT_NEAR(g.dimensions.x(), 0.12, 1e-9);
  EXPECT_NEAR(g.dimensions.y(), 0.06, 1e-9);
  EXPECT_NEAR(g.dimensions.z(), 0.04, 1e-9);
  EXPECT_POSE_NEAR(camera_table * makePose(0.05, 0.02, 0.03, 0, 0, yaw), g.pose, 1e-9, 1e-9);
  ASSERT_EQ(g.footprint.size(), 4u);
  EXPECT_NEAR(polygonArea(g.footprint), 0.12 * 0.06, 1e-12);  // counter-clockwise: positive
}

// The mesh is clipped exactly at the band; its vertices alone (a points-only model) are
// only the corners, so the bottom of that box is the top face: the clip is what makes
// the mesh's answer exact.
TEST_F(GroundTruthBoxTest, PointsOnlyModelKeepsItsPointsInTheBand) {
  const Pose table_object = makePose(0, 0, 0.025, 0, 0, 0.2);
  perception::SegmentationOptions seg;
  const GroundTruthBox g = groundTruthBox({{&points_, table_object}}, Pose::Identity(), seg);
  ASSERT_TRUE(g.valid);
  EXPECT_NEAR(g.dimensions.z(), seg.voxel_size, 1e-9);  // only the top corners: one voxel thick
  EXPECT_NEAR(g.pose.translation().z(), 0.05, 1e-9);
}

TEST_F(GroundTruthBoxTest, TwoModelsGiveTheBoxOfBoth) {
  perception::SegmentationOptions seg;
  const Pose a = makePose(0, 0, 0.025), b = makePose(0.2, 0, 0.025);
  const GroundTruthBox g = groundTruthBox({{&mesh_, a}, {&mesh_, b}}, Pose::Identity(), seg);
  ASSERT_TRUE(g.valid);
  EXPECT_NEAR(g.dimensions.x(), 0.32, 1e-9);
  EXPECT_NEAR(g.pose.translation().x(), 0.1, 1e-9);
}

TEST_F(GroundTruthBoxTest, ObjectBelowTheCutHasNoBox) {
  perception::SegmentationOptions seg;
  const GroundTruthBox g = groundTruthBox({{&mesh_, makePose(0, 0, -0.03)}}, Pose::Identity(), seg);
  EXPECT_FALSE(g.valid);
}

TEST(ConvexOverlapTest, SquaresOverlapByTheirCommonPart) {
  const std::vector<Eigen::Vector2d> a{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, b{{0.5, 0.5}, {1.5, 0.5}, {1.5, 1.5}, {0.5, 1.5}};
  EXPECT_NEAR(convexOverlapArea(a, b), 0.25, 1e-12);
  const std::vector<Eigen::Vector2d> far{{3, 3}, {4, 3}, {4, 4}, {3, 4}};
  EXPECT_EQ(convexOverlapArea(a, far), 0.0);
}

}  // namespace
}  // namespace pbd::datasets
