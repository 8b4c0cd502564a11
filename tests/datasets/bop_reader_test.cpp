// The BOP reader (datasets/bop.h): a dataset pbd writes itself reads back exactly, and every
// kind of bad input is refused with a message naming the file and the field.
#include "pbd/datasets/bop.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "datasets/synthetic_bop.h"
#include "util/test_util.h"

namespace pbd::datasets {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

nlohmann::json load(const std::string& path) { return nlohmann::json::parse(test::readFile(path)); }
void save(const std::string& path, const nlohmann::json& j) { test::writeFile(path, j.dump(1)); }

class BopReaderTest : public ::testing::Test {
 protected:
  void SetUp() override { test::writeSyntheticBop(dir_.path().string(), &scene_); }
  std::string scenePath(const std::string& f) const { return dir_.file("test/000001/" + f); }
  test::TempDir dir_;
  test::SyntheticBopScene scene_;
};

TEST_F(BopReaderTest, ReadsWhatWasWrittenInMetres) {
  BopDataset d;
  ASSERT_THAT(readBopDataset(dir_.path().string(), {}, &d), IsOk());
  ASSERT_EQ(d.views.size(), 3u);
  ASSERT_EQ(d.models.count(1), 1u);
  EXPECT_EQ(d.models.at(1).vertices.size(), 8u);
  EXPECT_EQ(d.models.at(1).triangles.size(), 12u);
  EXPECT_NEAR(d.models.at(1).vertices[7].x(), 0.06, 1e-9);  // 60 mm in the file
  for (std::size_t v = 0; v < d.views.size(); ++v) {
    EXPECT_EQ(d.views[v].im_id, static_cast<int>(v) + 1);
    ASSERT_TRUE(d.views[v].T_camera_world.has_value());
    EXPECT_POSE_NEAR(scene_.T_world_camera[v].inverse(), *d.views[v].T_camera_world, 1e-9, 1e-9);
    ASSERT_EQ(d.views[v].instances.size(), 1u);
    EXPECT_POSE_NEAR(scene_.T_world_camera[v].inverse() * scene_.T_world_object, d.views[v].instances[0].T_camera_model,
                     1e-9, 1e-9);
    EXPECT_DOUBLE_EQ(d.views[v].intrinsics.depth_scale, 1000.0);  // 1 mm per unit = 1000 units per metre
  }
  perception::PointCloud cloud;
  ASSERT_THAT(loadBopDepth(d.views[0], &cloud), IsOk());
  EXPECT_EQ(cloud.width, 640);
  EXPECT_EQ(cloud.height, 480);
  EXPECT_GT(cloud.countFinite(), 100000u);
}

// The two halves of a scene's views (tuning and held out) interleave over its image ids and
// together are every view.
TEST_F(BopReaderTest, ReadsTheEvenOrTheOddImagesOfEachScene) {
  auto ids = [&](BopReadOptions::Images images) {
    BopReadOptions o;
    o.images = images;
    BopDataset d;
    EXPECT_THAT(readBopDataset(dir_.path().string(), o, &d), IsOk());
    std::vector<int> out;
    for (const auto& v : d.views) out.push_back(v.im_id);
    return out;
  };
  EXPECT_EQ(ids(BopReadOptions::Images::kEven), std::vector<int>({2}));
  EXPECT_EQ(ids(BopReadOptions::Images::kOdd), std::vector<int>({1, 3}));
  EXPECT_EQ(ids(BopReadOptions::Images::kAll), std::vector<int>({1, 2, 3}));
  BopReadOptions::Images images = BopReadOptions::Images::kAll;
  EXPECT_TRUE(parseImages("odd", &images));
  EXPECT_EQ(images, BopReadOptions::Images::kOdd);
  EXPECT_FALSE(parseImages("half", &images));
  EXPECT_EQ(images, BopReadOptions::Images::kOdd);
}

TEST_F(BopReaderTest, RefusesAMissingField) {
  nlohmann::json cam = load(scenePath("scene_camera.json"));
  cam["2"].erase("cam_K");
  save(scenePath("scene_camera.json"), cam);
  BopDataset d;
  EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d),
              IsErrorWith(AllOf(HasSubstr("scene_camera.json: image 2"), HasSubstr("missing field 'cam_K'"))));
  EXPECT_TRUE(d.views.empty());
}

