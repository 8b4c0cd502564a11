// Segmentation stage clusters (stages.h): the voxels' neighbour lists and normals, and
// the clusters made of them.
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "stages.h"

namespace pbd::perception::segmentation {
namespace {

// Appends to out[used..] the ids of the grid entries f in [begin, end), f != self, whose
// squared distance to entry `self` is at most tol2; returns the new count. Branch-free
// (about a third of the candidates are neighbours, a branch on it is mispredicted often).
// With SSE2 (every x86-64) two candidates are tested at once: the same IEEE operations
// in the same order per lane ((ex^2 + ey^2) + ez^2, no fused multiply-add), so the same
// neighbours, in the same order; this loop was two thirds of the neighbour lists'
// instructions (callgrind, generated frames).
std::size_t appendWithin(const double* gx, const double* gy, const double* gz, const int* gid, int begin, int end,
                         int self, double tol2, int* out, std::size_t used) {
  const double px = gx[self], py = gy[self], pz = gz[self];
  int f = begin;
#ifdef __SSE2__
  const __m128d vx = _mm_set1_pd(px), vy = _mm_set1_pd(py), vz = _mm_set1_pd(pz), vt = _mm_set1_pd(tol2);
  for (; f + 1 < end; f += 2) {
    const __m128d ex = _mm_sub_pd(_mm_loadu_pd(gx + f), vx);
    const __m128d ey = _mm_sub_pd(_mm_loadu_pd(gy + f), vy);
    const __m128d ez = _mm_sub_pd(_mm_loadu_pd(gz + f), vz);
    const __m128d d2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(ex, ex), _mm_mul_pd(ey, ey)), _mm_mul_pd(ez, ez));
    const int within = _mm_movemask_pd(_mm_cmple_pd(d2, vt));
    out[used] = gid[f];
    used += static_cast<std::size_t>((within & 1) & (f != self));
    out[used] = gid[f + 1];
    used += static_cast<std::size_t>((within >> 1) & (f + 1 != self));
  }
#endif
  for (; f < end; ++f) {
    const double ex = gx[f] - px, ey = gy[f] - py, ez = gz[f] - pz;
    out[used] = gid[f];
    used += static_cast<std::size_t>((ex * ex + ey * ey + ez * ez <= tol2) & (f != self));
  }
  return used;
}

// Whether the box [lo, hi] comes within tol of p (squared: tol2): per coordinate
// max(0, lo - p, p - hi), squared and summed as (x^2 + y^2) + z^2, a lower bound of the
// distance to every point in the box. With SSE2, x and y in one step (the same values).
// Every voxel makes this test for each of the up to 27 cells around its own: it was a
// third of the neighbour lists' cycles (perf annotate, generated frames).
bool boxWithin(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& p, double tol2) {
  const double bz = std::max({0.0, lo.z() - p.z(), p.z() - hi.z()});
#ifdef __SSE2__
  const __m128d pxy = _mm_loadu_pd(p.data());
  const __m128d b = _mm_max_pd(_mm_max_pd(_mm_setzero_pd(), _mm_sub_pd(_mm_loadu_pd(lo.data()), pxy)),
                               _mm_sub_pd(pxy, _mm_loadu_pd(hi.data())));
  const __m128d sq = _mm_mul_pd(b, b);
  const double xy = _mm_cvtsd_f64(sq) + _mm_cvtsd_f64(_mm_unpackhi_pd(sq, sq));
  return !(xy + bz * bz > tol2);
#else
  const double bx = std::max({0.0, lo.x() - p.x(), p.x() - hi.x()});
  const double by = std::max({0.0, lo.y() - p.y(), p.y() - hi.y()});
  return !(bx * bx + by * by + bz * bz > tol2);
#endif
}

}  // namespace

