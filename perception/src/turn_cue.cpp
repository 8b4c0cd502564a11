#include "pbd/perception/turn_cue.h"

#include <cmath>

#include <Eigen/Geometry>

namespace pbd::perception {

bool TurnCueOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(height_tolerance > 0)) return fail("turn_cue.height_tolerance must be > 0");
  if (!(margin >= 0 && margin < 1)) return fail("turn_cue.margin must be in [0, 1)");
  if (!(min_turn_deg > 90 && min_turn_deg <= 180)) return fail("turn_cue.min_turn_deg must be in (90, 180]");
  if (!(max_offset_factor >= 1)) return fail("turn_cue.max_offset_factor must be >= 1");
  return true;
}

double yawBetweenDeg(const Pose& a, const Pose& b, const Eigen::Vector3d& up) {
  // Each frame's x axis projected on the table plane; the angle between the projections.
  const Eigen::Vector3d n = up.normalized();
  const auto flat = [&](const Pose& p) {
    const Eigen::Vector3d x = p.linear().col(0);
    return Eigen::Vector3d(x - x.dot(n) * n);
  };
  const Eigen::Vector3d u = flat(a), v = flat(b);
  if (u.norm() < 1e-9 || v.norm() < 1e-9) return 0.0;
  return std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / M_PI;
}

int preferByTurnCue(const std::vector<TurnCandidate>& c, int best, const Eigen::Vector3d& up,
                    const TurnCueOptions& opt) {
  if (!opt.enabled || best < 0 || best >= static_cast<int>(c.size())) return best;
  int chosen = best;
  double bar = c[best].fine_agreement + opt.margin;
  for (int j = 0; j < static_cast<int>(c.size()); ++j) {
    if (j == best || yawBetweenDeg(c[j].pose, c[best].pose, up) < opt.min_turn_deg) continue;
    if (c[j].fine_agreement > bar) bar = c[j].fine_agreement, chosen = j;
  }
  return chosen;
}

}  // namespace pbd::perception
