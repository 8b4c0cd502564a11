// Segmentation stages crop and plane (stages.h): the workspace points, the table plane,
// the working frame, and the table / above / near-table split of the points.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "stages.h"

namespace pbd::perception::segmentation {
namespace {

bool finite3(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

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

// The points (x[k], y[k], z[k]) within `dist` of the plane n . p + d = 0, counted in
// blocks; a hypothesis whose count cannot exceed `to_beat` even if every point left were
// an inlier stops there (its count is then at most to_beat: it could not have been
// chosen). With SSE2 (every x86-64) two points at once, with the IEEE operations of
// Eigen's n.dot(p) + d for a Vector3d in their order, ((nx x + ny y) + nz z) + d, so the
// same points count.
std::size_t countPlaneInliers(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                              const Eigen::Vector3d& n, double d, double dist, std::size_t to_beat) {
  constexpr std::size_t kBlock = 256;
  const std::size_t size = x.size();
  std::size_t count = 0;
  for (std::size_t k = 0; k < size && count + (size - k) > to_beat;) {
    const std::size_t block_end = std::min(size, k + kBlock);
#ifdef __SSE2__
    const __m128d nx = _mm_set1_pd(n.x()), ny = _mm_set1_pd(n.y()), nz = _mm_set1_pd(n.z()), vd = _mm_set1_pd(d);
    const __m128d vdist = _mm_set1_pd(dist), sign = _mm_set1_pd(-0.0);
    for (; k + 1 < block_end; k += 2) {
      const __m128d xy = _mm_add_pd(_mm_mul_pd(nx, _mm_loadu_pd(&x[k])), _mm_mul_pd(ny, _mm_loadu_pd(&y[k])));
      const __m128d v = _mm_add_pd(_mm_add_pd(xy, _mm_mul_pd(nz, _mm_loadu_pd(&z[k]))), vd);
      const int in = _mm_movemask_pd(_mm_cmplt_pd(_mm_andnot_pd(sign, v), vdist));
      count += static_cast<std::size_t>((in & 1) + (in >> 1));
    }
#endif
    for (; k < block_end; ++k)
      count += static_cast<std::size_t>(std::abs(n.x() * x[k] + n.y() * y[k] + n.z() * z[k] + d) < dist);
  }
  return count;
}

std::string degrees(double deg) { return std::to_string(static_cast<int>(std::lround(deg))); }

}  // namespace

Status cropWorkspace(const PointCloud& cloud, const Pose& T, bool has_extrinsics, const SegmentationOptions& opt,
                     Scratch* s, SegmentationResult* r) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float range2 = static_cast<float>(opt.max_range * opt.max_range);
  std::vector<std::uint32_t>& idx = s->idx;
  idx.clear();
  idx.reserve(cloud.size());
  // Workspace points, compact (pts[k] is cloud point idx[k]).
  std::vector<Eigen::Vector3f>& pts = s->pts;
  pts.clear();
  pts.reserve(cloud.size());
  // The workspace test compares each coordinate as a double, as the box is given.
  const Eigen::Vector3d& lo = opt.workspace_min;
  const Eigen::Vector3d& hi = opt.workspace_max;
  auto inside = [&](const Eigen::Vector3f& q) {
    const double x = q.x(), y = q.y(), z = q.z();
    return !(x < lo.x() || y < lo.y() || z < lo.z() || x > hi.x() || y > hi.y() || z > hi.z());
  };
  std::size_t finite = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!finite3(p)) continue;
    ++finite;
    if (p.squaredNorm() > range2) continue;
    const Eigen::Vector3f q = rigidMap(R, t, p);
    if (has_extrinsics && !inside(q)) continue;
    pts.push_back(q);
    idx.push_back(static_cast<std::uint32_t>(i));
  }
  r->finite_points += finite;
  r->workspace_points = idx.size();
  if (r->finite_points == 0) return Status::Error("the cloud has no finite points (all NaN)");
  if (idx.size() < 3)
    return Status::Error(has_extrinsics ? "no points inside the workspace (check the camera-to-base transform)"
                                        : "no points within range");
  return Status::Ok();
}

