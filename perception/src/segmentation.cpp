// Tabletop segmentation (see segmentation.h for the pipeline and its conventions): the
// options, the 2-D geometry the stages share, and segmentTabletop, which runs the stages
// of segmentation/stages.h in order and times them.
#include "pbd/perception/segmentation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "segmentation/stages.h"

namespace pbd::perception {
namespace {

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

namespace segmentation {

SmallestEigen smallestEigen(const Eigen::Matrix3d& A) {
  SmallestEigen out;
  out.sum = A.trace();
  // Scaled to entries of at most 1 and shifted by the mean eigenvalue, so the cubic's
  // coefficients are well conditioned whatever the units and the patch's offset.
  const double scale = A.cwiseAbs().maxCoeff();
  if (!(scale > 0)) return out;
  const double q = A.trace() / (3 * scale);
  Eigen::Matrix3d C = A / scale;
  C.diagonal().array() -= q;
  const double p2 = C.squaredNorm() / 6;
  if (!(p2 > 0)) {  // a multiple of the identity: every direction is an eigenvector
    out.value = q * scale;
    return out;
  }
  const double pp = std::sqrt(p2);
  const double r = std::clamp((C / pp).determinant() / 2, -1.0, 1.0);
  const double phi = std::acos(r) / 3;
  // The smallest of the three roots q + 2 p cos(phi + 2 pi k / 3), k = 0, 1, 2.
  const double lambda = q + 2 * pp * std::cos(phi + 2 * M_PI / 3);
  out.value = lambda * scale;
  Eigen::Matrix3d M = A / scale;
  M.diagonal().array() -= lambda;
  const Eigen::Vector3d c01 = M.row(0).cross(M.row(1)), c02 = M.row(0).cross(M.row(2)),
                        c12 = M.row(1).cross(M.row(2));
  const double n01 = c01.squaredNorm(), n02 = c02.squaredNorm(), n12 = c12.squaredNorm();
  const double best = std::max({n01, n02, n12});
  if (best > 1e-24) {
    out.vector = (best == n01 ? c01 : best == n02 ? c02 : c12) / std::sqrt(best);
    return out;
  }
  // Rank 1 (the two smallest equal): any direction across the longest row.
  int row = 0;
  M.rowwise().squaredNorm().maxCoeff(&row);
  const Eigen::Vector3d u = M.row(row).transpose();
  if (u.squaredNorm() > 0) out.vector = u.unitOrthogonal();
  return out;
}

namespace {

// The scratches no call holds now (ScratchLease).
struct KeptScratches {
  std::mutex mutex;
  std::vector<std::unique_ptr<Scratch>> free;
};
KeptScratches& keptScratches() {
  static KeptScratches* kept = new KeptScratches();  // never destroyed: leases may end during exit
  return *kept;
}

}  // namespace

ScratchLease::ScratchLease() {
  KeptScratches& kept = keptScratches();
  {
    std::lock_guard<std::mutex> lock(kept.mutex);
    if (!kept.free.empty()) {
      scratch_ = std::move(kept.free.back());
      kept.free.pop_back();
    }
  }
  if (!scratch_) scratch_ = std::make_unique<Scratch>();
}

ScratchLease::~ScratchLease() {
  KeptScratches& kept = keptScratches();
  std::lock_guard<std::mutex> lock(kept.mutex);
  kept.free.push_back(std::move(scratch_));
}

}  // namespace segmentation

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

namespace {

// Akl-Toussaint (1978) heuristic: the points strictly inside the octagon of the extreme
// points in 8 directions (x, y, x + y, x - y, each way) cannot be vertices of the hull,
// so they are dropped before the sort. A table's inliers (8000) and an object's
// footprint (thousands of voxels) keep a few hundred: the sort was the hull's cost.
void dropInsideExtremeOctagon(std::vector<Eigen::Vector2d>* pts) {
  std::vector<Eigen::Vector2d>& p = *pts;
  if (p.size() < 16) return;
  // Extreme points in the directions -90, -45, 0, 45, 90, 135, 180, 225 deg: in that
  // order they go counter-clockwise round the hull.
  std::array<std::size_t, 8> e{};
  std::array<double, 8> best;
  auto scores = [](const Eigen::Vector2d& q) {
    return std::array<double, 8>{-q.y(), q.x() - q.y(), q.x(), q.x() + q.y(),
                                 q.y(), q.y() - q.x(), -q.x(), -q.x() - q.y()};
  };
  best = scores(p[0]);
  for (std::size_t k = 1; k < p.size(); ++k) {
    const std::array<double, 8> sc = scores(p[k]);
    for (int d = 0; d < 8; ++d)
      if (sc[d] > best[d]) best[d] = sc[d], e[d] = k;
  }
  std::vector<Eigen::Vector3d> edges;  // (a, b, c): inside when a x + b y + c > 0
  for (int d = 0; d < 8; ++d) {
    const Eigen::Vector2d& u = p[e[d]];
    const Eigen::Vector2d& v = p[e[(d + 1) % 8]];
    if (u == v) continue;
    edges.emplace_back(-(v.y() - u.y()), v.x() - u.x(), (v.y() - u.y()) * u.x() - (v.x() - u.x()) * u.y());
  }
  if (edges.size() < 3) return;
  auto strictlyInside = [&](const Eigen::Vector2d& q) {
    for (const auto& l : edges)
      if (!(l.x() * q.x() + l.y() * q.y() + l.z() > 0)) return false;
    return true;
  };
  p.erase(std::remove_if(p.begin(), p.end(), strictlyInside), p.end());
}

}  // namespace

std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> p) {
  dropInsideExtremeOctagon(&p);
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

SegmentationResult segmentTabletop(const PointCloud& cloud, const std::optional<Pose>& T_base_cloud,
                                   const SegmentationOptions& opt, const std::string& name) {
  using namespace segmentation;
  const double t_start = cpuNowMs();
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
  const bool extrinsics = T_base_cloud.has_value();
  const Pose T = T_base_cloud.value_or(Pose::Identity());
  ScratchLease lease;
  Scratch& scratch = lease.scratch();

  // 1. Crop.
  double t0 = cpuNowMs();
  if (Status s = cropWorkspace(cloud, T, extrinsics, opt, &scratch, &r); !s.ok()) return fail(s.message());
  r.timings.crop_ms = msSince(t0);

  // 2. Plane, working frame, table / above / near-table points.
  t0 = cpuNowMs();
  PlaneFit plane;
  if (Status s = fitTablePlane(scratch.pts, extrinsics, T.translation(), opt, &plane); !s.ok()) return fail(s.message());
  r.timings.ransac_ms = msSince(t0);
  const double t_classify = cpuNowMs();
  const Pose W = workingFrame(plane, T, extrinsics);
  TableSplit split;
  if (Status s = classifyPoints(cloud, plane, W, opt, &scratch, &split, &r); !s.ok()) return fail(s.message());
  r.timings.classify_ms = msSince(t_classify);
  r.timings.plane_ms = msSince(t0);

  // 3. Object points: the voxel filter of the points that stand over the table.
  t0 = cpuNowMs();
  const Eigen::Vector3d sensor_w = W.inverse() * T.translation();
  const bool use_color = opt.color_threshold > 0 && cloud.rgb.size() == cloud.size();
  const ConvexRegion region = tableRegion(cloud, T, W, split, scratch.idx, opt);
  const ObjectVoxels voxels = voxelizeObjectPoints(cloud, sensor_w, region, use_color, opt, &scratch, &r);
  r.timings.voxel_ms = msSince(t0);

  // 4. Clusters: neighbour lists, normals, faces and their merges (or the flood fill).
  t0 = cpuNowMs();
  std::vector<int> start;
  neighbourLists(voxels.centroid, opt.cluster_tolerance, &scratch, &start);
  r.timings.neighbours_ms = msSince(t0);
  const double t_normals = cpuNowMs();
  std::vector<Eigen::Vector3d> normal;
  std::vector<double> curvature;
  if (opt.split_concave) voxelNormals(voxels.centroid, scratch.nbr, start, sensor_w, &normal, &curvature);
  r.timings.normals_ms = msSince(t_normals);
  const double t_split = cpuNowMs();
  const VoxelGraph graph{voxels.centroid, normal,   curvature, scratch.nbr, start, use_color ? &voxels.color : nullptr,
                         sensor_w};
  const Clusters clusters = clusterVoxels(graph, opt);
  r.timings.split_ms = msSince(t_split);
  r.timings.cluster_ms = msSince(t0);

  // 5. Landmarks: one per large-enough cluster, the points' labels, fine models, the
  // near-table recovery.
  t0 = cpuNowMs();
  std::vector<int> object_of_cluster;
  std::vector<Candidate> candidates = boxLandmarks(clusters, voxels.centroid, W, opt, &object_of_cluster);
  labelPointsAndFineModels(clusters, voxels, object_of_cluster, W, opt, &scratch, &candidates, &r);
  const double t_near = cpuNowMs();
  recoverNearTable(split.low, clusters, voxels.centroid, object_of_cluster, opt, scratch, &candidates, &r);
  r.timings.near_table_ms = msSince(t_near);
  for (auto& c : candidates) r.objects.push_back(std::move(c.object));
  nameObjects(&r.objects);
  r.timings.boxes_ms = msSince(t0);
  r.timings.total_ms = msSince(t_start);
  return r;
}

}  // namespace pbd::perception
