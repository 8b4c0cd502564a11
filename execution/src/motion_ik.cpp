#include "motion_ik.h"

#include <algorithm>
#include <cmath>

#include "pbd/execution/trajectory.h"

namespace pbd::execution_detail {

double largestJointChange(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const std::vector<bool>& continuous) {
  double largest = 0.0;
  for (int j = 0; j < a.size(); ++j) {
    const bool wraps = static_cast<std::size_t>(j) < continuous.size() && continuous[static_cast<std::size_t>(j)];
    largest = std::max(largest, std::abs(wraps ? shortestAngularDistance(a[j], b[j]) : b[j] - a[j]));
  }
  return largest;
}

MotionIkResult solveMotionPath(const std::vector<Pose>& targets, const Eigen::VectorXd& seed,
                               const std::function<planning::IkResult(const Pose&, const Eigen::VectorXd&)>& solve_at,
                               const std::vector<bool>& continuous, double max_joint_step) {
  MotionIkResult out;
  Eigen::VectorXd previous = seed;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    planning::IkResult r = solve_at(targets[i], previous);
    if (!r.success) {
      out.outcome = MotionIkResult::Outcome::kUnreachable;
      out.failed = i;
      out.ik = std::move(r);
      return out;
    }
    // The first sample is where the approach from the previous step ends (a keyframe-like
    // move of any length); from there on the arm must follow the path continuously.
    if (i > 0) {
      const double jump = largestJointChange(previous, r.q, continuous);
      if (jump > max_joint_step) {
        out.outcome = MotionIkResult::Outcome::kDiscontinuous;
        out.failed = i;
        out.jump = jump;
        return out;
      }
    }
    previous = r.q;
    out.configurations.push_back(r.q);
  }
  return out;
}

namespace {

// a + f (b - a), continuous joints the short way.
Eigen::VectorXd between(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double f, const std::vector<bool>& continuous) {
  Eigen::VectorXd q = a;
  for (int j = 0; j < a.size(); ++j) {
    const bool wraps = static_cast<std::size_t>(j) < continuous.size() && continuous[static_cast<std::size_t>(j)];
    q[j] += f * (wraps ? shortestAngularDistance(a[j], b[j]) : b[j] - a[j]);
  }
  return q;
}

}  // namespace

std::vector<Eigen::VectorXd> resampleConfigurations(const std::vector<Eigen::VectorXd>& path, std::size_t count,
                                                    const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                                                    const std::vector<bool>& continuous) {
  std::vector<Eigen::VectorXd> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    // Evenly by index: the i-th of `count` at the same fraction of the other path.
    const double f = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
    if (path.empty()) {
      out.push_back(between(from, to, f, continuous));
      continue;
    }
    const double x = f * static_cast<double>(path.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(x));
    const std::size_t hi = std::min(lo + 1, path.size() - 1);
    out.push_back(between(path[lo], path[hi], x - static_cast<double>(lo), continuous));
  }
  return out;
}

}  // namespace pbd::execution_detail
