// The segmentation on generated scenes of each failure class of a tabletop segmentation
// (sim/segmentation_scenes.h: stacked, touching, occluded, grazing, cluttered), scored against the
// scenes' exact per-point labels as `pbd eval-segmentation` scores them. The scenes are
// from the development set (seed 1, the set the segmentation's rules were chosen on);
// the held-out set (seed 2) is scored in docs/results.md, not here.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <utility>

#include "pbd/datasets/segmentation_scenes.h"
#include "pbd/perception/segmentation.h"
#include "pbd/perception/segmentation_eval.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

// The development set: 10 scenes of each class.
const std::vector<sim::SegmentationScene>& developmentScenes() {
  static const std::vector<sim::SegmentationScene> scenes = sim::planSegmentationScenes(1, 10);
  return scenes;
}

// The development set of the vote minimum (stages.h, kMinConvexJoinVotes): seed 5, 10
// scenes of each class.
const std::vector<sim::SegmentationScene>& voteDevelopmentScenes() {
  static const std::vector<sim::SegmentationScene> scenes = sim::planSegmentationScenes(5, 10);
  return scenes;
}

const sim::SegmentationScene& scene(const std::string& name, const std::vector<sim::SegmentationScene>& set) {
  for (const auto& s : set)
    if (s.name == name) return s;
  ADD_FAILURE() << "no scene " << name;
  return set.front();
}
const sim::SegmentationScene& scene(const std::string& name) { return scene(name, developmentScenes()); }

// Segments the scene's cloud in its camera frame (no robot: the table is the dominant
// plane, as for recorded mOSD clouds) and scores it by whole objects.
SceneScore segmentAndScore(const sim::SegmentationScene& s) {
  const PointCloud cloud = datasets::renderLabelledScene(s);
  const SegmentationResult r = segmentTabletop(cloud, std::nullopt, {}, s.name);
  EXPECT_THAT(r.status, IsOk());
  SegmentationScoreOptions opt;
  opt.merge_object_parts = true;
  SceneScore score;
  EXPECT_THAT(scoreSegmentation(cloud, r, s.name, opt, &score), IsOk());
  return score;
}

void expectEachObjectFoundOnce(const std::string& name,
                               const std::vector<sim::SegmentationScene>& set = developmentScenes()) {
  SCOPED_TRACE(name);
  const sim::SegmentationScene& s = scene(name, set);
  const SceneScore score = segmentAndScore(s);
  EXPECT_EQ(score.objects_present, static_cast<int>(s.scene.objects.size()));
  EXPECT_EQ(score.objects_found_once, score.objects_present);
  EXPECT_EQ(score.under_segmented, 0);
  EXPECT_EQ(score.over_segmented, 0);
  EXPECT_EQ(score.false_clusters, 0);
  EXPECT_GE(score.point_precision, 0.95);
  EXPECT_GE(score.point_recall, 0.95);
}

TEST(SegmentationScenes, SameSeedSameScenesAndEveryObjectLabelled) {
  const auto again = sim::planSegmentationScenes(1, 10);
  ASSERT_EQ(again.size(), developmentScenes().size());
  ASSERT_EQ(again.size(), 50u);
  for (std::size_t i = 0; i < again.size(); ++i) {
    EXPECT_EQ(again[i].name, developmentScenes()[i].name);
    EXPECT_TRUE(again[i].T_base_camera.isApprox(developmentScenes()[i].T_base_camera));
  }
  // Every object of a scene is seen and carries its own label; the table is label 1.
  for (const char* name : {"stacked_000", "touching_000", "occluded_000", "grazing_000", "cluttered_000"}) {
    SCOPED_TRACE(name);
    const sim::SegmentationScene& s = scene(name);
    std::vector<int> visible;
    const PointCloud cloud = datasets::renderLabelledScene(s, &visible);
    ASSERT_EQ(cloud.labels.size(), cloud.size());
    std::set<std::uint32_t> labels(cloud.labels.begin(), cloud.labels.end());
    EXPECT_TRUE(labels.count(1));
    for (std::size_t k = 0; k < s.scene.objects.size(); ++k) {
      EXPECT_TRUE(labels.count(datasets::segmentationLabel(static_cast<int>(k)))) << "object " << k;
      EXPECT_GT(visible[k], 200) << "object " << k;
    }
  }
}

