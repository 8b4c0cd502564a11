// Symmetry of object landmarks about the table normal and the resolution of a seen
// landmark's yaw to the symmetry-equivalent nearest its demonstration yaw
// (execution/landmark_symmetry.h): on made-up landmarks, then on what the head Kinect
// really sees of the catalogue's objects.
#include "pbd/execution/landmark_symmetry.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"
#include "pbd/sim/depth_camera.h"
#include "pbd/sim/object_scenes.h"
#include "pbd/sim/pr2_camera.h"
#include "util/test_util.h"

namespace pbd {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Points on the top and the outline of an object, in its landmark frame: a disc of
// diameter `d` (round) or a w x l rectangle, on a 4 mm grid (segmentation's voxel).
std::vector<Eigen::Vector3f> topPoints(double w, double l, bool round) {
  std::vector<Eigen::Vector3f> out;
  const int nx = static_cast<int>(std::round(w / 0.004)), ny = static_cast<int>(std::round(l / 0.004));
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j) {
      const double x = -w / 2 + i * w / nx, y = -l / 2 + j * l / ny;
      if (round && std::hypot(x / (w / 2), y / (l / 2)) > 1.0 + 1e-9) continue;
      out.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.01f);
    }
  return out;
}

Landmark object(const std::string& name, const Pose& pose, double w, double l, bool round) {
  return makeObjectLandmark(name, pose, {w, l, 0.05}, topPoints(w, l, round));
}

// The yaw (deg) of a landmark's x axis about base z.
double yawDeg(const Pose& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)) / kDeg; }

// Angle difference wrapped to (-180, 180].
double wrapDeg(double a) {
  a = std::remainder(a, 360.0);
  return a <= -180.0 ? a + 360.0 : a;
}

TEST(LandmarkSymmetry, ClassifiesBySquarenessAndFill) {
  const Pose at = makePose(0.6, 0.1, 0.75, 0, 0, 0.4);
  EXPECT_EQ(yawSymmetry(object("snack box", at, 0.10, 0.045, false)), YawSymmetry::kHalfTurn);
  EXPECT_EQ(yawSymmetry(object("block", at, 0.05, 0.05, false)), YawSymmetry::kQuarterTurn);
  EXPECT_EQ(yawSymmetry(object("plate", at, 0.22, 0.22, true)), YawSymmetry::kContinuous);
  EXPECT_EQ(yawSymmetry(object("cup", at, 0.08, 0.08, true)), YawSymmetry::kContinuous);
  // An ellipse is not a square footprint: its half turn only.
  EXPECT_EQ(yawSymmetry(object("oval dish", at, 0.20, 0.12, true)), YawSymmetry::kHalfTurn);
  // Fill: a disc covers pi/4 of its square, a grid rectangle nearly all of it.
  EXPECT_NEAR(footprintFill(object("plate", at, 0.22, 0.22, true)), M_PI / 4, 0.03);
  EXPECT_GT(footprintFill(object("block", at, 0.05, 0.05, false)), 0.95);
  // Too few points to judge roundness: a square is a box.
  Landmark few = makeObjectLandmark("cup", at, {0.08, 0.08, 0.1}, {Eigen::Vector3f::Zero()});
  EXPECT_EQ(footprintFill(few), -1.0);
  EXPECT_EQ(yawSymmetry(few), YawSymmetry::kQuarterTurn);
  // Not objects: no symmetry.
  EXPECT_EQ(yawSymmetry(makeMarkerLandmark("tag", at, 3)), YawSymmetry::kNone);
  EXPECT_EQ(yawSymmetry(baseLandmark()), YawSymmetry::kNone);
  // The pair: the demonstration's word, the seen one's on roundness when the demo has no points.
  EXPECT_EQ(pairSymmetry(few, object("cup", at, 0.08, 0.08, true)), YawSymmetry::kContinuous);
  EXPECT_EQ(pairSymmetry(object("cup", at, 0.08, 0.08, true), few), YawSymmetry::kContinuous);
  EXPECT_EQ(pairSymmetry(makeMarkerLandmark("tag", at, 3), object("cup", at, 0.08, 0.08, true)), YawSymmetry::kNone);
}

