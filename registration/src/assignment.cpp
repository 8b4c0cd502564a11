#include "pbd/registration/assignment.h"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <limits>

namespace pbd::registration {

// Kuhn-Munkres with row/column potentials u, v (reduced cost c_ij - u_i - v_j >= 0),
// adding one row at a time and augmenting along a shortest path in reduced costs
// (Dijkstra without a heap: dense matrices, O(cols) per scan). Each row costs at most
// O(rows * cols), hence O(rows^2 * cols) overall; in practice paths are short.
std::vector<int> solveAssignment(const Eigen::MatrixXd& cost) {
  const int n = static_cast<int>(cost.rows());
  const int m = static_cast<int>(cost.cols());
  assert(n <= m);
  if (n == 0) return {};
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based with column 0 as the virtual start, the classic formulation.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), min_to(m + 1);
  std::vector<int> row_of_col(m + 1, 0), prev_col(m + 1, 0);
  std::vector<char> used(m + 1);
  // Column-major Eigen: read rows through a row-major copy for cache-friendly scans.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c = cost;
  for (int i = 1; i <= n; ++i) {
    row_of_col[0] = i;
    int col0 = 0;
    std::fill(min_to.begin(), min_to.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[col0] = 1;
      const int row = row_of_col[col0];
      const double* crow = c.data() + static_cast<std::ptrdiff_t>(row - 1) * m;
      double delta = kInf;
      int col1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double reduced = crow[j - 1] - u[row] - v[j];
        if (reduced < min_to[j]) {
          min_to[j] = reduced;
          prev_col[j] = col0;
        }
        if (min_to[j] < delta) {
          delta = min_to[j];
          col1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[row_of_col[j]] += delta;
          v[j] -= delta;
        } else {
          min_to[j] -= delta;
        }
      }
      col0 = col1;
    } while (row_of_col[col0] != 0);
    // Augment along the path back to the virtual column.
    do {
      const int col1 = prev_col[col0];
      row_of_col[col0] = row_of_col[col1];
      col0 = col1;
    } while (col0 != 0);
  }
  std::vector<int> col_of_row(n, -1);
  for (int j = 1; j <= m; ++j)
    if (row_of_col[j] != 0) col_of_row[row_of_col[j] - 1] = j - 1;
  return col_of_row;
}

}  // namespace pbd::registration
