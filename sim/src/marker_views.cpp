// Random tag views for the generated marker evaluation set.
#include <array>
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
  if (r.placement != "board" && r.placement != "table" && r.placement != "object" && r.placement != "mixed")
    return Status::Error("marker views: placement '" + r.placement + "' is not one of board, table, object, mixed");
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
    std::string placement = r.placement;
    if (placement == "mixed") placement = std::array<const char*, 3>{"board", "table", "object"}[static_cast<int>(U(rng) * 3) % 3];
    if (placement == "board") return view;
    // The quiet zone's half diagonal: the tag, turned any way in its plane, stays
    // inside a face whose centre is at least this far from every edge.
    const double reach = half * std::sqrt(2.0) + 0.005;
    const auto uniform = [&](double lo, double hi) { return lo + U(rng) * (hi - lo); };
    // A table top through `point` with normal `up` (2.0 x 1.6 m, wood-like grain: large
    // enough to fill the view at these distances, so the table, not the wall behind it,
    // is the dominant plane perception sees).
    const auto table = [&](const Eigen::Vector3d& point, const Eigen::Vector3d& up) {
      SimSurface t;
      Eigen::Matrix3d R;
      R.col(2) = up;
      R.col(0) = Eigen::AngleAxisd(2.0 * M_PI * U(rng), up) * up.unitOrthogonal();
      R.col(1) = up.cross(R.col(0));
      t.camera_T_surface.linear() = R;
      t.camera_T_surface.translation() = point + R.col(0) * uniform(-0.2, 0.2) + R.col(1) * uniform(-0.15, 0.15);
      t.half_x = 1.0;
      t.half_y = 0.8;
      t.level = 120.0;
      t.texture = 12.0;
      return t;
    };
    const Eigen::Vector3d c = T.translation();
    if (placement == "table") {
      view.placement = "table";
      view.surfaces.push_back(table(c, z));
      return view;
    }
    Eigen::Matrix3d B;  // box axes in the camera frame
    Eigen::Vector3d size, box_centre, table_point, up;
    if (U(rng) < 0.5) {
      // On the top face: the box's up is the tag's normal, the table under the box.
      view.placement = "object_top";
      up = z;
      B.col(2) = z;
      B.col(0) = Eigen::AngleAxisd(2.0 * M_PI * U(rng), z) * z.unitOrthogonal();
      B.col(1) = z.cross(B.col(0));
      size = {uniform(0.20, 0.32), uniform(0.20, 0.32), uniform(0.05, 0.25)};
      box_centre = c + B.col(0) * uniform(-1.0, 1.0) * (0.5 * size.x() - reach) +
                   B.col(1) * uniform(-1.0, 1.0) * (0.5 * size.y() - reach) - 0.5 * size.z() * z;
    } else {
      // On a side face: the box's up is the image's up (-y of the optical frame) made
      // perpendicular to the tag's normal, flipped if the camera would be under the table.
      view.placement = "object_side";
      up = Eigen::Vector3d(0.0, -1.0, 0.0) - z * (-z.y());
      up = up.norm() > 1e-6 ? up.normalized() : T.linear().col(1);
      size = {uniform(0.10, 0.30), uniform(0.20, 0.32), uniform(0.20, 0.32)};
      const double dy = uniform(-1.0, 1.0) * (0.5 * size.y() - reach), dz = uniform(-1.0, 1.0) * (0.5 * size.z() - reach);
      for (int flip = 0; flip < 2; ++flip) {
        B.col(0) = z;  // the face with the tag is the box's +x face
        B.col(2) = up;
        B.col(1) = up.cross(z);
        box_centre = c + B.col(1) * dy + B.col(2) * dz - 0.5 * size.x() * z;
        if (-(box_centre - 0.5 * size.z() * up).dot(up) > 0.0) break;
        up = -up;
      }
    }
    view.camera_T_box.linear() = B;
    view.camera_T_box.translation() = box_centre;
    view.box_size = size;
    view.surfaces = boxSurfaces(view.camera_T_box, size, 175.0);
    view.surfaces.push_back(table(box_centre - 0.5 * size.z() * up, up));  // under the box
    return view;
  }
}

SimScene markerViewScene(const MarkerView& view) {
  SimScene scene;
  scene.tags.push_back(view.tag);
  if (view.placement != "board") {
    scene.tags.back().board_margin_m = 0.0;  // printed on the surface
    // The room behind a table lies beyond the Kinect v1's 4 m range: the image sees the
    // wall's texture, the depth image has no return there (as for a real far wall),
    // so the table is the only large plane in the depth.
    scene.background_distance_m = 5.0;
  }
  scene.surfaces = view.surfaces;
  return scene;
}

}  // namespace pbd::sim
