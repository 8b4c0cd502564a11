// pbd/registration/assignment.h -- the linear assignment problem (Kuhn-Munkres / Hungarian).
//
// Used by the "hungarian" and "geometric" matchers; public so it can be tested and
// timed on its own.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pbd::registration {

// Minimum-cost assignment of every row to a distinct column of a dense rows x cols cost
// matrix with rows <= cols (callers pad with "unmatched" columns when there are more
// rows). Returns the column of each row. Shortest augmenting paths with potentials
// (Kuhn-Munkres in the Jonker-Volgenant form): O(rows^2 * cols) in the worst case.
// Costs must be finite. Row-major, because the solver scans rows.
using CostMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
std::vector<int> solveAssignment(const CostMatrix& cost);

// One allowed pairing of a row with a column and its cost (>= 0).
struct AssignmentEdge {
  int col = 0;
  double cost = 0.0;
};

// The same problem on a sparse graph: rows[i] lists the columns row i may take (each at
// most once per row), columns are 0..cols-1, and any row may instead stay unmatched at
// `unmatched_cost` (a private "unmatched" column). Minimizes the total cost; returns the
// column of each row, -1 when it stays unmatched. With unmatched_cost larger than the
// sum of any rows.size() allowed costs, the most rows are matched first.
// Successive shortest augmenting paths (Dijkstra on reduced costs with a binary heap,
// row and column potentials): O(n * E log E) in the worst case, E = number of edges,
// and it touches only the columns a path explores -- no dense matrix, which at
// n = 1000 costs more to allocate and fill than the search itself.
std::vector<int> solveSparseAssignment(const std::vector<std::vector<AssignmentEdge>>& rows, int cols,
                                       double unmatched_cost);

}  // namespace pbd::registration
