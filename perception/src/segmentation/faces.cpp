// Segmentation stage faces (stages.h, SplitMethod::kConvexFaces): smooth faces grown over
// flat voxels, the other voxels given to the nearest face, the boundary votes between
// faces; then the merge rules (merge_rules.cpp) make segments of them.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#ifdef __SSE2__
#include <xmmintrin.h>
#endif

#include "stages.h"

namespace pbd::perception::segmentation {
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
    cell_id_.clear(n / 8 + 16);
    std::vector<int> cell_of(n), offset;
    for (std::size_t k = 0; k < n; ++k) {
      bool inserted = false;
      cell_of[k] = cell_id_.findOrInsert(key(cellOf(pts[k])), static_cast<int>(offset.size()), &inserted);
      if (inserted) offset.push_back(0);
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
    runs_of_.resize(offset.size());
    for (std::size_t c = 0; c < offset.size(); ++c) runs_of_[c] = {cell_runs[c], cell_runs[c + 1]};
    around_.resize(offset.size());
  }
  // Calls f(index) for every point of `group` within `radius` of p, in (cell, index) order.
  // A run whose bounding box is farther than the radius is skipped (its box distance is a
  // lower bound of its points' distances); the test of the others is branch-free (under
  // half of the candidates are hits: a branch on it is mispredicted often).
  template <class F>
  void forEachNear(const Eigen::Vector3d& p, double radius, int group, F&& f) const {
    const double r2 = radius * radius;
    hits_.clear();
    for (const auto& [first, last] : cellsAround(cellOf(p))) {
      const auto run = std::lower_bound(runs_.begin() + first, runs_.begin() + last, group,
                                        [](const Run& r, int g) { return r.group < g; });
      if (run == runs_.begin() + last || run->group != group) continue;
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
  // The runs of the occupied cells among the 27 around cell c, in (dx, dy, dz) order:
  // looked up once per occupied cell c (the patches of a boundary are queried from the
  // same few cells again and again), at every query from a cell holding no point.
  const std::vector<std::pair<int, int>>& cellsAround(const Eigen::Vector3i& c) const {
    const int own = cell_id_.find(key(c));
    std::vector<std::pair<int, int>>* out = &scratch_around_;
    if (own != CellIndex::kAbsent) {
      Around& a = around_[own];
      if (a.done) return a.runs;
      a.done = true;
      out = &a.runs;
    }
    out->clear();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int b = cell_id_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (b != CellIndex::kAbsent) out->push_back(runs_of_[b]);
        }
    return *out;
  }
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
  CellIndex cell_id_;                          // a cell's number by its key
  std::vector<std::pair<int, int>> runs_of_;  // a cell's runs, by its number
  struct Around {
    bool done = false;
    std::vector<std::pair<int, int>> runs;
  };
  mutable std::vector<Around> around_;  // per cell number
  mutable std::vector<std::pair<int, int>> scratch_around_;
  mutable std::vector<int> hits_;
};


// Flat voxels: curvature at most flat_curvature or, in a noisier frame, at most
// kNoisyFlatFactor x the frame's median (most of what is seen are faces, so the median is
// the noise's level: ~0.01 on the recorded Kinect scenes, ~0.06 on simulated Kinect
// frames, whose noise is not smoothed as a real Kinect's is).
std::vector<char> flatVoxels(const VoxelGraph& g, const SegmentationOptions& opt) {
  const int n = static_cast<int>(g.centroid.size());
  double flat_limit = opt.flat_curvature;
  if (n > 0) {
    std::vector<double> c = g.curvature;
    std::nth_element(c.begin(), c.begin() + n / 2, c.end());
    flat_limit = std::max(flat_limit, kNoisyFlatFactor * c[n / 2]);
  }
  std::vector<char> flat(n);
  for (int k = 0; k < n; ++k) flat[k] = g.curvature[k] <= flat_limit;
  return flat;
}

// The outward direction at voxel k's point p. The convexity test needs outward normals.
// A sensor sees the table top from above, so normals toward it are outward. When the
// cloud's origin is below the table it is not the sensor (a cloud given in base_link):
// then "outward" is away from the vertical axis of the connected component, through its
// foot on the table (right for the tops and sides of convex objects, which is what is
// seen from above).
class Outward {
 public:
  explicit Outward(const VoxelGraph& g) : sensor_(g.sensor), from_sensor_(g.sensor.z() > 0) {
    if (from_sensor_) return;
    const int n = static_cast<int>(g.centroid.size());
    component_.assign(n, -1);
    std::vector<int> members;
    for (int s = 0; s < n; ++s) {
      if (component_[s] >= 0) continue;
      const int c = static_cast<int>(foot_of_.size());
      members.assign(1, s);
      component_[s] = c;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t h = 0; h < members.size(); ++h) {
        sum += g.centroid[members[h]];
        for (int e = g.start[members[h]]; e < g.start[members[h] + 1]; ++e)
          if (const int q = g.nbr[e]; component_[q] < 0) component_[q] = c, members.push_back(q);
      }
      foot_of_.emplace_back(sum.x() / members.size(), sum.y() / members.size(), 0.0);
    }
  }
  bool fromSensor() const { return from_sensor_; }
  Eigen::Vector3d operator()(int k, const Eigen::Vector3d& p) const {
    return from_sensor_ ? Eigen::Vector3d(sensor_ - p) : Eigen::Vector3d(p - foot_of_[component_[k]]);
  }

