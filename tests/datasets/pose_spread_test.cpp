// The multi-view consistency score (datasets/pose_spread.h).
#include "pbd/datasets/pose_spread.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pbd::datasets {
namespace {

constexpr double kDeg = M_PI / 180;

TEST(PoseSpreadTest, DistancesToTheComponentWiseMedian) {
  // Origins 0, 1, 2, 3 and 10 mm along x: median 2 mm; distances 2, 1, 0, 1, 8 mm.
  std::vector<Pose> poses;
  for (double x : {0.0, 0.001, 0.002, 0.003, 0.010}) poses.push_back(makePose(x, 0.05, 0.02));
  std::vector<double> pos, yaw;
  appendSpread(poses, Eigen::Vector3d::UnitZ(), 0.0, &pos, &yaw);
  ASSERT_EQ(pos.size(), 5u);
  EXPECT_NEAR(pos[0], 0.002, 1e-12);
  EXPECT_NEAR(pos[2], 0.0, 1e-12);
  EXPECT_NEAR(pos[4], 0.008, 1e-12);
  EXPECT_TRUE(yaw.empty());  // period 0: yaw not scored
  const SpreadStats s = spreadStats(pos, yaw);
  EXPECT_EQ(s.count, 5);
  EXPECT_NEAR(s.median_position, 0.001, 1e-12);
  // p90 as core/statistics.h defines it: sorted 0, 1, 1, 2, 8 mm, h = 0.9 * 4 = 3.6, so
  // 2 + 0.6 * (8 - 2) = 5.6 mm.
  EXPECT_NEAR(s.p90_position, 0.0056, 1e-12);
}

TEST(PoseSpreadTest, YawIsMeasuredModuloTheObjectsSymmetry) {
  // A box's x axis is defined up to a half turn: 190 deg is 10 deg.
  std::vector<Pose> poses;
  for (double y : {10.0, 12.0, 8.0, 190.0, 11.0}) poses.push_back(makePose(0, 0, 0, 0, 0, y * kDeg));
  std::vector<double> pos, yaw;
  appendSpread(poses, Eigen::Vector3d::UnitZ(), M_PI, &pos, &yaw);
  ASSERT_EQ(yaw.size(), 5u);
  EXPECT_NEAR(yaw[0], 0.0, 1e-9);
  EXPECT_NEAR(yaw[1], 2.0, 1e-9);
  EXPECT_NEAR(yaw[2], 2.0, 1e-9);
  EXPECT_NEAR(yaw[3], 0.0, 1e-9);
  EXPECT_NEAR(yaw[4], 1.0, 1e-9);
  // Without the symmetry the half-turned one is 180 deg off.
  yaw.clear();
  appendSpread(poses, Eigen::Vector3d::UnitZ(), 2 * M_PI, &pos, &yaw);
  EXPECT_GT(yaw[3], 170.0);
}

TEST(PoseSpreadTest, ConstantOffsetOfTheTruthDoesNotEnter) {
  // The same landmark seen through a truth that is off by a constant transform: the spread
  // is that of the landmarks alone.
  std::vector<Pose> a, b;
  const Pose offset = makePose(0.007, -0.003, 0.002, 0, 0, 0.05);
  for (double x : {0.0, 0.001, 0.004}) {
    a.push_back(makePose(x, 0, 0, 0, 0, 0.1 * x));
    b.push_back(offset * makePose(x, 0, 0, 0, 0, 0.1 * x));
  }
  std::vector<double> pa, ya, pb, yb;
  appendSpread(a, Eigen::Vector3d::UnitZ(), M_PI, &pa, &ya);
  appendSpread(b, Eigen::Vector3d::UnitZ(), M_PI, &pb, &yb);
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_NEAR(pa[i], pb[i], 1e-12);
    EXPECT_NEAR(ya[i], yb[i], 1e-9);
  }
}

}  // namespace
}  // namespace pbd::datasets