TEST(LandmarkSymmetry, TurningKeepsTheObjectWhereItIs) {
  const Landmark box = object("snack box", makePose(0.6, 0.1, 0.75, 0, 0, 0.4), 0.10, 0.045, false);
  for (double turn : {M_PI, 0.5 * M_PI, -0.5 * M_PI, 0.3, 2.0}) {
    const Landmark t = turnLandmark(box, turn);
    EXPECT_NEAR(wrapDeg(yawDeg(t.pose) - yawDeg(box.pose)), wrapDeg(turn / kDeg), 1e-9);
    EXPECT_TRUE(t.pose.translation().isApprox(box.pose.translation()));
    ASSERT_EQ(t.points.size(), box.points.size());
    for (std::size_t i = 0; i < box.points.size(); i += 37)
      EXPECT_LT((t.pose * t.points[i].cast<double>() - box.pose * box.points[i].cast<double>()).norm(), 1e-6);
    // A quarter turn puts the length along the new x.
    const bool odd = std::abs(std::abs(turn) - 0.5 * M_PI) < 1e-9 || std::abs(turn - 2.0) < 1e-9;
    EXPECT_DOUBLE_EQ(t.dimensions.x(), odd ? box.dimensions.y() : box.dimensions.x()) << turn;
  }
}

TEST(LandmarkSymmetry, HalfTurnedBoxIsResolvedToTheDemonstrationYaw) {
  const Landmark demo = object("snack box", makePose(0.6, -0.2, 0.75, 0, 0, 89 * kDeg), 0.10, 0.045, false);
  // The same box seen as -89 deg (the default scene's snack box, 3 views of 8), and
  // moved a little: the frame half-turned back, nothing else changed.
  Landmark seen = object("object1", makePose(0.62, -0.18, 0.75, 0, 0, -89 * kDeg), 0.10, 0.045, false);
  YawResolution r;
  const Landmark resolved = resolveSymmetricYaw(demo, seen, yawSymmetry(demo), &r);
  EXPECT_EQ(r.symmetry, YawSymmetry::kHalfTurn);
  EXPECT_NEAR(std::abs(r.turn), M_PI, 1e-9);
  EXPECT_NEAR(wrapDeg(yawDeg(resolved.pose) - 91.0), 0.0, 1e-9);
  EXPECT_TRUE(resolved.pose.translation().isApprox(seen.pose.translation()));
  EXPECT_EQ(resolved.dimensions, seen.dimensions);
  // Seen at the demonstration's yaw: nothing to do.
  seen.pose = makePose(0.62, -0.18, 0.75, 0, 0, 80 * kDeg);
  EXPECT_POSE_NEAR(seen.pose, resolveSymmetricYaw(demo, seen, YawSymmetry::kHalfTurn, &r).pose);
  EXPECT_EQ(r.turn, 0.0);
}

TEST(LandmarkSymmetry, ARealTurnIsKept) {
  const Landmark demo = object("snack box", makePose(0.6, -0.2, 0.75, 0, 0, 10 * kDeg), 0.10, 0.045, false);
  // Turned 60 deg: seen at 70 deg, or as the same rectangle at -110 deg. Either way the
  // resolved frame is at 70: the 60 deg turn is the object's.
  for (double seen_yaw : {70.0, -110.0}) {
    const Landmark seen = object("object1", makePose(0.6, -0.2, 0.75, 0, 0, seen_yaw * kDeg), 0.10, 0.045, false);
    const Landmark resolved = resolveSymmetricYaw(demo, seen, YawSymmetry::kHalfTurn);
    EXPECT_NEAR(wrapDeg(yawDeg(resolved.pose) - 70.0), 0.0, 1e-9) << seen_yaw;
  }
  // Turned 90 deg: both quarter-turned frames are the same rectangle; the step turns 90.
  const Landmark quarter = object("object1", makePose(0.6, -0.2, 0.75, 0, 0, 100 * kDeg), 0.10, 0.045, false);
  const double d = wrapDeg(yawDeg(resolveSymmetricYaw(demo, quarter, YawSymmetry::kHalfTurn).pose) - 10.0);
  EXPECT_NEAR(std::abs(d), 90.0, 1e-9);
  // A square block turned 30 deg keeps its 30 deg (seen as 30 + any quarter turn).
  const Landmark block = object("block", makePose(0.6, 0, 0.75, 0, 0, 0), 0.05, 0.05, false);
  for (double q : {0.0, 90.0, 180.0, -90.0}) {
    const Landmark seen = object("object2", makePose(0.6, 0, 0.75, 0, 0, (30.0 + q) * kDeg), 0.05, 0.05, false);
    YawResolution r;
    const Landmark resolved = resolveSymmetricYaw(block, seen, yawSymmetry(block), &r);
    EXPECT_EQ(r.symmetry, YawSymmetry::kQuarterTurn);
    EXPECT_NEAR(wrapDeg(yawDeg(resolved.pose) - 30.0), 0.0, 1e-9) << q;
  }
}