 private:
  Eigen::Vector3d sensor_;
  bool from_sensor_;
  std::vector<int> component_;
  std::vector<Eigen::Vector3d> foot_of_;
};

// row[x] = min(row[x], z) for x in [begin, end): a voxel's square in the depth buffer,
// four at a time with SSE (a minimum is exact: the same values as one at a time; no NaN
// is written to the buffer, which starts at +infinity).
void minInto(float* row, int begin, int end, float z) {
  int x = begin;
#ifdef __SSE2__
  const __m128 vz = _mm_set1_ps(z);
  for (; x + 3 < end; x += 4) _mm_storeu_ps(row + x, _mm_min_ps(_mm_loadu_ps(row + x), vz));
#endif
  for (; x < end; ++x) row[x] = std::min(row[x], z);
}

// With a sensor, surfaces it cannot have seen (hidden behind nearer voxels along the
// same ray: the far faces of a box in a cloud sampled all round) have no outward normal
// toward it; they are not flat here, so they take the nearest face instead of voting. A
// small depth buffer over the voxels' directions from the sensor: each voxel covers its
// own angular extent; hidden = more than 5 voxels behind the nearest one.
void unflagHidden(const VoxelGraph& g, const SegmentationOptions& opt, std::vector<char>* flat) {
  const int n = static_cast<int>(g.centroid.size());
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
  if (!(in_front && cols * rows < 4e6)) return;
  const int w = static_cast<int>(cols), h = static_cast<int>(rows);
  std::vector<float> depth(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
  auto cell = [&](int k) {
    return Eigen::Vector2i(std::min(w - 1, static_cast<int>((uvz[k].x() - lo.x()) / bin)),
                           std::min(h - 1, static_cast<int>((uvz[k].y() - lo.y()) / bin)));
  };
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2i q = cell(k);
    const int r = static_cast<int>(std::ceil(0.6 * opt.voxel_size / uvz[k].z() / bin));
    const float zk = static_cast<float>(uvz[k].z());
    const int x0 = std::max(0, q.x() - r), x1 = std::min(w - 1, q.x() + r);
    for (int y = std::max(0, q.y() - r); y <= std::min(h - 1, q.y() + r); ++y)
      minInto(depth.data() + static_cast<std::size_t>(y) * w, x0, x1 + 1, zk);
  }
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2i q = cell(k);
    if (depth[static_cast<std::size_t>(q.y()) * w + q.x()] < uvz[k].z() - 5 * opt.voxel_size) (*flat)[k] = 0;
  }
}

