// Recorded data through rosbag: a cloud from the simulated head Kinect written as a
// PointCloud2 bag reads back point for point, and `pbd perceive --bag` finds the same
// landmarks as `pbd perceive` on the PCD of the same cloud.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "pbd/perception/cloud.h"
#include "pbd/ros/bag.h"
#include "ros/fake_scene.h"
#include "util/test_util.h"

namespace {

using pbd::perception::PointCloud;

const char* kTopic = "/head_mount_kinect/depth_registered/points";

PointCloud simulatedCloud() { return pbd::rostest::fakeKinectCloud(); }

std::string run(const std::string& args) {
  std::string out;
  FILE* p = ::popen((std::string(PBD_CLI_PATH) + " " + args + " 2>&1").c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  ::pclose(p);
  return out;
}

TEST(RosBag, CloudRoundTripsPointForPoint) {
  pbd::test::TempDir tmp;
  const PointCloud cloud = simulatedCloud();
  const std::string bag = (tmp.path() / "scene.bag").string();
  ASSERT_TRUE(pbd::ros::writeBagCloud(bag, kTopic, cloud).ok());
  PointCloud back;
  pbd::Status s = pbd::ros::readBagCloud(bag, {}, &back);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(back.width, cloud.width);
  EXPECT_EQ(back.height, cloud.height);
  EXPECT_EQ(back.frame, cloud.frame);
  ASSERT_EQ(back.size(), cloud.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const bool nan_a = !cloud.points[i].allFinite(), nan_b = !back.points[i].allFinite();
    if (nan_a ? nan_b : cloud.points[i] == back.points[i]) ++same;
  }
  EXPECT_EQ(same, cloud.size());
  EXPECT_GT(cloud.countFinite(), cloud.size() / 2);  // the camera saw the table
}

TEST(RosBag, WrongTopicAndNotABagAreClearErrors) {
  pbd::test::TempDir tmp;
  const std::string bag = (tmp.path() / "scene.bag").string();
  ASSERT_TRUE(pbd::ros::writeBagCloud(bag, kTopic, simulatedCloud()).ok());
  PointCloud back;
  pbd::ros::BagCloudOptions options;
  options.topic = "/camera/points";
  EXPECT_THAT(pbd::ros::readBagCloud(bag, options, &back),
              pbd::IsErrorWith(::testing::AllOf(::testing::HasSubstr("no PointCloud2 messages on /camera/points"),
                                                ::testing::HasSubstr(kTopic))));
  options.topic.clear();
  options.index = 3;
  EXPECT_THAT(pbd::ros::readBagCloud(bag, options, &back), pbd::IsErrorWith(::testing::HasSubstr("1 message(s); index 3")));
  const std::string text = (tmp.path() / "notes.bag").string();
  std::ofstream(text) << "not a bag\n";
  EXPECT_THAT(pbd::ros::readBagCloud(text, {}, &back), pbd::IsErrorWith(::testing::HasSubstr("not a readable rosbag")));
  EXPECT_TRUE(back.empty());
}

TEST(RosBag, PerceiveFromTheBagFindsTheSameLandmarksAsFromThePcd) {
  pbd::test::TempDir tmp;
  const PointCloud cloud = simulatedCloud();
  const std::string bag = (tmp.path() / "scene.bag").string();
  const std::string pcd = (tmp.path() / "scene.pcd").string();
  ASSERT_TRUE(pbd::ros::writeBagCloud(bag, kTopic, cloud).ok());
  ASSERT_TRUE(pbd::perception::writePcd(pcd, cloud).ok());
  const std::string head = " --pr2-head 0.2,0,0.8 --json";
  const std::string from_pcd = run("perceive " + pcd + head);
  const std::string from_bag = run("perceive --bag " + bag + " --topic " + kTopic + head);
  nlohmann::json a, b;
  ASSERT_NO_THROW(a = nlohmann::json::parse(from_pcd)) << from_pcd;
  ASSERT_NO_THROW(b = nlohmann::json::parse(from_bag)) << from_bag;
  ASSERT_TRUE(a.contains("landmarks")) << from_pcd;
  EXPECT_EQ(a["landmarks"].size(), 2u) << from_pcd;
  EXPECT_EQ(a["landmarks"], b["landmarks"]);
  EXPECT_EQ(a["table"], b["table"]);
  EXPECT_EQ(a["finite_points"], b["finite_points"]);

  // --bag and a cloud file together are refused, naming both.
  EXPECT_NE(run("perceive " + pcd + " --bag " + bag).find("not both"), std::string::npos);
}

// `pbd eval-localization` on recorded bags: a generated set whose every view's PCD is turned
// into a PointCloud2 bag, the ground-truth JSON beside it naming the bag ("cloud"), scores
// exactly as the PCD set (same clouds, same segmentation, same errors).
TEST(RosBag, EvalLocalizationReadsBagViewsAsThePcdViews) {
  pbd::test::TempDir tmp;
  const std::string pcd_dir = (tmp.path() / "pcd").string(), bag_dir = (tmp.path() / "bag").string();
  const std::string made = run("dataset objects --seed 3 --views 4 " + pcd_dir);
  std::filesystem::create_directories(bag_dir);
  int views = 0;
  for (const auto& e : std::filesystem::directory_iterator(pcd_dir)) {
    if (e.path().extension() != ".json") continue;
    nlohmann::json j = nlohmann::json::parse(std::ifstream(e.path()), nullptr, false);
    if (!j.is_object() || !j.contains("cloud")) continue;
    PointCloud cloud;
    const std::string pcd = (std::filesystem::path(pcd_dir) / j["cloud"].get<std::string>()).string();
    ASSERT_TRUE(pbd::perception::loadPcd(pcd, &cloud).ok()) << pcd;
    const std::string bag_name = e.path().stem().string() + ".bag";
    ASSERT_TRUE(pbd::ros::writeBagCloud((std::filesystem::path(bag_dir) / bag_name).string(), kTopic, cloud).ok());
    j["cloud"] = bag_name;
    std::ofstream(std::filesystem::path(bag_dir) / e.path().filename()) << j.dump(2);
    ++views;
  }
  ASSERT_EQ(views, 4) << made;
  const std::string from_pcd = run("eval-localization --json " + pcd_dir);
  const std::string from_bag = run("eval-localization --json --topic " + std::string(kTopic) + " " + bag_dir);
  nlohmann::json a, b;
  ASSERT_NO_THROW(a = nlohmann::json::parse(from_pcd.substr(from_pcd.find('{')))) << from_pcd;
  ASSERT_NO_THROW(b = nlohmann::json::parse(from_bag.substr(from_bag.find('{')))) << from_bag;
  EXPECT_EQ(b["views"], 4);
  EXPECT_GT(a["objects_found"].get<int>(), 0) << from_pcd;
  for (const char* key : {"views", "objects_present", "objects_found", "false_landmarks", "object_views_scored"})
    EXPECT_EQ(a[key], b[key]) << key;
  for (const char* stat : {"median_position_error_m", "max_position_error_m", "median_yaw_error_deg"}) {
    EXPECT_EQ(a["box_center"][stat], b["box_center"][stat]) << stat;
    EXPECT_EQ(a["icp"][stat], b["icp"][stat]) << stat;
  }
  // A bag without the topic asked for: the error names the file and the topic.
  const std::string wrong = run("eval-localization --json --topic /camera/points " + bag_dir);
  EXPECT_NE(wrong.find("no PointCloud2 messages on /camera/points"), std::string::npos) << wrong;
}


// A bag whose connection record declares a 2.3 GB header (found by fuzz_rosbag: rosbag
// allocated it): refused with the reason, nothing allocated for it.
TEST(RosBag, RecordLongerThanTheFileIsRefused) {
  const std::string bag = std::string(PBD_SOURCE_DIR) + "/tests/ros/fixtures/fuzz_bag_huge_header.bag";
  PointCloud cloud;
  const pbd::Status s = pbd::ros::readBagCloud(bag, {}, &cloud);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a readable rosbag"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("declares a header of 3145728 bytes; 919 are left"), std::string::npos) << s.message();
  EXPECT_TRUE(cloud.empty());
}

}  // namespace
