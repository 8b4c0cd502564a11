// Tabletop segmentation (see segmentation.h for the pipeline and its conventions).
#include "pbd/perception/segmentation.h"

#include <algorithm>
#include <Eigen/Eigenvalues>
#include <ctime>
#include <cmath>
#include <numeric>
#include <random>
#include <climits>
#include <limits>
#include <cstdint>
#include <unordered_map>
#include <array>
#include <map>
#include <set>

namespace pbd::perception {
namespace {

// Timings are CPU time of the calling thread: "ms on one core", meaningful even when
// other processes share the machine.
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  }
};
double msSince(double t0) { return Clock::now() - t0; }

bool finite3(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

// Packs three signed 21-bit cell coordinates into one key.
std::uint64_t cellKey(int x, int y, int z) {
  constexpr std::uint64_t m = (1u << 21) - 1;
  return ((static_cast<std::uint64_t>(x) & m) << 42) | ((static_cast<std::uint64_t>(y) & m) << 21) |
         (static_cast<std::uint64_t>(z) & m);
}

// A fine-model cell of object `obj` (< kMaxFineObjects): the object in the top 10 bits,
// then three signed 18-bit cell coordinates (+-131 000 cells: 13 m at the smallest grid
// IsValid allows), so one 64-bit compare orders the cells object by object.
constexpr std::size_t kMaxFineObjects = 1024;
std::uint64_t fineKey(std::size_t obj, int x, int y, int z) {
  constexpr std::uint64_t m = (1u << 18) - 1;
  return (static_cast<std::uint64_t>(obj) << 54) | ((static_cast<std::uint64_t>(x) & m) << 36) |
         ((static_cast<std::uint64_t>(y) & m) << 18) | (static_cast<std::uint64_t>(z) & m);
}

// Least-squares plane through points (PCA): unit normal and offset.
bool fitPlane(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d* n, double* d) {
  if (pts.size() < 3) return false;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  *n = es.eigenvectors().col(0).normalized();
  *d = -n->dot(c);
  return true;
}

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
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
double kinectAxialSigma(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

// Buffers of segmentTabletop kept from one call to the next on the same thread (cleared,
// not freed). A 640x480 frame's buffers are megabytes, and fresh ones are page-faulted in
// 4 KiB at a time on first touch: in a profile of generated frames (perf record), page
// faults and zero-filling were ~20% of the segmentation's CPU time.
struct Scratch {
  std::vector<std::uint32_t> idx, above, kept, kept_pts;
  std::vector<Eigen::Vector3f> pts;
  // (fineKey, point in W) of the points of objects with a fine model.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fine_cells;
  std::vector<int> point_voxel, by_voxel, nbr;
};
Scratch& threadScratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

bool SegmentationOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& r) {
    if (why) *why = "segmentation options: " + r;
    return false;
  };
  if (!(workspace_min.array() < workspace_max.array()).all()) return fail("workspace_min must be < workspace_max");
  if (!(max_range > 0)) return fail("max_range must be > 0");
  if (ransac_iterations < 1) return fail("ransac_iterations must be >= 1");
  if (!(plane_distance > 0 && plane_distance < 0.2)) return fail("plane_distance must be in (0, 0.2) m");
  if (plane_sample_points < 100) return fail("plane_sample_points must be >= 100");
  if (!(max_plane_tilt_deg > 0 && max_plane_tilt_deg <= 90)) return fail("max_plane_tilt_deg must be in (0, 90]");
  if (min_table_points < 3) return fail("min_table_points must be >= 3");
  if (!(min_object_height >= 0 && min_object_height < max_object_height))
    return fail("need 0 <= min_object_height < max_object_height");
  if (!(table_margin >= 0)) return fail("table_margin must be >= 0");
  if (!(near_table_radius >= 0 && near_table_radius < 0.05)) return fail("near_table_radius must be in [0, 0.05) m");
  if (!(voxel_size > 0.0005 && voxel_size < 0.1)) return fail("voxel_size must be in (0.0005, 0.1) m");
  if (!(cluster_tolerance > 0 && cluster_tolerance >= voxel_size))
    return fail("cluster_tolerance must be > 0 and >= voxel_size");
  if (!(concave_angle_deg >= 0 && concave_angle_deg <= 180)) return fail("concave_angle_deg must be in [0, 180]");
  if (!(smooth_angle_deg > 0 && smooth_angle_deg < 90)) return fail("smooth_angle_deg must be in (0, 90)");
  if (!(flat_curvature > 0 && flat_curvature <= 1.0 / 3.0)) return fail("flat_curvature must be in (0, 1/3]");
  if (!(convex_patch_radius >= voxel_size && convex_patch_radius < 0.2))
    return fail("convex_patch_radius must be in [voxel_size, 0.2) m");
  if (!(convex_fraction >= 0 && convex_fraction <= 1)) return fail("convex_fraction must be in [0, 1]");
  if (min_cluster_voxels < 1 || max_cluster_voxels < min_cluster_voxels)
    return fail("need 1 <= min_cluster_voxels <= max_cluster_voxels");
  if (!(fine_model_grid == 0 || (fine_model_grid >= 0.0001 && fine_model_grid <= voxel_size)))
    return fail("fine_model_grid must be 0 (the voxel centroids for every object) or in [0.0001, voxel_size] m");
  if (!(fine_model_max_length >= 0)) return fail("fine_model_max_length must be >= 0 m");
  return true;
}

std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

Rectangle2d minAreaRectangle(const std::vector<Eigen::Vector2d>& points) {
  Rectangle2d best;
  if (points.empty()) return best;
  const auto hull = convexHull(points);
  if (hull.size() < 3) {
    // Degenerate (a point or a segment): the rectangle of the segment.
    Eigen::Vector2d a = hull.front(), b = hull.back();
    best.center = 0.5 * (a + b);
    best.extents = Eigen::Vector2d((b - a).norm(), 0.0);
    best.yaw = (b - a).norm() > 0 ? std::atan2((b - a).y(), (b - a).x()) : 0.0;
  } else {
    double best_area = std::numeric_limits<double>::infinity();
    // The minimum-area rectangle has a side collinear with a hull edge (Freeman &
    // Shapira 1975), so trying every edge direction is exact.
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d e = (hull[(i + 1) % hull.size()] - hull[i]).normalized();
      const Eigen::Vector2d f(-e.y(), e.x());
      double lo_e = 1e300, hi_e = -1e300, lo_f = 1e300, hi_f = -1e300;
      for (const auto& q : hull) {
        const double a = q.dot(e), b = q.dot(f);
        lo_e = std::min(lo_e, a), hi_e = std::max(hi_e, a), lo_f = std::min(lo_f, b), hi_f = std::max(hi_f, b);
      }
      const double area = (hi_e - lo_e) * (hi_f - lo_f);
      if (area < best_area - 1e-15) {
        best_area = area;
        best.center = 0.5 * (lo_e + hi_e) * e + 0.5 * (lo_f + hi_f) * f;
        best.extents = Eigen::Vector2d(hi_e - lo_e, hi_f - lo_f);
        best.yaw = std::atan2(e.y(), e.x());
      }
    }
  }
  if (best.extents.x() < best.extents.y()) {
    std::swap(best.extents.x(), best.extents.y());
    best.yaw += M_PI / 2;
  }
  // A rectangle is symmetric under a half turn: keep yaw in (-pi/2, pi/2].
  while (best.yaw > M_PI / 2) best.yaw -= M_PI;
  while (best.yaw <= -M_PI / 2) best.yaw += M_PI;
  return best;
}

