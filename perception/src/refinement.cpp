// Point-to-plane ICP with Ceres (see refinement.h).
#include "pbd/perception/refinement.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

namespace pbd::perception {
namespace {

// A static 3-d tree (median splits over an index array) for nearest-neighbour and
// radius queries on a few thousand points.
class GridIndex {
 public:
  GridIndex(const std::vector<Eigen::Vector3d>& pts, double /*unused*/ = 0) : pts_(pts), idx_(pts.size()) {
    for (std::size_t i = 0; i < idx_.size(); ++i) idx_[i] = static_cast<int>(i);
    build(0, static_cast<int>(idx_.size()), 0);
  }
  // Index of the nearest point within `radius`, or -1.
  int nearest(const Eigen::Vector3d& q, double radius, double* dist2) const {
    int best = -1;
    double bd = radius * radius;
    search(0, static_cast<int>(idx_.size()), q, &best, &bd);
    if (dist2) *dist2 = bd;
    return best;
  }
  template <class F>
  void within(const Eigen::Vector3d& q, double radius, F f) const {
    range(0, static_cast<int>(idx_.size()), q, radius * radius, f);
  }

 private:
  // Node = the median element of [lo, hi); its split axis is stored per index.
  void build(int lo, int hi, int depth) {
    if (hi - lo <= 1) {
      if (hi - lo == 1) axis_[idx_[lo]] = 0;
      return;
    }
    // Split on the axis of largest spread.
    Eigen::Vector3d mn = pts_[idx_[lo]], mx = mn;
    for (int i = lo; i < hi; ++i) mn = mn.cwiseMin(pts_[idx_[i]]), mx = mx.cwiseMax(pts_[idx_[i]]);
    int axis;
    (mx - mn).maxCoeff(&axis);
    const int mid = (lo + hi) / 2;
    std::nth_element(idx_.begin() + lo, idx_.begin() + mid, idx_.begin() + hi,
                     [&](int a, int b) { return pts_[a][axis] < pts_[b][axis]; });
    axis_[idx_[mid]] = static_cast<std::int8_t>(axis);
    build(lo, mid, depth + 1);
    build(mid + 1, hi, depth + 1);
  }
  void search(int lo, int hi, const Eigen::Vector3d& q, int* best, double* bd) const {
    if (lo >= hi) return;
    const int mid = (lo + hi) / 2;
    const int i = idx_[mid];
    const double d = (pts_[i] - q).squaredNorm();
    if (d < *bd) *bd = d, *best = i;
    if (hi - lo == 1) return;
    const int a = axis_[i];
    const double diff = q[a] - pts_[i][a];
    if (diff < 0) {
      search(lo, mid, q, best, bd);
      if (diff * diff < *bd) search(mid + 1, hi, q, best, bd);
    } else {
      search(mid + 1, hi, q, best, bd);
      if (diff * diff < *bd) search(lo, mid, q, best, bd);
    }
  }
  template <class F>
  void range(int lo, int hi, const Eigen::Vector3d& q, double r2, F& f) const {
    if (lo >= hi) return;
    const int mid = (lo + hi) / 2;
    const int i = idx_[mid];
    if ((pts_[i] - q).squaredNorm() <= r2) f(i);
    if (hi - lo == 1) return;
    const int a = axis_[i];
    const double diff = q[a] - pts_[i][a];
    if (diff < 0 || diff * diff <= r2) range(lo, mid, q, r2, f);
    if (diff >= 0 || diff * diff <= r2) range(mid + 1, hi, q, r2, f);
  }
  const std::vector<Eigen::Vector3d>& pts_;
  std::vector<int> idx_;
  std::vector<std::int8_t> axis_ = std::vector<std::int8_t>(pts_.size(), 0);
};

// Residual of one correspondence, in the hypothesis frame (z = up): the point-to-plane
// distance n . e, plus (weight w) the in-plane part of e = R(yaw) p + t - q, which
// lets the edges of flat faces (a box's top) pull as well: in planar mode the top
// face alone says nothing about x, y, yaw through its normal. Analytic Jacobian (3
// parameters, 4 residuals): autodiff's jets cost about as much as the rest of an ICP
// iteration here (profiled with perf on eval-localization, see perception/README.md).
class PlanarResidual : public ceres::SizedCostFunction<4, 3> {
 public:
  PlanarResidual(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n, double w)
      : p_(p), q_(q), n_(n), w_(w) {}
  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const double* x = params[0];
    const double c = std::cos(x[2]), s = std::sin(x[2]);
    const Eigen::Vector3d e(c * p_.x() - s * p_.y() + x[0] - q_.x(), s * p_.x() + c * p_.y() + x[1] - q_.y(),
                            p_.z() - q_.z());
    const double en = n_.dot(e);
    r[0] = en;
    const Eigen::Vector3d t = w_ * (e - en * n_);
    r[1] = t.x(), r[2] = t.y(), r[3] = t.z();
    if (jac && jac[0]) {
      // de/dx: columns (1,0,0), (0,1,0), (-s px - c py, c px - s py, 0).
      Eigen::Matrix3d de;
      de << 1, 0, -s * p_.x() - c * p_.y(), 0, 1, c * p_.x() - s * p_.y(), 0, 0, 0;
      const Eigen::RowVector3d dn = n_.transpose() * de;
      const Eigen::Matrix3d dt = w_ * (de - n_ * dn);
      double* J = jac[0];  // row-major 4 x 3
      for (int k = 0; k < 3; ++k) J[k] = dn[k];
      for (int row = 0; row < 3; ++row)
        for (int k = 0; k < 3; ++k) J[3 * (row + 1) + k] = dt(row, k);
    }
    return true;
  }

