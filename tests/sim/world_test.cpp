// Scene files: loading, errors naming the file and the field, variations, judging.
#include "pbd/sim/world.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "util/test_util.h"

namespace pbd::sim {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = M_PI / 180.0;

const char* kMinimal = R"({
  "table": {"center": [0.8, 0.0, 0.7]},
  "objects": [
    {"name": "box", "shape": "box", "size": [0.1, 0.05, 0.08], "position": [0.6, -0.2],
     "vary": {"x": [-0.03, 0.03], "y": [-0.02, 0.02], "yaw_deg": [-30, 30]}},
    {"name": "plate", "shape": "plate", "size": [0.2, 0.2, 0.02], "position": [0.7, 0.2]}
  ],
  "success": {"object": "box", "relation": "on_top_of", "other": "plate"}
})";

Status parse(const std::string& text, World* w) { return parseWorld(text, "t.json", w); }

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(WorldTest, ShippedScenesLoad) {
  World w;
  ASSERT_THAT(loadWorld(defaultScenePath(), &w), IsOk());
  EXPECT_EQ(w.name, "tabletop");
  EXPECT_GE(w.objects.size(), 2u);
  ASSERT_TRUE(w.success.has_value());
  ASSERT_THAT(loadWorld(datasetsDir() + "/examples/pick_place/scene.json", &w), IsOk());
  ASSERT_TRUE(w.success.has_value());
  EXPECT_EQ(w.success->kind, SuccessCriterion::Kind::kPose);
}

TEST(WorldTest, ObjectsGivenByXyRestOnTheTable) {
  World w;
  ASSERT_THAT(parse(kMinimal, &w), IsOk());
  ASSERT_NE(w.find("box"), nullptr);
  EXPECT_NEAR(w.find("box")->body.pose.translation().z(), 0.7 + 0.04, 1e-12);
  EXPECT_EQ(w.find("plate")->body.shape, Shape::kBowl);
  EXPECT_EQ(w.find("plate")->body.kind, "plate");
  EXPECT_NEAR(w.find("box")->vary.yaw[1], 30 * kDeg, 1e-12);
  EXPECT_EQ(w.scene().objects.size(), 2u);
}

TEST(WorldTest, ErrorsNameTheFileAndTheField) {
  World w;
  EXPECT_THAT(loadWorld("/no/such/scene.json", &w), IsErrorWith(HasSubstr("'/no/such/scene.json': cannot be opened")));
  EXPECT_THAT(parse("{ not json", &w), IsErrorWith(HasSubstr("t.json: not valid JSON")));
  EXPECT_THAT(parse(replaced(kMinimal, "[0.1, 0.05, 0.08]", "[0.1, -0.05, 0.08]"), &w),
              IsErrorWith(HasSubstr("t.json: objects[0].size: needs 3 positive numbers")));
  EXPECT_THAT(parse(replaced(kMinimal, "\"shape\": \"box\"", "\"shape\": \"banana\""), &w),
              IsErrorWith(HasSubstr("objects[0].shape: 'banana' is not one of")));
  EXPECT_THAT(parse(replaced(kMinimal, "\"other\": \"plate\"", "\"other\": \"tray\""), &w),
              IsErrorWith(HasSubstr("success.other: 'tray' is not an object of the scene")));
  EXPECT_THAT(parse(replaced(kMinimal, "\"name\": \"plate\"", "\"name\": \"box\""), &w),
              IsErrorWith(HasSubstr("objects[1].name: 'box' is used by an earlier object")));
  EXPECT_THAT(parse(replaced(kMinimal, "[-30, 30]", "[30, -30]"), &w),
              IsErrorWith(HasSubstr("objects[0].vary.yaw_deg: lower bound above upper bound")));
  EXPECT_THAT(parse(replaced(kMinimal, "\"center\"", "\"centre\""), &w),
              IsErrorWith(HasSubstr("table.centre: is not a known field")));
  EXPECT_THAT(parse(replaced(kMinimal, "\"size\": [0.2, 0.2, 0.02]", "\"size\": [0.2, 0.3, 0.02]"), &w),
              IsErrorWith(HasSubstr("objects[1].size: a plate is round")));
  EXPECT_TRUE(w.objects.empty());  // untouched by the failed parses
}