namespace {

// A uniform grid over `pts` for radius queries among the points of one group (a face);
// with cell >= radius the 27 cells around a point's own cell hold every point within the
// radius. Items are sorted by (cell, group, index), so a query reads only its group's run
// of each cell (found by binary search) and visits the points in the same order as a scan
// of the whole cell that skipped the other groups would. Not thread-safe (one query buffer).
class PointGrid {
 public:
  PointGrid(const std::vector<Eigen::Vector3d>& pts, const std::vector<int>& group, double cell)
      : cell_(cell) {
    // Bucketed by cell in index order (a counting sort: no comparison sort of all the
    // points), then each cell's points stably sorted by group: (cell, group, index).
    const std::size_t n = pts.size();
    range_.reserve(n / 8 + 16);
    std::vector<int> cell_of(n), offset;
    for (std::size_t k = 0; k < n; ++k) {
      const auto [it, inserted] = range_.try_emplace(key(cellOf(pts[k])), static_cast<int>(offset.size()), 0);
      if (inserted) offset.push_back(0);
      cell_of[k] = it->second.first;
      ++offset[cell_of[k]];
    }
    std::vector<int> cell_start(offset.size() + 1, 0);
    for (std::size_t c = 0; c < offset.size(); ++c) cell_start[c + 1] = cell_start[c] + offset[c];
    std::copy(cell_start.begin(), cell_start.end() - 1, offset.begin());
    items_.resize(n);
    for (std::size_t k = 0; k < n; ++k) items_[offset[cell_of[k]]++] = static_cast<int>(k);
    pos_.resize(n);
    std::vector<int> cell_runs(offset.size() + 1, 0);
    for (std::size_t c = 0; c < offset.size(); ++c) {
      const auto first = items_.begin() + cell_start[c], last = items_.begin() + cell_start[c + 1];
      std::stable_sort(first, last, [&](int x, int y) { return group[x] < group[y]; });
      cell_runs[c] = static_cast<int>(runs_.size());
      // Runs of one (cell, group), each with the bounding box of its points.
      for (int e = cell_start[c]; e < cell_start[c + 1];) {
        Run run;
        run.group = group[items_[e]], run.begin = e;
        run.lo = run.hi = pts[items_[e]];
        for (; e < cell_start[c + 1] && group[items_[e]] == run.group; ++e) {
          pos_[e] = pts[items_[e]];
          run.lo = run.lo.cwiseMin(pos_[e]), run.hi = run.hi.cwiseMax(pos_[e]);
        }
        run.end = e;
        runs_.push_back(run);
      }
    }
    cell_runs[offset.size()] = static_cast<int>(runs_.size());
    for (auto& [k, r] : range_) r = {cell_runs[r.first], cell_runs[r.first + 1]};
  }
  // Calls f(index) for every point of `group` within `radius` of p, in (cell, index) order.
  // A run whose bounding box is farther than the radius is skipped (its box distance is a
  // lower bound of its points' distances); the test of the others is branch-free (under
  // half of the candidates are hits: a branch on it is mispredicted often).
  template <class F>
  void forEachNear(const Eigen::Vector3d& p, double radius, int group, F&& f) const {
    const double r2 = radius * radius;
    const Eigen::Vector3i c = cellOf(p);
    hits_.clear();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = range_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == range_.end()) continue;
          const auto run = std::lower_bound(runs_.begin() + it->second.first, runs_.begin() + it->second.second, group,
                                            [](const Run& r, int g) { return r.group < g; });
          if (run == runs_.begin() + it->second.second || run->group != group) continue;
          const double bx = std::max({0.0, run->lo.x() - p.x(), p.x() - run->hi.x()});
          const double by = std::max({0.0, run->lo.y() - p.y(), p.y() - run->hi.y()});
          const double bz = std::max({0.0, run->lo.z() - p.z(), p.z() - run->hi.z()});
          if (bx * bx + by * by + bz * bz > r2) continue;
          const std::size_t used = hits_.size();
          hits_.resize(used + static_cast<std::size_t>(run->end - run->begin));
          std::size_t n = used;
          for (int e = run->begin; e < run->end; ++e) {
            hits_[n] = items_[e];
            n += static_cast<std::size_t>((pos_[e] - p).squaredNorm() <= r2);
          }
          hits_.resize(n);
        }
    for (int q : hits_) f(q);
  }

 private:
  Eigen::Vector3i cellOf(const Eigen::Vector3d& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell_)), static_cast<int>(std::floor(p.y() / cell_)),
                           static_cast<int>(std::floor(p.z() / cell_)));
  }
  static std::uint64_t key(const Eigen::Vector3i& c) { return cellKey(c.x(), c.y(), c.z()); }
  struct Run {
    int group = 0, begin = 0, end = 0;
    Eigen::Vector3d lo, hi;
  };
  double cell_;
  std::vector<int> items_;
  std::vector<Eigen::Vector3d> pos_;
  std::vector<Run> runs_;
  std::unordered_map<std::uint64_t, std::pair<int, int>> range_;  // cell -> its runs
  mutable std::vector<int> hits_;
};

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

// The voxel graph the splitting works on (positions in the working frame W, z up).
struct VoxelGraph {
  const std::vector<Eigen::Vector3d>& centroid;
  const std::vector<Eigen::Vector3d>& normal;  // toward the sensor (the cloud's origin)
  const std::vector<double>& curvature;        // surface variation, 1 where unknown
  const std::vector<int>& nbr;                 // CSR neighbour lists (within the cluster tolerance)
  const std::vector<int>& start;
  const std::vector<Eigen::Vector3d>* color;  // mean RGB per voxel, or null
  Eigen::Vector3d sensor;
};

// Fewer flat voxels than this (a 2 x 2 cm patch at 4 mm) make no face.
constexpr int kMinFaceVoxels = 25;
// A rim (see convexFaceSegments): both faces' tops, and the join's highest point, within
// kRimTops of the higher top (m): a cup's lip plus Kinect noise.
constexpr double kRimTops = 0.015;
constexpr double kNoisyFlatFactor = 1.25;
// Rim voxels that must occlude a concave inside for it to join (see convexFaceSegments,
// step 5): as many as a face needs, more than a noisy corner gives.
constexpr int kRimOcclusionVoxels = kMinFaceVoxels;
// Pieces of one top (convexFaceSegments, step 6): how much of the narrower piece's width
// across the gap the other's must overlap, and the narrower over the wider at least.
constexpr double kPieceOverlap = 0.8;

