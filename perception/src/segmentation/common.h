// Helpers the segmentation stages share (internal to pbd::perception; see segmentation.h
// for the pipeline and stages.h for the stages themselves).
#pragma once

#include <Eigen/Core>
#include "pbd/core/stopwatch.h"
#include <cmath>
#include <cstdint>
#include <algorithm>
#include <numeric>
#include <utility>
#include <memory>
#include <vector>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace pbd::perception::segmentation {

// Timings are CPU time of the calling thread: "ms on one core", meaningful even when
// other processes share the machine.
inline double cpuNowMs() { return threadCpuMs(); }
inline double msSince(double t0) { return cpuNowMs() - t0; }

// R p + t for a float point, written out: the per-point loops of the crop and the table
// split ran Eigen's product through an out-of-line call per point (a fifth of the
// segmentation's instructions in a callgrind profile of generated frames). The sums are
// in Eigen's order for a 3-term dot product, a0 b0 + (a1 b1 + a2 b2), then + t, so the
// result is the same float, bit for bit.
inline Eigen::Vector3f rigidMap(const Eigen::Matrix3f& R, const Eigen::Vector3f& t, const Eigen::Vector3f& p) {
  const float x = p.x(), y = p.y(), z = p.z();
  return Eigen::Vector3f(R(0, 0) * x + (R(0, 1) * y + R(0, 2) * z) + t.x(),
                         R(1, 0) * x + (R(1, 1) * y + R(1, 2) * z) + t.y(),
                         R(2, 0) * x + (R(2, 1) * y + R(2, 2) * z) + t.z());
}

// Packs three signed 21-bit cell coordinates into one key.
inline std::uint64_t cellKey(int x, int y, int z) {
  constexpr std::uint64_t m = (1u << 21) - 1;
  return ((static_cast<std::uint64_t>(x) & m) << 42) | ((static_cast<std::uint64_t>(y) & m) << 21) |
         (static_cast<std::uint64_t>(z) & m);
}

// A map from cell keys (cellKey) to non-negative ints in one flat table (open addressing,
// linear probing; Knuth, TAOCP vol. 3, 6.4): no allocation per key, and clear() keeps the
// table for the next frame. std::unordered_map allocated a node per key: in the voxel
// filter of mOSD test58 its 28,888 allocations and frees were a quarter of the stage's
// instructions (callgrind). cellKey fills 63 bits, so the top bit marks an empty slot.
class CellIndex {
 public:
  static constexpr int kAbsent = -1;
  // Empties the map, with a table for at least `expected` keys (kept from the last frame
  // unless it is more than 4 times that).
  void clear(std::size_t expected = 0) {
    std::size_t cap = 16;
    while (cap < 2 * expected) cap *= 2;
    if (slots_.size() < cap || slots_.size() > 4 * cap)
      slots_.assign(cap, Slot{});
    else if (used_ > 0)
      std::fill(slots_.begin(), slots_.end(), Slot{});
    mask_ = slots_.size() - 1;
    used_ = 0;
  }
  // The value of `key`; absent, it is inserted with `value` (*inserted says which).
  int findOrInsert(std::uint64_t key, int value, bool* inserted) {
    if (2 * (used_ + 1) > slots_.size()) grow();
    std::size_t i = slot(key);
    while (slots_[i].key != key) {
      if (slots_[i].key == kEmpty) {
        slots_[i] = Slot{key, value};
        ++used_;
        *inserted = true;
        return value;
      }
      i = (i + 1) & mask_;
    }
    *inserted = false;
    return slots_[i].value;
  }
  int find(std::uint64_t key) const {
    if (slots_.empty()) return kAbsent;
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (slots_[i].key == key) return slots_[i].value;
      if (slots_[i].key == kEmpty) return kAbsent;
    }
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  struct Slot {
    std::uint64_t key = kEmpty;
    int value = kAbsent;
  };
  // Fibonacci hashing: the high bits of key times 2^64 / golden ratio.
  std::size_t slot(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 32) & mask_;
  }
  void grow() {
    std::vector<Slot> old;
    old.swap(slots_);
    slots_.assign(std::max<std::size_t>(16, 2 * old.size()), Slot{});
    mask_ = slots_.size() - 1;
    used_ = 0;
    bool inserted = false;
    for (const Slot& e : old)
      if (e.key != kEmpty) findOrInsert(e.key, e.value, &inserted);
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0, used_ = 0;
};

