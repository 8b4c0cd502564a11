// The two-arm path check (path_check.h): dense samples at a resolution from link geometry.
#include "pbd/planning/path_check.h"

#include <algorithm>
#include <cmath>

namespace pbd::planning {
namespace {

// Radius of the smallest sphere about the shape's origin that holds it.
double boundingRadius(const CollisionShape& s) {
  switch (s.type) {
    case ShapeType::kBox: return 0.5 * s.box_size.norm();
    case ShapeType::kSphere: return s.radius;
    case ShapeType::kCylinder: return std::hypot(s.radius, 0.5 * s.length);
    case ShapeType::kCapsule: return s.radius + 0.5 * s.length;
    case ShapeType::kMesh: return 0.0;  // not collided (collision.cpp)
  }
  return 0.0;
}

// How much deeper a contact of the start may get along the move (m): FCL's distances of
// boxes carry about a tenth of a millimetre of numerical noise, and a hand sliding along
// the table at the start's height must not be refused for it.
constexpr double kStartDepthTolerance = 1e-3;

}  // namespace

bool PathCheckOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(max_point_step > 0) || !std::isfinite(max_point_step)) return fail("max_point_step must be positive and finite");
  if (max_samples < 1) return fail("max_samples must be at least 1");
  return true;
}

const char* toString(PathOutcome outcome) {
  switch (outcome) {
    case PathOutcome::kClear: return "clear";
    case PathOutcome::kWorld: return "touches the world";
    case PathOutcome::kArms: return "the arms touch";
    case PathOutcome::kTooLong: return "too long to check";
  }
  return "unknown";
}

Eigen::VectorXd jointReach(const ChainModel& chain) {
  const int n = chain.numJoints();
  const auto& segments = chain.segments();
  Eigen::VectorXd reach = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    if (segments[static_cast<std::size_t>(j)].type == JointType::kPrismatic) {
      reach[j] = 1.0;
      continue;
    }
    // Joint j's child frame sits on its axis; a shape on frame i >= j is at most the
    // fixed offsets of joints j+1..i, its own offset and its radius away from it.
    for (const auto& shape : chain.attachedShapes()) {
      if (shape.frame < j) continue;
      double r = shape.offset.translation().norm() + boundingRadius(shape.shape);
      for (int m = j + 1; m <= shape.frame; ++m) r += segments[static_cast<std::size_t>(m)].fixed.translation().norm();
      reach[j] = std::max(reach[j], r);
    }
  }
  return reach;
}

int pathSamples(const Eigen::VectorXd& reach, const Eigen::VectorXd& dq, double max_step) {
  const double travel = reach.cwiseProduct(dq.cwiseAbs()).sum();
  return std::max(1, static_cast<int>(std::ceil(travel / max_step)));
}

PathCheckResult checkTwoArmPath(std::array<ArmCollisionChecker*, 2> checkers,
                                const std::array<Eigen::VectorXd, 2>& reach,
                                const std::array<Eigen::VectorXd, 2>& from, const std::array<Eigen::VectorXd, 2>& to,
                                const PathCheckOptions& options) {
  PathCheckResult result;
  const std::array<Eigen::VectorXd, 2> delta = {to[0] - from[0], to[1] - from[1]};
  const int n = std::max(pathSamples(reach[0], delta[0], options.max_point_step),
                         pathSamples(reach[1], delta[1], options.max_point_step));
  if (n > options.max_samples) {
    result.outcome = PathOutcome::kTooLong;
    return result;
  }
  // The start is where the arms are: what is within the margin there may stay, not go deeper.
  struct StartContactsScope {
    std::array<ArmCollisionChecker*, 2> checkers;
    ~StartContactsScope() {
      for (auto* c : checkers) c->setStartContacts({});
    }
  } scope{checkers};
  for (int a = 0; a < 2; ++a) {
    std::vector<StartContact> at_start =
        checkers[a]->marginContacts(from[a], a == 0 ? checkers[1] : nullptr, a == 0 ? &from[1] : nullptr);
    result.start_contacts += static_cast<int>(at_start.size());
    checkers[a]->setStartContacts(std::move(at_start), kStartDepthTolerance);
  }
  // The arms' own pair at half the step (CollisionOptions::arm_margin: both arms move, so
  // one's points move relative to the other's by up to twice a single arm's step).
  std::array<Eigen::VectorXd, 2> q;
  for (int half = 1; half <= 2 * n; ++half) {
    const double s = static_cast<double>(half) / (2 * n);
    for (int a = 0; a < 2; ++a) q[a] = from[a] + s * delta[a];
    const bool world_sample = half % 2 == 0;
    if (world_sample) ++result.samples;
    for (int a = 0; a < 2 && world_sample; ++a)
      if (checkers[a]->inCollision(q[a], /*with_margin=*/true, &result.pair)) {
        result.outcome = PathOutcome::kWorld;
        result.arm = a;
        result.s = s;
        return result;
      }
    if (checkers[0]->armsTouch(q[0], *checkers[1], q[1], /*with_margin=*/true, &result.pair)) {
      result.outcome = PathOutcome::kArms;
      result.arm = 0;
      result.s = s;
      return result;
    }
  }
  return result;
}

}  // namespace pbd::planning