void neighbourLists(const std::vector<Eigen::Vector3d>& centroid, double tol, Scratch* s, std::vector<int>* start_out) {
  const double tol2 = tol * tol;
  auto cellOf = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / tol)), static_cast<int>(std::floor(p.y() / tol)),
                           static_cast<int>(std::floor(p.z() / tol)));
  };
  // Grid: the voxels bucketed by cell (cells numbered as first met in voxel order, each
  // cell's voxels in index order: a counting sort, no comparison sort), each cell's range
  // in that order and the bounding box of its voxels' centroids; the centroids are copied
  // in that order coordinate by coordinate, so the distance tests read memory in order.
  // Voxels come in key order (x, y, z of the voxel grid), so the next voxel is mostly in
  // the cell of the one before: that cell is checked before the hash map.
  const std::size_t nvox = centroid.size();
  NeighbourScratch& ns = s->neighbours;
  ns.cell_of.resize(nvox);
  ns.cell_coord.clear();
  ns.cell_index.clear(nvox / 4 + 16);
  std::uint64_t last_key = 0;
  int last_cell = -1;
  for (std::size_t k = 0; k < nvox; ++k) {
    const Eigen::Vector3i c = cellOf(centroid[k]);
    const std::uint64_t key = cellKey(c.x(), c.y(), c.z());
    if (last_cell < 0 || key != last_key) {
      bool inserted = false;
      last_cell = ns.cell_index.findOrInsert(key, static_cast<int>(ns.cell_coord.size()), &inserted);
      if (inserted) ns.cell_coord.push_back(c);
      last_key = key;
    }
    ns.cell_of[k] = last_cell;
  }
  const std::size_t ncell = ns.cell_coord.size();
  std::vector<int>& cell_begin = ns.cell_begin;
  cell_begin.assign(ncell + 1, 0);
  for (std::size_t k = 0; k < nvox; ++k) ++cell_begin[ns.cell_of[k] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_begin[c + 1] += cell_begin[c];
  ns.fill.assign(cell_begin.begin(), cell_begin.end() - 1);
  ns.pos.resize(nvox);
  ns.gx.resize(nvox), ns.gy.resize(nvox), ns.gz.resize(nvox), ns.gid.resize(nvox);
  for (std::size_t k = 0; k < nvox; ++k) {
    const int e = ns.fill[ns.cell_of[k]]++;
    const Eigen::Vector3d& p = centroid[k];
    ns.pos[k] = e;
    ns.gx[e] = p.x(), ns.gy[e] = p.y(), ns.gz[e] = p.z(), ns.gid[e] = static_cast<int>(k);
  }
  ns.lo.resize(ncell), ns.hi.resize(ncell);
  for (std::size_t c = 0; c < ncell; ++c) {
    Eigen::Vector3d lo = centroid[ns.gid[cell_begin[c]]], hi = lo;
    for (int e = cell_begin[c] + 1; e < cell_begin[c + 1]; ++e) {
      const Eigen::Vector3d p(ns.gx[e], ns.gy[e], ns.gz[e]);
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    ns.lo[c] = lo, ns.hi[c] = hi;
  }
  // The occupied cells among the 27 around each cell, in (dx, dy, dz) order, looked up once per cell.
  ns.around_begin.assign(ncell + 1, 0);
  ns.around.clear();
  for (std::size_t c = 0; c < ncell; ++c) {
    const Eigen::Vector3i& cc = ns.cell_coord[c];
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int b = ns.cell_index.find(cellKey(cc.x() + dx, cc.y() + dy, cc.z() + dz));
          if (b != CellIndex::kAbsent) ns.around.push_back(b);
        }
    ns.around_begin[c + 1] = static_cast<int>(ns.around.size());
  }
  // Neighbour lists in one flat array (CSR), written in voxel order (no copy). A cell
  // whose centroids' bounding box is farther than the tolerance from the voxel is skipped
  // whole (the box distance is a lower bound of every distance to its voxels, so nothing
  // within the tolerance is lost); the others are tested by appendWithin. s->nbr keeps its
  // size from call to call (entries from start[nvox] on are not used): resizing it to each
  // frame's count zero-filled what the next larger frame wrote over anyway.
  std::vector<int>& nbr = s->nbr;
  std::vector<int>& start = *start_out;
  start.resize(nvox + 1);
  if (nbr.size() < nvox * 48 + 64) nbr.resize(nvox * 48 + 64);
  std::size_t used = 0;
  for (std::size_t k = 0; k < nvox; ++k) {
    const int e = ns.pos[k];
    const Eigen::Vector3d p(ns.gx[e], ns.gy[e], ns.gz[e]);
    const int c = ns.cell_of[k];
    start[k] = static_cast<int>(used);
    for (int a = ns.around_begin[c]; a < ns.around_begin[c + 1]; ++a) {
      const int b = ns.around[a];
      if (!boxWithin(ns.lo[b], ns.hi[b], p, tol2)) continue;
      const std::size_t size = static_cast<std::size_t>(cell_begin[b + 1] - cell_begin[b]);
      if (nbr.size() < used + size) nbr.resize(2 * nbr.size() + size);
      used = appendWithin(ns.gx.data(), ns.gy.data(), ns.gz.data(), ns.gid.data(), cell_begin[b], cell_begin[b + 1], e,
                          tol2, nbr.data(), used);
    }
  }
  start[nvox] = static_cast<int>(used);
}