TEST(WorldTest, VariationsStayInTheirRangesAndRepeatPerSeed) {
  World w;
  ASSERT_THAT(parse(kMinimal, &w), IsOk());
  const Pose nominal = w.find("box")->body.pose;
  double max_yaw = 0.0;
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    World a, b;
    ASSERT_THAT(varyWorld(w, seed, &a), IsOk());
    ASSERT_THAT(varyWorld(w, seed, &b), IsOk());
    const Pose p = a.find("box")->body.pose;
    EXPECT_TRUE(p.isApprox(b.find("box")->body.pose, 0.0));
    const Eigen::Vector3d d = p.translation() - nominal.translation();
    EXPECT_LE(std::abs(d.x()), 0.03 + 1e-12);
    EXPECT_LE(std::abs(d.y()), 0.02 + 1e-12);
    EXPECT_NEAR(d.z(), 0.0, 1e-12);
    const double yaw = std::atan2(p.linear()(1, 0), p.linear()(0, 0));
    EXPECT_LE(std::abs(yaw), 30 * kDeg + 1e-9);
    max_yaw = std::max(max_yaw, std::abs(yaw));
    // The plate has no ranges: it stays.
    EXPECT_TRUE(a.find("plate")->body.pose.isApprox(w.find("plate")->body.pose, 0.0));
  }
  EXPECT_GT(max_yaw, 20 * kDeg);  // the draws do cover the range
}

TEST(WorldTest, ImpossibleVariationsAreRefused) {
  World w;
  ASSERT_THAT(parse(replaced(kMinimal, "[-0.03, 0.03]", "[2.0, 3.0]"), &w), IsOk());
  World out;
  EXPECT_THAT(varyWorld(w, 1, &out), IsErrorWith(HasSubstr("no arrangement within the variation ranges")));
}

TEST(WorldTest, JudgesPoseTargetsModuloSymmetry) {
  World w;
  ASSERT_THAT(parse(kMinimal, &w), IsOk());
  SuccessCriterion c;
  c.object = "box";
  c.target = makePose(0.6, -0.2, 0.74, 0, 0, 0);
  EXPECT_THAT(judgeSuccess(w, c), IsOk());
  // A box turned half a turn looks the same.
  w.find("box")->body.pose = makePose(0.6, -0.2, 0.74, 0, 0, M_PI);
  EXPECT_THAT(judgeSuccess(w, c), IsOk());
  w.find("box")->body.pose = makePose(0.6, -0.2, 0.74, 0, 0, 8 * kDeg);
  EXPECT_THAT(judgeSuccess(w, c), IsErrorWith(HasSubstr("8.0 deg from its target")));
  w.find("box")->body.pose = makePose(0.62, -0.2, 0.74, 0, 0, 0);
  EXPECT_THAT(judgeSuccess(w, c), IsErrorWith(HasSubstr("0.020 m")));
  w.find("box")->body.pose = makePose(0.6, -0.2, 0.74, M_PI / 2, 0, 0);
  EXPECT_THAT(judgeSuccess(w, c), IsErrorWith(HasSubstr("not upright")));
}

TEST(WorldTest, JudgesOnTopOf) {
  World w;
  ASSERT_THAT(parse(kMinimal, &w), IsOk());
  EXPECT_THAT(judgeSuccess(w, *w.success), IsErrorWith(HasSubstr("box is not over plate")));
  // On the plate: its bottom at the plate's rim height.
  w.find("box")->body.pose = makePose(0.7, 0.2, 0.72 + 0.04, 0, 0, 0.3);
  EXPECT_THAT(judgeSuccess(w, *w.success), IsOk());
  w.find("box")->body.pose = makePose(0.7, 0.2, 0.9, 0, 0, 0.3);
  EXPECT_THAT(judgeSuccess(w, *w.success), IsErrorWith(HasSubstr("not resting on it")));
}

}  // namespace
}  // namespace pbd::sim
