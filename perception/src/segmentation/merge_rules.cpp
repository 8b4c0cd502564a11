// Segmentation stage merge rules (stages.h): which faces make one segment. Each rule
// unites faces in a union-find; a later rule sees the segments the earlier ones made.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "stages.h"

namespace pbd::perception::segmentation {
namespace {

// The segment (root face) of every voxel and each segment's top (its highest voxel).
void segmentsAndTops(const VoxelGraph& g, const std::vector<int>& face, int faces, UnionFind* uf, std::vector<int>* seg,
                     std::vector<double>* seg_top) {
  const int n = static_cast<int>(g.centroid.size());
  seg->assign(n, 0);
  seg_top->assign(faces, -std::numeric_limits<double>::infinity());
  for (int k = 0; k < n; ++k) {
    const int r = (*seg)[k] = uf->find(face[k]);
    (*seg_top)[r] = std::max((*seg_top)[r], g.centroid[k].z());
  }
}

// The voxels joinOccludedInsides looks at: those of the concave segments (`inside`: mean
// n . (x - c) below -voxel_size, m, and at least kMinFaceVoxels voxels) and the rim
// voxels (`rim`: the top kRimTops of a segment that is not concave itself and whose top
// is a concave segment's, within kRimTops).
struct RimAndInside {
  std::vector<int> seg;
  std::vector<double> seg_top, concave_tops;
  std::vector<int> rim, inside;
};
RimAndInside rimAndInsideVoxels(const VoxelGraph& g, const std::vector<Eigen::Vector3d>& normal,
                                const std::vector<int>& face, int faces, const SegmentationOptions& opt, UnionFind* uf) {
  const int n = static_cast<int>(g.centroid.size());
  RimAndInside ri;
  const std::vector<int>& seg = ri.seg;
  const std::vector<double>& seg_top = ri.seg_top;
  segmentsAndTops(g, face, faces, uf, &ri.seg, &ri.seg_top);
  std::vector<Eigen::Vector3d> seg_sum(faces, Eigen::Vector3d::Zero());
  std::vector<int> seg_count(faces, 0);
  for (int k = 0; k < n; ++k) {
    seg_sum[seg[k]] += g.centroid[k];
    ++seg_count[seg[k]];
  }
  std::vector<double> concavity(faces, 0.0);  // mean n . (x - c), m
  for (int k = 0; k < n; ++k) {
    const int r = seg[k];
    concavity[r] += normal[k].dot(g.centroid[k] - seg_sum[r] / seg_count[r]) / seg_count[r];
  }
  std::vector<char> concave(faces, 0);
  for (int f = 0; f < faces; ++f)
    if (seg_count[f] >= kMinFaceVoxels && concavity[f] < -opt.voxel_size)
      concave[f] = 1, ri.concave_tops.push_back(seg_top[f]);
  auto rimCandidate = [&](int k) {
    const int r = seg[k];
    if (concave[r] || g.centroid[k].z() < seg_top[r] - kRimTops) return false;
    for (double t : ri.concave_tops)
      if (std::abs(t - seg_top[r]) <= kRimTops) return true;
    return false;
  };
  if (!ri.concave_tops.empty())
    for (int k = 0; k < n; ++k) {
      if (concave[seg[k]]) ri.inside.push_back(k);
      if (rimCandidate(k)) ri.rim.push_back(k);
    }
  return ri;
}

// Per (rim segment, inside segment): how many of the rim segment's rim voxels have a
// voxel of the inside segment behind them (within the cluster tolerance of the ray
// through the rim voxel, farther than it), the two segments' tops within kRimTops.
std::map<std::pair<int, int>, int> rimOcclusions(const VoxelGraph& g, const RimAndInside& ri,
                                                 const SegmentationOptions& opt) {
  const int n = static_cast<int>(g.centroid.size());
  const std::vector<int>& seg = ri.seg;
  const std::vector<double>& seg_top = ri.seg_top;
  const std::vector<int>& rim = ri.rim;
  const std::vector<int>& inside = ri.inside;
  std::map<std::pair<int, int>, int> occluding;  // (rim segment, inside segment) -> rim voxels
  // Directions from the sensor on a plane at unit distance along the view axis (the
  // insides' mean direction), and ranges.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int k : inside) mean += g.centroid[k];
  const Eigen::Vector3d axis =
      inside.empty() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d((mean / inside.size() - g.sensor).normalized());
  const Eigen::Vector3d bu = axis.unitOrthogonal(), bv = axis.cross(bu);
  std::vector<Eigen::Vector3d> uvr(n);  // (u, v, range), of the rim and inside voxels
  double min_depth = std::numeric_limits<double>::infinity();
  bool in_front = !inside.empty() && !rim.empty();
  for (const auto* list : {&inside, &rim})
    for (std::size_t e = 0; e < list->size() && in_front; ++e) {
      const int k = (*list)[e];
      const Eigen::Vector3d d = g.centroid[k] - g.sensor;
      const double z = d.dot(axis);
      in_front = z > 0.05;
      uvr[k] = Eigen::Vector3d(d.dot(bu) / z, d.dot(bv) / z, d.norm());
      if (list == &rim) min_depth = std::min(min_depth, z);
    }
  if (!in_front) return occluding;
  const double tol = opt.cluster_tolerance;
  // Cells of the largest angular tolerance a rim voxel asks for (at the nearest one).
  const double cell = tol / min_depth;
  // A dense grid of cells over the rim voxels' directions (grown by a cell), holding the
  // inside voxels that fall in it (a counting sort: two passes, no comparison sort).
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (int k : rim) lo = lo.cwiseMin(uvr[k].head<2>()), hi = hi.cwiseMax(uvr[k].head<2>());
  lo.array() -= cell, hi.array() += cell;
  const int gw = static_cast<int>((hi.x() - lo.x()) / cell) + 1, gh = static_cast<int>((hi.y() - lo.y()) / cell) + 1;
  auto cellIndex = [&](const Eigen::Vector3d& q) -> int {
    const int cu = static_cast<int>((q.x() - lo.x()) / cell), cv = static_cast<int>((q.y() - lo.y()) / cell);
    return q.x() < lo.x() || q.y() < lo.y() || cu >= gw || cv >= gh ? -1 : cv * gw + cu;
  };
  std::vector<int> cell_start(static_cast<std::size_t>(gw) * gh + 1, 0), in_cell;
  for (int k : inside)
    if (const int c = cellIndex(uvr[k]); c >= 0) ++cell_start[c + 1];
  for (std::size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
  in_cell.resize(cell_start.back());
  {
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    for (int k : inside)
      if (const int c = cellIndex(uvr[k]); c >= 0) in_cell[fill[c]++] = k;
  }
  std::vector<int> behind;
  for (int a : rim) {
    const int ra = seg[a];
    const double ang = tol / uvr[a].z(), ang2 = ang * ang;
    const int cu = static_cast<int>((uvr[a].x() - lo.x()) / cell), cv = static_cast<int>((uvr[a].y() - lo.y()) / cell);
    behind.clear();
    // Done once every concave segment is found behind this voxel (usually one).
    auto done = [&] { return behind.size() == ri.concave_tops.size(); };
    for (int v = std::max(0, cv - 1); v <= std::min(gh - 1, cv + 1) && !done(); ++v)
      for (int u = std::max(0, cu - 1); u <= std::min(gw - 1, cu + 1) && !done(); ++u) {
        const int c = v * gw + u;
        for (int e = cell_start[c]; e < cell_start[c + 1]; ++e) {
          const int b = in_cell[e];
          if (uvr[b].z() <= uvr[a].z() + tol || (uvr[b].head<2>() - uvr[a].head<2>()).squaredNorm() > ang2) continue;
          const int rb = seg[b];
          if (rb == ra || std::abs(seg_top[ra] - seg_top[rb]) > kRimTops) continue;
          if (std::find(behind.begin(), behind.end(), rb) == behind.end()) behind.push_back(rb);
        }
      }
    for (int rb : behind) ++occluding[{ra, rb}];
  }
  return occluding;
}

// Two top bands (a's and b's, a before b) at one height that could be pieces of one face
// on both sides of an occluder: d the unit direction a -> b, [from, to] the gap along d
// (a's far edge, b's near edge), [lo, hi] their overlap across d, height the lower top.
struct Piece {
  int a, b;
  Eigen::Vector2d d;
  double from, to;
  double lo, hi;
  double height;
};
// The pairs of segments whose top bands (their top kRimTops, at least kMinFaceVoxels
// voxels) are at one height (within kRimTops), as wide as each other across the line
// joining them and side by side across it (each's width overlaps the other's by
// kPieceOverlap of the narrower), with a gap of more than the cluster tolerance.
std::vector<Piece> topPieces(const VoxelGraph& g, const std::vector<int>& seg, const std::vector<double>& seg_top,
                             int faces, const SegmentationOptions& opt) {
  const int n = static_cast<int>(g.centroid.size());
  std::vector<std::vector<Eigen::Vector2d>> band(faces);
  for (int k = 0; k < n; ++k)
    if (g.centroid[k].z() >= seg_top[seg[k]] - kRimTops) band[seg[k]].emplace_back(g.centroid[k].x(), g.centroid[k].y());
  std::vector<int> tops;
  std::vector<Eigen::Vector2d> band_mean(faces, Eigen::Vector2d::Zero());
  for (int f = 0; f < faces; ++f)
    if (static_cast<int>(band[f].size()) >= kMinFaceVoxels) {
      tops.push_back(f);
      for (const auto& q : band[f]) band_mean[f] += q;
      band_mean[f] /= static_cast<double>(band[f].size());
    }
  std::vector<Piece> pieces;
  for (std::size_t i = 0; i < tops.size(); ++i)
    for (std::size_t j = i + 1; j < tops.size(); ++j) {
      const int a = tops[i], b = tops[j];
      if (std::abs(seg_top[a] - seg_top[b]) > kRimTops) continue;
      Eigen::Vector2d d = band_mean[b] - band_mean[a];
      if (d.norm() < 1e-6) continue;
      d.normalize();
      const Eigen::Vector2d e(-d.y(), d.x());
      double a_hi = -1e300, b_lo = 1e300, a_elo = 1e300, a_ehi = -1e300, b_elo = 1e300, b_ehi = -1e300;
      for (const auto& q : band[a])
        a_hi = std::max(a_hi, q.dot(d)), a_elo = std::min(a_elo, q.dot(e)), a_ehi = std::max(a_ehi, q.dot(e));
      for (const auto& q : band[b])
        b_lo = std::min(b_lo, q.dot(d)), b_elo = std::min(b_elo, q.dot(e)), b_ehi = std::max(b_ehi, q.dot(e));
      const double lo = std::max(a_elo, b_elo), hi = std::min(a_ehi, b_ehi);
      const double narrower = std::min(a_ehi - a_elo, b_ehi - b_elo);
      if (hi - lo < kPieceOverlap * narrower || std::max(a_ehi - a_elo, b_ehi - b_elo) > narrower / kPieceOverlap)
        continue;
      if (b_lo - a_hi <= opt.cluster_tolerance) continue;  // touching: the rules before decide
      pieces.push_back({a, b, d, a_hi, b_lo, lo, hi, std::min(seg_top[a], seg_top[b])});
    }
  return pieces;
}

}  // namespace

void mergeConvexJoins(const Joins& joins, const SegmentationOptions& opt, UnionFind* uf) {
  for (const auto& [ab, v] : joins)
    if (v.convex + v.concave >= kMinConvexJoinVotes && v.convex >= opt.convex_fraction * (v.convex + v.concave))
      uf->unite(ab.first, ab.second);
}

// Faces of the same height that meet up at their common top are a rim: a cup's or bowl's
// outside and inside. Seen from above a rim is a grazing double edge whose normals flip,
// so its votes are unreliable. A stacked object rises above the join, a lower neighbour
// meets a taller one below its top; objects of one height touching at their tops are
// merged (nothing in the geometry tells them apart).
void mergeRims(const VoxelGraph& g, const std::vector<int>& face, int faces, const Joins& joins, UnionFind* uf) {
  const int n = static_cast<int>(g.centroid.size());
  std::vector<double> face_top(faces, -std::numeric_limits<double>::infinity());
  for (int k = 0; k < n; ++k) face_top[face[k]] = std::max(face_top[face[k]], g.centroid[k].z());
  for (const auto& [ab, v] : joins) {
    const double ta = face_top[ab.first], tb = face_top[ab.second];
    if (std::abs(ta - tb) <= kRimTops && v.high >= std::max(ta, tb) - kRimTops) uf->unite(ab.first, ab.second);
  }
}

// A segment seen inside another from above (90% of its footprint inside the other's
// hull, grown by a voxel) and not rising above it (a cup's or bowl's inner bottom and
// walls meet at a concave edge) is part of it.
void mergeEnclosed(const VoxelGraph& g, const std::vector<int>& face, int faces, const Joins& joins,
                   const SegmentationOptions& opt, UnionFind* uf) {
  const int n = static_cast<int>(g.centroid.size());
  std::vector<std::vector<Eigen::Vector2d>> foot(faces);
  std::vector<double> top(faces, -1e300);
  for (int k = 0; k < n; ++k) {
    const int r = uf->find(face[k]);
    foot[r].emplace_back(g.centroid[k].x(), g.centroid[k].y());
    top[r] = std::max(top[r], g.centroid[k].z());
  }
  std::map<int, ConvexRegion> hulls;
  auto hullOf = [&](int r) -> const ConvexRegion& {
    auto it = hulls.find(r);
    if (it == hulls.end()) it = hulls.emplace(r, ConvexRegion(convexHull(foot[r]))).first;
    return it->second;
  };
  auto inside = [&](int inner, int outer) {
    if (top[inner] > top[outer] + opt.voxel_size) return false;
    const auto& h = hullOf(outer);
    std::size_t in = 0;
    for (const auto& p : foot[inner]) in += h.contains(p, opt.voxel_size);
    return in >= 0.9 * foot[inner].size();
  };
  std::vector<std::pair<int, int>> enclosed;
  std::set<std::pair<int, int>> seen;
  for (const auto& [ab, v] : joins) {
    int a = uf->find(ab.first), b = uf->find(ab.second);
    if (a == b) continue;
    if (b < a) std::swap(a, b);
    if (!seen.insert({a, b}).second) continue;
    if (inside(a, b) || inside(b, a)) enclosed.emplace_back(a, b);
  }
  for (const auto& [a, b] : enclosed) uf->unite(a, b);
}

// The inside of a container seen over its near rim (mOSD learn33, test43, test55: a bowl
// seen obliquely). The sensor looks over the front rim onto the far inner wall; the inner
// bottom and near inner wall between them are hidden, so the outer front wall and the
// inside do not touch (a gap of several cm) and are separate clusters. Seen from the
// sensor, though, the inside lies right behind the rim (an occlusion edge), both reach
// the rim's height, and the inside is concave (its normals point toward its own
// centroid's side: mean n . (x - c) < 0; 0 for a flat face, > 0 for the outside of a
// convex object). A concave segment B joins the segment A whose rim (its top kRimTops)
// occludes it along at least kRimOcclusionVoxels of A's rim voxels when their tops are
// within kRimTops. Objects standing behind others show their outsides (flat or convex),
// not a concave inside. Needs the sensor.
void joinOccludedInsides(const VoxelGraph& g, const std::vector<Eigen::Vector3d>& normal, const std::vector<int>& face,
                         int faces, const SegmentationOptions& opt, UnionFind* uf) {
  const RimAndInside ri = rimAndInsideVoxels(g, normal, face, faces, opt, uf);
  for (const auto& [ab, count] : rimOcclusions(g, ri, opt))
    if (count >= kRimOcclusionVoxels) uf->unite(ab.first, ab.second);
}

// Two pieces of one top face seen on both sides of an occluder (mOSD test24: a box lying
// under another that crosses it; its top is seen in front of and behind the upper box):
// the pairs of topPieces whose gap along the line joining them is hidden from the sensor
// all along (every point of it at their top's height is behind a nearer voxel as seen:
// were it not, the sensor would see the table or something else there) are one object.
// Two equal boxes in a row whose gap something hides are joined too: nothing seen tells
// them apart.
void joinOccludedPieces(const VoxelGraph& g, const std::vector<int>& face, int faces, const SegmentationOptions& opt,
                        UnionFind* uf) {
  const int n = static_cast<int>(g.centroid.size());
  std::vector<int> seg;
  std::vector<double> seg_top;
  segmentsAndTops(g, face, faces, uf, &seg, &seg_top);
  const std::vector<Piece> pieces = topPieces(g, seg, seg_top, faces, opt);
  if (pieces.empty()) return;
  // Every voxel's direction from the sensor (unit-depth plane along the voxels' mean
  // direction) on a grid, to ask whether something nearer hides a point.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : g.centroid) mean += p;
  const Eigen::Vector3d axis = (mean / n - g.sensor).normalized();
  const Eigen::Vector3d bu = axis.unitOrthogonal(), bv = axis.cross(bu);
  std::vector<Eigen::Vector3d> uvr(n);
  double min_depth = std::numeric_limits<double>::infinity();
  bool in_front = true;
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (int k = 0; k < n && in_front; ++k) {
    const Eigen::Vector3d d = g.centroid[k] - g.sensor;
    const double z = d.dot(axis);
    in_front = z > 0.05;
    uvr[k] = Eigen::Vector3d(d.dot(bu) / z, d.dot(bv) / z, d.norm());
    min_depth = std::min(min_depth, z);
    lo = lo.cwiseMin(uvr[k].head<2>()), hi = hi.cwiseMax(uvr[k].head<2>());
  }
  const double cell = opt.cluster_tolerance / std::max(min_depth, 0.05);
  const double cols = (hi.x() - lo.x()) / cell + 1, rows = (hi.y() - lo.y()) / cell + 1;
  if (!(in_front && cols * rows < 4e6)) return;
  const int gw = static_cast<int>(cols), gh = static_cast<int>(rows);
  std::vector<int> cell_start(static_cast<std::size_t>(gw) * gh + 1, 0), in_cell(n);
  auto cellOf = [&](const Eigen::Vector2d& q, int* cu, int* cv) {
    *cu = static_cast<int>(std::floor((q.x() - lo.x()) / cell)), *cv = static_cast<int>(std::floor((q.y() - lo.y()) / cell));
  };
  for (int k = 0; k < n; ++k) {
    int cu, cv;
    cellOf(uvr[k].head<2>(), &cu, &cv);
    ++cell_start[cv * gw + cu + 1];
  }
  for (std::size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
  {
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    for (int k = 0; k < n; ++k) {
      int cu, cv;
      cellOf(uvr[k].head<2>(), &cu, &cv);
      in_cell[fill[cv * gw + cu]++] = k;
    }
  }
  // Hidden: a voxel within the cluster tolerance of the ray to q (as an angle at the
  // voxel's range) and nearer than q by more than it.
  auto hidden = [&](const Eigen::Vector3d& q) {
    const Eigen::Vector3d d = q - g.sensor;
    const double z = d.dot(axis);
    if (z <= 0.05) return false;
    const Eigen::Vector2d uv(d.dot(bu) / z, d.dot(bv) / z);
    const double range = d.norm();
    int cu, cv;
    cellOf(uv, &cu, &cv);
    for (int v = std::max(0, cv - 1); v <= std::min(gh - 1, cv + 1); ++v)
      for (int u = std::max(0, cu - 1); u <= std::min(gw - 1, cu + 1); ++u)
        for (int e = cell_start[v * gw + u]; e < cell_start[v * gw + u + 1]; ++e) {
          const int k = in_cell[e];
          if (uvr[k].z() >= range - opt.cluster_tolerance) continue;
          const double ang = opt.cluster_tolerance / uvr[k].z();
          if ((uvr[k].head<2>() - uv).squaredNorm() <= ang * ang) return true;
        }
    return false;
  };
  for (const Piece& pc : pieces) {
    const Eigen::Vector2d e(-pc.d.y(), pc.d.x());
    bool all_hidden = true;
    for (double t = pc.from + opt.voxel_size; t < pc.to && all_hidden; t += opt.voxel_size)
      for (double w : {0.25, 0.5, 0.75}) {
        const Eigen::Vector2d xy = t * pc.d + (pc.lo + w * (pc.hi - pc.lo)) * e;
        if (!hidden(Eigen::Vector3d(xy.x(), xy.y(), pc.height))) {
          all_hidden = false;
          break;
        }
      }
    if (all_hidden) uf->unite(pc.a, pc.b);
  }
}

}  // namespace pbd::perception::segmentation