TEST(SegmentationScenes, StackedObjectsRestOnEachOther) {
  for (const auto& s : developmentScenes()) {
    if (s.kind != sim::SegmentationClass::kStacked) continue;
    SCOPED_TRACE(s.name);
    // The pile: object k + 1 stands on object k's top (the last object stands apart).
    const auto& o = s.scene.objects;
    ASSERT_GE(o.size(), 2u);
    const double top0 = o[0].pose.translation().z() + 0.5 * o[0].size.z();
    EXPECT_NEAR(o[1].pose.translation().z() - 0.5 * o[1].size.z(), top0, 1e-9);
  }
}

// The cluttered scenes come after the four other classes' (interleaved as before), so a
// seed's scenes of those classes keep their names and places in the set.
TEST(SegmentationScenes, ClutteredScenesComeAfterTheOtherClasses) {
  const auto& dev = developmentScenes();
  ASSERT_EQ(dev.size(), 50u);
  const char* order[] = {"stacked", "touching", "occluded", "grazing"};
  for (int i = 0; i < 40; ++i) EXPECT_STREQ(sim::toString(dev[i].kind), order[i % 4]) << dev[i].name;
  for (int i = 40; i < 50; ++i) EXPECT_EQ(dev[i].kind, sim::SegmentationClass::kCluttered) << dev[i].name;
}

// The footprint of an object on the table as a polygon (boxes: 4 corners, round shapes:
// 64 points on the circle), for the gap test below, written apart from the generator's.
std::vector<Eigen::Vector2d> outline(const sim::SceneObject& o) {
  std::vector<Eigen::Vector2d> pts;
  const Eigen::Vector2d c = o.pose.translation().head<2>();
  const Eigen::Vector2d ax = o.pose.rotation().col(0).head<2>().normalized(), ay(-ax.y(), ax.x());
  if (o.shape == sim::Shape::kBox) {
    for (const auto& [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})  // in turn around the box
      pts.push_back(c + 0.5 * sx * o.size.x() * ax + 0.5 * sy * o.size.y() * ay);
  } else {
    for (int k = 0; k < 64; ++k)
      pts.push_back(c + 0.5 * o.size.x() * Eigen::Vector2d(std::cos(k * M_PI / 32), std::sin(k * M_PI / 32)));
  }
  return pts;
}

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (a + t * (b - a) - p).norm();
}

// The gap between two convex footprints: 0 when a vertex of one is inside the other or
// edges cross (not possible for separated outlines), else the least vertex-edge distance.
double separation(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  auto inside = [](const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& P) {
    const Eigen::Vector2d c = std::accumulate(P.begin(), P.end(), Eigen::Vector2d(0, 0)) / double(P.size());
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Eigen::Vector2d e = P[(i + 1) % P.size()] - P[i], nrm(e.y(), -e.x());
      if (nrm.dot(p - P[i]) * nrm.dot(c - P[i]) < 0) return false;
    }
    return true;
  };
  double d = 1e9;
  for (const auto* p : {&a, &b}) {
    const auto& P = *p;
    const auto& Q = p == &a ? b : a;
    for (const auto& q : Q) {
      if (inside(q, P)) return 0.0;
      for (std::size_t i = 0; i < P.size(); ++i) d = std::min(d, segmentDistance(q, P[i], P[(i + 1) % P.size()]));
    }
  }
  return d;
}