// Smooth faces: region growing over flat voxels, flattest seeds first (PCL's
// RegionGrowing order), a neighbour joining when its normal is within smooth_angle_deg.
// Returns the number of faces; face[k] = -1 for the voxels no face took.
// A neighbour's joining depends on the pair alone (the normals' angle, the colours), and
// neighbourhood is mutual, so each face is a whole connected component of the flat voxels
// under that relation, whichever seed grows it first: the seed order only numbers the
// faces. So the components are grown from seeds in index order, and then numbered by
// their flattest voxel (curvature, ties by index: the order a stable sort of all the
// voxels gives the seeds), as growing from the flattest seed first numbers them. Sorting
// the faces instead of every flat voxel by curvature.
int growSmoothFaces(const VoxelGraph& g, const std::vector<Eigen::Vector3d>& normal, const std::vector<char>& flat,
                    const SegmentationOptions& opt, std::vector<int>* face_out) {
  const int n = static_cast<int>(g.centroid.size());
  const double cos_smooth = std::cos(opt.smooth_angle_deg * M_PI / 180.0);
  std::vector<int>& face = *face_out;
  face.assign(n, -1);
  std::vector<std::pair<double, int>> flattest;  // per component: its first voxel by (curvature, index)
  std::vector<int> queue;
  queue.reserve(n);
  for (int s = 0; s < n; ++s) {
    if (!flat[s] || face[s] >= 0) continue;
    const int f = static_cast<int>(flattest.size());
    face[s] = f;
    std::pair<double, int> first{g.curvature[s], s};
    queue.assign(1, s);
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const int p = queue[head];
      for (int e = g.start[p]; e < g.start[p + 1]; ++e) {
        const int q = g.nbr[e];
        if (face[q] >= 0 || !flat[q] || normal[p].dot(normal[q]) < cos_smooth) continue;
        if (g.color && ((*g.color)[p] - (*g.color)[q]).norm() > opt.color_threshold) continue;
        face[q] = f;
        queue.push_back(q);
        first = std::min(first, std::pair<double, int>(g.curvature[q], q));
      }
    }
    flattest.push_back(first);
  }
  const int faces = static_cast<int>(flattest.size());
  std::vector<int> by_seed(faces);
  std::iota(by_seed.begin(), by_seed.end(), 0);
  std::sort(by_seed.begin(), by_seed.end(), [&](int a, int b) { return flattest[a] < flattest[b]; });
  std::vector<int> number(faces);
  for (int r = 0; r < faces; ++r) number[by_seed[r]] = r;
  for (int k = 0; k < n; ++k)
    if (face[k] >= 0) face[k] = number[face[k]];
  return faces;
}

// Faces of a few flat voxels (isolated flat spots on edges or in noise) are not faces:
// their voxels are left to the real faces around them (face -1, not flat). Returns the
// number of faces kept (renumbered in order).
int dropSmallFaces(int faces, std::vector<int>* face, std::vector<char>* flat) {
  const int n = static_cast<int>(face->size());
  std::vector<int> flat_count(faces, 0);
  for (int k = 0; k < n; ++k)
    if ((*face)[k] >= 0) ++flat_count[(*face)[k]];
  std::vector<int> renumber(faces, -1);
  int kept = 0;
  for (int f = 0; f < faces; ++f)
    if (flat_count[f] >= kMinFaceVoxels) renumber[f] = kept++;
  for (int k = 0; k < n; ++k)
    if ((*face)[k] >= 0) {
      (*face)[k] = renumber[(*face)[k]];
      if ((*face)[k] < 0) (*flat)[k] = 0;
    }
  return kept;
}

// Voxels that are not flat (edges, corners, noise) take the nearest face in hops (a
// breadth-first search from every face at once); components with no flat voxel at all
// (thin parts) become faces of their own. Returns the number of faces. boundary[k]: voxel
// k has a neighbour of another face. The search reads every voxel's neighbours once, each
// of them with its face final or given now, so every pair of neighbours in two faces is
// seen from the one read second: the votes then read only these voxels' neighbours.
int assignNearestFace(const VoxelGraph& g, int faces, std::vector<int>* face_io, std::vector<char>* boundary) {
  const int n = static_cast<int>(g.centroid.size());
  std::vector<int>& face = *face_io;
  boundary->assign(n, 0);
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
      } else if (face[q] != face[p]) {
        (*boundary)[p] = (*boundary)[q] = 1;
      }
  }
  return faces;
}

