#include "pbd/datasets/ground_truth_box.h"

#include <algorithm>
#include <cmath>

namespace pbd::datasets {
namespace {

// Sutherland-Hodgman: the part of polygon `in` where keep(p) >= 0 (keep is affine in p).
template <class P, class F>
std::vector<P> clipBy(const std::vector<P>& in, F keep) {
  std::vector<P> out;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const P& a = in[i];
    const P& b = in[(i + 1) % in.size()];
    const double ka = keep(a), kb = keep(b);
    if (ka >= 0) out.push_back(a);
    if ((ka >= 0) != (kb >= 0)) out.push_back(a + (b - a) * (ka / (ka - kb)));
  }
  return out;
}

// The points of the models' surface in the band lo < z <= hi of the table frame.
std::vector<Eigen::Vector3d> surfaceInBand(const std::vector<PosedModel>& models, const Pose& table_frame, double lo,
                                           double hi) {
  std::vector<Eigen::Vector3d> kept;
  const Pose to_table_inv = table_frame.inverse();
  for (const PosedModel& pm : models) {
    const Pose T = to_table_inv * pm.T_frame_model;
    std::vector<Eigen::Vector3d> v;
    v.reserve(pm.model->vertices.size());
    for (const auto& p : pm.model->vertices) v.push_back(T * p);
    if (pm.model->triangles.empty()) {
      for (const auto& p : v)
        if (p.z() > lo && p.z() <= hi) kept.push_back(p);
      continue;
    }
    for (const auto& t : pm.model->triangles) {
      const Eigen::Vector3d &a = v[t[0]], &b = v[t[1]], &c = v[t[2]];
      const double zmin = std::min({a.z(), b.z(), c.z()}), zmax = std::max({a.z(), b.z(), c.z()});
      if (zmax < lo || zmin > hi) continue;  // wholly outside the band
      if (zmin >= lo && zmax <= hi) {        // wholly inside: its corners are its extremes
        kept.insert(kept.end(), {a, b, c});
        continue;
      }
      std::vector<Eigen::Vector3d> poly{a, b, c};
      poly = clipBy(poly, [lo](const Eigen::Vector3d& p) { return p.z() - lo; });
      poly = clipBy(poly, [hi](const Eigen::Vector3d& p) { return hi - p.z(); });
      kept.insert(kept.end(), poly.begin(), poly.end());
    }
  }
  return kept;
}

// Akl-Toussaint: drops the points strictly inside the octagon of the extreme points along
// x, y and the two diagonals; they cannot be on the convex hull, so the minimum-area
// rectangle is unchanged and its hull sort sees a few hundred points instead of ~1e5.
std::vector<Eigen::Vector2d> hullCandidates(const std::vector<Eigen::Vector2d>& pts) {
  const Eigen::Vector2d dirs[8] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
  Eigen::Vector2d ext[8];
  double best[8];
  for (int k = 0; k < 8; ++k) best[k] = -1e300;
  for (const auto& p : pts)
    for (int k = 0; k < 8; ++k)
      if (const double d = dirs[k].dot(p); d > best[k]) best[k] = d, ext[k] = p;
  std::vector<Eigen::Vector2d> octagon;
  for (const auto& e : ext)
    if (octagon.empty() || (e - octagon.back()).norm() > 0) octagon.push_back(e);
  if (octagon.size() > 1 && (octagon.front() - octagon.back()).norm() == 0) octagon.pop_back();
  if (octagon.size() < 3) return pts;
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : pts) {
    bool inside = true;
    for (std::size_t i = 0; i < octagon.size() && inside; ++i) {
      const Eigen::Vector2d &e0 = octagon[i], &e1 = octagon[(i + 1) % octagon.size()];
      inside = (e1.x() - e0.x()) * (p.y() - e0.y()) - (e1.y() - e0.y()) * (p.x() - e0.x()) > 0;
    }
    if (!inside) out.push_back(p);
  }
  return out;
}

}  // namespace

GroundTruthBox groundTruthBox(const std::vector<PosedModel>& models, const Pose& table_frame,
                              const perception::SegmentationOptions& options) {
  GroundTruthBox box;
  const auto pts = surfaceInBand(models, table_frame, options.min_object_height, options.max_object_height);
  if (pts.empty()) return box;
  std::vector<Eigen::Vector2d> foot;
  foot.reserve(pts.size());
  double zlo = 1e300, zhi = -1e300;
  for (const auto& p : pts) {
    foot.emplace_back(p.x(), p.y());
    zlo = std::min(zlo, p.z()), zhi = std::max(zhi, p.z());
  }
  const perception::Rectangle2d rect = perception::minAreaRectangle(hullCandidates(foot));
  box.valid = true;
  box.dimensions = Eigen::Vector3d(std::max(rect.extents.x(), options.voxel_size),
                                   std::max(rect.extents.y(), options.voxel_size), std::max(zhi - zlo, options.voxel_size));
  box.pose = table_frame * makePose(rect.center.x(), rect.center.y(), 0.5 * (zlo + zhi), 0, 0, rect.yaw);
  box.footprint = boxFootprint(box.pose, box.dimensions, table_frame);
  return box;
}

std::vector<Eigen::Vector2d> boxFootprint(const Pose& box, const Eigen::Vector3d& dims, const Pose& table_frame) {
  const Pose in_table = table_frame.inverse() * box;
  std::vector<Eigen::Vector2d> corners;
  for (const auto& c : {Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1), Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1)}) {
    const Eigen::Vector3d p = in_table * Eigen::Vector3d(0.5 * c.x() * dims.x(), 0.5 * c.y() * dims.y(), 0);
    corners.emplace_back(p.x(), p.y());
  }
  // Counter-clockwise seen from above (+z), whatever the box's own z says.
  if (polygonArea(corners) < 0) std::reverse(corners.begin(), corners.end());
  return corners;
}

double polygonArea(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& w = p[(i + 1) % p.size()];
    a += u.x() * w.y() - w.x() * u.y();
  }
  return 0.5 * a;
}

double convexOverlapArea(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  std::vector<Eigen::Vector2d> poly = a;
  for (std::size_t i = 0; i < b.size() && !poly.empty(); ++i) {
    const Eigen::Vector2d e0 = b[i], e1 = b[(i + 1) % b.size()];
    // Left of the edge e0 -> e1 is inside a counter-clockwise polygon.
    poly = clipBy(poly, [&](const Eigen::Vector2d& p) {
      return (e1.x() - e0.x()) * (p.y() - e0.y()) - (e1.y() - e0.y()) * (p.x() - e0.x());
    });
  }
  return poly.size() < 3 ? 0.0 : std::abs(polygonArea(poly));
}

}  // namespace pbd::datasets