 private:
  Eigen::Vector3d p_, q_, n_;
  double w_;
};

// Planar, with the in-plane part taken across the target's face border only: w m . e,
// m = the target point's edge direction (zero inside a face). Point-to-point in-plane
// pulls every point of a face to its nearest sample, so the two voxel lattices (the
// demonstration's and today's, turned against each other by the object's motion)
// lock onto each other; across borders only the outline pulls.
class EdgeResidual : public ceres::SizedCostFunction<2, 3> {
 public:
  EdgeResidual(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n, const Eigen::Vector3d& m,
               double w)
      : p_(p), q_(q), n_(n), m_(m), w_(w) {}
  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const double* x = params[0];
    const double c = std::cos(x[2]), s = std::sin(x[2]);
    const Eigen::Vector3d e(c * p_.x() - s * p_.y() + x[0] - q_.x(), s * p_.x() + c * p_.y() + x[1] - q_.y(),
                            p_.z() - q_.z());
    r[0] = n_.dot(e);
    r[1] = w_ * m_.dot(e);
    if (jac && jac[0]) {
      const Eigen::Vector3d dyaw(-s * p_.x() - c * p_.y(), c * p_.x() - s * p_.y(), 0);
      double* J = jac[0];  // row-major 2 x 3
      J[0] = n_.x(), J[1] = n_.y(), J[2] = n_.dot(dyaw);
      J[3] = w_ * m_.x(), J[4] = w_ * m_.y(), J[5] = w_ * m_.dot(dyaw);
    }
    return true;
  }

 private:
  Eigen::Vector3d p_, q_, n_, m_;
  double w_;
};

// Same with a full rotation (angle-axis x[0..2]) and translation x[3..5].
struct FullResidual {
  FullResidual(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n) : p_(p), q_(q), n_(n) {}
  template <class T>
  bool operator()(const T* x, T* r) const {
    const T p[3] = {T(p_.x()), T(p_.y()), T(p_.z())};
    T rp[3];
    ceres::AngleAxisRotatePoint(x, p, rp);
    r[0] = n_.x() * (rp[0] + x[3] - q_.x()) + n_.y() * (rp[1] + x[4] - q_.y()) + n_.z() * (rp[2] + x[5] - q_.z());
    return true;
  }
  Eigen::Vector3d p_, q_, n_;
};

