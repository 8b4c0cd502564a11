#include "pbd/sim/wiping.h"

#include <algorithm>
#include <cmath>

namespace pbd::sim {
namespace {

// Cells along the object's x and y.
Eigen::Vector2i gridSize(const WorldObject& object) {
  const Eigen::Vector3d& s = object.body.size;
  return {std::max(1, static_cast<int>(std::ceil(s.x() / kWipeCell - 1e-9))),
          std::max(1, static_cast<int>(std::ceil(s.y() / kWipeCell - 1e-9)))};
}

}  // namespace

void markWiped(WorldObject& object, const Eigen::Vector3d& tool, const SuccessCriterion& criterion) {
  const Eigen::Vector2i n = gridSize(object);
  if (object.wiped.size() != static_cast<std::size_t>(n.x() * n.y()))
    object.wiped.assign(static_cast<std::size_t>(n.x() * n.y()), 0);
  const Eigen::Vector3d local = object.body.pose.inverse(Eigen::Isometry) * tool;
  const Eigen::Vector3d& s = object.body.size;
  const double above = local.z() - 0.5 * s.z();
  if (above < 0.0 || above > criterion.wipe_above) return;
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j) {
      const Eigen::Vector2d centre(-0.5 * s.x() + (i + 0.5) * s.x() / n.x(), -0.5 * s.y() + (j + 0.5) * s.y() / n.y());
      if ((local.head<2>() - centre).norm() <= criterion.wipe_radius)
        object.wiped[static_cast<std::size_t>(i * n.y() + j)] = 1;
    }
}

double wipedFraction(const WorldObject& object) {
  if (object.wiped.empty()) return 0.0;
  return static_cast<double>(std::count(object.wiped.begin(), object.wiped.end(), 1)) /
         static_cast<double>(object.wiped.size());
}

}  // namespace pbd::sim
