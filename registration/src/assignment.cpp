#include "pbd/registration/assignment.h"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace pbd::registration {

// Kuhn-Munkres with row/column potentials u, v (reduced cost c_ij - u_i - v_j >= 0),
// adding one row at a time and augmenting along a shortest path in reduced costs
// (Dijkstra without a heap: dense matrices, O(cols) per scan). Each row costs at most
// O(rows * cols), hence O(rows^2 * cols) overall; in practice paths are short.
std::vector<int> solveAssignment(const CostMatrix& cost) {
  const int n = static_cast<int>(cost.rows());
  const int m = static_cast<int>(cost.cols());
  assert(n <= m);
  if (n == 0) return {};
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based with column 0 as the virtual start, the classic formulation.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), min_to(m + 1);
  std::vector<int> row_of_col(m + 1, 0), prev_col(m + 1, 0);
  std::vector<char> used(m + 1);
  const CostMatrix& c = cost;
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

// Potentials u (rows) and v (columns) keep every reduced cost c_ij - u_i - v_j >= 0 and
// the matched edges at 0. Each new row r runs Dijkstra over columns on reduced costs
// until it pops a free column (its private "unmatched" column is always free), then
// the potentials move by the distances (which keeps both properties: Johnson's
// reweighting) and the path is flipped. v starts at 0 and only decreases, so a new
// row's edges have reduced cost c >= 0 against u_r = 0.
std::vector<int> solveSparseAssignment(const std::vector<std::vector<AssignmentEdge>>& rows, int cols,
                                       double unmatched_cost) {
  const int n = static_cast<int>(rows.size());
  const int total_cols = cols + n;  // column cols + i: row i unmatched
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> u(static_cast<std::size_t>(n), 0.0), v(static_cast<std::size_t>(total_cols), 0.0);
  std::vector<int> row_of_col(static_cast<std::size_t>(total_cols), -1), col_of_row(static_cast<std::size_t>(n), -1);
  std::vector<double> dist(static_cast<std::size_t>(total_cols), kInf);
  std::vector<int> pred(static_cast<std::size_t>(total_cols), -1);  // the row a column was reached from
  std::vector<char> done(static_cast<std::size_t>(total_cols), 0);
  std::vector<int> touched;
  using Item = std::pair<double, int>;  // (distance, column)
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;

  for (int r = 0; r < n; ++r) {
    // Fast path: when the row's cheapest column (in reduced cost) is free, that single
    // edge is the shortest augmenting path (every other path costs at least as much, all
    // reduced costs being >= 0). Most rows end here, without touching the heap.
    {
      int best_col = cols + r;
      double best = unmatched_cost - v[static_cast<std::size_t>(cols + r)];
      for (const AssignmentEdge& e : rows[static_cast<std::size_t>(r)]) {
        const double d = e.cost - v[static_cast<std::size_t>(e.col)];
        if (d < best) best = d, best_col = e.col;
      }
      if (row_of_col[static_cast<std::size_t>(best_col)] < 0) {
        u[static_cast<std::size_t>(r)] = best;
        row_of_col[static_cast<std::size_t>(best_col)] = r;
        col_of_row[static_cast<std::size_t>(r)] = best_col;
        continue;
      }
    }
    auto relax = [&](int i, double base) {
      const auto ui = u[static_cast<std::size_t>(i)];
      auto visit = [&](int j, double c) {
        const double d = base + c - ui - v[static_cast<std::size_t>(j)];
        if (d < dist[static_cast<std::size_t>(j)]) {
          if (dist[static_cast<std::size_t>(j)] == kInf) touched.push_back(j);
          dist[static_cast<std::size_t>(j)] = d;
          pred[static_cast<std::size_t>(j)] = i;
          heap.push({d, j});
        }
      };
      for (const AssignmentEdge& e : rows[static_cast<std::size_t>(i)])
        if (!done[static_cast<std::size_t>(e.col)]) visit(e.col, e.cost);
      if (!done[static_cast<std::size_t>(cols + i)]) visit(cols + i, unmatched_cost);
    };
    relax(r, 0.0);
    int sink = -1;
    std::vector<int> finalized;
    while (!heap.empty()) {
      const auto [d, j] = heap.top();
      heap.pop();
      if (done[static_cast<std::size_t>(j)] || d > dist[static_cast<std::size_t>(j)]) continue;
      done[static_cast<std::size_t>(j)] = 1;
      finalized.push_back(j);
      const int i = row_of_col[static_cast<std::size_t>(j)];
      if (i < 0) {
        sink = j;
        break;
      }
      relax(i, d);
    }
    assert(sink >= 0);  // the row's own unmatched column is always reachable
    const double big_d = dist[static_cast<std::size_t>(sink)];
    u[static_cast<std::size_t>(r)] += big_d;
    for (int j : finalized) {
      const double dj = dist[static_cast<std::size_t>(j)];
      v[static_cast<std::size_t>(j)] += dj - big_d;
      const int i = row_of_col[static_cast<std::size_t>(j)];
      if (j != sink && i >= 0) u[static_cast<std::size_t>(i)] += big_d - dj;
    }
    // Flip the path: sink <- pred row <- that row's old column <- ... <- r.
    for (int j = sink;;) {
      const int i = pred[static_cast<std::size_t>(j)];
      const int next = col_of_row[static_cast<std::size_t>(i)];
      col_of_row[static_cast<std::size_t>(i)] = j;
      row_of_col[static_cast<std::size_t>(j)] = i;
      if (i == r) break;
      j = next;
    }
    for (int j : touched) {
      dist[static_cast<std::size_t>(j)] = kInf;
      done[static_cast<std::size_t>(j)] = 0;
      pred[static_cast<std::size_t>(j)] = -1;
    }
    touched.clear();
    heap = decltype(heap)();
  }
  for (int i = 0; i < n; ++i)
    if (col_of_row[static_cast<std::size_t>(i)] >= cols) col_of_row[static_cast<std::size_t>(i)] = -1;
  return col_of_row;
}

}  // namespace pbd::registration