// A convex polygon as half-planes (unit inward normal n, offset c: n . p + c >= 0 inside),
// so a point test is two multiply-adds per edge (no square root or division per edge).
// With an inside grid (addInsideGrid), a point in a grid cell whose four corners pass the
// test for that margin passes it too (each half-plane's n . p + c is affine, so its
// minimum over a cell is at a corner): it is answered without its edges' tests.
class ConvexRegion {
 public:
  explicit ConvexRegion(const std::vector<Eigen::Vector2d>& hull) {
    if (hull.size() < 3) return;
    lo_ = hi_ = hull[0];
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d& a = hull[i];
      lo_ = lo_.cwiseMin(a), hi_ = hi_.cwiseMax(a);
      const Eigen::Vector2d e = hull[(i + 1) % hull.size()] - a;
      const double len = e.norm();
      if (len < 1e-12) continue;
      const Eigen::Vector2d n(-e.y() / len, e.x() / len);  // left of a CCW edge = inside
      lines_.emplace_back(n.x(), n.y(), -n.dot(a));
    }
  }
  bool contains(const Eigen::Vector2d& p, double margin) const {
    if (margin == grid_margin_ && !inside_.empty()) {
      const double u = (p.x() - grid_lo_.x()) / cell_, v = (p.y() - grid_lo_.y()) / cell_;
      if (u >= 0 && v >= 0 && u < cols_ && v < rows_ &&
          inside_[static_cast<std::size_t>(v) * static_cast<std::size_t>(cols_) + static_cast<std::size_t>(u)])
        return true;
    }
    return test(p, margin);
  }
  // Marks the cells (side `cell`, over the polygon's box grown by `margin`) inside the
  // polygon grown by `margin`, for contains(p, margin). No grid beyond kMaxGridCells.
  void addInsideGrid(double margin, double cell) {
    if (lines_.empty() || !(cell > 0)) return;
    const Eigen::Vector2d lo = lo_ - Eigen::Vector2d::Constant(margin), hi = hi_ + Eigen::Vector2d::Constant(margin);
    const double cols = std::ceil((hi.x() - lo.x()) / cell), rows = std::ceil((hi.y() - lo.y()) / cell);
    if (!(cols >= 1 && rows >= 1 && cols * rows <= kMaxGridCells)) return;
    const int w = static_cast<int>(cols), h = static_cast<int>(rows);
    std::vector<char> corner_in(static_cast<std::size_t>(w + 1) * (h + 1));
    for (int y = 0; y <= h; ++y)
      for (int x = 0; x <= w; ++x)
        corner_in[static_cast<std::size_t>(y) * (w + 1) + x] = test(lo + cell * Eigen::Vector2d(x, y), margin);
    inside_.assign(static_cast<std::size_t>(w) * h, 0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t c = static_cast<std::size_t>(y) * (w + 1) + x;
        inside_[static_cast<std::size_t>(y) * w + x] =
            corner_in[c] && corner_in[c + 1] && corner_in[c + w + 1] && corner_in[c + w + 2];
      }
    grid_lo_ = lo, cell_ = cell, cols_ = w, rows_ = h, grid_margin_ = margin;
  }

 private:
  static constexpr double kMaxGridCells = 1 << 20;
  bool test(const Eigen::Vector2d& p, double margin) const {
    if (lines_.empty()) return false;
    for (const auto& l : lines_)
      if (l.x() * p.x() + l.y() * p.y() + l.z() < -margin) return false;
    return true;
  }
  std::vector<Eigen::Vector3d> lines_;
  Eigen::Vector2d lo_ = Eigen::Vector2d::Zero(), hi_ = Eigen::Vector2d::Zero();
  // The inside grid, when built.
  std::vector<char> inside_;
  Eigen::Vector2d grid_lo_ = Eigen::Vector2d::Zero();
  double cell_ = 0, grid_margin_ = -1;
  int cols_ = 0, rows_ = 0;
};

// The smallest eigenvalue of a symmetric 3x3 matrix (a covariance), a unit eigenvector of
// it and the sum of the three (the trace): what a PCA normal and its surface variation
// need. Closed form (Smith 1961, "Eigenvalues of a symmetric 3 x 3 matrix", CACM 4(4)):
// the roots of the characteristic cubic of the shifted, scaled matrix by its
// trigonometric solution, then the eigenvector as the longest cross product of two rows
// of A - lambda I. Eigen's SelfAdjointEigenSolver::computeDirect finds all three
// eigenvectors; the normals of every voxel and of every convexity patch need one, and the
// solver was a tenth of the segmentation's instructions (callgrind, generated frames).
struct SmallestEigen {
  double value = 0, sum = 0;
  Eigen::Vector3d vector = Eigen::Vector3d::UnitX();
};
SmallestEigen smallestEigen(const Eigen::Matrix3d& A);

