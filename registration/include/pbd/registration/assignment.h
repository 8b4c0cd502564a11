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
// Costs must be finite.
std::vector<int> solveAssignment(const Eigen::MatrixXd& cost);

}  // namespace pbd::registration
