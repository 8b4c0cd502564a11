// The one definition of median, percentile, mean and max every report uses.
#include "pbd/core/statistics.h"

#include "pbd/core/format.h"
#include "util/test_util.h"

namespace pbd {
namespace {

TEST(Statistics, PercentileInterpolatesBetweenTheClosestRanks) {
  // Unsorted on purpose: the helper sorts its copy.
  const std::vector<double> v = {40, 10, 30, 20};
  EXPECT_DOUBLE_EQ(percentile(v, 0.0), 10);
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 40);
  // h = q (n - 1) = 2.7: x_2 + 0.7 (x_3 - x_2).
  EXPECT_DOUBLE_EQ(percentile(v, 0.9), 37);
  // Nearest rank would give 40 here and 20 for the median; the stated definition does not.
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 25);
  EXPECT_DOUBLE_EQ(percentile(v, -1.0), 10);
  EXPECT_DOUBLE_EQ(percentile(v, 2.0), 40);
}

TEST(Statistics, MedianMeanAndMax) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2);
  EXPECT_DOUBLE_EQ(median({4, 1, 3, 2}), 2.5);
  EXPECT_DOUBLE_EQ(mean({1, 2, 6}), 3);
  EXPECT_DOUBLE_EQ(maxValue({-3, -1, -2}), -1);
  for (double empty : {median({}), percentile({}, 0.9), mean({}), maxValue({})}) EXPECT_EQ(empty, 0.0);
}

TEST(Format, FixedRoundsLikePrintf) {
  EXPECT_EQ(fixed(0.1249, 3), "0.125");
  EXPECT_EQ(fixed(2.0, 0), "2");
  EXPECT_EQ(fixed(-1.26e-3, 4), "-0.0013");
  EXPECT_EQ(fixed(123456789.0, 2), "123456789.00");
}

}  // namespace
}  // namespace pbd
