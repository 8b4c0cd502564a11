// Helpers the segmentation stages share (internal to pbd::perception; see segmentation.h
// for the pipeline and stages.h for the stages themselves).
#pragma once

#include <Eigen/Core>
#include "pbd/core/stopwatch.h"
#include <cstdint>
#include <numeric>
#include <utility>
#include <memory>
#include <vector>

namespace pbd::perception::segmentation {

// Timings are CPU time of the calling thread: "ms on one core", meaningful even when
// other processes share the machine.
inline double cpuNowMs() { return threadCpuMs(); }
inline double msSince(double t0) { return cpuNowMs() - t0; }

// Packs three signed 21-bit cell coordinates into one key.
inline std::uint64_t cellKey(int x, int y, int z) {
  constexpr std::uint64_t m = (1u << 21) - 1;
  return ((static_cast<std::uint64_t>(x) & m) << 42) | ((static_cast<std::uint64_t>(y) & m) << 21) |
         (static_cast<std::uint64_t>(z) & m);
}

// A convex polygon as half-planes (unit inward normal n, offset c: n . p + c >= 0 inside),
// so a point test is two multiply-adds per edge (no square root or division per edge).
class ConvexRegion {
 public:
  explicit ConvexRegion(const std::vector<Eigen::Vector2d>& hull) {
    if (hull.size() < 3) return;
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d& a = hull[i];
      const Eigen::Vector2d e = hull[(i + 1) % hull.size()] - a;
      const double len = e.norm();
      if (len < 1e-12) continue;
      const Eigen::Vector2d n(-e.y() / len, e.x() / len);  // left of a CCW edge = inside
      lines_.emplace_back(n.x(), n.y(), -n.dot(a));
    }
  }
  bool contains(const Eigen::Vector2d& p, double margin) const {
    if (lines_.empty()) return false;
    for (const auto& l : lines_)
      if (l.x() * p.x() + l.y() * p.y() + l.z() < -margin) return false;
    return true;
  }

 private:
  std::vector<Eigen::Vector3d> lines_;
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

// Buffers of segmentTabletop kept from one call to the next (cleared, not freed). A
// 640x480 frame's buffers are megabytes, and fresh ones are page-faulted in 4 KiB at a
// time on first touch: in a profile of generated frames (perf record), page faults and
// zero-filling were ~20% of the segmentation's CPU time.
struct Scratch {
  std::vector<std::uint32_t> idx, above, kept, kept_pts;
  std::vector<Eigen::Vector3f> pts;
  // (fineKey, point in W) of the points of objects with a fine model.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fine_cells;
  std::vector<int> point_voxel, by_voxel, nbr;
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