TEST_F(BopReaderTest, RefusesHalfACameraPose) {
  nlohmann::json cam = load(scenePath("scene_camera.json"));
  cam["1"].erase("cam_t_w2c");
  save(scenePath("scene_camera.json"), cam);
  BopDataset d;
  EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d), IsErrorWith(HasSubstr("'cam_t_w2c' is missing")));
}

TEST_F(BopReaderTest, RefusesAnUnknownObjectId) {
  nlohmann::json gt = load(scenePath("scene_gt.json"));
  gt["3"][0]["obj_id"] = 7;
  save(scenePath("scene_gt.json"), gt);
  BopDataset d;
  EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d),
              IsErrorWith(AllOf(HasSubstr("scene_gt.json: image 3 instance 0"), HasSubstr("unknown object id 7"),
                                HasSubstr("obj_000007.ply"))));
}

TEST_F(BopReaderTest, RefusesAnObjectIdBeyondSixDigits) {
  // From fuzz_bop (UBSan: 1e19 converted to int before it was checked).
  for (double bad : {1e19, -3.0, 2.5, 1e6}) {
    nlohmann::json gt = load(scenePath("scene_gt.json"));
    gt["3"][0]["obj_id"] = bad;
    save(scenePath("scene_gt.json"), gt);
    BopDataset d;
    EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d),
                IsErrorWith(AllOf(HasSubstr("scene_gt.json: image 3 instance 0"),
                                  HasSubstr("field 'obj_id' must be a whole number in 0..999999"))))
        << bad;
  }
}

TEST_F(BopReaderTest, RefusesARotationThatIsNotOne) {
  nlohmann::json gt = load(scenePath("scene_gt.json"));
  gt["1"][0]["cam_R_m2c"][0] = 2.0;
  save(scenePath("scene_gt.json"), gt);
  BopDataset d;
  EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d),
              IsErrorWith(AllOf(HasSubstr("image 1 instance 0"), HasSubstr("'cam_R_m2c' is not a rotation"))));
}

TEST_F(BopReaderTest, RefusesADepthImageOfTheWrongSize) {
  nlohmann::json cam = load(dir_.file("camera.json"));
  cam["width"] = 320;
  cam["height"] = 240;
  save(dir_.file("camera.json"), cam);
  BopDataset d;
  ASSERT_THAT(readBopDataset(dir_.path().string(), {}, &d), IsOk());
  perception::PointCloud cloud;
  EXPECT_THAT(loadBopDepth(d.views[0], &cloud),
              IsErrorWith(AllOf(HasSubstr("000001.png"), HasSubstr("640x480"), HasSubstr("320x240"))));
  EXPECT_TRUE(cloud.empty());
}

TEST_F(BopReaderTest, RefusesAnUnreadablePng) {
  test::writeFile(scenePath("depth/000002.png"), "\x89PNG\r\n\x1a\n this is not a PNG any more");
  BopDataset d;
  ASSERT_THAT(readBopDataset(dir_.path().string(), {}, &d), IsOk());
  perception::PointCloud cloud;
  EXPECT_THAT(loadBopDepth(d.views[1], &cloud),
              IsErrorWith(AllOf(HasSubstr("000002.png"), HasSubstr("not a readable image"))));
}

TEST_F(BopReaderTest, RefusesAMissingDepthImageAndAnUnknownScene) {
  std::filesystem::remove(scenePath("depth/000003.png"));
  BopDataset d;
  EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d),
              IsErrorWith(AllOf(HasSubstr("image 3"), HasSubstr("000003.png is missing"))));
  BopReadOptions only;
  only.scenes = {4};
  EXPECT_THAT(readBopDataset(dir_.path().string(), only, &d), IsErrorWith(HasSubstr("no scene 4")));
}

TEST_F(BopReaderTest, RefusesATruncatedModel) {
  const std::string ply = dir_.file("models/obj_000001.ply");
  std::string text = test::readFile(ply);
  test::writeFile(ply, text.substr(0, text.size() - 20));
  BopDataset d;
  EXPECT_THAT(readBopDataset(dir_.path().string(), {}, &d),
              IsErrorWith(AllOf(HasSubstr("obj_000001.ply"), HasSubstr("face"))));
}

}  // namespace
}  // namespace pbd::datasets
