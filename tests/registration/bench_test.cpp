// The benchmark function on a few scenes: correctness of the invariants, not timing.
#include <nlohmann/json.hpp>

#include "registration_bench.h"
#include "util/test_util.h"

namespace pbd::bench {
namespace {

TEST(RegistrationBench, FewScenesKeepTheInvariantsAndReportEveryField) {
  RegistrationBenchOptions o;
  o.seed = 3;
  o.scenes = 40;
  o.robot_moved_scenes = 10;
  o.timing_sizes = {10};
  const RegistrationBenchReport r = runRegistrationBench(o);
  EXPECT_EQ(r.scenes, 40);
  ASSERT_EQ(r.matchers.size(), 3u);
  for (const auto& m : r.matchers) {
    EXPECT_EQ(m.one_to_one_violations, 0) << m.matcher;
    EXPECT_EQ(m.type_mixing_violations, 0) << m.matcher;
    EXPECT_EQ(m.incomplete_scenes, 0) << m.matcher << ": every true partner is seen";
    EXPECT_DOUBLE_EQ(m.correct_rate, static_cast<double>(m.correct_scenes) / r.scenes) << m.matcher;
    ASSERT_EQ(m.ms_per_call.size(), 1u);
  }
  // What the benchmark exists to show, with a margin: on these scenes (measured with
  // this seed: geometric 40/40, greedy and hungarian 24/40 each) the geometry-aware
  // matcher gets at least 38 right and the size-only matchers at most 28.
  EXPECT_GE(r.matchers[2].correct_scenes, 38) << r.matchers[2].matcher;
  for (std::size_t q : {0u, 1u}) EXPECT_LE(r.matchers[q].correct_scenes, 28) << r.matchers[q].matcher;
  const auto j = nlohmann::json::parse(formatRegistrationBenchJson(r));
  for (const char* m : {"greedy", "hungarian", "geometric"})
    for (const char* field : {"correct_rate", "correct_rate_lookalike", "ms_n10"})
      EXPECT_TRUE(j.at(m).contains(field)) << m << "." << field;
  EXPECT_TRUE(j.contains("targets"));
  EXPECT_THAT(formatRegistrationBenchTable(r), ::testing::HasSubstr("geometric"));
}

// The default keeps every draw: the rates on all draws, on the well-posed ones and on
// the ill-posed ones are reported together, with the moved-far share of each.
TEST(RegistrationBench, AllDrawsAreReportedWithTheIllPosedOnesApart) {
  RegistrationBenchOptions o;
  o.seed = 3;
  o.scenes = 300;
  o.robot_moved_scenes = 0;
  o.timing_sizes = {};
  const RegistrationBenchReport r = runRegistrationBench(o);
  EXPECT_FALSE(r.unique_answer);
  EXPECT_EQ(r.rejected_draws, 0);
  ASSERT_GT(r.ambiguous_scenes, 0) << "no ill-posed draw in 300: the default redraws them";
  // Every ill-posed scene has an object moved far; the rest of the moved-far ones are well-posed.
  EXPECT_EQ(r.moved_far_scenes, r.unambiguous_moved_far_scenes + r.ambiguous_scenes);
  for (const auto& m : r.matchers) {
    EXPECT_EQ(m.unambiguous_scenes, r.scenes - r.ambiguous_scenes) << m.matcher;
    EXPECT_EQ(m.unambiguous_correct + m.ambiguous_correct, m.correct_scenes) << m.matcher;
    EXPECT_DOUBLE_EQ(m.correct_rate, static_cast<double>(m.correct_scenes) / r.scenes) << m.matcher;
  }
  const std::string table = formatRegistrationBenchTable(r);
  EXPECT_THAT(table, ::testing::HasSubstr("all draws"));
  EXPECT_THAT(table, ::testing::HasSubstr("ill-posed"));
  EXPECT_THAT(table, ::testing::HasSubstr("moved far"));
  const auto j = nlohmann::json::parse(formatRegistrationBenchJson(r));
  EXPECT_TRUE(j.at("geometric").contains("correct_rate_ambiguous"));
  EXPECT_TRUE(j.contains("unambiguous_moved_far_scenes"));

  // Redrawn, the same seed has no ill-posed scene left and counts the draws it rejected.
  o.unique_answer = true;
  const RegistrationBenchReport redrawn = runRegistrationBench(o);
  EXPECT_EQ(redrawn.ambiguous_scenes, 0);
  EXPECT_GT(redrawn.rejected_draws, 0);
}

TEST(RegistrationBench, SameSeedSameNumbers) {
  RegistrationBenchOptions o;
  o.scenes = 20;
  o.robot_moved_scenes = 0;
  o.timing_sizes = {};
  const auto a = runRegistrationBench(o), b = runRegistrationBench(o);
  for (std::size_t k = 0; k < a.matchers.size(); ++k)
    EXPECT_EQ(a.matchers[k].correct_scenes, b.matchers[k].correct_scenes);
}

// A run split into blocks of its scenes (correctness and robot-moved, the middle block
// holding some of both), each part carried as counts JSON, merges into the whole run's
// report: every rate, count, failure and target the same. No timing (it is measured).
TEST(RegistrationBench, PartsOfTheScenesMergeToTheWholeRun) {
  RegistrationBenchOptions o;
  o.seed = 3;
  o.scenes = 40;
  o.robot_moved_scenes = 10;
  o.timing_sizes = {};
  const RegistrationBenchReport whole = runRegistrationBench(o);
  std::vector<RegistrationBenchReport> parts;
  for (const auto& [begin, end] : std::vector<std::pair<int, int>>{{0, 17}, {17, 45}, {45, 50}}) {
    RegistrationBenchOptions part = o;
    part.keep_scene = [begin = begin, end = end](int unit, int units) {
      EXPECT_EQ(units, 50);
      return unit >= begin && unit < end;
    };
    RegistrationBenchReport back;
    ASSERT_THAT(registrationBenchFromCountsJson(registrationBenchCountsJson(runRegistrationBench(part)), &back),
                IsOk());
    parts.push_back(back);
  }
  EXPECT_EQ(parts[0].scenes + parts[1].scenes + parts[2].scenes, 40);
  EXPECT_EQ(parts[1].robot_moved_scenes, 5);
  RegistrationBenchReport merged;
  ASSERT_THAT(mergeRegistrationBench(parts, &merged), IsOk());
  EXPECT_EQ(formatRegistrationBenchJson(merged), formatRegistrationBenchJson(whole));
  EXPECT_EQ(formatRegistrationBenchTable(merged), formatRegistrationBenchTable(whole));

  parts[2].seed = 4;
  EXPECT_THAT(mergeRegistrationBench(parts, &merged), IsErrorWith(::testing::HasSubstr("part 3: another seed")));
  RegistrationBenchReport bad;
  EXPECT_THAT(registrationBenchFromCountsJson(nlohmann::json{{"seed", 1}}, &bad),
              IsErrorWith(::testing::HasSubstr("registration bench counts")));
}

}  // namespace
}  // namespace pbd::bench
