// Segmentation stage landmarks (stages.h): a box landmark per cluster, the points'
// labels, the fine models, and the near-table recovery.
#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <string>

#include "stages.h"

#include "pbd/perception/object_kind.h"

namespace pbd::perception::segmentation {
namespace {

// A fine-model cell of object `obj` (< kMaxFineObjects): the object in the top 10 bits,
// then three signed 18-bit cell coordinates (+-131 000 cells: 13 m at the smallest grid
// IsValid allows), so one 64-bit compare orders the cells object by object.
constexpr std::size_t kMaxFineObjects = 1024;
std::uint64_t fineKey(std::size_t obj, int x, int y, int z) {
  constexpr std::uint64_t m = (1u << 18) - 1;
  return (static_cast<std::uint64_t>(obj) << 54) | ((static_cast<std::uint64_t>(x) & m) << 36) |
         ((static_cast<std::uint64_t>(y) & m) << 18) | (static_cast<std::uint64_t>(z) & m);
}

// The landmark of one cluster: the box its footprint's minimum-area rectangle spans
// between its lowest and highest voxel (in the output frame), its voxel centroids as the
// model (landmark frame) and as points (output frame).
Candidate boxOfCluster(const std::vector<int>& m, int cluster, const std::vector<Eigen::Vector3d>& centroid,
                       const Pose& W, const SegmentationOptions& opt) {
  std::vector<Eigen::Vector2d> foot;
  foot.reserve(m.size());
  double zlo = 1e300, zhi = -1e300;
  for (int k : m) {
    foot.emplace_back(centroid[k].x(), centroid[k].y());
    zlo = std::min(zlo, centroid[k].z());
    zhi = std::max(zhi, centroid[k].z());
  }
  const Rectangle2d rect = minAreaRectangle(foot);
  // The box spans the voxel centroids; widen by one voxel so a box of a flat face is not 0 thick.
  const Eigen::Vector3d dims(std::max(rect.extents.x(), opt.voxel_size), std::max(rect.extents.y(), opt.voxel_size),
                             std::max(zhi - zlo, opt.voxel_size));
  const Pose box_w = makePose(rect.center.x(), rect.center.y(), 0.5 * (zlo + zhi), 0, 0, rect.yaw);
  const Pose box = W * box_w;
  const Pose box_inv_w = box_w.inverse();
  Candidate cand;
  cand.cluster = cluster;
  cand.center = rect.center;
  std::vector<Eigen::Vector3f> local;
  local.reserve(m.size());
  cand.object.points.reserve(m.size());
  for (int k : m) {
    local.push_back((box_inv_w * centroid[k]).cast<float>());
    cand.object.points.push_back((W * centroid[k]).cast<float>());
  }
  for (int sx : {-1, 1})
    for (int sy : {-1, 1}) {
      const int ex = sx, ey = sx * sy;  // corners in order around the rectangle
      cand.object.footprint.push_back(
          W * (box_w * Eigen::Vector3d(0.5 * ex * dims.x(), 0.5 * ey * dims.y(), -0.5 * dims.z())));
    }
  cand.object.landmark = makeObjectLandmark("", box, dims, std::move(local));
  return cand;
}

using Feet = std::vector<std::pair<std::uint64_t, int>>;  // (cell key, voxel), sorted

// Where each cell's feet are in `feet` (sorted by cell key, then voxel): a dense grid of
// the cells between the feet's lowest and highest cell coordinates, or (when that would
// exceed kMaxCells) a binary search of the keys.
class FeetGrid {
 public:
  FeetGrid(const Feet& feet, const std::vector<Eigen::Vector3d>& centroid, double rad) {
    if (feet.empty()) return;
    int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
    for (const auto& f : feet) {
      const int x = static_cast<int>(std::floor(centroid[f.second].x() / rad));
      const int y = static_cast<int>(std::floor(centroid[f.second].y() / rad));
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
    const std::int64_t cells = (static_cast<std::int64_t>(x1) - x0 + 1) * (static_cast<std::int64_t>(y1) - y0 + 1);
    if (cells > kMaxCells) return;
    x0_ = x0, y0_ = y0, w_ = x1 - x0 + 1, h_ = y1 - y0 + 1;
    begin_.assign(static_cast<std::size_t>(cells), 0);
    end_.assign(static_cast<std::size_t>(cells), 0);
    for (std::size_t a = 0; a < feet.size();) {
      std::size_t b = a;
      while (b < feet.size() && feet[b].first == feet[a].first) ++b;
      const int x = static_cast<int>(std::floor(centroid[feet[a].second].x() / rad));
      const int y = static_cast<int>(std::floor(centroid[feet[a].second].y() / rad));
      const std::size_t c = static_cast<std::size_t>(y - y0_) * w_ + (x - x0_);
      begin_[c] = static_cast<int>(a), end_[c] = static_cast<int>(b);
      a = b;
    }
    dense_ = true;
  }
  // The feet of cell (cx, cy).
  std::pair<Feet::const_iterator, Feet::const_iterator> run(int cx, int cy, const Feet& feet) const {
    if (!dense_) {
      const std::uint64_t key = cellKey(cx, cy, 0);
      auto it = std::lower_bound(feet.begin(), feet.end(), std::make_pair(key, INT_MIN));
      auto end = it;
      while (end != feet.end() && end->first == key) ++end;
      return {it, end};
    }
    if (cx < x0_ || cy < y0_ || cx >= x0_ + w_ || cy >= y0_ + h_) return {feet.end(), feet.end()};
    const std::size_t c = static_cast<std::size_t>(cy - y0_) * w_ + (cx - x0_);
    return {feet.begin() + begin_[c], feet.begin() + end_[c]};
  }

 private:
  static constexpr std::int64_t kMaxCells = 1 << 22;
  bool dense_ = false;
  int x0_ = 0, y0_ = 0, w_ = 0, h_ = 0;
  std::vector<int> begin_, end_;
};

}  // namespace

std::vector<Candidate> boxLandmarks(const Clusters& clusters, const std::vector<Eigen::Vector3d>& centroid,
                                    const Pose& W, const SegmentationOptions& opt, std::vector<int>* object_of_cluster) {
  std::vector<Candidate> candidates;
  for (std::size_t c = 0; c < clusters.members.size(); ++c) {
    const auto& m = clusters.members[c];
    if (static_cast<int>(m.size()) < opt.min_cluster_voxels || static_cast<int>(m.size()) > opt.max_cluster_voxels)
      continue;
    candidates.push_back(boxOfCluster(m, static_cast<int>(c), centroid, W, opt));
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.center.y() != b.center.y()) return a.center.y() > b.center.y();
    return a.center.x() < b.center.x();
  });
  object_of_cluster->assign(clusters.members.size(), -1);
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    (*object_of_cluster)[candidates[k].cluster] = static_cast<int>(k);
  }
  return candidates;
}