TEST(SegmentationScenes, ClutteredScenesPackNineObjectsCloseTogether) {
  int scenes = 0;
  for (const auto& s : developmentScenes()) {
    if (s.kind != sim::SegmentationClass::kCluttered) continue;
    SCOPED_TRACE(s.name);
    ++scenes;
    const auto& o = s.scene.objects;
    ASSERT_EQ(o.size(), 9u);
    const double table_top = s.scene.table.pose.translation().z();
    for (std::size_t k = 0; k < o.size(); ++k) {
      EXPECT_NEAR(o[k].pose.translation().z() - 0.5 * o[k].size.z(), table_top, 1e-9) << "object " << k;
      EXPECT_LE(std::max(o[k].size.x(), o[k].size.y()), 0.16 + 1e-9) << "object " << k;
      // No two closer than 5 mm, and every object after the first within 3 cm of one placed
      // before it. The generator measures round footprints as inscribed 24-gons, up to
      // 0.86% of the radius inside the circle (0.7 mm at the largest, 8 cm): the true gap
      // may be that much less than the 5 mm it kept.
      // Round footprints are 64-gons here (within 0.1 mm of the circle).
      double nearest_before = 1e9;
      for (std::size_t q = 0; q < o.size(); ++q) {
        if (q == k) continue;
        const double gap = separation(outline(o[k]), outline(o[q]));
        EXPECT_GE(gap, 0.005 - 0.0008) << "objects " << k << " and " << q;
        if (q < k) nearest_before = std::min(nearest_before, gap);
      }
      if (k > 0) {
        EXPECT_LE(nearest_before, 0.03 + 0.0002) << "object " << k;
      }
    }
  }
  EXPECT_EQ(scenes, 10);
}

TEST(SegmentationScenes, GrazingSideIsSeenNearlyEdgeOn) {
  for (const auto& s : developmentScenes()) {
    if (s.kind != sim::SegmentationClass::kGrazing) continue;
    SCOPED_TRACE(s.name);
    ASSERT_EQ(s.scene.objects.size(), 1u);
    const sim::SceneObject& box = s.scene.objects[0];
    const Eigen::Vector3d ray = (box.pose.translation() - s.T_base_camera.translation()).normalized();
    // The most oblique of the four sides that face the sensor.
    double worst = 0;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d n = box.pose.rotation() * Eigen::Vector3d(std::cos(k * M_PI / 2), std::sin(k * M_PI / 2), 0);
      if (n.dot(-ray) > 0) worst = std::max(worst, std::acos(n.dot(-ray)) * 180 / M_PI);
    }
    EXPECT_GE(worst, 70.0);
    EXPECT_LE(worst, 86.0);
  }
}

// Each class: scenes whose every object must be found once. Stacked_001 (a cylinder on a
// cylinder) and touching_005 (a cylinder and boxes in a row) were merged before the
// same-object and step votes (stages.h).
// Disabled: the step and same-object votes between faces that split these scenes also
// lost the real tray of bop_tabletop_d435 in 7 of its 83 views
// (BopRealDataTest.TabletopTrayIsFoundInAtLeast98PercentOfTheViewsThatSeeIt: 76 of 83), so
// they are not in the segmentation; these two classes are still merged. docs/results.md.
TEST(SegmentationScenes, DISABLED_StackedObjectsAreFoundOnceEach) {
  for (const char* name : {"stacked_000", "stacked_001", "stacked_002"}) expectEachObjectFoundOnce(name);
}

// Disabled for the same reason as the stacked scenes above.
TEST(SegmentationScenes, DISABLED_TouchingRowsAreFoundOnceEach) {
  for (const char* name : {"touching_001", "touching_005", "touching_008"}) expectEachObjectFoundOnce(name);
}

// A pile whose objects touch in the voxel graph along a short stretch: their faces' few
// boundary votes no longer merge them (kMinConvexJoinVotes; without it pbd
// eval-segmentation of this scene finds one cluster of two objects).
TEST(SegmentationScenes, ObjectsTouchingAlongAShortStretchAreFoundOnceEach) {
  expectEachObjectFoundOnce("stacked_008", voteDevelopmentScenes());
}

TEST(SegmentationScenes, ObjectsBehindObjectsAreFoundOnceEach) {
  for (const char* name : {"occluded_000", "occluded_001", "occluded_002"}) expectEachObjectFoundOnce(name);
}

TEST(SegmentationScenes, BoxesSeenAtAGrazingAngleStayWhole) {
  for (const char* name : {"grazing_000", "grazing_001", "grazing_002"}) expectEachObjectFoundOnce(name);
}

}  // namespace
}  // namespace pbd::perception
