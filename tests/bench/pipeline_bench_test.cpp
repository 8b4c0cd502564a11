// `pbd bench pipeline` on the default scene with 2 repetitions: its JSON has every stage
// of every interaction, each measured, and the stages of a repetition fit in its total.
#include "pipeline_bench.h"

#include <nlohmann/json.hpp>

#include "util/test_util.h"

namespace pbd::bench {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

class PipelineBenchTest : public ::testing::Test {
 protected:
  // One run shared by the tests (a run demonstrates the action and takes seconds).
  static void SetUpTestSuite() {
    PipelineBenchOptions o;
    o.reps = 2;
    PipelineBenchReport report;
    status_ = new Status(runPipelineBench(o, &report, nullptr));
    if (status_->ok()) json_ = new json(json::parse(formatJson(report)));
  }
  static void TearDownTestSuite() {
    delete status_;
    delete json_;
  }
  void SetUp() override {
    ASSERT_THAT(*status_, IsOk());
    ASSERT_NE(json_, nullptr);
  }
  static const json& interactions() { return (*json_)["interactions"]; }

  static Status* status_;
  static json* json_;
};
Status* PipelineBenchTest::status_ = nullptr;
json* PipelineBenchTest::json_ = nullptr;

TEST_F(PipelineBenchTest, EveryInteractionHasEveryStageMeasured) {
  // The previews perceive nothing of their own after the first one (apps/serve_preview.h):
  // their render and segmentation are checked apart below.
  const std::map<std::string, std::vector<std::string>> expected = {
      {"record_object_poses", {"total", "total_without_render", "render", "segmentation"}},
      {"reachability_after_record", {"total", "total_without_render", "registration", "icp", "ik", "trajectory_timing"}},
      {"preview_after_edit", {"total", "total_without_render", "registration", "icp", "ik", "trajectory_timing"}},
      {"execute_action", {"total", "total_without_render", "render", "segmentation", "registration", "icp", "ik", "trajectory_timing"}},
  };
  for (const auto& [interaction, stages] : expected) {
    ASSERT_TRUE(interactions().contains(interaction)) << interaction;
    const json& got = interactions()[interaction]["stages"];
    for (const auto& stage : stages) {
      SCOPED_TRACE(interaction + " " + stage);
      ASSERT_TRUE(got.contains(stage));
      const json& s = got[stage];
      // At least one sample per repetition (ICP: one per located landmark, IK: per step).
      EXPECT_GE(s["count"].get<int>(), 2);
      EXPECT_GT(s["wall_median_ms"].get<double>(), 0.0);
      EXPECT_GT(s["cpu_median_ms"].get<double>(), 0.0);
      EXPECT_GE(s["wall_p90_ms"].get<double>(), s["wall_median_ms"].get<double>());
      EXPECT_GE(s["cpu_p90_ms"].get<double>(), s["cpu_median_ms"].get<double>());
    }
  }
  // The scene's three objects are seen, and ICP ran on the two the action uses (snack
  // box and plate), twice each.
  EXPECT_EQ((*json_)["landmarks_seen"].get<int>(), 3);
  EXPECT_EQ(interactions()["execute_action"]["stages"]["icp"]["count"].get<int>(), 4);
  EXPECT_EQ((*json_)["steps"].get<int>(), 6);
}

// EXECUTE ACTION's command alone (perceive, plan, hand the plan over) is reported beside
// the total, not in it. Its wall time is not compared with the total's: the executor
// thread may send the first trajectory point before the command's call has returned
// (seen in a suite run: command 160.4 ms, first point 159.8 ms).
TEST_F(PipelineBenchTest, TheExecuteCommandIsReportedBesideTheTotal) {
  const json& stages = interactions()["execute_action"]["stages"];
  ASSERT_TRUE(stages.contains("command"));
  const json& command = stages["command"];
  EXPECT_FALSE(command["part_of_total"].get<bool>());
  EXPECT_EQ(command["count"], stages["total"]["count"]);
  EXPECT_GT(command["cpu_median_ms"].get<double>(), 0.0);
  EXPECT_GT(command["wall_median_ms"].get<double>(), 0.0);
  // The total's CPU time is the calling thread's, which is the command's.
  EXPECT_DOUBLE_EQ(command["cpu_median_ms"].get<double>(), stages["total"]["cpu_median_ms"].get<double>());
}

// What the previews reuse (as `pbd serve`): the reachability after a record perceives only
// in the first repetition (later ones take the record's landmarks, the world unchanged);
// the preview after an edit perceives nothing, answers both refinements from the kept ones
// and solves the IK of the edited step's arm only.
TEST_F(PipelineBenchTest, ThePreviewsReuseWhatDidNotChange) {
  ASSERT_TRUE((*json_)["reuse_refinements"].get<bool>());
  const json& after_record = interactions()["reachability_after_record"];
  EXPECT_EQ(after_record["stages"]["render"]["count"].get<int>(), 1);
  EXPECT_EQ(after_record["stages"]["segmentation"]["count"].get<int>(), 1);
  EXPECT_EQ(after_record["refinements"]["icp_ran"].get<int>(), 4);  // the record's new views
  const json& preview = interactions()["preview_after_edit"];
  EXPECT_EQ(preview["stages"]["render"]["count"].get<int>(), 0);
  EXPECT_EQ(preview["stages"]["segmentation"]["count"].get<int>(), 0);
  EXPECT_EQ(preview["refinements"]["icp_ran"].get<int>(), 0);
  EXPECT_EQ(preview["refinements"]["reused"].get<int>(), 4);
  EXPECT_EQ(preview["ik_arms"]["solved"].get<int>(), 2);  // one arm of one step per repetition
  // EXECUTE ACTION sees a new frame: ICP runs.
  EXPECT_EQ(interactions()["execute_action"]["refinements"]["icp_ran"].get<int>(), 4);
  EXPECT_EQ(interactions()["execute_action"]["refinements"]["reused"].get<int>(), 0);
}

TEST_F(PipelineBenchTest, StagesOfARepetitionFitInItsTotal) {
  for (const auto& [interaction, body] : interactions().items()) {
    const json& reps = body["repetitions"];
    ASSERT_EQ(reps.size(), 2u) << interaction;
    for (const auto& r : reps) {
      SCOPED_TRACE(interaction + ": " + r.dump());
      EXPECT_GT(r["stages_wall_ms"].get<double>(), 0.0);
      EXPECT_LE(r["stages_wall_ms"].get<double>(), r["total_wall_ms"].get<double>());
      EXPECT_LE(r["stages_cpu_ms"].get<double>(), r["total_cpu_ms"].get<double>());
    }
    // Without the render the interaction is shorter (when it rendered), and still takes time.
    const json& stages = body["stages"];
    if (stages["render"]["count"].get<int>() > 0)
      EXPECT_LT(stages["total_without_render"]["wall_median_ms"].get<double>(), stages["total"]["wall_median_ms"].get<double>());
    else
      EXPECT_EQ(stages["total_without_render"]["wall_median_ms"].get<double>(), stages["total"]["wall_median_ms"].get<double>());
    EXPECT_GT(stages["total_without_render"]["wall_median_ms"].get<double>(), 0.0);
  }
}

TEST_F(PipelineBenchTest, TheLoadAverageIsStated) {
  ASSERT_EQ((*json_)["load_average_before"].size(), 3u);
  ASSERT_EQ((*json_)["load_average_after"].size(), 3u);
  EXPECT_GE((*json_)["load_average_after"][0].get<double>(), 0.0);
}

TEST_F(PipelineBenchTest, TheGicpPeerRanOnTheSameViewsAsIcpWhenBuiltWithPcl) {
  if (!(*json_)["has_gicp_peer"].get<bool>()) GTEST_SKIP() << "built without PCL";
  const json& stages = interactions()["execute_action"]["stages"];
  ASSERT_TRUE(stages.contains("gicp_peer"));
  EXPECT_EQ(stages["gicp_peer"]["count"], stages["icp"]["count"]);
  EXPECT_FALSE(stages["gicp_peer"]["part_of_total"].get<bool>());
  EXPECT_GT(stages["gicp_peer"]["cpu_median_ms"].get<double>(), 0.0);
}

TEST(PipelineBenchInput, BadInputIsNamed) {
  PipelineBenchReport report;
  PipelineBenchOptions o;
  o.reps = 0;
  EXPECT_THAT(runPipelineBench(o, &report, nullptr).message(), HasSubstr("reps must be at least 1"));
  o.reps = 1;
  o.scene_path = "/no/such/scene.json";
  EXPECT_THAT(runPipelineBench(o, &report, nullptr).message(), HasSubstr("/no/such/scene.json"));
  o.scene_path.clear();
  o.demo_path = "/no/such/demo.txt";
  EXPECT_THAT(runPipelineBench(o, &report, nullptr).message(), HasSubstr("demo script '/no/such/demo.txt'"));
  o.demo_path.clear();
  o.reuse.position_tolerance = -0.001;
  EXPECT_THAT(runPipelineBench(o, &report, nullptr).message(), HasSubstr("reuse: position_tolerance"));
}

}  // namespace
}  // namespace pbd::bench