TEST(LandmarkSymmetry, ARoundObjectKeepsTheDemonstrationYawAndTheSeenPosition) {
  const Landmark demo = object("plate", makePose(0.68, 0, 0.72, 0, 0, 25 * kDeg), 0.22, 0.22, true);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> yaw(-180.0, 180.0);
  for (int i = 0; i < 20; ++i) {
    const Pose at = makePose(0.66, 0.03, 0.72, 0, 0, yaw(rng) * kDeg);
    const Landmark seen = object("object3", at, 0.22, 0.22, true);
    YawResolution r;
    const Landmark resolved = resolveSymmetricYaw(demo, seen, yawSymmetry(demo), &r);
    EXPECT_EQ(r.symmetry, YawSymmetry::kContinuous);
    EXPECT_NEAR(wrapDeg(yawDeg(resolved.pose) - 25.0), 0.0, 1e-9);
    EXPECT_TRUE(resolved.pose.translation().isApprox(at.translation()));
  }
}

TEST(LandmarkSymmetry, OptionsAreChecked) {
  pbd::test::expectOptionChecked(SymmetryOptions{}, [](SymmetryOptions& o) { o.square_tolerance = -0.01; },
                                 "square_tolerance");
  pbd::test::expectOptionChecked(SymmetryOptions{}, [](SymmetryOptions& o) { o.round_max_fill = 0.0; },
                                 "round_max_fill");
  pbd::test::expectOptionChecked(SymmetryOptions{}, [](SymmetryOptions& o) { o.min_shape_points = 2; },
                                 "min_shape_points");
}

// What the head Kinect sees: generated views of the object catalogue (4 objects a
// table, moved and turned, several viewpoints; sim/object_scenes.h), segmented as at
// execution. Every landmark matched to its object must get the object's symmetry
// (SceneObject::yawSymmetry, the scene's truth). Also prints the measured width-length
// gaps and fills the defaults of SymmetryOptions were chosen against (there from 96
// views; 48 here to keep the test short).
TEST(LandmarkSymmetry, TheHeadKinectsViewsOfTheCatalogueGetTheirObjectsSymmetry) {
  const std::vector<sim::PlannedView> views = sim::planObjectViews(7, 48);
  ASSERT_EQ(views.size(), 48u);
  const SymmetryOptions options;
  std::map<std::string, std::pair<int, int>> per_kind;  // kind -> (right, total)
  std::map<std::string, std::array<double, 4>> ranges;  // kind -> gap min/max, fill min/max
  int right = 0, total = 0;
  for (const auto& v : views) {
    const sim::DepthFrame f = sim::renderDepth(v.scene, v.T_base_camera, sim::SimCamera{}, sim::KinectNoise{}, v.render_seed);
    perception::PointCloud cloud;
    cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
    const perception::SegmentationResult seg = perception::segmentTabletop(cloud, v.T_base_camera);
    ASSERT_TRUE(seg.status.ok()) << v.name << ": " << seg.status.message();
    for (const auto& o : v.scene.objects) {
      // The landmark whose centre is nearest the object's (in the table plane), within 4 cm.
      const perception::ObjectCluster* best = nullptr;
      double best_d = 0.04;
      for (const auto& c : seg.objects) {
        const double d = (c.landmark.pose.translation() - o.pose.translation()).head<2>().norm();
        if (d < best_d) best_d = d, best = &c;
      }
      if (!best) continue;  // not found (occluded, or out of view): not this test's business
      const int truth = o.yawSymmetry();
      const YawSymmetry expected =
          truth == 0 ? YawSymmetry::kContinuous : truth == 4 ? YawSymmetry::kQuarterTurn : YawSymmetry::kHalfTurn;
      const YawSymmetry got = yawSymmetry(best->landmark, options);
      const Eigen::Vector3d& d = best->landmark.dimensions;
      const double gap = std::abs(d.x() - d.y()), fill = footprintFill(best->landmark, options);
      auto& r = ranges.try_emplace(o.kind, std::array<double, 4>{1e9, -1e9, 1e9, -1e9}).first->second;
      r = {std::min(r[0], gap), std::max(r[1], gap), std::min(r[2], fill), std::max(r[3], fill)};
      auto& k = per_kind[o.kind];
      ++k.second, ++total;
      if (got == expected) ++k.first, ++right;
      else
        ADD_FAILURE() << v.name << " " << o.kind << ": " << toString(got) << " instead of " << toString(expected)
                      << " (width " << d.x() << ", length " << d.y() << ", fill " << fill << ")";
    }
  }
  for (const auto& [kind, k] : per_kind) {
    const auto& r = ranges[kind];
    std::printf("%-9s %2d/%2d right; |width - length| %.4f..%.4f m; fill %.3f..%.3f\n", kind.c_str(), k.first,
                k.second, r[0], r[1], r[2], r[3]);
  }
  RecordProperty("right", std::to_string(right) + "/" + std::to_string(total));
  EXPECT_GE(total, 150) << "too few objects found to say anything";
}

}  // namespace
}  // namespace pbd
