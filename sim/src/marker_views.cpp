// Random tag views for the generated marker evaluation set.
#include <cmath>

#include "pbd/sim/marker_views.h"

namespace pbd::sim {

Status checkRanges(const MarkerViewRanges& r) {
  if (!(r.min_distance_m > 0.0) || !(r.max_distance_m >= r.min_distance_m))
    return Status::Error("marker views: distances must satisfy 0 < min <= max");
  if (!(r.min_tilt_deg >= 0.0) || !(r.max_tilt_deg >= r.min_tilt_deg) || !(r.max_tilt_deg < 85.0))
    return Status::Error("marker views: tilts must satisfy 0 <= min <= max < 85 deg");
  if (!(r.tag_size_m > 0.0)) return Status::Error("marker views: tag size must be positive");
  if (tagFamilySize(r.family) == 0) return Status::Error("marker views: family '" + r.family + "' cannot be rendered");
  return Status::Ok();
}

MarkerView sampleMarkerView(const PinholeCamera& cam, const MarkerViewRanges& r, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  TagPattern pattern;
  MarkerView view;
  view.tag.family = r.family;
  view.tag.size_m = r.tag_size_m;
  view.tag.id = static_cast<int>(U(rng) * tagFamilySize(r.family)) % tagFamilySize(r.family);
  (void)makeTagPattern(r.family, view.tag.id, &pattern);
  const double half = 0.5 * r.tag_size_m * pattern.total_width / pattern.border_width;  // with quiet zone
  for (int attempt = 0;; ++attempt) {
    const double dist = r.min_distance_m + U(rng) * (r.max_distance_m - r.min_distance_m);
    const double tilt = (r.min_tilt_deg + U(rng) * (r.max_tilt_deg - r.min_tilt_deg)) * M_PI / 180.0;
    const double u = U(rng) * (cam.width - 1), v = U(rng) * (cam.height - 1);
    const Eigen::Vector3d centre = Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0).normalized() * dist;
    const Eigen::Vector3d to_cam = -centre.normalized();
    // Tilt: turn the normal away from the line of sight about a random perpendicular axis.
    Eigen::Vector3d e1 = to_cam.unitOrthogonal(), e2 = to_cam.cross(e1);
    const double az = 2.0 * M_PI * U(rng);
    const Eigen::Vector3d axis = std::cos(az) * e1 + std::sin(az) * e2;
    const Eigen::Vector3d z = Eigen::AngleAxisd(tilt, axis) * to_cam;
    // In-plane rotation: uniform.
    Eigen::Vector3d x0 = z.unitOrthogonal();
    const Eigen::Vector3d x = Eigen::AngleAxisd(2.0 * M_PI * U(rng), z) * x0;
    Pose T = Pose::Identity();
    T.linear().col(0) = x;
    T.linear().col(1) = z.cross(x);
    T.linear().col(2) = z;
    T.translation() = centre;
    bool inside = true;
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0}) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(sx * half, sy * half, 0.0);
        const double pu = cam.fx * p.x() / p.z() + cam.cx, pv = cam.fy * p.y() / p.z() + cam.cy;
        if (p.z() <= 0.0 || pu < r.image_margin_px || pv < r.image_margin_px || pu > cam.width - 1 - r.image_margin_px ||
            pv > cam.height - 1 - r.image_margin_px)
          inside = false;
      }
    if (!inside && attempt < 1000) continue;
    view.tag.camera_T_tag = T;
    view.distance_m = dist;
    view.tilt_deg = tilt * 180.0 / M_PI;
    return view;
  }
}

}  // namespace pbd::sim
