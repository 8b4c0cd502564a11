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
    EXPECT_GE(m.correct_rate, 0.0);
    EXPECT_LE(m.correct_rate, 1.0);
    ASSERT_EQ(m.ms_per_call.size(), 1u);
  }
  const auto j = nlohmann::json::parse(formatRegistrationBenchJson(r));
  for (const char* m : {"greedy", "hungarian", "geometric"})
    for (const char* field : {"correct_rate", "correct_rate_lookalike", "ms_n10"})
      EXPECT_TRUE(j.at(m).contains(field)) << m << "." << field;
  EXPECT_TRUE(j.contains("targets"));
  EXPECT_THAT(formatRegistrationBenchTable(r), ::testing::HasSubstr("geometric"));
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

}  // namespace
}  // namespace pbd::bench