void voxelNormals(const std::vector<Eigen::Vector3d>& centroid, const std::vector<int>& nbr,
                  const std::vector<int>& start, const Eigen::Vector3d& sensor_w, std::vector<Eigen::Vector3d>* normal,
                  std::vector<double>* curvature) {
  normal->assign(centroid.size(), Eigen::Vector3d::UnitZ());
  curvature->assign(centroid.size(), 1.0);
  for (std::size_t k = 0; k < centroid.size(); ++k) {
    const Eigen::Vector3d& p = centroid[k];
    const int n = start[k + 1] - start[k] + 1;
    if (n < 4) continue;
    MomentSums sums(p);
    for (int e = start[k]; e < start[k + 1]; ++e) sums.add(centroid[nbr[e]]);
    const Eigen::Matrix3d sq = sums.products();
    const Eigen::Vector3d sum = sums.sum();
    const Eigen::Vector3d mean = sum / n;
    const SmallestEigen es = smallestEigen(sq / n - mean * mean.transpose());
    Eigen::Vector3d nk = es.vector;
    if (nk.dot(sensor_w - p) < 0) nk = -nk;
    (*normal)[k] = nk;
    (*curvature)[k] = es.sum > 0 ? std::max(0.0, es.value) / es.sum : 1.0;
  }
}

namespace {

// Fragments too small to be objects (split off by noisy normals) rejoin the neighbouring
// segment they touch most; isolated ones stay noise.
void rejoinFragments(const VoxelGraph& g, const SegmentationOptions& opt, Clusters* cl) {
  auto& clusters = cl->members;
  auto& cluster_of = cl->cluster_of;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    if (clusters[c].empty() || static_cast<int>(clusters[c].size()) >= opt.min_cluster_voxels) continue;
    std::unordered_map<int, int> touch;
    for (int p : clusters[c])
      for (int e = g.start[p]; e < g.start[p + 1]; ++e)
        if (cluster_of[g.nbr[e]] != static_cast<int>(c)) ++touch[cluster_of[g.nbr[e]]];
    int best = -1, best_n = 0;
    for (const auto& [other, n] : touch)
      if (n > best_n || (n == best_n && other < best)) best = other, best_n = n;
    if (best < 0) continue;
    for (int p : clusters[c]) cluster_of[p] = best;
    auto& dst = clusters[best];
    dst.insert(dst.end(), clusters[c].begin(), clusters[c].end());
    clusters[c].clear();
  }
}

}  // namespace

Clusters clusterVoxels(const VoxelGraph& g, const SegmentationOptions& opt) {
  const std::vector<Eigen::Vector3d>& centroid = g.centroid;
  // Two neighbouring voxels belong together unless (split_concave) they meet at a sharp
  // concave edge: the locally convex connectivity of LCCP (Stein et al., CVPR 2014):
  // convex when (n_i - n_j) . (x_i - x_j) > 0, and concave joins are kept when the
  // normals differ by less than concave_angle_deg (smoothly curved surfaces).
  const double cos_concave = std::cos(opt.concave_angle_deg * M_PI / 180.0);
  auto joined = [&](int i, int j) {
    if (g.color && ((*g.color)[i] - (*g.color)[j]).norm() > opt.color_threshold) return false;
    if (!opt.split_concave) return true;
    const Eigen::Vector3d d = centroid[i] - centroid[j];
    if ((g.normal[i] - g.normal[j]).dot(d) > -1e-4 * d.norm()) return true;  // convex (or flat)
    return g.normal[i].dot(g.normal[j]) >= cos_concave;
  };
  Clusters cl;
  std::vector<int>& cluster_of = cl.cluster_of;
  std::vector<std::vector<int>>& clusters = cl.members;
  cluster_of.assign(centroid.size(), -1);
  if (opt.split_concave && opt.split_method == SegmentationOptions::SplitMethod::kConvexFaces) {
    const std::vector<int> label = convexFaceSegments(g, opt);
    // Clusters numbered in voxel order (deterministic).
    std::vector<int> id(centroid.size(), -1);
    for (std::size_t k = 0; k < centroid.size(); ++k) {
      int& c = id[label[k]];
      if (c < 0) c = static_cast<int>(clusters.size()), clusters.emplace_back();
      cluster_of[k] = c;
      clusters[c].push_back(static_cast<int>(k));
    }
  }
  for (std::size_t seed = 0; seed < centroid.size(); ++seed) {
    if (cluster_of[seed] >= 0) continue;
    const int cid = static_cast<int>(clusters.size());
    clusters.emplace_back();
    std::vector<int>& members = clusters.back();
    members.push_back(static_cast<int>(seed));
    cluster_of[seed] = cid;
    for (std::size_t head = 0; head < members.size(); ++head) {
      const int p = members[head];
      for (int e = g.start[p]; e < g.start[p + 1]; ++e)
        if (const int q = g.nbr[e]; cluster_of[q] < 0 && joined(p, q)) {
          cluster_of[q] = cid;
          members.push_back(q);
        }
    }
  }
  if (opt.split_concave) rejoinFragments(g, opt, &cl);
  return cl;
}

}  // namespace pbd::perception::segmentation