// Boundary votes. Each voxel next to another face votes once per such face, with its
// nearest voxel there: the LCCP convexity of the two sides' patches, each patch the
// voxels of its own face within convex_patch_radius (centroid + PCA normal).
Joins boundaryVotes(const VoxelGraph& g, const std::vector<int>& face, const std::vector<char>& boundary,
                    const Outward& outward, const SegmentationOptions& opt) {
  const int n = static_cast<int>(g.centroid.size());
  const double R = opt.convex_patch_radius;
  const PointGrid grid(g.centroid, face, R);
  struct Patch {
    Eigen::Vector3d c = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::UnitZ();
    bool ok = false;
  };
  // Patches only for the voxels next to another face (a fraction of all), made the first
  // time one is asked for: patch_of[k] indexes `patches`, -1 until then.
  std::vector<int> patch_of(n, -1);
  std::vector<Patch> patches;
  auto patchOf = [&](int k) -> int {
    if (patch_of[k] >= 0) return patch_of[k];
    patch_of[k] = static_cast<int>(patches.size());
    Patch& P = patches.emplace_back();
    MomentSums sums;
    int m = 0;
    grid.forEachNear(g.centroid[k], R, face[k], [&](int i) {
      sums.add(g.centroid[i]);
      ++m;
    });
    if (m < 5) return patch_of[k];
    const Eigen::Matrix3d sq = sums.products();
    const Eigen::Vector3d sum = sums.sum();
    P.c = sum / m;
    P.n = smallestEigen(sq / m - P.c * P.c.transpose()).vector;
    if (P.n.dot(outward(k, P.c)) < 0) P.n = -P.n;
    P.ok = true;
    return patch_of[k];
  };
  const double cos_concave = std::cos(opt.concave_angle_deg * M_PI / 180.0);
  Joins votes;
  // The joins looked up last, by a hash of their pair of faces: neighbouring voxels (close
  // in index order) mostly lie along the same join, so most votes need no map lookup. Map
  // nodes do not move, so the pointers stay good.
  struct Recent {
    std::pair<int, int> ab{-1, -1};
    Join* join = nullptr;
  };
  std::array<Recent, 64> recent{};
  auto joinOf = [&](int a, int b) -> Join& {
    Recent& r = recent[static_cast<std::size_t>(a * 31 + b) & 63];
    if (r.ab != std::pair<int, int>(a, b)) r.ab = {a, b}, r.join = &votes[{a, b}];
    return *r.join;
  };
  std::vector<std::pair<int, int>> nearest;  // (face, voxel) of the current voxel's other faces
  for (int i = 0; i < n; ++i) {
    if (!boundary[i]) continue;  // no neighbour in another face: no vote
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
      Join& v = joinOf(std::min(face[i], fj), std::max(face[i], fj));
      v.high = std::max({v.high, g.centroid[i].z(), g.centroid[j].z()});
      const int pa = patchOf(i), pb = patchOf(j);  // both made before either is read
      const Patch& a = patches[pa];
      const Patch& b = patches[pb];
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
  return votes;
}

}  // namespace

std::vector<int> convexFaceSegments(const VoxelGraph& g, const SegmentationOptions& opt) {
  const int n = static_cast<int>(g.centroid.size());
  std::vector<char> flat = flatVoxels(g, opt);
  const Outward outward(g);
  // The voxel normals point toward the sensor, so with one they are outward already; a
  // flipped copy only for a cloud whose origin is not the sensor.
  std::vector<Eigen::Vector3d> flipped;
  if (!outward.fromSensor()) {
    flipped = g.normal;
    for (int k = 0; k < n; ++k)
      if (flipped[k].dot(outward(k, g.centroid[k])) < 0) flipped[k] = -flipped[k];
  }
  const std::vector<Eigen::Vector3d>& normal = outward.fromSensor() ? g.normal : flipped;
  if (outward.fromSensor() && n > 0) unflagHidden(g, opt, &flat);

  std::vector<int> face;
  int faces = growSmoothFaces(g, normal, flat, opt, &face);
  faces = dropSmallFaces(faces, &face, &flat);
  std::vector<char> boundary;
  faces = assignNearestFace(g, faces, &face, &boundary);
  const Joins joins = boundaryVotes(g, face, boundary, outward, opt);

  UnionFind uf(faces);
  mergeConvexJoins(joins, opt, &uf);
  mergeRims(g, face, faces, joins, &uf);
  mergeEnclosed(g, face, faces, joins, opt, &uf);
  if (opt.join_occluded_insides && outward.fromSensor() && n > 0) joinOccludedInsides(g, normal, face, faces, opt, &uf);
  if (opt.join_occluded_pieces && outward.fromSensor() && n > 0) joinOccludedPieces(g, face, faces, opt, &uf);

  std::vector<int> label(n);
  for (int k = 0; k < n; ++k) label[k] = uf.find(face[k]);
  return label;
}

}  // namespace pbd::perception::segmentation
