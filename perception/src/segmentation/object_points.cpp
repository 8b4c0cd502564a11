// Segmentation stage object points (stages.h): the region of the table objects stand
// over, and the voxel filter of the points above it.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "stages.h"

namespace pbd::perception::segmentation {

// The table under the image's near corners (beyond the paper). Where the visible table
// reaches both image borders that meet at a corner of the near border, the table's edges
// are out of view on both sides, so the table (a convex top) goes on under that corner
// even where objects hide it there: their feet and rays fall in the corner between the
// visible table's hull and the two borders (mOSD test58: the boxes in the lower right
// corner, cut off by both borders). The corner's ray, where it meets the plane, joins the
// hull of the region objects must stand over. Image directions are the cloud frame's
// x / z, y / z (a camera frame, z forward); the borders are the extreme directions of the
// workspace points (strided, as the plane sample): the image's, or the workspace crop's,
// beyond which the table is not looked at either. "Reaching" one is coming within
// kBorderFraction of the extent of what is seen (~12 px of a 640 px image).
ConvexRegion tableRegion(const PointCloud& cloud, const Pose& T, const Pose& W, const TableSplit& split,
                         const std::vector<std::uint32_t>& idx, const SegmentationOptions& opt) {
  const Pose Winv = W.inverse();
  const Eigen::Vector3d sensor_w = Winv * T.translation();
  const bool sensor_above = sensor_w.z() > 0;
  const std::vector<Eigen::Vector2d>& hull = split.hull;
  std::vector<Eigen::Vector2d> region = hull;
  if (opt.table_under_corners && sensor_above && !split.table_cloud.empty()) {
    constexpr double kBorderFraction = 0.02;
    const std::size_t step = std::max<std::size_t>(1, idx.size() / 20000);
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300), tlo = lo, thi = hi;
    bool camera_frame = true;
    auto dir = [&](std::uint32_t i, Eigen::Vector2d* d) {
      const Eigen::Vector3f& p = cloud.points[i];
      if (!(p.z() > 0.05f)) return false;
      *d = Eigen::Vector2d(p.x() / p.z(), p.y() / p.z());
      return true;
    };
    Eigen::Vector2d d;
    for (std::size_t k = 0; k < idx.size() && camera_frame; k += step) {
      camera_frame = dir(idx[k], &d);
      lo = lo.cwiseMin(d), hi = hi.cwiseMax(d);
    }
    for (std::uint32_t i : split.table_cloud)
      if (camera_frame && dir(i, &d)) tlo = tlo.cwiseMin(d), thi = thi.cwiseMax(d);
    if (camera_frame) {
      const Eigen::Vector2d margin = kBorderFraction * (hi - lo);
      const bool reach_lo_u = tlo.x() <= lo.x() + margin.x(), reach_hi_u = thi.x() >= hi.x() - margin.x();
      const bool reach_lo_v = tlo.y() <= lo.y() + margin.y(), reach_hi_v = thi.y() >= hi.y() - margin.y();
      const Eigen::Matrix3d R_w_cloud = Winv.linear() * T.linear();
      // Only the two corners of the near border (the ones whose rays meet the plane nearest
      // the sensor's foot): there the hidden table lies between the visible table and the
      // sensor, as at the lower border of the ray test. Toward the far border the table may
      // end anywhere beyond what is seen (mOSD and the shared clouds have clutter there).
      struct Corner {
        double distance = std::numeric_limits<double>::infinity();
        Eigen::Vector2d hit = Eigen::Vector2d::Zero();
        bool reached = false;
      };
      std::array<Corner, 4> corners;
      for (int cu = 0; cu < 2; ++cu)
        for (int cv = 0; cv < 2; ++cv) {
          Corner& c = corners[2 * cu + cv];
          c.reached = (cu ? reach_hi_u : reach_lo_u) && (cv ? reach_hi_v : reach_lo_v);
          const Eigen::Vector3d ray = R_w_cloud * Eigen::Vector3d(cu ? hi.x() : lo.x(), cv ? hi.y() : lo.y(), 1.0);
          if (ray.z() >= -1e-9) continue;  // the corner's ray does not meet the plane
          const double t = -sensor_w.z() / ray.z();
          c.hit = sensor_w.head<2>() + t * ray.head<2>();
          c.distance = (c.hit - sensor_w.head<2>()).norm();
        }
      std::array<int, 4> by_distance{0, 1, 2, 3};
      std::sort(by_distance.begin(), by_distance.end(),
                [&](int a, int b) { return corners[a].distance < corners[b].distance; });
      for (int e = 0; e < 2; ++e) {
        const Corner& c = corners[by_distance[e]];
        if (c.reached && std::isfinite(c.distance)) region.push_back(c.hit);
      }
    }
  }
  // Every point above the table is tested against this region (straight down, then
  // along its ray): the inside grid answers most of them without the 20-30 edges' tests.
  constexpr double kInsideGridCell = 0.02;
  ConvexRegion out(region.size() > hull.size() ? convexHull(region) : hull);
  out.addInsideGrid(opt.table_margin, kInsideGridCell);
  return out;
}