Status fitTablePlane(const std::vector<Eigen::Vector3f>& pts, bool has_extrinsics, const Eigen::Vector3d& sensor,
                     const SegmentationOptions& opt, PlaneFit* plane) {
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / static_cast<std::size_t>(opt.plane_sample_points));
  std::vector<Eigen::Vector3d> sample;
  for (std::size_t k = 0; k < pts.size(); k += stride) sample.push_back(pts[k].cast<double>());
  const std::size_t eval_stride = std::max<std::size_t>(1, sample.size() / 4000);
  // The points a hypothesis is scored on, coordinate by coordinate.
  std::vector<double> ex, ey, ez;
  for (std::size_t k = 0; k < sample.size(); k += eval_stride)
    ex.push_back(sample[k].x()), ey.push_back(sample[k].y()), ez.push_back(sample[k].z());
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
    if (has_extrinsics && std::abs(n.z()) < cos_tilt) continue;
    const double d = -n.dot(a);
    const std::size_t count = countPlaneInliers(ex, ey, ez, n, d, opt.plane_distance, best_count);
    if (count > best_count) best_count = count, best_n = n, best_d = d;
  }
  if (best_count < 3)
    return Status::Error(has_extrinsics ? "no table plane: no plane within " + degrees(opt.max_plane_tilt_deg) +
                                              " deg of horizontal among the " + std::to_string(pts.size()) +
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
  if (has_extrinsics ? best_n.z() < 0 : best_n.dot(sensor) + best_d < 0) best_n = -best_n, best_d = -best_d;
  if (has_extrinsics && best_n.z() < cos_tilt)
    return Status::Error("no table plane: the dominant plane is tilted more than " + degrees(opt.max_plane_tilt_deg) +
                         " deg from horizontal");
  plane->normal = best_n;
  plane->offset = best_d;
  return Status::Ok();
}

Pose workingFrame(const PlaneFit& plane, const Pose& T, bool has_extrinsics) {
  const Eigen::Vector3d sensor = T.translation();
  Pose W = Pose::Identity();
  const Eigen::Vector3d z = plane.normal;
  Eigen::Vector3d fwd = has_extrinsics ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(T.linear().col(2));
  Eigen::Vector3d x = fwd - fwd.dot(z) * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX() - z.x() * z;
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  W.linear().col(0) = x, W.linear().col(1) = y, W.linear().col(2) = z;
  const Eigen::Vector3d origin = has_extrinsics ? Eigen::Vector3d(0, 0, -plane.offset / z.z())
                                                : Eigen::Vector3d(sensor - (z.dot(sensor) + plane.offset) * z);
  W.translation() = origin;
  return W;
}

Status classifyPoints(const PointCloud& cloud, const PlaneFit& plane, const Pose& W, const SegmentationOptions& opt,
                      Scratch* s, TableSplit* split, SegmentationResult* r) {
  const Pose Winv = W.inverse();
  const Eigen::Matrix3f Rw = Winv.linear().cast<float>();
  const Eigen::Vector3f tw = Winv.translation().cast<float>();
  const std::vector<std::uint32_t>& idx = s->idx;
  std::vector<Eigen::Vector3f>& pts = s->pts;
  r->point_class.assign(cloud.size(), SegmentationResult::kOtherPoint);
  std::vector<Eigen::Vector2d> table2d;
  std::vector<std::uint32_t>& above = s->above;
  above.clear();
  std::vector<std::uint32_t>& table = s->table;  // the inliers, indices into pts
  table.clear();
  std::size_t table_count = 0;
  const float pd = static_cast<float>(opt.plane_distance);
  const float hmin = static_cast<float>(opt.min_object_height), hmax = static_cast<float>(opt.max_object_height);
  // 2 sigma at the nearest depth Nguyen et al. fitted (0.4 m) is below every band's floor.
  const float low_floor = static_cast<float>(2 * kinectAxialSigma(0.4));
  // Points in W (z = height above the plane).
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const Eigen::Vector3f w = rigidMap(Rw, tw, pts[k]);
    pts[k] = w;
    if (std::abs(w.z()) < pd) {
      r->point_class[idx[k]] = SegmentationResult::kTablePoint;
      table.push_back(static_cast<std::uint32_t>(k));
      ++table_count;
    }
    if (w.z() > hmin && w.z() <= hmax) {
      above.push_back(static_cast<std::uint32_t>(k));
    } else if (opt.recover_near_table && w.z() <= hmin && w.z() >= low_floor) {
      // Candidates of the near-table recovery: heights in [2 sigma, min_object_height].
      // The range stands in for the depth (it is >= the depth: a slightly wider band).
      const double range = (cloud.points[idx[k]].cast<double>()).norm();
      if (w.z() >= 2 * kinectAxialSigma(range)) split->low.push_back(static_cast<std::uint32_t>(k));
    }
  }
  if (table_count < static_cast<std::size_t>(opt.min_table_points))
    return Status::Error("no table plane: the dominant plane has only " + std::to_string(table_count) +
                         " points (need " + std::to_string(opt.min_table_points) + ")");
  {
    // Hull from a bounded subsample of the inliers (the hull of a dense sample is the
    // hull of the set to within the sampling gap).
    const std::size_t step = std::max<std::size_t>(1, table_count / 8000);
    for (std::size_t n = 0; n < table.size(); n += step) {
      const std::uint32_t k = table[n];
      table2d.emplace_back(pts[k].x(), pts[k].y());
      split->table_cloud.push_back(idx[k]);
    }
  }
  split->hull = convexHull(table2d);
  r->table.normal = plane.normal;
  r->table.offset = plane.offset;
  r->table.frame = W;
  r->table.inliers = table_count;
  for (const auto& h : split->hull) r->table.polygon.push_back(W * Eigen::Vector3d(h.x(), h.y(), 0.0));
  return Status::Ok();
}

}  // namespace pbd::perception::segmentation
