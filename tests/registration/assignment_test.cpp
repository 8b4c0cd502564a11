#include "pbd/registration/assignment.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "util/test_util.h"

namespace pbd::registration {
namespace {

double costOf(const CostMatrix& c, const std::vector<int>& col) {
  double sum = 0.0;
  for (std::size_t i = 0; i < col.size(); ++i) sum += c(static_cast<Eigen::Index>(i), col[i]);
  return sum;
}

// Brute force over all injective row -> column maps.
double bruteForce(const CostMatrix& c) {
  std::vector<int> cols(static_cast<std::size_t>(c.cols()));
  std::iota(cols.begin(), cols.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < c.rows(); ++i) sum += c(i, cols[static_cast<std::size_t>(i)]);
    best = std::min(best, sum);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}

TEST(SolveAssignment, EmptyAndSingle) {
  EXPECT_TRUE(solveAssignment(CostMatrix(0, 3)).empty());
  CostMatrix one(1, 3);
  one << 3, 1, 2;
  EXPECT_EQ(solveAssignment(one), std::vector<int>{1});
}

TEST(SolveAssignment, MatchesBruteForceOnRandomRectangularMatrices) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = 1 + trial % 5, cols = rows + (trial / 5) % 3;
    CostMatrix c(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) c(i, j) = trial % 2 ? u(rng) : std::floor(4 * u(rng));  // ties too
    const std::vector<int> col = solveAssignment(c);
    ASSERT_EQ(col.size(), static_cast<std::size_t>(rows));
    EXPECT_EQ(std::set<int>(col.begin(), col.end()).size(), col.size()) << "not one-to-one";
    EXPECT_NEAR(costOf(c, col), bruteForce(c), 1e-9) << "trial " << trial;
  }
}

}  // namespace
}  // namespace pbd::registration

namespace pbd::registration {
namespace {

// The sparse solver against the dense one on the same problems: forbidden pairs and
// "unmatched" padding columns cost `unmatched` in the dense form.
TEST(SolveSparseAssignment, AgreesWithTheDenseSolver) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 7, cols = trial % 6;
    const double unmatched = rows + 1.0;
    std::vector<std::vector<AssignmentEdge>> sparse(static_cast<std::size_t>(rows));
    CostMatrix dense = CostMatrix::Constant(rows, cols + rows, unmatched);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        if (u(rng) < 0.5) {
          const double c = trial % 3 ? u(rng) : std::floor(3 * u(rng)) / 3;  // ties too
          sparse[static_cast<std::size_t>(i)].push_back({j, c});
          dense(i, j) = c;
        }
    const std::vector<int> s = solveSparseAssignment(sparse, cols, unmatched);
    const std::vector<int> d = solveAssignment(dense);
    double sparse_cost = 0.0, dense_cost = 0.0;
    std::set<int> used;
    for (int i = 0; i < rows; ++i) {
      const int j = s[static_cast<std::size_t>(i)];
      if (j < 0) {
        sparse_cost += unmatched;
        continue;
      }
      EXPECT_TRUE(used.insert(j).second) << "column " << j << " used twice";
      EXPECT_LT(dense(i, j), unmatched) << "a forbidden pair";
      sparse_cost += dense(i, j);
    }
    for (int i = 0; i < rows; ++i) dense_cost += dense(i, d[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(sparse_cost, dense_cost, 1e-9) << "trial " << trial;
  }
}

}  // namespace
}  // namespace pbd::registration