ObjectVoxels voxelizeObjectPoints(const PointCloud& cloud, const Eigen::Vector3d& sensor_w, const ConvexRegion& region,
                                  bool use_color, const SegmentationOptions& opt, Scratch* s, SegmentationResult* r) {
  // Over the table: the point's foot straight down is inside the region (grown by the
  // margin), or the sensor's ray through the point meets the plane inside it. The visible
  // table ends where the image's lower border cuts it off, but the upper parts of an object
  // standing there are seen nearer the sensor than that cut, so their feet fall outside the
  // polygon (mOSD test55 and test58: the tops of the front objects). A ray can only meet the
  // plane beyond the point when the sensor is above it.
  const bool sensor_above = sensor_w.z() > 0;
  auto overTable = [&](const Eigen::Vector3f& w) {
    if (region.contains(Eigen::Vector2d(w.x(), w.y()), opt.table_margin)) return true;
    if (!sensor_above || w.z() >= sensor_w.z()) return false;
    const double t = sensor_w.z() / (sensor_w.z() - w.z());
    const Eigen::Vector2d hit = sensor_w.head<2>() + t * (w.cast<double>().head<2>() - sensor_w.head<2>());
    return region.contains(hit, opt.table_margin);
  };
  const double inv_voxel = 1.0 / opt.voxel_size;
  CellIndex& voxel_of = s->voxel_of;
  voxel_of.clear(s->above.size() / 4 + 16);
  struct Voxel {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    std::uint64_t key = 0;
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  };
  std::vector<Voxel> voxels;
  const std::vector<std::uint32_t>& idx = s->idx;
  const std::vector<Eigen::Vector3f>& pts = s->pts;
  std::vector<int>& point_voxel = s->point_voxel;
  std::vector<std::uint32_t>& kept = s->kept;
  std::vector<std::uint32_t>& kept_pts = s->kept_pts;
  point_voxel.clear();
  kept.clear();
  kept_pts.clear();
  point_voxel.reserve(s->above.size());
  // Points come in the cloud's order: in an organized cloud the next pixel is often in the
  // voxel of the one before (pixels ~1.7 mm apart at 1 m, voxels 4 mm), so the last
  // voxel is checked before the hash map.
  std::uint64_t last_key = 0;
  int last_voxel = -1;
  for (std::uint32_t k : s->above) {
    const Eigen::Vector3f& w = pts[k];
    if (!overTable(w)) continue;
    const std::uint64_t key = cellKey(static_cast<int>(std::floor(w.x() * inv_voxel)),
                                      static_cast<int>(std::floor(w.y() * inv_voxel)),
                                      static_cast<int>(std::floor(w.z() * inv_voxel)));
    if (last_voxel < 0 || key != last_key) {
      bool inserted = false;
      last_voxel = voxel_of.findOrInsert(key, static_cast<int>(voxels.size()), &inserted);
      if (inserted) voxels.push_back(Voxel{Eigen::Vector3d::Zero(), 0, key, Eigen::Vector3d::Zero()});
      last_key = key;
    }
    Voxel& v = voxels[last_voxel];
    v.sum += w.cast<double>();
    if (use_color) {
      const std::uint32_t c = cloud.rgb[idx[k]];
      v.rgb += Eigen::Vector3d((c >> 16) & 255, (c >> 8) & 255, c & 255);
    }
    ++v.count;
    point_voxel.push_back(last_voxel);
    kept.push_back(idx[k]);  // the cloud index
    kept_pts.push_back(k);   // its point in W
  }
  r->object_points = kept.size();
  // Deterministic voxel order (by key), whatever the hash map did.
  std::vector<std::pair<std::uint64_t, int>> by_key(voxels.size());
  for (std::size_t k = 0; k < voxels.size(); ++k) by_key[k] = {voxels[k].key, static_cast<int>(k)};
  std::sort(by_key.begin(), by_key.end());  // keys are unique: the same order as by key alone
  std::vector<int> order(voxels.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = by_key[k].second;
  ObjectVoxels out;
  out.rank.resize(voxels.size());
  for (std::size_t k = 0; k < order.size(); ++k) out.rank[order[k]] = static_cast<int>(k);
  out.centroid.resize(voxels.size());
  out.color.resize(use_color ? voxels.size() : 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    out.centroid[k] = voxels[order[k]].sum / voxels[order[k]].count;
    if (use_color) out.color[k] = voxels[order[k]].rgb / voxels[order[k]].count;
  }
  return out;
}

}  // namespace pbd::perception::segmentation