struct Fit {
  double fitness = 0, rmse = 0;
  double agreement = 0;  // top-view height agreement, see TopView
  int common_cells = 0;
};

// The object seen from above: per cell of a grid on the table plane, the highest point.
// The head camera looks down on the table, so at the demonstration and now it sees the
// object's top surfaces, while which sides it sees depends on the viewpoint. Comparing
// the top views only where both have points scores what both views know and ignores
// what one of them could not see. Overlap fractions (the fitness) do not: they reward
// the pose that puts the faces seen at the demonstration where faces are seen now,
// and for an object turned by about half a turn that is the half-turned hypothesis,
// whose sides land where the camera sees sides now (a knob on the top then lands on
// the wrong end and shows as a height conflict here).
class TopView {
 public:
  TopView(const Pose& table_from, double cell) : from_(table_from), inv_cell_(1.0 / cell) {}
  void add(const Eigen::Vector3d& p) {
    const Eigen::Vector3d l = from_ * p;
    const std::int64_t key = (static_cast<std::int64_t>(std::floor(l.x() * inv_cell_)) << 32) ^
                             static_cast<std::uint32_t>(static_cast<std::int32_t>(std::floor(l.y() * inv_cell_)));
    auto [it, inserted] = top_.emplace(key, l.z());
    if (!inserted) it->second = std::max(it->second, l.z());
  }
  // Cells both views have, and the fraction of them whose heights agree within `tol`.
  static void compare(const TopView& a, const TopView& b, double tol, int* common, double* agreement) {
    int n = 0, agree = 0;
    for (const auto& [key, z] : a.top_) {
      auto it = b.top_.find(key);
      if (it == b.top_.end()) continue;
      ++n;
      if (std::abs(it->second - z) <= tol) ++agree;
    }
    *common = n;
    *agreement = n ? static_cast<double>(agree) / n : 0.0;
  }

 private:
  Pose from_;
  double inv_cell_;
  std::unordered_map<std::int64_t, double> top_;
};

// Fitness of model pose P: the mean of the two inlier fractions, model points near
// the cluster and cluster points near the model, so that a pose that covers only part
// of what is seen, or overhangs it, scores lower. The RMSE is of the model's inliers.
Fit evaluate(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& full_model, const Pose& P,
             const GridIndex& index, const std::vector<Eigen::Vector3d>& target_sample, double inlier,
             const TopView& target_top, const Pose& table_from, const RefinementOptions& opt) {
  Fit f;
  if (model.empty() || target_sample.empty()) return f;
  // The top view from every model point: a subsample's highest point per cell is not
  // the surface's.
  TopView model_top(table_from, opt.top_view_cell);
  for (const auto& p : full_model) model_top.add(P * p);
  TopView::compare(model_top, target_top, opt.top_view_tolerance, &f.common_cells, &f.agreement);
  int n = 0;
  double sum = 0;
  std::vector<Eigen::Vector3d> moved;
  moved.reserve(model.size());
  for (const auto& p : model) {
    moved.push_back(P * p);
    double d2;
    if (index.nearest(moved.back(), inlier, &d2) >= 0) ++n, sum += d2;
  }
  const GridIndex model_index(moved, inlier);
  int m = 0;
  for (const auto& q : target_sample)
    if (model_index.nearest(q, inlier, nullptr) >= 0) ++m;
  f.fitness = 0.5 * (static_cast<double>(n) / static_cast<double>(model.size()) +
                     static_cast<double>(m) / static_cast<double>(target_sample.size()));
  f.rmse = n ? std::sqrt(sum / n) : 0.0;
  return f;
}

// Top-view agreement first (what both views saw must agree); equal agreement (within
// `tol`) is decided by the fitness, then by the residual.
bool better(const Fit& a, const Fit& b, double tol) {
  if (std::abs(a.agreement - b.agreement) > tol) return a.agreement > b.agreement;
  if (std::abs(a.fitness - b.fitness) > 1e-3) return a.fitness > b.fitness;
  return a.rmse < b.rmse;
}

}  // namespace

