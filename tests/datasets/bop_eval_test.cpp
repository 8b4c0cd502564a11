// The localization evaluation on recorded views (datasets/bop_eval.h), on a BOP scene pbd
// writes itself (noise-free depth of one box on a table, known poses).
#include "pbd/datasets/bop_eval.h"

#include <gtest/gtest.h>

#include "datasets/synthetic_bop.h"
#include "pbd/datasets/bop_eval_svg.h"
#include "util/test_util.h"

namespace pbd::datasets {
namespace {

class BopEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_.views = 6;
    test::writeSyntheticBop(dir_.path().string(), &scene_);
    ASSERT_THAT(readBopDataset(dir_.path().string(), {}, &data_), IsOk());
  }
  test::TempDir dir_;
  test::SyntheticBopScene scene_;
  BopDataset data_;
};

TEST_F(BopEvalTest, FindsTheBoxAndScoresItAgainstItsGroundTruthBox) {
  BopEvalOptions opt;
  opt.demonstration_every = 3;  // images 1 and 4 are demonstrations
  BopEvalReport r;
  ASSERT_THAT(evaluateBop(data_, opt, &r), IsOk());
  EXPECT_EQ(r.views, 6);
  EXPECT_EQ(r.views_without_table, 0);
  EXPECT_EQ(r.present, 6);
  EXPECT_EQ(r.found_alone, 6);
  EXPECT_EQ(r.false_landmarks, 0);
  ASSERT_EQ(r.records.size(), 6u);
  for (const auto& x : r.records) {
    EXPECT_EQ(x.outcome, InstanceOutcome::kFoundAlone);
    EXPECT_GT(x.visible_fraction, 0.99);  // alone in the image, nothing hides it
    // 4 cm above the cut; the table plane is the one found in 1 mm depth steps (off by < 0.1 mm).
    EXPECT_NEAR(x.gt_height, 0.04, 1e-4);
    // Noise-free depth, 1 mm depth steps and 4 mm voxels: the box found is within a few
    // mm of the ground-truth box, and its yaw within a degree.
    EXPECT_LT(x.position_error, 0.004) << "image " << x.im_id;
    EXPECT_GE(x.yaw_error_deg, 0.0);
    EXPECT_LT(x.yaw_error_deg, 1.0);
  }
  ASSERT_EQ(r.groups.size(), 1u);
  const BopGroupSummary& g = r.groups[0];
  EXPECT_EQ(g.group, "1#0");
  EXPECT_EQ(g.views_found, 6);
  EXPECT_TRUE(g.yaw_scored);
  EXPECT_EQ(g.demonstration_views, 2);
  // Images 2, 3, 5, 6 aligned to the demonstrations in turn: 2 and 5 to 1, 3 and 6 to 4.
  EXPECT_EQ(g.icp_pairs, 4);
  EXPECT_EQ(g.icp_half_turned, 0);
  EXPECT_EQ(g.box_spread.count, 6);
  EXPECT_EQ(g.icp_spread.count, 4);
  EXPECT_LT(g.box_spread.p90_position, 0.004);
  EXPECT_LT(g.icp_spread.p90_position, 0.003);
  // One record per alignment, each against the demonstration's landmark carried by the
  // ground truth: noise-free views of a box that does not move put ICP within a few mm.
  ASSERT_EQ(r.icp_pairs.size(), 4u);
  const int demo_of[] = {0, 0, 1, 4, 0, 1, 4};  // by image id, see above
  for (const auto& p : r.icp_pairs) {
    EXPECT_EQ(p.group, "1#0");
    EXPECT_EQ(p.demo_im_id, demo_of[p.im_id]) << "image " << p.im_id;
    EXPECT_TRUE(p.refined) << "image " << p.im_id;
    EXPECT_LT(p.icp_error.norm(), 0.003) << "image " << p.im_id;
    EXPECT_GE(p.icp_yaw_deg, 0.0);
    EXPECT_LT(p.icp_yaw_deg, 1.0) << "image " << p.im_id;
    EXPECT_LT(p.icp_turn_deg, 1.0) << "image " << p.im_id;  // not the half turn
    EXPECT_GT(p.points, 10);
    // The cameras stand on an arc about the box, 1.2 rad over the 6 views (synthetic_bop.cpp).
    EXPECT_NEAR(p.view_azimuth_deg, std::abs(p.im_id - p.demo_im_id) * 1.2 / 5 * 180 / M_PI, 0.5);
    EXPECT_GT(p.dimensions.x(), 0.0);
  }
  const std::string svg = spreadSvg(r, "synthetic");
  EXPECT_THAT(svg, ::testing::HasSubstr("scene 1: 1#0"));
  EXPECT_THAT(svg, ::testing::HasSubstr("yaw spread"));
}