void labelPointsAndFineModels(const Clusters& clusters, const ObjectVoxels& voxels,
                              const std::vector<int>& object_of_cluster, const Pose& W, const SegmentationOptions& opt,
                              Scratch* s, std::vector<Candidate>* candidates_io, SegmentationResult* r) {
  std::vector<Candidate>& candidates = *candidates_io;
  const std::vector<Eigen::Vector3f>& pts = s->pts;
  // Fine models (SegmentationOptions::fine_model_grid): which objects get one (the first
  // kMaxFineObjects only: a key holds 10 bits of object index), and their points' cells,
  // collected in the labelling pass below.
  std::vector<char> fine(candidates.size(), 0);
  bool any_fine = false;
  if (opt.fine_model_grid > 0)
    for (std::size_t k = 0; k < candidates.size() && k < kMaxFineObjects; ++k)
      if (candidates[k].object.landmark.dimensions.x() <= opt.fine_model_max_length) fine[k] = 1, any_fine = true;
  auto& fine_cells = s->fine_cells;
  fine_cells.clear();
  const double inv_fine = any_fine ? 1.0 / opt.fine_model_grid : 0.0;
  for (std::size_t k = 0; k < s->kept.size(); ++k) {
    const int obj = object_of_cluster[clusters.cluster_of[voxels.rank[s->point_voxel[k]]]];
    if (obj >= 0) {
      r->point_class[s->kept[k]] = obj;
      ++candidates[obj].object.source_points;
      if (fine[obj]) {
        const Eigen::Vector3f& w = pts[s->kept_pts[k]];
        fine_cells.emplace_back(fineKey(obj, static_cast<int>(std::floor(w.x() * inv_fine)),
                                        static_cast<int>(std::floor(w.y() * inv_fine)),
                                        static_cast<int>(std::floor(w.z() * inv_fine))),
                                s->kept_pts[k]);
      }
    }
  }
  // The fine models replace the voxel centroids as the objects' points: each cell's mean,
  // cells in key order; sorting by point index too makes each mean's sum order, and so its
  // rounding, the same whatever the sort did.
  if (fine_cells.empty()) return;
  std::sort(fine_cells.begin(), fine_cells.end());
  for (std::size_t a = 0; a < fine_cells.size();) {
    const std::uint64_t obj = fine_cells[a].first >> 54;
    std::size_t end = a;
    while (end < fine_cells.size() && (fine_cells[end].first >> 54) == obj) ++end;
    ObjectCluster& o = candidates[obj].object;
    const Pose box_inv = o.landmark.pose.inverse();
    o.points.clear();
    o.landmark.points.clear();
    for (std::size_t b = a; b < end;) {
      const std::uint64_t cell = fine_cells[b].first;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (; b < end && fine_cells[b].first == cell; ++b, ++n) sum += pts[fine_cells[b].second].cast<double>();
      const Eigen::Vector3d p = W * (sum / n);
      o.points.push_back(p.cast<float>());
      o.landmark.points.push_back((box_inv * p).cast<float>());
    }
    a = end;
  }
}