bool RefinementOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& r) {
    if (why) *why = "refinement options: " + r;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 90)) return fail("max_normal_angle_deg must be in (0, 90]");
  if (!(top_view_cell > 0) || !(top_view_tolerance > 0)) return fail("top_view_cell and top_view_tolerance must be > 0");
  if (!(agreement_tolerance >= 0 && agreement_tolerance < 1)) return fail("agreement_tolerance must be in [0, 1)");
  if (!(final_correspondence_distance > 0 && initial_correspondence_distance >= final_correspondence_distance))
    return fail("need 0 < final_correspondence_distance <= initial_correspondence_distance");
  if (!(loss_scale > 0)) return fail("loss_scale must be > 0");
  if (!(normal_radius > 0) || !(inlier_distance > 0)) return fail("normal_radius and inlier_distance must be > 0");
  if (max_model_points < 10) return fail("max_model_points must be >= 10");
  if (max_constraining_points < 0) return fail("max_constraining_points must be >= 0 (0: no limit)");
  if (!(edge_threshold > 0 && edge_threshold < 1)) return fail("edge_threshold must be in (0, 1)");
  if (!(convergence_displacement >= 0)) return fail("convergence_displacement must be >= 0");
  if (!(max_offset >= 0)) return fail("max_offset must be >= 0 (0: no guard)");
  if (!(point_to_point_weight >= 0)) return fail("point_to_point_weight must be >= 0");
  return true;
}