// SplitMethod::kConvexFaces (segmentation.h): a segment label per voxel.
std::vector<int> convexFaceSegments(const VoxelGraph& g, const SegmentationOptions& opt) {
  const int n = static_cast<int>(g.centroid.size());
  // Flat: at most flat_curvature, or, in a noisier frame, at most kNoisyFlatFactor x the
  // frame's median (most of what is seen are faces, so the median is the noise's level:
  // ~0.01 on the recorded Kinect scenes, ~0.06 on simulated Kinect frames, whose noise
  // is not smoothed as a real Kinect's is).
  double flat_limit = opt.flat_curvature;
  if (n > 0) {
    std::vector<double> c = g.curvature;
    std::nth_element(c.begin(), c.begin() + n / 2, c.end());
    flat_limit = std::max(flat_limit, kNoisyFlatFactor * c[n / 2]);
  }
  std::vector<char> flat(n);
  for (int k = 0; k < n; ++k) flat[k] = g.curvature[k] <= flat_limit;
  // The convexity test needs outward normals. A sensor sees the table top from above,
  // so normals toward it are outward. When the cloud's origin is below the table it is
  // not the sensor (a cloud given in base_link): then "outward" is away from the
  // vertical axis of the connected component, through its foot on the table (right
  // for the tops and sides of convex objects, which is what is seen from above).
  const bool from_sensor = g.sensor.z() > 0;
  std::vector<int> component;
  std::vector<Eigen::Vector3d> foot_of;
  if (!from_sensor) {
    component.assign(n, -1);
    std::vector<int> members;
    for (int s = 0; s < n; ++s) {
      if (component[s] >= 0) continue;
      const int c = static_cast<int>(foot_of.size());
      members.assign(1, s);
      component[s] = c;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t h = 0; h < members.size(); ++h) {
        sum += g.centroid[members[h]];
        for (int e = g.start[members[h]]; e < g.start[members[h] + 1]; ++e)
          if (const int q = g.nbr[e]; component[q] < 0) component[q] = c, members.push_back(q);
      }
      foot_of.emplace_back(sum.x() / members.size(), sum.y() / members.size(), 0.0);
    }
  }
  auto outward = [&](int k, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return from_sensor ? Eigen::Vector3d(g.sensor - p) : Eigen::Vector3d(p - foot_of[component[k]]);
  };
  std::vector<Eigen::Vector3d> normal = g.normal;
  if (!from_sensor)
    for (int k = 0; k < n; ++k)
      if (normal[k].dot(outward(k, g.centroid[k])) < 0) normal[k] = -normal[k];
  // With a sensor, surfaces it cannot have seen (hidden behind nearer voxels along the
  // same ray: the far faces of a box in a cloud sampled all round) have no outward
  // normal toward it; they are not flat here, so they take the nearest face instead of
  // voting. A small depth buffer over the voxels' directions from the sensor: each voxel
  // covers its own angular extent; hidden = more than 5 voxels behind the nearest one.
  if (from_sensor && n > 0) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : g.centroid) mean += p;
    const Eigen::Vector3d a = (mean / n - g.sensor).normalized();
    const Eigen::Vector3d b = a.unitOrthogonal(), c = a.cross(b);
    std::vector<Eigen::Vector3d> uvz(n);
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    double zmax = 0;
    bool in_front = true;
    for (int k = 0; k < n && in_front; ++k) {
      const Eigen::Vector3d d = g.centroid[k] - g.sensor;
      const double z = d.dot(a);
      in_front = z > 0.05;
      uvz[k] = Eigen::Vector3d(d.dot(b) / z, d.dot(c) / z, z);
      lo = lo.cwiseMin(uvz[k].head<2>()), hi = hi.cwiseMax(uvz[k].head<2>());
      zmax = std::max(zmax, z);
    }
    const double bin = opt.voxel_size / (2 * zmax);
    const double cols = in_front ? (hi.x() - lo.x()) / bin + 1 : 0, rows = in_front ? (hi.y() - lo.y()) / bin + 1 : 0;
    if (in_front && cols * rows < 4e6) {
      const int w = static_cast<int>(cols), h = static_cast<int>(rows);
      std::vector<float> depth(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
      auto cell = [&](int k) {
        return Eigen::Vector2i(std::min(w - 1, static_cast<int>((uvz[k].x() - lo.x()) / bin)),
                               std::min(h - 1, static_cast<int>((uvz[k].y() - lo.y()) / bin)));
      };
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector2i q = cell(k);
        const int r = static_cast<int>(std::ceil(0.6 * opt.voxel_size / uvz[k].z() / bin));
        for (int y = std::max(0, q.y() - r); y <= std::min(h - 1, q.y() + r); ++y)
          for (int x = std::max(0, q.x() - r); x <= std::min(w - 1, q.x() + r); ++x) {
            float& z = depth[static_cast<std::size_t>(y) * w + x];
            z = std::min(z, static_cast<float>(uvz[k].z()));
          }
      }
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector2i q = cell(k);
        if (depth[static_cast<std::size_t>(q.y()) * w + q.x()] < uvz[k].z() - 5 * opt.voxel_size) flat[k] = 0;
      }
    }
  }

  // 1. Smooth faces: region growing over flat voxels, flattest seeds first (PCL's
  // RegionGrowing order), a neighbour joining when its normal is within smooth_angle_deg.
  // Only flat voxels seed faces, so only they are ordered: by curvature, ties by index
  // (the order a stable sort of all the voxels gives them).
  std::vector<std::pair<double, int>> by_curvature;
  by_curvature.reserve(n);
  for (int k = 0; k < n; ++k)
    if (flat[k]) by_curvature.emplace_back(g.curvature[k], k);
  std::sort(by_curvature.begin(), by_curvature.end());
  std::vector<int> order(by_curvature.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = by_curvature[k].second;
  const double cos_smooth = std::cos(opt.smooth_angle_deg * M_PI / 180.0);
  std::vector<int> face(n, -1);
  int faces = 0;
  std::vector<int> queue;
  queue.reserve(n);
  for (int s : order) {
    if (!flat[s] || face[s] >= 0) continue;
    const int f = faces++;
    face[s] = f;
    std::size_t head = queue.size();
    queue.push_back(s);
    for (; head < queue.size(); ++head) {
      const int p = queue[head];
      for (int e = g.start[p]; e < g.start[p + 1]; ++e) {
        const int q = g.nbr[e];
        if (face[q] >= 0 || !flat[q] || normal[p].dot(normal[q]) < cos_smooth) continue;
        if (g.color && ((*g.color)[p] - (*g.color)[q]).norm() > opt.color_threshold) continue;
        face[q] = f;
        queue.push_back(q);
      }
    }
  }
  // Faces of a few flat voxels (isolated flat spots on edges or in noise) are not faces:
  // their voxels are left to the real faces around them.
  {
    std::vector<int> flat_count(faces, 0);
    for (int k = 0; k < n; ++k)
      if (face[k] >= 0) ++flat_count[face[k]];
    std::vector<int> renumber(faces, -1);
    int kept = 0;
    for (int f = 0; f < faces; ++f)
      if (flat_count[f] >= kMinFaceVoxels) renumber[f] = kept++;
    for (int k = 0; k < n; ++k)
      if (face[k] >= 0) {
        face[k] = renumber[face[k]];
        if (face[k] < 0) flat[k] = 0;
      }
    faces = kept;
  }
  // 2. Voxels that are not flat (edges, corners, noise) take the nearest face in hops
  // (a breadth-first search from every face at once); components with no flat voxel at
  // all (thin parts) become faces of their own.
  std::vector<int> frontier;
  frontier.reserve(n);
  for (int k = 0; k < n; ++k)
    if (face[k] >= 0) frontier.push_back(k);
  // Seeds are searched from a cursor: a voxel once given a face keeps it, so the first
  // voxel without one never lies before the last seed (a rescan from 0 was quadratic).
  int seed_cursor = 0;
  for (std::size_t head = 0;; ++head) {
    if (head == frontier.size()) {
      while (seed_cursor < n && face[seed_cursor] >= 0) ++seed_cursor;
      if (seed_cursor == n) break;
      const int seed = seed_cursor;
      face[seed] = faces++;
      frontier.push_back(seed);
    }
    const int p = frontier[head];
    for (int e = g.start[p]; e < g.start[p + 1]; ++e)
      if (const int q = g.nbr[e]; face[q] < 0) {
        face[q] = face[p];
        frontier.push_back(q);
      }
  }

  // 3. Boundary votes. Each voxel next to another face votes once per such face, with
  // its nearest voxel there: the LCCP convexity of the two sides' patches, each patch
  // the voxels of its own face within convex_patch_radius (centroid + PCA normal).
  const double R = opt.convex_patch_radius;
  const PointGrid grid(g.centroid, face, R);
  struct Patch {
    Eigen::Vector3d c = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::UnitZ();
    bool done = false, ok = false;
  };
  std::vector<Patch> patch(n);
  auto patchOf = [&](int k) -> const Patch& {
    Patch& P = patch[k];
    if (P.done) return P;
    P.done = true;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
    int m = 0;
    grid.forEachNear(g.centroid[k], R, face[k], [&](int q) {
      sum += g.centroid[q];
      sq += g.centroid[q] * g.centroid[q].transpose();
      ++m;
    });
    if (m < 5) return P;
    P.c = sum / m;
    // Closed-form 3x3 eigen decomposition (Eigen's computeDirect): several times faster
    // than the iterative solver, and exact enough for a normal of a patch of ~30 voxels.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(sq / m - P.c * P.c.transpose());
    P.n = es.eigenvectors().col(0);
    if (P.n.dot(outward(k, P.c)) < 0) P.n = -P.n;
    P.ok = true;
    return P;
  };
  const double cos_concave = std::cos(opt.concave_angle_deg * M_PI / 180.0);
  // (face a < face b) -> votes and where the faces meet; every touching pair is listed.
  struct Join {
    int convex = 0, concave = 0;
    double high = -std::numeric_limits<double>::infinity();  // highest voxel along the join
  };
  std::map<std::pair<int, int>, Join> votes;
  std::vector<std::pair<int, int>> nearest;  // (face, voxel) of the current voxel's other faces
  for (int i = 0; i < n; ++i) {
    nearest.clear();
    for (int e = g.start[i]; e < g.start[i + 1]; ++e) {
      const int j = g.nbr[e];
      if (face[j] == face[i]) continue;
      auto it = std::find_if(nearest.begin(), nearest.end(), [&](const auto& fj) { return fj.first == face[j]; });
      if (it == nearest.end())
        nearest.emplace_back(face[j], j);
      else if ((g.centroid[j] - g.centroid[i]).squaredNorm() < (g.centroid[it->second] - g.centroid[i]).squaredNorm())
        it->second = j;
    }
    for (const auto& [fj, j] : nearest) {
      Join& v = votes[{std::min(face[i], fj), std::max(face[i], fj)}];
      v.high = std::max({v.high, g.centroid[i].z(), g.centroid[j].z()});
      const Patch& a = patchOf(i);
      const Patch& b = patchOf(j);
      if (!a.ok || !b.ok) continue;
      const Eigen::Vector3d d = a.c - b.c;
      const double len = d.norm();
      if (len < 1e-9) continue;
      // Convex when the normals open away from each other along the join, (n_a - n_b) .
      // (c_a - c_b) > 0; a concave join of nearly parallel normals is noise on one surface
      // (LCCP's concavity tolerance).
      const bool convex = (a.n - b.n).dot(d) / len >= 0 || a.n.dot(b.n) >= cos_concave;
      ++(convex ? v.convex : v.concave);
    }
  }
  UnionFind uf(faces);
  for (const auto& [ab, v] : votes)
    if (v.convex + v.concave > 0 && v.convex >= opt.convex_fraction * (v.convex + v.concave))
      uf.unite(ab.first, ab.second);
  // Faces of the same height that meet up at their common top are a rim: a cup's or
  // bowl's outside and inside. Seen from above a rim is a grazing double edge whose
  // normals flip, so its votes are unreliable. A stacked object rises above the join,
  // a lower neighbour meets a taller one below its top; objects of one height touching
  // at their tops are merged (nothing in the geometry tells them apart).
  {
    std::vector<double> face_top(faces, -std::numeric_limits<double>::infinity());
    for (int k = 0; k < n; ++k) face_top[face[k]] = std::max(face_top[face[k]], g.centroid[k].z());
    for (const auto& [ab, v] : votes) {
      const double ta = face_top[ab.first], tb = face_top[ab.second];
      if (std::abs(ta - tb) <= kRimTops && v.high >= std::max(ta, tb) - kRimTops)
        uf.unite(ab.first, ab.second);
    }
  }

  // 4. A segment seen inside another from above and not rising above it (a cup's or
  // bowl's inner bottom and walls meet at a concave edge) is part of it.
  std::vector<std::vector<Eigen::Vector2d>> foot(faces);
  std::vector<double> top(faces, -1e300);
  for (int k = 0; k < n; ++k) {
    const int r = uf.find(face[k]);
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
  {
    std::set<std::pair<int, int>> seen;
    for (const auto& [ab, v] : votes) {
      int a = uf.find(ab.first), b = uf.find(ab.second);
      if (a == b) continue;
      if (b < a) std::swap(a, b);
      if (!seen.insert({a, b}).second) continue;
      if (inside(a, b) || inside(b, a)) enclosed.emplace_back(a, b);
    }
  }
  for (const auto& [a, b] : enclosed) uf.unite(a, b);

  // 5. The inside of a container seen over its near rim (mOSD learn33, test43, test55: a
  // bowl seen obliquely). The sensor looks over the front rim onto the far inner wall;
  // the inner bottom and near inner wall between them are hidden, so the outer front wall
  // and the inside do not touch (a gap of several cm) and are separate clusters. Seen
  // from the sensor, though, the inside lies right behind the rim (an occlusion edge),
  // both reach the rim's height, and the inside is concave (its normals point toward its
  // own centroid's side: mean n . (x - c) < 0; 0 for a flat face, > 0 for the outside
  // of a convex object). A concave segment B joins the segment A whose rim (its top
  // kRimTops) occludes it along at least kRimOcclusionVoxels of A's rim voxels (a voxel
  // of B within the cluster tolerance of the ray through the rim voxel, farther than it)
  // when their tops are within kRimTops. Objects standing behind others show their
  // outsides (flat or convex), not a concave inside. Needs the sensor (from_sensor).
  if (opt.join_occluded_insides && from_sensor && n > 0) {
    std::vector<int> seg(n);
    std::vector<double> seg_top(faces, -std::numeric_limits<double>::infinity());
    std::vector<Eigen::Vector3d> seg_sum(faces, Eigen::Vector3d::Zero());
    std::vector<int> seg_count(faces, 0);
    for (int k = 0; k < n; ++k) {
      const int r = seg[k] = uf.find(face[k]);
      seg_top[r] = std::max(seg_top[r], g.centroid[k].z());
      seg_sum[r] += g.centroid[k];
      ++seg_count[r];
    }
    std::vector<double> concavity(faces, 0.0);  // mean n . (x - c), m
    for (int k = 0; k < n; ++k) {
      const int r = seg[k];
      concavity[r] += normal[k].dot(g.centroid[k] - seg_sum[r] / seg_count[r]) / seg_count[r];
    }
    std::vector<char> concave(faces, 0);
    std::vector<double> concave_tops;
    for (int f = 0; f < faces; ++f)
      if (seg_count[f] >= kMinFaceVoxels && concavity[f] < -opt.voxel_size) concave[f] = 1, concave_tops.push_back(seg_top[f]);
    // Rim voxels (the top kRimTops of a segment that is not concave itself and whose top
    // is a concave segment's, within kRimTops) and the concave segments' voxels: the
    // only ones the test looks at.
    auto rimCandidate = [&](int k) {
      const int r = seg[k];
      if (concave[r] || g.centroid[k].z() < seg_top[r] - kRimTops) return false;
      for (double t : concave_tops)
        if (std::abs(t - seg_top[r]) <= kRimTops) return true;
      return false;
    };
    std::vector<int> rim, inside;
    if (!concave_tops.empty())
      for (int k = 0; k < n; ++k) {
        if (concave[seg[k]]) inside.push_back(k);
        if (rimCandidate(k)) rim.push_back(k);
      }
    // Directions from the sensor on a plane at unit distance along the view axis (the
    // insides' mean direction), and ranges.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k : inside) mean += g.centroid[k];
    const Eigen::Vector3d axis = inside.empty() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d((mean / inside.size() - g.sensor).normalized());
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
    if (in_front) {
      const double tol = opt.cluster_tolerance;
      // Cells of the largest angular tolerance a rim voxel asks for (at the nearest one).
      const double cell = tol / min_depth;
      // A dense grid of cells over the rim voxels' directions (grown by a cell), holding
      // the inside voxels that fall in it (a counting sort: two passes, no comparison sort).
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
      std::map<std::pair<int, int>, int> occluding;  // (rim segment, inside segment) -> rim voxels
      std::vector<int> behind;
      for (int a : rim) {
        const int ra = seg[a];
        const double ang = tol / uvr[a].z(), ang2 = ang * ang;
        const int cu = static_cast<int>((uvr[a].x() - lo.x()) / cell), cv = static_cast<int>((uvr[a].y() - lo.y()) / cell);
        behind.clear();
        // Done once every concave segment is found behind this voxel (usually one).
        auto done = [&] { return behind.size() == concave_tops.size(); };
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
      for (const auto& [ab, count] : occluding)
        if (count >= kRimOcclusionVoxels) uf.unite(ab.first, ab.second);
    }
  }

  // 6. Two pieces of one top face seen on both sides of an occluder (mOSD test24: a box
  // lying under another that crosses it; its top is seen in front of and behind the upper
  // box). Segments A and B whose top bands (their top kRimTops) are at one height (within
  // kRimTops), as wide as each other across the line joining them and side by side
  // across it (each's width overlaps the other's by kPieceOverlap of the narrower), and
  // whose gap along that line is hidden from the sensor all along (every point of it at
  // their top's height is behind a nearer voxel as seen: were it not, the sensor would
  // see the table or something else there) are one object. Two equal boxes in a row whose
  // gap something hides are joined too: nothing seen tells them apart.
  if (opt.join_occluded_pieces && from_sensor && n > 0) {
    std::vector<int> seg(n);
    std::vector<double> seg_top(faces, -std::numeric_limits<double>::infinity());
    for (int k = 0; k < n; ++k) {
      seg[k] = uf.find(face[k]);
      seg_top[seg[k]] = std::max(seg_top[seg[k]], g.centroid[k].z());
    }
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
    struct Piece {
      int a, b;
      Eigen::Vector2d d;  // unit, a -> b
      double from, to;    // the gap along d (a's far edge, b's near edge)
      double lo, hi;      // the overlap across d
      double height;
    };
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
        for (const auto& q : band[a]) a_hi = std::max(a_hi, q.dot(d)), a_elo = std::min(a_elo, q.dot(e)), a_ehi = std::max(a_ehi, q.dot(e));
        for (const auto& q : band[b]) b_lo = std::min(b_lo, q.dot(d)), b_elo = std::min(b_elo, q.dot(e)), b_ehi = std::max(b_ehi, q.dot(e));
        const double lo = std::max(a_elo, b_elo), hi = std::min(a_ehi, b_ehi);
        const double narrower = std::min(a_ehi - a_elo, b_ehi - b_elo);
        if (hi - lo < kPieceOverlap * narrower || std::max(a_ehi - a_elo, b_ehi - b_elo) > narrower / kPieceOverlap) continue;
        if (b_lo - a_hi <= opt.cluster_tolerance) continue;  // touching: the steps above decide
        pieces.push_back({a, b, d, a_hi, b_lo, lo, hi, std::min(seg_top[a], seg_top[b])});
      }
    if (!pieces.empty()) {
      // Every voxel's direction from the sensor (unit-depth plane along the pieces' mean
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
      if (in_front && cols * rows < 4e6) {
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
          if (all_hidden) uf.unite(pc.a, pc.b);
        }
      }
    }
  }

  std::vector<int> label(n);
  for (int k = 0; k < n; ++k) label[k] = uf.find(face[k]);
  return label;
}

}  // namespace

