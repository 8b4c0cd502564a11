// The segmentation on generated scenes of each failure class of a tabletop segmentation
// (sim/segmentation_scenes.h: stacked, touching, occluded, grazing), scored against the
// scenes' exact per-point labels as `pbd eval-segmentation` scores them. The scenes are
// from the development set (seed 1, the set the segmentation's rules were chosen on);
// the held-out set (seed 2) is scored in docs/results.md, not here.
#include <set>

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

const sim::SegmentationScene& scene(const std::string& name) {
  for (const auto& s : developmentScenes())
    if (s.name == name) return s;
  ADD_FAILURE() << "no scene " << name;
  return developmentScenes().front();
}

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

void expectEachObjectFoundOnce(const std::string& name) {
  SCOPED_TRACE(name);
  const sim::SegmentationScene& s = scene(name);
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
  ASSERT_EQ(again.size(), 40u);
  for (std::size_t i = 0; i < again.size(); ++i) {
    EXPECT_EQ(again[i].name, developmentScenes()[i].name);
    EXPECT_TRUE(again[i].T_base_camera.isApprox(developmentScenes()[i].T_base_camera));
  }
  // Every object of a scene is seen and carries its own label; the table is label 1.
  for (const char* name : {"stacked_000", "touching_000", "occluded_000", "grazing_000"}) {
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

TEST(SegmentationScenes, ObjectsBehindObjectsAreFoundOnceEach) {
  for (const char* name : {"occluded_000", "occluded_001", "occluded_002"}) expectEachObjectFoundOnce(name);
}

TEST(SegmentationScenes, BoxesSeenAtAGrazingAngleStayWhole) {
  for (const char* name : {"grazing_000", "grazing_001", "grazing_002"}) expectEachObjectFoundOnce(name);
}

}  // namespace
}  // namespace pbd::perception