RefinementResult refineLandmark(const Landmark& demo, const Pose& current_box, const Eigen::Vector3d& current_dims,
                                const std::vector<Eigen::Vector3f>& target_f, const Eigen::Vector3d& up_in,
                                double table_offset, double demo_height, const RefinementOptions& opt) {
  RefinementResult res;
  res.pose = current_box;
  std::string why;
  if (!opt.IsValid(&why)) {
    res.message = why;
    return res;
  }
  if (demo.points.size() < 10 || target_f.size() < 10) {
    res.message = "too few points to refine landmark '" + demo.name + "' (model " +
                  std::to_string(demo.points.size()) + ", cluster " + std::to_string(target_f.size()) + ")";
    return res;
  }
  const Eigen::Vector3d up = up_in.normalized();
  // Model subsample (deterministic stride).
  std::vector<Eigen::Vector3d> model;
  const std::size_t stride = std::max<std::size_t>(1, demo.points.size() / static_cast<std::size_t>(opt.max_model_points));
  for (std::size_t i = 0; i < demo.points.size(); i += stride) model.push_back(demo.points[i].cast<double>());
  std::vector<Eigen::Vector3d> target;
  target.reserve(target_f.size());
  for (const auto& q : target_f) target.push_back(q.cast<double>());
  std::vector<Eigen::Vector3d> target_sample;
  const std::size_t tstride = std::max<std::size_t>(1, target.size() / static_cast<std::size_t>(opt.max_model_points));
  for (std::size_t i = 0; i < target.size(); i += tstride) target_sample.push_back(target[i]);
  const double cell = std::max({opt.initial_correspondence_distance, opt.normal_radius, opt.inlier_distance});
  const GridIndex index(target, cell);
  // Normals by PCA of each point's neighbourhood (smallest-eigenvalue direction; the
  // sign is unknown and not needed: correspondences compare |n_model . n_target|).
  // Isolated points get the table normal.
  const auto pcaNormals = [&](const std::vector<Eigen::Vector3d>& pts, const GridIndex& idx,
                              std::vector<Eigen::Vector3d>* edges) {
    std::vector<Eigen::Vector3d> out(pts.size(), up);
    if (edges) edges->assign(pts.size(), Eigen::Vector3d::Zero());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
      int n = 0;
      idx.within(pts[i], opt.normal_radius, [&](int j) {
        c += pts[j];
        s += pts[j] * pts[j].transpose();
        ++n;
      });
      if (n < 5) continue;
      c /= n;
      const Eigen::Matrix3d cov = s / n - c * c.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      out[i] = es.eigenvectors().col(0);
      if (edges) {
        // Edge direction: the point's offset from its neighbourhood's centroid, in the
        // surface's tangent plane. Inside a face it is ~0 (noise); on a face's border
        // the neighbourhood is a half disc whose centroid lies 4r/(3 pi) ~ 0.42 r
        // inside, so the offset points outward, across the border.
        Eigen::Vector3d off = pts[i] - c;
        off -= off.dot(out[i]) * out[i];
        if (off.norm() > opt.edge_threshold * opt.normal_radius) (*edges)[i] = off.normalized();
      }
    }
    return out;
  };
  std::vector<Eigen::Vector3d> edges;
  const std::vector<Eigen::Vector3d> normals =
      pcaNormals(target, index, opt.planar && opt.edge_in_plane ? &edges : nullptr);
  // Model normals from the full demonstration cloud (the subsample is too sparse).
  std::vector<Eigen::Vector3d> full_model;
  full_model.reserve(demo.points.size());
  for (const auto& p : demo.points) full_model.push_back(p.cast<double>());
  const GridIndex full_model_index(full_model);
  std::vector<Eigen::Vector3d> model_normals(model.size(), Eigen::Vector3d::UnitZ());
  // ICP's own model points: the fitness subsample, or (planar, keep_constraining_points)
  // that subsample plus every point on a side face or a face border of the full model.
  std::vector<Eigen::Vector3d> icp_model, icp_normals;
  {
    const bool keep = opt.planar && opt.keep_constraining_points && stride > 1;
    std::vector<Eigen::Vector3d> model_edges;
    std::vector<Eigen::Vector3d> all = pcaNormals(full_model, full_model_index, keep ? &model_edges : nullptr);
    for (std::size_t i = 0; i < model.size(); ++i) model_normals[i] = all[i * stride];
    if (keep) {
      // The model is in the landmark frame (z = the table normal). In planar mode the
      // top face's interior constrains neither x, y nor yaw (its point-to-plane part is
      // blind to them, its in-plane part only locks the two voxel lattices); side faces
      // (normal within 45 deg of the table plane) and borders carry the yaw.
      const double side = std::cos(M_PI / 4);
      const auto constraining = [&](std::size_t i) {
        return i % stride != 0 && (std::abs(all[i].z()) < side || model_edges[i].squaredNorm() > 0);
      };
      // Beyond max_constraining_points, a deterministic stride over them.
      std::size_t n_constraining = 0;
      for (std::size_t i = 0; i < full_model.size(); ++i) n_constraining += constraining(i);
      const std::size_t cstride =
          opt.max_constraining_points > 0
              ? std::max<std::size_t>(1, (n_constraining + opt.max_constraining_points - 1) /
                                             static_cast<std::size_t>(opt.max_constraining_points))
              : 1;
      for (std::size_t i = 0, c = 0; i < full_model.size(); ++i)
        if (i % stride == 0 || (constraining(i) && c++ % cstride == 0))
          icp_model.push_back(full_model[i]), icp_normals.push_back(all[i]);
    } else {
      icp_model = model, icp_normals = model_normals;
    }
  }
  const double min_normal_dot = std::cos(opt.max_normal_angle_deg * M_PI / 180.0);

  // The table frame of the top views: z = up, origin at the current box.
  Pose table_frame = Pose::Identity();
  {
    Eigen::Vector3d x = current_box.linear().col(0) - current_box.linear().col(0).dot(up) * up;
    if (x.norm() < 1e-6) x = up.unitOrthogonal();
    x.normalize();
    table_frame.linear().col(0) = x;
    table_frame.linear().col(1) = up.cross(x);
    table_frame.linear().col(2) = up;
    table_frame.translation() = current_box.translation();
  }
  const Pose table_from = table_frame.inverse();
  TopView target_top(table_from, opt.top_view_cell);
  for (const auto& q : target) target_top.add(q);
  const auto score = [&](const Pose& P) {
    return evaluate(model, full_model, P, index, target_sample, opt.inlier_distance, target_top, table_from, opt);
  };

  // Hypotheses: the current box, at the demonstration's height above the table in
  // planar mode, turned by the yaws the footprint cannot tell apart.
  Pose base = current_box;
  if (opt.planar) {
    const Eigen::Vector3d p = current_box.translation();
    const double h = up.dot(p) + table_offset;
    base.translation() = p + (demo_height - h) * up;
  }
  const auto nearSquare = [&](const Eigen::Vector3d& d) {
    return std::abs(d.x() - d.y()) < opt.square_tolerance * std::max(d.x(), d.y());
  };
  const int nyaw = !opt.yaw_hypotheses ? 1 : (nearSquare(demo.dimensions) || nearSquare(current_dims)) ? 4 : 2;
  res.hypotheses = nyaw;

  ceres::HuberLoss huber(opt.loss_scale);
  // The model's reach from its origin: a turn dr moves its farthest point by dr * this.
  double model_radius = 0;
  for (const auto& p : model) model_radius = std::max(model_radius, p.norm());
  // The box centre moves from the object-fixed place by up to half of what the view
  // hides, so a move that large is plausible: half the change of the footprint's extent
  // (demonstration box against the box now, per side), plus max_offset for noise.
  const double max_move = opt.max_offset + 0.5 * std::hypot(demo.dimensions.x() - current_dims.x(),
                                                             demo.dimensions.y() - current_dims.y());
  bool have = false;
  Fit best_fit, best_initial_fit;
  Pose best_pose = base, best_initial = base;
  for (int h = 0; h < nyaw; ++h) {
    const Pose P0 = base * makePose(0, 0, 0, 0, 0, h * 2 * M_PI / nyaw);
    const Fit f0 = score(P0);
    if (h == 0 || better(f0, best_initial_fit, opt.agreement_tolerance)) best_initial_fit = f0, best_initial = P0;
    Pose P = P0;
    int it = 0, last_used = 0;
    // Coarse to fine: the correspondence distance halves (down to the final one) only
    // once ICP has converged at the current distance. A fixed schedule that shrinks with
    // the iteration count cuts off the correspondences a hypothesis still far off in a
    // weakly constrained direction needs, and leaves it stalled a few mm off (which is
    // how a correct hypothesis once lost to a half-turned one on an asymmetric object).
    double maxd = opt.initial_correspondence_distance;
    for (; it < opt.max_iterations; ++it) {
      // Work in P's frame: the solved increment is applied on the right.
      const Pose Pinv = P.inverse();
      // One loss object for every residual of every iteration (owned here, not by the
      // problem): allocating one per correspondence showed in the profile.
      ceres::Problem::Options po;
      po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
      ceres::Problem problem(po);
      double x[6] = {0, 0, 0, 0, 0, 0};
      int used = 0;
      for (std::size_t i = 0; i < icp_model.size(); ++i) {
        const Eigen::Vector3d& p = icp_model[i];
        double d2;
        const int j = index.nearest(P * p, maxd, &d2);
        if (j < 0) continue;
        // A model point on a face the camera does not see now is matched to the
        // nearest point of another face (a side to the top's edge): its normal tells.
        if (std::abs((P.linear() * icp_normals[i]).dot(normals[j])) < min_normal_dot) continue;
        const Eigen::Vector3d q = Pinv * target[j];
        Eigen::Vector3d n = Pinv.linear() * normals[j];
        if (opt.symmetric_normals) {
          // Model normal in P's frame is icp_normals[i] (the increment acts on the right).
          const Eigen::Vector3d nm = n.dot(icp_normals[i]) < 0 ? Eigen::Vector3d(-icp_normals[i]) : icp_normals[i];
          n = (n + nm).normalized();
        }
        const double w = opt.final_point_to_point_weight >= 0 && maxd <= opt.final_correspondence_distance
                             ? opt.final_point_to_point_weight
                             : opt.point_to_point_weight;
        ceres::LossFunction* loss = &huber;
        if (opt.planar)
          problem.AddResidualBlock(opt.edge_in_plane ? static_cast<ceres::CostFunction*>(new EdgeResidual(
                                                          p, q, n, Pinv.linear() * edges[j], w))
                                                    : new PlanarResidual(p, q, n, w),
                                   loss, x);
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FullResidual, 1, 6>(new FullResidual(p, q, n)),
                                   loss, x);
        ++used;
      }
      if (used < 10) break;
      last_used = used;
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = 4;
      so.num_threads = 1;
      so.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(so, &problem, &summary);
      Pose D = Pose::Identity();
      double dt, dr;
      if (opt.planar) {
        D = makePose(x[0], x[1], 0, 0, 0, x[2]);
        dt = std::hypot(x[0], x[1]);
        dr = std::abs(x[2]);
      } else {
        const Eigen::Vector3d aa(x[0], x[1], x[2]);
        if (aa.norm() > 0) D.linear() = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
        D.translation() = Eigen::Vector3d(x[3], x[4], x[5]);
        dt = D.translation().norm();
        dr = aa.norm();
      }
      P = P * D;
      const bool converged = opt.convergence_displacement > 0
                                 ? dt + dr * model_radius < opt.convergence_displacement
                                 : dt < opt.convergence_translation && dr < opt.convergence_rotation;
      if (converged) {
        if (maxd <= opt.final_correspondence_distance) {
          ++it;
          break;
        }
        maxd = std::max(opt.final_correspondence_distance, 0.5 * maxd);
      }
    }
    const Fit f = score(P);
    const Eigen::Vector3d moved = P.translation() - current_box.translation();
    const double offset = (moved - moved.dot(up) * up).norm();
    if (opt.max_offset > 0 && offset > max_move) {
      ++res.far_hypotheses;
      continue;
    }
    if (!have || better(f, best_fit, opt.agreement_tolerance)) {
      have = true;
      res.offset = offset;
      best_fit = f, best_pose = P;
      res.best_hypothesis = h;
      res.iterations = it;
      res.correspondences = last_used;
    }
  }
  res.initial_fitness = best_initial_fit.fitness;
  res.initial_rmse = best_initial_fit.rmse;
  res.fitness = best_fit.fitness;
  res.rmse = best_fit.rmse;
  res.initial_agreement = best_initial_fit.agreement;
  res.agreement = best_fit.agreement;
  // Worse: less top-view agreement (beyond its tolerance), or no gain in agreement and
  // a lower fitness.
  if (!have) {
    res.pose = best_initial;
    res.refined = false;
    res.rejected_far = true;
    res.initial_fitness = best_initial_fit.fitness, res.initial_rmse = best_initial_fit.rmse;
    res.initial_agreement = best_initial_fit.agreement;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "refinement rejected: every hypothesis moved the landmark more than %.1f mm from the box found now "
                  "(max_offset %.1f mm + half the change of the box's extent)",
                  1000 * max_move, 1000 * opt.max_offset);
    res.message = "landmark '" + demo.name + "': " + buf;
    return res;
  }
  const bool less_agreement = best_fit.agreement < best_initial_fit.agreement - opt.agreement_tolerance;
  const bool no_gain = best_fit.agreement <= best_initial_fit.agreement;
  if (less_agreement || (no_gain && best_fit.fitness < best_initial_fit.fitness - opt.reject_tolerance)) {
    res.pose = best_initial;
    res.refined = false;
    res.offset = 0;
    char buf[160];
    std::snprintf(buf, sizeof buf, "refinement rejected: top-view agreement %.3f, fitness %.3f < initial %.3f, %.3f",
                  best_fit.agreement, best_fit.fitness, best_initial_fit.agreement, best_initial_fit.fitness);
    res.message = "landmark '" + demo.name + "': " + buf;
  } else {
    res.pose = best_pose;
    res.refined = true;
  }
  return res;
}

}  // namespace pbd::perception