// Sums of points q and of their products q q^T (the 6 distinct ones; the other 3 are the
// same products in the other order), for a PCA: the voxel normals and the convexity
// patches. Each sum is accumulated in the order the points come, as one double at a time
// would; with SSE2 two sums share a register ((x, y), (xx, xy), (xz, yy), (yz, zz): each
// lane the same multiply and add as alone, no fused multiply-add), so the sums are the
// same doubles in fewer instructions (voxelNormals on mOSD test58: 48.8 -> 40.3 million
// instructions, callgrind).
class MomentSums {
 public:
  MomentSums() = default;
  explicit MomentSums(const Eigen::Vector3d& first) {  // the sums of `first` alone
#ifdef __SSE2__
    const __m128d xy = _mm_loadu_pd(first.data()), zz = _mm_set1_pd(first.z());
    s_xy_ = xy, s_z_ = first.z();
    p_xx_xy_ = _mm_mul_pd(_mm_unpacklo_pd(xy, xy), xy);
    p_xz_yy_ = _mm_mul_pd(xy, _mm_move_sd(xy, zz));
    p_yz_zz_ = _mm_mul_pd(_mm_shuffle_pd(xy, zz, 1), zz);
#else
    add(first);
#endif
  }
  void add(const Eigen::Vector3d& q) {
#ifdef __SSE2__
    const __m128d xy = _mm_loadu_pd(q.data()), zz = _mm_set1_pd(q.z());
    s_xy_ = _mm_add_pd(s_xy_, xy);
    s_z_ += q.z();
    p_xx_xy_ = _mm_add_pd(p_xx_xy_, _mm_mul_pd(_mm_unpacklo_pd(xy, xy), xy));  // (x x, x y)
    p_xz_yy_ = _mm_add_pd(p_xz_yy_, _mm_mul_pd(xy, _mm_move_sd(xy, zz)));     // (x z, y y)
    p_yz_zz_ = _mm_add_pd(p_yz_zz_, _mm_mul_pd(_mm_shuffle_pd(xy, zz, 1), zz));  // (y z, z z)
#else
    s_ += q;
    xx_ += q.x() * q.x(), xy_ += q.x() * q.y(), xz_ += q.x() * q.z();
    yy_ += q.y() * q.y(), yz_ += q.y() * q.z(), zz_ += q.z() * q.z();
#endif
  }
  Eigen::Vector3d sum() const {
#ifdef __SSE2__
    return Eigen::Vector3d(_mm_cvtsd_f64(s_xy_), _mm_cvtsd_f64(_mm_unpackhi_pd(s_xy_, s_xy_)), s_z_);
#else
    return s_;
#endif
  }
  // The sum of q q^T.
  Eigen::Matrix3d products() const {
#ifdef __SSE2__
    double a[2], b[2], c[2];
    _mm_storeu_pd(a, p_xx_xy_), _mm_storeu_pd(b, p_xz_yy_), _mm_storeu_pd(c, p_yz_zz_);
    const double xx = a[0], xy = a[1], xz = b[0], yy = b[1], yz = c[0], zz = c[1];
#else
    const double xx = xx_, xy = xy_, xz = xz_, yy = yy_, yz = yz_, zz = zz_;
#endif
    Eigen::Matrix3d m;
    m << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return m;
  }

 private:
#ifdef __SSE2__
  __m128d s_xy_ = _mm_setzero_pd(), p_xx_xy_ = _mm_setzero_pd(), p_xz_yy_ = _mm_setzero_pd(),
          p_yz_zz_ = _mm_setzero_pd();
  double s_z_ = 0;
#else
  Eigen::Vector3d s_ = Eigen::Vector3d::Zero();
  double xx_ = 0, xy_ = 0, xz_ = 0, yy_ = 0, yz_ = 0, zz_ = 0;
#endif
};

// Kinect v1 axial (depth) noise sigma at depth z, m: 0.0012 + 0.0019 (z - 0.4)^2 (Nguyen,
// Izadi, Lovell 2012, fitted over 0.4-3 m).
inline double kinectAxialSigma(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  // The smaller root stays the root (deterministic whatever the call order).
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent[b] = a;
  }
};

// The grid neighbourLists (stages.h) builds its lists from: cells of the tolerance's size.
struct NeighbourScratch {
  std::vector<int> cell_of, cell_begin, fill, pos, gid, around_begin, around;
  std::vector<double> gx, gy, gz;
  std::vector<Eigen::Vector3i> cell_coord;
  std::vector<Eigen::Vector3d> lo, hi;  // each cell's centroids' bounding box
  CellIndex cell_index;
};

// Buffers of segmentTabletop kept from one call to the next (cleared, not freed). A
// 640x480 frame's buffers are megabytes, and fresh ones are page-faulted in 4 KiB at a
// time on first touch: in a profile of generated frames (perf record), page faults and
// zero-filling were ~20% of the segmentation's CPU time.
struct Scratch {
  std::vector<std::uint32_t> idx, above, table, kept, kept_pts;
  std::vector<Eigen::Vector3f> pts;
  // (fineKey, point in W) of the points of objects with a fine model.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fine_cells;
  std::vector<int> point_voxel, nbr;
  NeighbourScratch neighbours;
  CellIndex voxel_of;  // the voxel filter's voxel per key
};

// One Scratch lent to one segmentTabletop call: a kept one when there is one, else a new
// one; given back to the kept ones when the lease ends. So as many are kept as calls ever
// ran at the same time, whatever the thread. (They were thread_local: `pbd serve` runs each
// command on whichever of its HTTP workers took the request, threads that live as long as
// the server, and every worker that ran EXECUTE ACTION kept a frame's buffers: the server
// grew by megabytes per execution; docs/reliability.md, "Memory during executions".)
class ScratchLease {
 public:
  ScratchLease();
  ~ScratchLease();
  ScratchLease(const ScratchLease&) = delete;
  ScratchLease& operator=(const ScratchLease&) = delete;
  Scratch& scratch() { return *scratch_; }

 private:
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace pbd::perception::segmentation
