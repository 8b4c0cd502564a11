// Own recordings (datasets/recorded_views.h): PCD clouds and a poses file score as the same
// views in the BOP layout do, and bad files are refused naming the view and the field.
#include "pbd/datasets/recorded_views.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "datasets/synthetic_bop.h"
#include "pbd/datasets/bop_eval.h"
#include "util/test_util.h"

namespace pbd::datasets {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

nlohmann::json rowMajor(const Pose& p) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(p.matrix()(r, c));
  return m;
}

class RecordedViewsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_.views = 4;
    test::writeSyntheticBop(bop_.path().string(), &scene_);
    ASSERT_THAT(readBopDataset(bop_.path().string(), {}, &bop_data_), IsOk());
    // The same views as PCD clouds (camera frame, metres) with a poses file.
    test::writeBoxPly(own_.file("box.ply"), scene_.box_size, 1.0);
    file_ = {{"format", "pbd-recorded-views"},
             {"version", 1},
             {"intrinsics", {{"width", 640}, {"height", 480}, {"fx", 525.0}, {"fy", 525.0}, {"cx", 319.5}, {"cy", 239.5}}},
             {"models", {{"1", "box.ply"}}},
             {"views", nlohmann::json::array()}};
    for (std::size_t v = 0; v < bop_data_.views.size(); ++v) {
      perception::PointCloud cloud;
      ASSERT_THAT(loadBopDepth(bop_data_.views[v], &cloud), IsOk());
      const std::string name = "view_" + std::to_string(v) + ".pcd";
      ASSERT_THAT(perception::writePcd(own_.file(name), cloud), IsOk());
      file_["views"].push_back(
          {{"cloud", name},
           {"T_world_camera", rowMajor(scene_.T_world_camera[v])},
           {"objects", {{{"id", 1}, {"T_camera_object", rowMajor(bop_data_.views[v].instances[0].T_camera_model)}}}}});
    }
  }
  void save() { test::writeFile(own_.file("views.json"), file_.dump(1)); }
  test::TempDir bop_, own_;
  test::SyntheticBopScene scene_;
  BopDataset bop_data_;
  nlohmann::json file_;
};

TEST_F(RecordedViewsTest, ScoresAsTheSameViewsInTheBopLayout) {
  save();
  BopDataset own;
  ASSERT_THAT(readRecordedViews(own_.file("views.json"), &own), IsOk());
  ASSERT_EQ(own.views.size(), 4u);
  BopEvalOptions opt;
  opt.demonstration_every = 2;
  BopEvalReport from_bop, from_own;
  ASSERT_THAT(evaluateBop(bop_data_, opt, &from_bop), IsOk());
  opt.load_cloud = loadRecordedCloud;
  ASSERT_THAT(evaluateBop(own, opt, &from_own), IsOk());
  EXPECT_EQ(from_own.found_alone, 4);
  ASSERT_EQ(from_own.records.size(), from_bop.records.size());
  for (std::size_t i = 0; i < from_own.records.size(); ++i) {
    EXPECT_NEAR(from_own.records[i].position_error, from_bop.records[i].position_error, 1e-6);
    EXPECT_NEAR(from_own.records[i].visible_fraction, from_bop.records[i].visible_fraction, 1e-9);
  }
  ASSERT_EQ(from_own.groups.size(), 1u);
  EXPECT_EQ(from_own.groups[0].icp_pairs, from_bop.groups[0].icp_pairs);
}

TEST_F(RecordedViewsTest, RefusesAnUnknownObjectAndAMissingCloud) {
  file_["views"][2]["objects"][0]["id"] = 5;
  save();
  BopDataset own;
  EXPECT_THAT(readRecordedViews(own_.file("views.json"), &own),
              IsErrorWith(AllOf(HasSubstr("views.json view 2 object 0"), HasSubstr("unknown object id 5"))));
  file_["views"][2]["objects"][0]["id"] = 1;
  file_["views"][1]["cloud"] = "nowhere.pcd";
  save();
  EXPECT_THAT(readRecordedViews(own_.file("views.json"), &own),
              IsErrorWith(AllOf(HasSubstr("view 1"), HasSubstr("nowhere.pcd not found"))));
  file_["views"][1]["cloud"] = "view_1.pcd";
  file_["views"][0]["T_world_camera"][0] = 3.0;
  save();
  EXPECT_THAT(readRecordedViews(own_.file("views.json"), &own),
              IsErrorWith(AllOf(HasSubstr("view 0"), HasSubstr("'T_world_camera' is not a rigid transform"))));
  EXPECT_TRUE(own.views.empty());
}

}  // namespace
}  // namespace pbd::datasets