SegmentationResult segmentTabletop(const PointCloud& cloud, const std::optional<Pose>& T_base_cloud,
                                   const SegmentationOptions& opt, const std::string& name) {
  const auto t_start = Clock::now();
  SegmentationResult r;
  r.frame = T_base_cloud ? "base_link" : (cloud.frame.empty() ? "camera" : cloud.frame);
  r.input_points = cloud.size();
  auto fail = [&](const std::string& reason) {
    SegmentationResult e;
    e.frame = r.frame;
    e.input_points = r.input_points;
    e.finite_points = r.finite_points;
    e.workspace_points = r.workspace_points;
    e.status = Status::Error("cannot segment '" + name + "': " + reason);
    return e;
  };
  std::string why;
  if (!opt.IsValid(&why)) return fail(why);
  if (T_base_cloud && !isRigidTransform(*T_base_cloud, 1e-4, &why)) return fail("camera-to-base transform: " + why);
  if (cloud.empty()) return fail("the cloud has no points");

  // 1. Finite points within range, mapped to the output frame, cropped to the workspace.
  auto t0 = Clock::now();
  const Pose T = T_base_cloud.value_or(Pose::Identity());
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float range2 = static_cast<float>(opt.max_range * opt.max_range);
  // The sensor origin in the output frame (the cloud frame's origin).
  const Eigen::Vector3d sensor = T.translation();
  Scratch& scratch = threadScratch();
  std::vector<std::uint32_t>& idx = scratch.idx;
  idx.clear();
  idx.reserve(cloud.size());
  // Workspace points, compact (pts[k] is cloud point idx[k]).
  std::vector<Eigen::Vector3f>& pts = scratch.pts;
  pts.clear();
  pts.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!finite3(p)) continue;
    ++r.finite_points;
    if (p.squaredNorm() > range2) continue;
    const Eigen::Vector3f q = R * p + t;
    if (T_base_cloud) {
      if ((q.cast<double>().array() < opt.workspace_min.array()).any() ||
          (q.cast<double>().array() > opt.workspace_max.array()).any())
        continue;
    }
    pts.push_back(q);
    idx.push_back(static_cast<std::uint32_t>(i));
  }
  r.workspace_points = idx.size();
  if (r.finite_points == 0) return fail("the cloud has no finite points (all NaN)");
  if (idx.size() < 3)
    return fail(T_base_cloud ? "no points inside the workspace (check the camera-to-base transform)"
                             : "no points within range");
  r.timings.crop_ms = msSince(t0);

  // 2. Dominant plane by RANSAC on a deterministic stride subsample.
  t0 = Clock::now();
  const std::size_t stride = std::max<std::size_t>(1, idx.size() / static_cast<std::size_t>(opt.plane_sample_points));
  std::vector<Eigen::Vector3d> sample;
  for (std::size_t k = 0; k < idx.size(); k += stride) sample.push_back(pts[k].cast<double>());
  const std::size_t eval_stride = std::max<std::size_t>(1, sample.size() / 4000);
  std::mt19937 rng(opt.seed);
  std::uniform_int_distribution<std::size_t> pick(0, sample.size() - 1);
  const double cos_tilt = std::cos(opt.max_plane_tilt_deg * M_PI / 180.0);
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0;
  std::size_t best_count = 0;
  for (int it = 0; it < opt.ransac_iterations; ++it) {
    const Eigen::Vector3d& a = sample[pick(rng)];
    const Eigen::Vector3d& b = sample[pick(rng)];
    const Eigen::Vector3d& c = sample[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (T_base_cloud && std::abs(n.z()) < cos_tilt) continue;
    const double d = -n.dot(a);
    std::size_t count = 0;
    for (std::size_t k = 0; k < sample.size(); k += eval_stride)
      if (std::abs(n.dot(sample[k]) + d) < opt.plane_distance) ++count;
    if (count > best_count) best_count = count, best_n = n, best_d = d;
  }
  if (best_count < 3)
    return fail(T_base_cloud ? "no table plane: no plane within " + std::to_string(static_cast<int>(std::lround(opt.max_plane_tilt_deg))) +
                                   " deg of horizontal among the " + std::to_string(idx.size()) +
                                   " workspace points (check the camera-to-base transform)"
                             : std::string("no table plane found (no plane hypothesis had inliers)"));
  // Refine with least squares on the inliers (twice, the second time with the better model).
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector3d> in;
    for (const auto& p : sample)
      if (std::abs(best_n.dot(p) + best_d) < opt.plane_distance) in.push_back(p);
    Eigen::Vector3d n;
    double d;
    if (!fitPlane(in, &n, &d)) break;
    if (n.dot(best_n) < 0) n = -n, d = -d;
    best_n = n, best_d = d;
  }
  // Orient "up": base +z with extrinsics, toward the sensor otherwise.
  if (T_base_cloud ? best_n.z() < 0 : best_n.dot(sensor) + best_d < 0) best_n = -best_n, best_d = -best_d;
  if (T_base_cloud && best_n.z() < cos_tilt)
    return fail("no table plane: the dominant plane is tilted more than " + std::to_string(static_cast<int>(std::lround(opt.max_plane_tilt_deg))) +
                " deg from horizontal");

  r.timings.ransac_ms = msSince(t0);
  const auto t_classify = Clock::now();
  // Working frame W: z = up, origin = the sensor projected on the plane, x = the
  // sensor's viewing direction (or base x) projected on the plane.
  Pose W = Pose::Identity();
  {
    const Eigen::Vector3d z = best_n;
    Eigen::Vector3d fwd = T_base_cloud ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(T.linear().col(2));
    Eigen::Vector3d x = fwd - fwd.dot(z) * z;
    if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX() - z.x() * z;
    x.normalize();
    const Eigen::Vector3d y = z.cross(x);
    W.linear().col(0) = x, W.linear().col(1) = y, W.linear().col(2) = z;
    const Eigen::Vector3d origin = T_base_cloud ? Eigen::Vector3d(0, 0, -best_d / z.z())
                                                : Eigen::Vector3d(sensor - (z.dot(sensor) + best_d) * z);
    W.translation() = origin;
  }
  const Pose Winv = W.inverse();
  const Eigen::Matrix3f Rw = Winv.linear().cast<float>();
  const Eigen::Vector3f tw = Winv.translation().cast<float>();

  // Classify every workspace point: table inlier, above (candidate object), other.
  r.point_class.assign(cloud.size(), SegmentationResult::kOtherPoint);
  std::vector<Eigen::Vector2d> table2d;
  std::vector<std::uint32_t> table_cloud;  // the cloud indices of table2d's points
  std::vector<std::uint32_t>& above = scratch.above;
  above.clear();
  // Candidates of the near-table recovery (step 5): heights in [2 sigma, min_object_height].
  std::vector<std::uint32_t> low;
  std::size_t table_count = 0;
  const float pd = static_cast<float>(opt.plane_distance);
  const float hmin = static_cast<float>(opt.min_object_height), hmax = static_cast<float>(opt.max_object_height);
  // 2 sigma at the nearest depth Nguyen et al. fitted (0.4 m) is below every band's floor.
  const float low_floor = static_cast<float>(2 * kinectAxialSigma(0.4));
  // Points in W (z = height above the plane).
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const Eigen::Vector3f w = Rw * pts[k] + tw;
    pts[k] = w;
    if (std::abs(w.z()) < pd) {
      r.point_class[idx[k]] = SegmentationResult::kTablePoint;
      ++table_count;
    }
    if (w.z() > hmin && w.z() <= hmax) {
      above.push_back(static_cast<std::uint32_t>(k));
    } else if (opt.recover_near_table && w.z() <= hmin && w.z() >= low_floor) {
      // The range stands in for the depth (it is >= the depth: a slightly wider band).
      const double range = (cloud.points[idx[k]].cast<double>()).norm();
      if (w.z() >= 2 * kinectAxialSigma(range)) low.push_back(static_cast<std::uint32_t>(k));
    }
  }
  if (table_count < static_cast<std::size_t>(opt.min_table_points))
    return fail("no table plane: the dominant plane has only " + std::to_string(table_count) + " points (need " +
                std::to_string(opt.min_table_points) + ")");
  {
    // Hull from a bounded subsample of the inliers (the hull of a dense sample is the
    // hull of the set to within the sampling gap).
    const std::size_t s = std::max<std::size_t>(1, table_count / 8000);
    std::size_t n = 0;
    for (std::size_t k = 0; k < idx.size(); ++k)
      if (r.point_class[idx[k]] == SegmentationResult::kTablePoint && (n++ % s) == 0) {
        table2d.emplace_back(pts[k].x(), pts[k].y());
        table_cloud.push_back(idx[k]);
      }
  }
  const auto hull = convexHull(table2d);
  r.table.normal = best_n;
  r.table.offset = best_d;
  r.table.frame = W;
  r.table.inliers = table_count;
  for (const auto& h : hull) r.table.polygon.push_back(W * Eigen::Vector3d(h.x(), h.y(), 0.0));
  r.timings.classify_ms = msSince(t_classify);
  r.timings.plane_ms = msSince(t0);

  // 3. Voxel filter of the object points that lie over the table.
  t0 = Clock::now();
  // Over the table: the point's foot straight down is inside the polygon (grown by the
  // margin), or the sensor's ray through the point meets the plane inside it. The visible
  // table ends where the image's lower border cuts it off, but the upper parts of an object
  // standing there are seen nearer the sensor than that cut, so their feet fall outside the
  // polygon (mOSD test55 and test58: the tops of the front objects). A ray can only meet the
  // plane beyond the point when the sensor is above it.
  const Eigen::Vector3d sensor_w = Winv * sensor;
  const bool sensor_above = sensor_w.z() > 0;
  // The table under the image's near corners (beyond the paper). Where the visible table
  // reaches both image borders that meet at a corner of the near border, the table's edges are out of view on
  // both sides, so the table (a convex top) goes on under that corner even where objects
  // hide it there: their feet and rays fall in the corner between the visible table's hull
  // and the two borders (mOSD test58: the boxes in the lower right corner, cut off by both
  // borders). The corner's ray, where it meets the plane, joins the hull of the region
  // objects must stand over. Image directions are the cloud frame's x / z, y / z (a
  // camera frame, z forward); the borders are the extreme directions of the workspace
  // points (strided, as the plane sample): the image's, or the workspace crop's, beyond
  // which the table is not looked at either. "Reaching" one is coming within
  // kBorderFraction of the extent of what is seen (~12 px of a 640 px image).
  std::vector<Eigen::Vector2d> region = hull;
  if (opt.table_under_corners && sensor_above && !table_cloud.empty()) {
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
    for (std::uint32_t i : table_cloud)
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
  const ConvexRegion table_region(region.size() > hull.size() ? convexHull(region) : hull);
  auto overTable = [&](const Eigen::Vector3f& w) {
    if (table_region.contains(Eigen::Vector2d(w.x(), w.y()), opt.table_margin)) return true;
    if (!sensor_above || w.z() >= sensor_w.z()) return false;
    const double t = sensor_w.z() / (sensor_w.z() - w.z());
    const Eigen::Vector2d hit = sensor_w.head<2>() + t * (w.cast<double>().head<2>() - sensor_w.head<2>());
    return table_region.contains(hit, opt.table_margin);
  };
  const double inv_voxel = 1.0 / opt.voxel_size;
  std::unordered_map<std::uint64_t, int> voxel_of;
  voxel_of.reserve(above.size() / 2 + 16);
  struct Voxel {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    std::uint64_t key = 0;
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  };
  const bool use_color = opt.color_threshold > 0 && cloud.rgb.size() == cloud.size();
  std::vector<Voxel> voxels;
  std::vector<int>& point_voxel = scratch.point_voxel;
  std::vector<std::uint32_t>& kept = scratch.kept;
  std::vector<std::uint32_t>& kept_pts = scratch.kept_pts;
  point_voxel.clear();
  kept.clear();
  kept_pts.clear();
  point_voxel.reserve(above.size());
  // Points come in the cloud's order: in an organized cloud the next pixel is often in the
  // voxel of the one before (pixels ~1.7 mm apart at 1 m, voxels 4 mm), so the last
  // voxel is checked before the hash map.
  std::uint64_t last_key = 0;
  int last_voxel = -1;
  for (std::uint32_t k : above) {
    const Eigen::Vector3f& w = pts[k];
    if (!overTable(w)) continue;
    const std::uint64_t key = cellKey(static_cast<int>(std::floor(w.x() * inv_voxel)),
                                      static_cast<int>(std::floor(w.y() * inv_voxel)),
                                      static_cast<int>(std::floor(w.z() * inv_voxel)));
    if (last_voxel < 0 || key != last_key) {
      auto [it, inserted] = voxel_of.try_emplace(key, static_cast<int>(voxels.size()));
      if (inserted) voxels.push_back(Voxel{Eigen::Vector3d::Zero(), 0, key, Eigen::Vector3d::Zero()});
      last_key = key, last_voxel = it->second;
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
  r.object_points = kept.size();
  // Deterministic voxel order (by key), whatever the hash map did.
  std::vector<std::pair<std::uint64_t, int>> by_key(voxels.size());
  for (std::size_t k = 0; k < voxels.size(); ++k) by_key[k] = {voxels[k].key, static_cast<int>(k)};
  std::sort(by_key.begin(), by_key.end());  // keys are unique: the same order as by key alone
  std::vector<int> order(voxels.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = by_key[k].second;
  std::vector<int> rank(voxels.size());
  for (std::size_t k = 0; k < order.size(); ++k) rank[order[k]] = static_cast<int>(k);
  std::vector<Eigen::Vector3d> centroid(voxels.size());
  std::vector<Eigen::Vector3d> color(use_color ? voxels.size() : 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    centroid[k] = voxels[order[k]].sum / voxels[order[k]].count;
    if (use_color) color[k] = voxels[order[k]].rgb / voxels[order[k]].count;
  }
  r.timings.voxel_ms = msSince(t0);

  // 4. Euclidean clustering of the voxel centroids (grid of cluster_tolerance cells,
  // 27-neighbourhood, breadth first).
  t0 = Clock::now();
  const double tol = opt.cluster_tolerance, tol2 = tol * tol;
  auto cellOf = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / tol)), static_cast<int>(std::floor(p.y() / tol)),
                           static_cast<int>(std::floor(p.z() / tol)));
  };
  // Grid: voxel indices sorted by cell (then by index), each occupied cell's range in that
  // order and the bounding box of its voxels' centroids; the centroids are copied in that
  // order coordinate by coordinate, so the distance tests read memory in order.
  const std::size_t nvox = centroid.size();
  std::vector<std::pair<std::uint64_t, int>> by_cell(nvox);
  for (std::size_t k = 0; k < nvox; ++k) {
    const Eigen::Vector3i c = cellOf(centroid[k]);
    by_cell[k] = {cellKey(c.x(), c.y(), c.z()), static_cast<int>(k)};
  }
  std::sort(by_cell.begin(), by_cell.end());
  std::vector<double> gx(nvox), gy(nvox), gz(nvox);
  std::vector<int> gid(nvox);
  for (std::size_t e = 0; e < nvox; ++e) {
    const Eigen::Vector3d& p = centroid[by_cell[e].second];
    gx[e] = p.x(), gy[e] = p.y(), gz[e] = p.z(), gid[e] = by_cell[e].second;
  }
  struct Cell {
    int begin = 0, end = 0;
    Eigen::Vector3d lo, hi;
  };
  std::vector<Cell> cells;
  std::unordered_map<std::uint64_t, int> cell_index;
  cell_index.reserve(nvox / 4 + 16);
  for (std::size_t a = 0; a < nvox;) {
    std::size_t b = a;
    Cell c;
    c.lo = c.hi = centroid[by_cell[a].second];
    while (b < nvox && by_cell[b].first == by_cell[a].first) {
      c.lo = c.lo.cwiseMin(centroid[by_cell[b].second]), c.hi = c.hi.cwiseMax(centroid[by_cell[b].second]);
      ++b;
    }
    c.begin = static_cast<int>(a), c.end = static_cast<int>(b);
    cell_index.emplace(by_cell[a].first, static_cast<int>(cells.size()));
    cells.push_back(c);
    a = b;
  }
  // Neighbour lists in one flat array (CSR): neighbours of k are nbr[start[k] .. start[k+1]).
  // The voxels are visited cell by cell (the 27 cells around it looked up once per cell).
  // A voxel's list is in the order of the 27 cells (dx, dy, dz ascending) and, within a
  // cell, of the voxel index. A cell whose centroids' bounding box is farther than the
  // tolerance from the voxel is skipped whole (the box distance is a lower bound of
  // every distance to its voxels, so nothing within the tolerance is lost); the test of
  // the others is branch-free (about a third of the candidates are neighbours, a branch
  // on it is mispredicted often).
  std::vector<int>& nbr = scratch.nbr;
  std::vector<int> start(nvox + 1, 0);
  {
    std::vector<int>& by_voxel = scratch.by_voxel;
    if (by_voxel.size() < nvox * 48 + 64) by_voxel.resize(nvox * 48 + 64);
    std::size_t used = 0;
    std::vector<int> first(nvox, 0), count(nvox, 0);
    std::array<int, 27> around{};
    for (std::size_t ci = 0; ci < cells.size(); ++ci) {
      const Cell& A = cells[ci];
      const Eigen::Vector3i c = cellOf(centroid[by_cell[A.begin].second]);
      int m = 0;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = cell_index.find(cellKey(c.x() + dx, c.y() + dy, c.z() + dz));
            if (it != cell_index.end()) around[m++] = it->second;
          }
      for (int e = A.begin; e < A.end; ++e) {
        const double px = gx[e], py = gy[e], pz = gz[e];
        const int k = gid[e];
        first[k] = static_cast<int>(used);
        for (int j = 0; j < m; ++j) {
          const Cell& B = cells[around[j]];
          const double bx = std::max({0.0, B.lo.x() - px, px - B.hi.x()});
          const double by = std::max({0.0, B.lo.y() - py, py - B.hi.y()});
          const double bz = std::max({0.0, B.lo.z() - pz, pz - B.hi.z()});
          if (bx * bx + by * by + bz * bz > tol2) continue;
          if (by_voxel.size() < used + static_cast<std::size_t>(B.end - B.begin))
            by_voxel.resize(2 * by_voxel.size() + static_cast<std::size_t>(B.end - B.begin));
          int* out = by_voxel.data();
          for (int f = B.begin; f < B.end; ++f) {
            const double ex = gx[f] - px, ey = gy[f] - py, ez = gz[f] - pz;
            out[used] = gid[f];
            used += static_cast<std::size_t>((ex * ex + ey * ey + ez * ez <= tol2) & (f != e));
          }
        }
        count[k] = static_cast<int>(used) - first[k];
      }
    }
    nbr.resize(used);
    for (std::size_t k = 0; k < nvox; ++k) {
      start[k + 1] = start[k] + count[k];
      std::copy_n(by_voxel.begin() + first[k], count[k], nbr.begin() + start[k]);
    }
  }
  r.timings.neighbours_ms = msSince(t0);
  const auto t_normals = Clock::now();
  // Voxel normals (PCA of the neighbours within the tolerance), oriented to the sensor,
  // for the convexity test below.
  std::vector<Eigen::Vector3d> normal(opt.split_concave ? centroid.size() : 0, Eigen::Vector3d::UnitZ());
  // Surface variation lambda0 / (l0 + l1 + l2) (Pauly et al. 2002); 1 = unknown (too few neighbours).
  std::vector<double> curvature(opt.split_concave ? centroid.size() : 0, 1.0);
  for (std::size_t k = 0; k < centroid.size() && opt.split_concave; ++k) {
    const Eigen::Vector3d& p = centroid[k];
    const int n = start[k + 1] - start[k] + 1;
    if (n < 4) continue;
    // Sums of the coordinates and of their products (the 6 distinct ones of q q^T).
    Eigen::Vector3d sum = p;
    double xx = p.x() * p.x(), xy = p.x() * p.y(), xz = p.x() * p.z(), yy = p.y() * p.y(), yz = p.y() * p.z(),
           zz = p.z() * p.z();
    for (int e = start[k]; e < start[k + 1]; ++e) {
      const Eigen::Vector3d& q = centroid[nbr[e]];
      sum += q;
      xx += q.x() * q.x(), xy += q.x() * q.y(), xz += q.x() * q.z();
      yy += q.y() * q.y(), yz += q.y() * q.z(), zz += q.z() * q.z();
    }
    Eigen::Matrix3d sq;
    sq << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    const Eigen::Vector3d mean = sum / n;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;  // closed form, as in patchOf
    es.computeDirect(sq / n - mean * mean.transpose());
    Eigen::Vector3d nk = es.eigenvectors().col(0);
    if (nk.dot(sensor_w - p) < 0) nk = -nk;
    normal[k] = nk;
    const double total = es.eigenvalues().sum();
    curvature[k] = total > 0 ? std::max(0.0, es.eigenvalues()(0)) / total : 1.0;
  }
  r.timings.normals_ms = msSince(t_normals);
  const auto t_split = Clock::now();
  // Two neighbouring voxels belong together unless (split_concave) they meet at a sharp
  // concave edge: the locally convex connectivity of LCCP (Stein et al., CVPR 2014):
  // convex when (n_i - n_j) . (x_i - x_j) > 0, and concave joins are kept when the
  // normals differ by less than concave_angle_deg (smoothly curved surfaces).
  const double cos_concave = std::cos(opt.concave_angle_deg * M_PI / 180.0);
  auto joined = [&](int i, int j) {
    if (use_color && (color[i] - color[j]).norm() > opt.color_threshold) return false;
    if (!opt.split_concave) return true;
    const Eigen::Vector3d d = centroid[i] - centroid[j];
    if ((normal[i] - normal[j]).dot(d) > -1e-4 * d.norm()) return true;  // convex (or flat)
    return normal[i].dot(normal[j]) >= cos_concave;
  };
  std::vector<int> cluster_of(centroid.size(), -1);
  std::vector<std::vector<int>> clusters;
  if (opt.split_concave && opt.split_method == SegmentationOptions::SplitMethod::kConvexFaces) {
    const VoxelGraph graph{centroid, normal, curvature, nbr, start, use_color ? &color : nullptr, sensor_w};
    const std::vector<int> label = convexFaceSegments(graph, opt);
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
      for (int e = start[p]; e < start[p + 1]; ++e)
        if (const int q = nbr[e]; cluster_of[q] < 0 && joined(p, q)) {
          cluster_of[q] = cid;
          members.push_back(q);
        }
    }
  }
  if (opt.split_concave) {
    // Fragments too small to be objects (split off by noisy normals) rejoin the
    // neighbouring segment they touch most; isolated ones stay noise.
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      if (clusters[c].empty() || static_cast<int>(clusters[c].size()) >= opt.min_cluster_voxels) continue;
      std::unordered_map<int, int> touch;
      for (int p : clusters[c])
        for (int e = start[p]; e < start[p + 1]; ++e)
          if (cluster_of[nbr[e]] != static_cast<int>(c)) ++touch[cluster_of[nbr[e]]];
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
  r.timings.split_ms = msSince(t_split);
  r.timings.cluster_ms = msSince(t0);

  // 5. One landmark per large-enough cluster.
  t0 = Clock::now();
  struct Candidate {
    ObjectCluster object;
    int cluster = -1;
    Eigen::Vector2d center;
  };
  std::vector<Candidate> candidates;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    const auto& m = clusters[c];
    if (static_cast<int>(m.size()) < opt.min_cluster_voxels || static_cast<int>(m.size()) > opt.max_cluster_voxels)
      continue;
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
    cand.cluster = static_cast<int>(c);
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
    candidates.push_back(std::move(cand));
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.center.y() != b.center.y()) return a.center.y() > b.center.y();
    return a.center.x() < b.center.x();
  });
  std::vector<int> object_of_cluster(clusters.size(), -1);
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    candidates[k].object.landmark.name = "object" + std::to_string(k + 1);
    object_of_cluster[candidates[k].cluster] = static_cast<int>(k);
  }
  // Fine models (SegmentationOptions::fine_model_grid): which objects get one (the first
  // kMaxFineObjects only: a key holds 10 bits of object index), and their points' cells,
  // collected in the labelling pass below.
  std::vector<char> fine(candidates.size(), 0);
  bool any_fine = false;
  if (opt.fine_model_grid > 0)
    for (std::size_t k = 0; k < candidates.size() && k < kMaxFineObjects; ++k)
      if (candidates[k].object.landmark.dimensions.x() <= opt.fine_model_max_length) fine[k] = 1, any_fine = true;
  auto& fine_cells = scratch.fine_cells;
  fine_cells.clear();
  const double inv_fine = any_fine ? 1.0 / opt.fine_model_grid : 0.0;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const int obj = object_of_cluster[cluster_of[rank[point_voxel[k]]]];
    if (obj >= 0) {
      r.point_class[kept[k]] = obj;
      ++candidates[obj].object.source_points;
      if (fine[obj]) {
        const Eigen::Vector3f& w = pts[kept_pts[k]];
        fine_cells.emplace_back(fineKey(obj, static_cast<int>(std::floor(w.x() * inv_fine)),
                                        static_cast<int>(std::floor(w.y() * inv_fine)),
                                        static_cast<int>(std::floor(w.z() * inv_fine))),
                                kept_pts[k]);
      }
    }
  }
  // The fine models replace the voxel centroids as the objects' points: each cell's mean,
  // cells in key order; sorting by point index too makes each mean's sum order, and so its
  // rounding, the same whatever the sort did.
  if (!fine_cells.empty()) {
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
  // Near-table recovery (SegmentationOptions::recover_near_table): a low point goes to the
  // object whose lowest voxel's foot is nearest its own, within near_table_radius. Objects
  // that do not reach down to the cut (stacked on another) have no lowest voxels here.
  const auto t_near = Clock::now();
  if (opt.recover_near_table && opt.near_table_radius > 0 && !low.empty() && !candidates.empty()) {
    const double rad = opt.near_table_radius, rad2 = rad * rad;
    const double foot_top = opt.min_object_height + opt.cluster_tolerance;
    auto cell2 = [&](double x, double y) {
      return cellKey(static_cast<int>(std::floor(x / rad)), static_cast<int>(std::floor(y / rad)), 0);
    };
    std::vector<std::pair<std::uint64_t, int>> feet;  // (cell, voxel), voxel of an object
    for (const auto& cand : candidates)
      for (int k : clusters[cand.cluster])
        if (centroid[k].z() <= foot_top) feet.emplace_back(cell2(centroid[k].x(), centroid[k].y()), k);
    std::sort(feet.begin(), feet.end());
    auto first = [&](std::uint64_t key) {
      return std::lower_bound(feet.begin(), feet.end(), std::make_pair(key, INT_MIN));
    };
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
      const Eigen::Vector3f& w = pts[k];
      if (w.x() < box_lo.x() || w.y() < box_lo.y() || w.x() > box_hi.x() || w.y() > box_hi.y()) continue;
      const int cx = static_cast<int>(std::floor(w.x() / rad)), cy = static_cast<int>(std::floor(w.y() / rad));
      double best = rad2;
      int best_obj = -1;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy) {
          const std::uint64_t key = cellKey(cx + dx, cy + dy, 0);
          for (auto it = first(key); it != feet.end() && it->first == key; ++it) {
            const Eigen::Vector3d& c = centroid[it->second];
            const double d2 = (c.x() - w.x()) * (c.x() - w.x()) + (c.y() - w.y()) * (c.y() - w.y());
            if (d2 <= best) best = d2, best_obj = object_of_cluster[cluster_of[it->second]];
          }
        }
      if (best_obj < 0) continue;
      r.point_class[idx[k]] = best_obj;
      ++candidates[best_obj].object.source_points;
      ++r.near_table_points;
    }
  }
  r.timings.near_table_ms = msSince(t_near);
  for (auto& c : candidates) r.objects.push_back(std::move(c.object));
  r.timings.boxes_ms = msSince(t0);
  r.timings.total_ms = msSince(t_start);
  return r;
}

}  // namespace pbd::perception