void recoverNearTable(const std::vector<std::uint32_t>& low, const Clusters& clusters,
                      const std::vector<Eigen::Vector3d>& centroid, const std::vector<int>& object_of_cluster,
                      const SegmentationOptions& opt, const Scratch& s, std::vector<Candidate>* candidates,
                      SegmentationResult* r) {
  // Objects that do not reach down to the cut (stacked on another) have no lowest voxels here.
  if (!(opt.recover_near_table && opt.near_table_radius > 0 && !low.empty() && !candidates->empty())) return;
  const double rad = opt.near_table_radius, rad2 = rad * rad;
  const double foot_top = opt.min_object_height + opt.cluster_tolerance;
  auto cell2 = [&](double x, double y) {
    return cellKey(static_cast<int>(std::floor(x / rad)), static_cast<int>(std::floor(y / rad)), 0);
  };
  std::vector<std::pair<std::uint64_t, int>> feet;  // (cell, voxel), voxel of an object
  for (const auto& cand : *candidates)
    for (int k : clusters.members[cand.cluster])
      if (centroid[k].z() <= foot_top) feet.emplace_back(cell2(centroid[k].x(), centroid[k].y()), k);
  std::sort(feet.begin(), feet.end());
  // The feet of each cell, found through a dense grid over the cells that hold feet (a
  // cell's run of `feet`, in the sorted order): one read per cell instead of a binary
  // search of all the feet. Where that grid would be large (feet spread over metres), the
  // binary search.
  const FeetGrid grid(feet, centroid, rad);
  auto run = [&](int cx, int cy) { return grid.run(cx, cy, feet); };
  // The feet's top-view bounding box, grown by the radius: most low points (table noise
  // far from any object) are rejected by it before any cell is looked up.
  Eigen::Vector2f box_lo(std::numeric_limits<float>::max(), std::numeric_limits<float>::max());
  Eigen::Vector2f box_hi = -box_lo;
  for (const auto& f : feet) {
    const Eigen::Vector2f c = centroid[f.second].head<2>().cast<float>();
    box_lo = box_lo.cwiseMin(c), box_hi = box_hi.cwiseMax(c);
  }
  box_lo.array() -= static_cast<float>(rad), box_hi.array() += static_cast<float>(rad);
  for (std::uint32_t k : low) {
    const Eigen::Vector3f& w = s.pts[k];
    if (w.x() < box_lo.x() || w.y() < box_lo.y() || w.x() > box_hi.x() || w.y() > box_hi.y()) continue;
    const int cx = static_cast<int>(std::floor(w.x() / rad)), cy = static_cast<int>(std::floor(w.y() / rad));
    double best = rad2;
    int best_obj = -1;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy) {
        const auto [begin, end] = run(cx + dx, cy + dy);
        for (auto it = begin; it != end; ++it) {
          const Eigen::Vector3d& c = centroid[it->second];
          const double d2 = (c.x() - w.x()) * (c.x() - w.x()) + (c.y() - w.y()) * (c.y() - w.y());
          if (d2 <= best) best = d2, best_obj = object_of_cluster[clusters.cluster_of[it->second]];
        }
      }
    if (best_obj < 0) continue;
    r->point_class[s.idx[k]] = best_obj;
    ++(*candidates)[best_obj].object.source_points;
    ++r->near_table_points;
  }
}

void nameObjects(std::vector<ObjectCluster>* objects) {
  std::vector<std::string> kinds;
  kinds.reserve(objects->size());
  for (const auto& o : *objects) kinds.push_back(objectKind(o.landmark));
  const std::vector<std::string> names = namesByKind(kinds);
  for (std::size_t k = 0; k < objects->size(); ++k) (*objects)[k].landmark.name = names[k];
}

}  // namespace pbd::perception::segmentation
