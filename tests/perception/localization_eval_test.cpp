// End to end on a tiny generated set: render, write, read back, segment, refine, score.
#include <filesystem>

#include "pbd/datasets/localization_eval.h"
#include "pbd/datasets/object_views.h"
#include "util/test_util.h"

namespace pbd::datasets {
namespace {

TEST(ObjectViews, SameSeedSameFilesAndTheEvaluationRuns) {
  test::TempDir a, b;
  ASSERT_THAT(writeObjectViews(21, 3, a.path().string()), IsOk());
  ASSERT_THAT(writeObjectViews(21, 3, b.path().string()), IsOk());
  for (const char* f : {"view_0000.pcd", "view_0002.json"})
    EXPECT_EQ(test::readFile(a.file(f)), test::readFile(b.file(f))) << f;
  std::vector<GtView> views;
  ASSERT_THAT(readGtViews(a.path().string(), &views), IsOk());
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[2].demonstration_view, "view_0000");
  LocalizationReport r;
  ASSERT_THAT(evaluateLocalization(a.path().string(), {}, &r), IsOk());
  EXPECT_EQ(r.views, 3);
  // Measured on this set (`pbd dataset objects --seed 21 --views 3 DIR && pbd
  // eval-localization DIR`): 12/12 objects found, 8 object views scored, median position
  // error 0.29 mm with ICP and 1.16 mm for the box centre. The bounds allow one object
  // missed and twice the measured medians; ICP must stay ahead of the box centre.
  EXPECT_EQ(r.objects_present, 12);
  EXPECT_GE(r.objects_found, 11);
  EXPECT_GE(r.icp.count, 7);
  EXPECT_LT(r.icp.median_position, 0.0006);
  EXPECT_LT(r.box_center.median_position, 0.0024);
  EXPECT_LT(r.icp.median_position, r.box_center.median_position);
}

TEST(ObjectViews, BadDirectoryIsAClearError) {
  LocalizationReport r;
  EXPECT_THAT(evaluateLocalization("/nonexistent/dir", {}, &r), IsErrorWith(::testing::HasSubstr("/nonexistent/dir")));
  test::TempDir d;
  EXPECT_THAT(evaluateLocalization(d.path().string(), {}, &r), IsErrorWith(::testing::HasSubstr("no ground-truth")));
  // Bad options are one clear error before any view is read, not every object missed.
  LocalizationEvalOptions bad;
  bad.segmentation.fine_model_grid = -1;
  EXPECT_THAT(evaluateLocalization(d.path().string(), bad, &r), IsErrorWith(::testing::HasSubstr("fine_model_grid")));
  bad = {};
  bad.refinement.max_iterations = 0;
  EXPECT_THAT(evaluateLocalization(d.path().string(), bad, &r), IsErrorWith(::testing::HasSubstr("max_iterations")));
}

}  // namespace
}  // namespace pbd::datasets