// A box looks the same turned by half a turn about its vertical axis: ground truth given so
// in two views (not demonstrations) leaves every landmark where it was, and the alignments
// to those views end a half turn from that truth, which the yaw spread (modulo a half turn)
// does not show and the half-turn count does.
TEST_F(BopEvalTest, AlignmentsEndingAHalfTurnFromTheTruthAreCounted) {
  for (auto& v : data_.views)
    if (v.im_id == 5 || v.im_id == 6) v.instances[0].T_camera_model = v.instances[0].T_camera_model * makePose(0, 0, 0, 0, 0, M_PI);
  BopEvalOptions opt;
  opt.demonstration_every = 3;
  BopEvalReport r;
  ASSERT_THAT(evaluateBop(data_, opt, &r), IsOk());
  ASSERT_EQ(r.groups.size(), 1u);
  EXPECT_EQ(r.groups[0].icp_pairs, 4);
  EXPECT_EQ(r.groups[0].icp_half_turned, 2);
  for (const auto& p : r.icp_pairs) {
    const bool turned = p.im_id == 5 || p.im_id == 6;
    EXPECT_NEAR(p.icp_turn_deg, turned ? 180.0 : 0.0, 1.0) << "image " << p.im_id;
    EXPECT_LT(p.icp_yaw_deg, 1.0) << "image " << p.im_id;
    EXPECT_LT(p.icp_error.norm(), 0.003) << "image " << p.im_id;  // the box's centre: a half turn does not move it
  }
}

// A ground-truth pose moved off the object: the instance's box no longer overlaps the
// landmark, so it is missed and the landmark is false.
TEST_F(BopEvalTest, GroundTruthAwayFromTheObjectIsMissedAndTheLandmarkFalse) {
  for (auto& v : data_.views) v.instances[0].T_camera_model = v.instances[0].T_camera_model * makePose(0.3, 0, 0);
  BopEvalOptions opt;
  opt.refine = false;
  BopEvalReport r;
  ASSERT_THAT(evaluateBop(data_, opt, &r), IsOk());
  EXPECT_EQ(r.found_alone, 0);
  EXPECT_EQ(r.false_landmarks, 6);
}

TEST_F(BopEvalTest, OptionsAreChecked) {
  test::expectOptionChecked(BopEvalOptions{}, [](BopEvalOptions& o) { o.demonstration_every = 0; },
                            "demonstration_every");
  test::expectOptionChecked(BopEvalOptions{}, [](BopEvalOptions& o) { o.min_box_overlap = 0; }, "min_box_overlap");
  BopEvalOptions bad;
  bad.min_visible_fraction = 2;
  BopEvalReport r;
  EXPECT_THAT(evaluateBop(data_, bad, &r), IsErrorWith(::testing::HasSubstr("min_visible_fraction")));
}

}  // namespace
}  // namespace pbd::datasets

namespace pbd::datasets {
namespace {

// The real recorded sets of ../shared/data (their SOURCE.md): the detection targets.
TEST(BopRealDataTest, YcbvEveryHalfVisibleObjectAtLeast4cmTallIsFound) {
  PBD_REQUIRE_SHARED_DATA("bop_ycbv_sample");
  BopDataset d;
  ASSERT_THAT(readBopDataset(test::sharedDataDir() + "/bop_ycbv_sample", {}, &d), IsOk());
  BopEvalOptions opt;
  opt.refine = false;  // one view per scene: no consistency to score
  BopEvalReport r;
  ASSERT_THAT(evaluateBop(d, opt, &r), IsOk());
  EXPECT_EQ(r.views, 2);
  EXPECT_GT(r.tall_present, 0);
  EXPECT_EQ(r.tall_found, r.tall_present);
}

TEST(BopRealDataTest, TabletopTrayIsFoundInAtLeast98PercentOfTheViewsThatSeeIt) {
  PBD_REQUIRE_SHARED_DATA("bop_tabletop_d435");
  BopDataset d;
  ASSERT_THAT(readBopDataset(test::sharedDataDir() + "/bop_tabletop_d435", {}, &d), IsOk());
  ASSERT_EQ(d.views.size(), 104u);
  BopEvalOptions opt;
  opt.refine = false;
  BopEvalReport r;
  ASSERT_THAT(evaluateBop(d, opt, &r), IsOk());
  int present = 0, found = 0;
  for (const auto& x : r.records) {
    if (x.obj_id != 2 || x.outcome == InstanceOutcome::kNotPresent) continue;  // obj 2: the tray
    ++present;
    found += x.outcome != InstanceOutcome::kMissed;
  }
  EXPECT_GT(present, 50);
  EXPECT_GE(found, 0.98 * present) << found << " of " << present;
}

}  // namespace
}  // namespace pbd::datasets
