// Point-to-plane ICP, planar steps in closed form or with Ceres (see refinement.h).
#include "pbd/perception/refinement.h"

#include "pbd/perception/detail/nearest_index.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace pbd::perception {
namespace {

using detail::GridIndex;
using detail::NearestMemo;

// Residual of one correspondence, in the hypothesis frame (z = up): the point-to-plane
// distance n . e, plus (weight w) the in-plane part of e = R(yaw) p + t - q, which
// lets the edges of flat faces (a box's top) pull as well: in planar mode the top
// face alone says nothing about x, y, yaw through its normal. Analytic Jacobian (3
// parameters x, y, yaw; 4 residuals, row-major): autodiff's jets cost about as much as
// the rest of an ICP iteration here (profiled with perf on eval-localization, see
// perception/README.md).
struct PlanarTerm {
  Eigen::Vector3d p, q, n;
  double w;
  static constexpr int kResiduals = 4;
  // c, s: cos and sin of x[2] (the caller computes them once for all terms).
  void evaluate(const double* x, double c, double s, double* r, double* J) const {
    const Eigen::Vector3d e(c * p.x() - s * p.y() + x[0] - q.x(), s * p.x() + c * p.y() + x[1] - q.y(), p.z() - q.z());
    const double en = n.dot(e);
    r[0] = en;
    const Eigen::Vector3d t = w * (e - en * n);
    r[1] = t.x(), r[2] = t.y(), r[3] = t.z();
    if (!J) return;
    // de/dx: columns (1,0,0), (0,1,0), (-s px - c py, c px - s py, 0).
    Eigen::Matrix3d de;
    de << 1, 0, -s * p.x() - c * p.y(), 0, 1, c * p.x() - s * p.y(), 0, 0, 0;
    const Eigen::RowVector3d dn = n.transpose() * de;
    const Eigen::Matrix3d dt = w * (de - n * dn);
    for (int k = 0; k < 3; ++k) J[k] = dn[k];
    for (int row = 0; row < 3; ++row)
      for (int k = 0; k < 3; ++k) J[3 * (row + 1) + k] = dt(row, k);
  }
  // This term's part of the Gauss-Newton normal equations, H += W J^T J, g += W J^T r, with
  // W the Huber weight of its squared norm (weight()), without forming r and J. With
  // |n| = 1 and u = the yaw column of de/dx: J^T J = (1 - w^2) dn^T dn + w^2 de^T de and
  // J^T r = (1 - w^2) (n . e) dn^T + w^2 de^T e, |r|^2 = (n . e)^2 + w^2 (|e|^2 - (n . e)^2),
  // since (I - n n^T) is a projection; the same sums as from evaluate() (to rounding),
  // for about a third of the arithmetic.
  template <class Weight>
  void accumulate(const double* x, double c, double s, const Weight& weight, Eigen::Matrix3d& H,
                  Eigen::Vector3d& g) const {
    const double ex = c * p.x() - s * p.y() + x[0] - q.x(), ey = s * p.x() + c * p.y() + x[1] - q.y(), ez = p.z() - q.z();
    const double ux = -s * p.x() - c * p.y(), uy = c * p.x() - s * p.y();
    const double en = n.x() * ex + n.y() * ey + n.z() * ez;
    const double w2 = w * w;
    const double W = weight(en * en + w2 * (ex * ex + ey * ey + ez * ez - en * en));
    const Eigen::Vector3d dn(n.x(), n.y(), n.x() * ux + n.y() * uy);
    const double a = W * (1 - w2), b = W * w2;
    H.noalias() += a * dn * dn.transpose();
    H(0, 0) += b, H(1, 1) += b;
    H(0, 2) += b * ux, H(2, 0) += b * ux;
    H(1, 2) += b * uy, H(2, 1) += b * uy;
    H(2, 2) += b * (ux * ux + uy * uy);
    g += a * en * dn;
    g += b * Eigen::Vector3d(ex, ey, ux * ex + uy * ey);
  }
};

// Planar, with the in-plane part taken across the target's face border only: w m . e,
// m = the target point's edge direction (zero inside a face). Point-to-point in-plane
// pulls every point of a face to its nearest sample, so the two voxel lattices (the
// demonstration's and today's, turned against each other by the object's motion)
// lock onto each other; across borders only the outline pulls.
struct EdgeTerm {
  Eigen::Vector3d p, q, n, m;
  double w;
  static constexpr int kResiduals = 2;
  void evaluate(const double* x, double c, double s, double* r, double* J) const {
    const Eigen::Vector3d e(c * p.x() - s * p.y() + x[0] - q.x(), s * p.x() + c * p.y() + x[1] - q.y(), p.z() - q.z());
    r[0] = n.dot(e);
    r[1] = w * m.dot(e);
    if (!J) return;
    const Eigen::Vector3d dyaw(-s * p.x() - c * p.y(), c * p.x() - s * p.y(), 0);
    J[0] = n.x(), J[1] = n.y(), J[2] = n.dot(dyaw);
    J[3] = w * m.x(), J[4] = w * m.y(), J[5] = w * m.dot(dyaw);
  }
  // This term's part of the normal equations (see PlanarTerm::accumulate), from r and J.
  template <class Weight>
  void accumulate(const double* x, double c, double s, const Weight& weight, Eigen::Matrix3d& H,
                  Eigen::Vector3d& g) const {
    double r[kResiduals], J[3 * kResiduals];
    evaluate(x, c, s, r, J);
    const Eigen::Map<const Eigen::Matrix<double, kResiduals, 3, Eigen::RowMajor>> Jm(J);
    const Eigen::Map<const Eigen::Matrix<double, kResiduals, 1>> rv(r);
    const double W = weight(rv.squaredNorm());
    H.noalias() += W * Jm.transpose() * Jm;
    g.noalias() += W * Jm.transpose() * rv;
  }
};

// A planar term as a Ceres cost function (RefinementOptions::Solver::kCeres).
template <class Term>
class CeresTerm : public ceres::SizedCostFunction<Term::kResiduals, 3> {
 public:
  explicit CeresTerm(const Term& t) : t_(t) {}
  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const double* x = params[0];
    t_.evaluate(x, std::cos(x[2]), std::sin(x[2]), r, jac && jac[0] ? jac[0] : nullptr);
    return true;
  }

 private:
  Term t_;
};

// The planar increment x (x, y, yaw) minimizing sum_i huber(|r_i(x)|^2) over the terms, by
// Gauss-Newton with iteratively reweighted least squares: at most `iterations` steps of
// the 3x3 normal equations (J^T W J) dx = -J^T W r, W = the Huber weight of each term's
// squared norm s (1 up to scale^2, scale / sqrt(s) beyond: the derivative of Ceres'
// HuberLoss, so both minimize the same robust cost). Stops early when a step moves by
// less than 1e-12 (m or rad), or moves a model of radius `radius` by less than
// `step_tolerance` (translation + turn x radius; RefinementOptions::solver_step_tolerance,
// 0: never). False when the normal equations are singular at x = 0.
template <class Term>
bool solvePlanarGaussNewton(const std::vector<Term>& terms, double scale, int iterations, double step_tolerance,
                            double radius, double* x) {
  const double scale2 = scale * scale;
  const auto huberWeight = [&](double s) { return s <= scale2 ? 1.0 : scale / std::sqrt(s); };
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const double c = std::cos(x[2]), sn = std::sin(x[2]);
    for (const Term& t : terms) t.accumulate(x, c, sn, huberWeight, H, g);
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 1e-18).all()) return it > 0;
    const Eigen::Vector3d dx = ldlt.solve(-g);
    x[0] += dx[0], x[1] += dx[1], x[2] += dx[2];
    if (dx.cwiseAbs().maxCoeff() < 1e-12) break;
    if (std::hypot(dx[0], dx[1]) + std::abs(dx[2]) * radius < step_tolerance) break;
  }
  return true;
}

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
  // The cluster's top view: a grid over the cells its points `pts` fall in.
  TopView(const Pose& table_from, double cell, const std::vector<Eigen::Vector3d>& pts)
      : from_(table_from), inv_cell_(1.0 / cell) {
    std::int64_t x1 = 0, y1 = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3d l = from_ * pts[i];
      const std::int64_t ix = cellOf(l, 0), iy = cellOf(l, 1);
      if (i == 0) x0_ = x1 = ix, y0_ = y1 = iy;
      x0_ = std::min(x0_, ix), x1 = std::max(x1, ix), y0_ = std::min(y0_, iy), y1 = std::max(y1, iy);
    }
    if (!pts.empty()) nx_ = x1 - x0_ + 1, ny_ = y1 - y0_ + 1;
    top_.assign(static_cast<std::size_t>(nx_ * ny_), kEmpty);
    for (const auto& p : pts) add(p);
  }
  // An empty view on `grid`'s cells (a model placed on the cluster's grid: its cells outside
  // the cluster's have no common cell with it and are not kept).
  static TopView emptyLike(const TopView& grid) {
    TopView v = grid;
    std::fill(v.top_.begin(), v.top_.end(), kEmpty);
    return v;
  }
  void add(const Eigen::Vector3d& p) {
    const Eigen::Vector3d l = from_ * p;
    const std::int64_t ix = cellOf(l, 0) - x0_, iy = cellOf(l, 1) - y0_;
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return;
    double& z = top_[static_cast<std::size_t>(iy * nx_ + ix)];
    z = std::max(z, l.z());
  }
  // Cells both views (on one grid) have, and the fraction of them whose heights agree
  // within `tol`.
  static void compare(const TopView& a, const TopView& b, double tol, int* common, double* agreement) {
    int n = 0, agree = 0;
    for (std::size_t k = 0; k < a.top_.size(); ++k) {
      if (a.top_[k] == kEmpty || b.top_[k] == kEmpty) continue;
      ++n;
      if (std::abs(b.top_[k] - a.top_[k]) <= tol) ++agree;
    }
    *common = n;
    *agreement = n ? static_cast<double>(agree) / n : 0.0;
  }

 private:
  static constexpr double kEmpty = -std::numeric_limits<double>::infinity();
  std::int64_t cellOf(const Eigen::Vector3d& l, int axis) const {
    return static_cast<std::int64_t>(std::floor(l[axis] * inv_cell_));
  }
  Pose from_;
  double inv_cell_;
  // Cells [x0_, x0_ + nx_) x [y0_, y0_ + ny_), row-major; the highest point's height or kEmpty.
  std::int64_t x0_ = 0, y0_ = 0, nx_ = 0, ny_ = 0;
  std::vector<double> top_;
};

// Fitness of model pose P: the mean of the two inlier fractions, model points near
// the cluster and cluster points near the model, so that a pose that covers only part
// of what is seen, or overhangs it, scores lower. The RMSE is of the model's inliers.
// `model_index`: the tree of `model` (in the model's frame), which the cluster's points
// are looked up in brought into that frame (P^-1 q: distances are the same).
Fit evaluate(const std::vector<Eigen::Vector3d>& model, const GridIndex& model_index,
             const std::vector<Eigen::Vector3d>& full_model, const Pose& P, const GridIndex& index,
             const std::vector<Eigen::Vector3d>& target_sample, double inlier, const TopView& target_top,
             const RefinementOptions& opt) {
  Fit f;
  if (model.empty() || target_sample.empty()) return f;
  // The top view from every model point: a subsample's highest point per cell is not
  // the surface's.
  TopView model_top = TopView::emptyLike(target_top);
  for (const auto& p : full_model) model_top.add(P * p);
  TopView::compare(model_top, target_top, opt.top_view_tolerance, &f.common_cells, &f.agreement);
  int n = 0;
  double sum = 0;
  for (const auto& p : model) {
    double d2;
    if (index.nearest(P * p, inlier, &d2) >= 0) ++n, sum += d2;
  }
  const Pose Pinv = P.inverse();
  int m = 0;
  for (const auto& q : target_sample)
    if (model_index.anyWithin(Pinv * q, inlier)) ++m;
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

// PCA normals (smallest-eigenvalue direction of the points within `radius`; the sign
// is unknown and not needed: correspondences compare |n_model . n_target|) and, when
// asked, edge directions, computed for a point the first time it is asked for: ICP
// needs them only for the target points it matches, a fraction of a dense cluster.
// Isolated points (fewer than 5 neighbours) get `up`.
class NormalField {
 public:
  NormalField(const std::vector<Eigen::Vector3d>& pts, const GridIndex& index, const Eigen::Vector3d& up, double radius,
              bool edges, double edge_threshold)
      : pts_(pts), index_(index), up_(up), radius_(radius), edges_(edges), edge_threshold_(edge_threshold),
        normal_(pts.size(), up), edge_(edges ? pts.size() : 0, Eigen::Vector3d::Zero()), done_(pts.size(), 0) {}
  const Eigen::Vector3d& normal(int i) {
    if (!done_[i]) compute(i);
    return normal_[i];
  }
  const Eigen::Vector3d& edge(int i) {
    if (!done_[i]) compute(i);
    return edge_[i];
  }

 private:
  void compute(int i) {
    done_[i] = 1;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    int n = 0;
    index_.within(pts_[i], radius_, [&](int j) {
      c += pts_[j];
      s += pts_[j] * pts_[j].transpose();
      ++n;
    });
    if (n < 5) return;
    c /= n;
    const Eigen::Matrix3d cov = s / n - c * c.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    normal_[i] = es.eigenvectors().col(0);
    if (!edges_) return;
    // Edge direction: the point's offset from its neighbourhood's centroid, in the
    // surface's tangent plane. Inside a face it is ~0 (noise); on a face's border the
    // neighbourhood is a half disc whose centroid lies 4r/(3 pi) ~ 0.42 r inside, so the
    // offset points outward, across the border.
    Eigen::Vector3d off = pts_[i] - c;
    off -= off.dot(normal_[i]) * normal_[i];
    if (off.norm() > edge_threshold_ * radius_) edge_[i] = off.normalized();
  }
  const std::vector<Eigen::Vector3d>& pts_;
  const GridIndex& index_;
  Eigen::Vector3d up_;
  double radius_;
  bool edges_;
  double edge_threshold_;
  std::vector<Eigen::Vector3d> normal_, edge_;
  std::vector<char> done_;
};

}  // namespace

// The demonstration model as ICP uses it (landmark frame, z = the table normal).
struct detail::IcpModel {
  std::vector<Eigen::Vector3d> full;          // every model point (top views, normals)
  std::vector<Eigen::Vector3d> fit;           // the fitness subsample (a deterministic stride)
  std::vector<Eigen::Vector3d> fit_normals;   // their normals
  std::unique_ptr<const GridIndex> fit_index;  // a tree of `fit` (set once the model is in place)
  std::vector<Eigen::Vector3d> icp, icp_normals;  // ICP's points at the final distance
  double radius = 0;                          // the fitness subsample's reach from the origin
  bool round = false;                         // a surface of revolution (roundAxis)
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // then a point of its axis (z = 0)
  RefinementOptions shaped_by;                // the options it was prepared with
};

namespace {

using detail::IcpModel;

// Whether the model is round about a vertical axis (RefinementOptions::round_axis_tolerance),
// and where that axis is (*axis, z = 0). On a surface of revolution every normal meets the
// axis, so seen from above the normal lines of the side points (normal within 45 deg of the
// table plane) pass through one point: the c minimizing sum_i |Q_i (c - p_i)|^2, Q_i = I -
// h_i h_i^T with h_i the normal's horizontal direction, solves (sum Q_i) c = sum Q_i p_i.
// On a box they do not: the lines of one face are parallel and a face's width apart, so
// their RMS distance from c is about width / sqrt(12), a third of the distance to the
// face, against the normals' noise on a round object. The smaller eigenvalue of sum Q_i
// over n is the spread of the normal directions (0 for one flat face, whose lines fix no
// point; 0.18 for a quarter of a circle seen): at least kMinSpread.
bool roundAxis(const std::vector<Eigen::Vector3d>& pts, const std::vector<Eigen::Vector3d>& normals, double tolerance,
               Eigen::Vector3d* axis) {
  constexpr int kMinSidePoints = 20;
  constexpr double kMinSpread = 0.05;
  if (!(tolerance > 0)) return false;
  const double side = std::sin(M_PI / 4);
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> lines;  // point, horizontal normal direction
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d h = normals[i].head<2>();
    if (h.norm() < side) continue;
    const Eigen::Vector2d u = h.normalized();
    const Eigen::Matrix2d Q = Eigen::Matrix2d::Identity() - u * u.transpose();
    A += Q, b += Q * pts[i].head<2>();
    lines.emplace_back(pts[i].head<2>(), u);
  }
  const int n = static_cast<int>(lines.size());
  if (n < kMinSidePoints) return false;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(A);
  if (es.eigenvalues()[0] < kMinSpread * n) return false;
  const Eigen::Vector2d c = A.ldlt().solve(b);
  double off2 = 0, reach = 0;
  for (const auto& [p, u] : lines) {
    const Eigen::Vector2d d = c - p;
    const double along = d.dot(u);
    off2 += d.squaredNorm() - along * along;
    reach += d.norm();
  }
  const double rms = std::sqrt(off2 / n);
  reach /= n;
  if (!(reach > 0) || rms > tolerance * reach) return false;
  *axis = Eigen::Vector3d(c.x(), c.y(), 0);
  return true;
}

// ICP's own model points: the fitness subsample, or (planar, keep_constraining_points)
// that subsample plus every point on a side face or a face border of the full model.
// The model's own frame has z = the table normal, so a point with too few neighbours for
// PCA gets that normal.
IcpModel prepareModel(const Landmark& demo, const RefinementOptions& opt) {
  IcpModel m;
  m.shaped_by = opt;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const std::size_t stride = std::max<std::size_t>(1, demo.points.size() / static_cast<std::size_t>(opt.max_model_points));
  for (std::size_t i = 0; i < demo.points.size(); i += stride) m.fit.push_back(demo.points[i].cast<double>());
  m.full.reserve(demo.points.size());
  for (const auto& p : demo.points) m.full.push_back(p.cast<double>());
  for (const auto& p : m.fit) m.radius = std::max(m.radius, p.norm());
  // Model normals from the full demonstration cloud (the subsample is too sparse).
  const GridIndex full_index(m.full);
  const bool keep = opt.planar && opt.keep_constraining_points && stride > 1;
  NormalField normals(m.full, full_index, up, opt.normal_radius, keep, opt.edge_threshold);
  m.fit_normals.reserve(m.fit.size());
  for (std::size_t i = 0; i < m.fit.size(); ++i) m.fit_normals.push_back(normals.normal(static_cast<int>(i * stride)));
  if (!keep) {
    m.icp = m.fit, m.icp_normals = m.fit_normals;
    m.round = opt.planar && roundAxis(m.icp, m.icp_normals, opt.round_axis_tolerance, &m.axis);
    return m;
  }
  // In planar mode the top face's interior constrains neither x, y nor yaw (its
  // point-to-plane part is blind to them, its in-plane part only locks the two voxel
  // lattices); side faces (normal within 45 deg of the table plane) and borders carry the yaw.
  const double side = std::cos(M_PI / 4);
  const auto constraining = [&](std::size_t i) {
    const int k = static_cast<int>(i);
    return i % stride != 0 && (std::abs(normals.normal(k).z()) < side || normals.edge(k).squaredNorm() > 0);
  };
  // Beyond max_constraining_points, a deterministic stride over them.
  std::size_t n_constraining = 0;
  for (std::size_t i = 0; i < m.full.size(); ++i) n_constraining += constraining(i);
  const std::size_t cstride =
      opt.max_constraining_points > 0
          ? std::max<std::size_t>(1, (n_constraining + opt.max_constraining_points - 1) /
                                         static_cast<std::size_t>(opt.max_constraining_points))
          : 1;
  for (std::size_t i = 0, c = 0; i < m.full.size(); ++i)
    if (i % stride == 0 || (constraining(i) && c++ % cstride == 0))
      m.icp.push_back(m.full[i]), m.icp_normals.push_back(normals.normal(static_cast<int>(i)));
  m.round = roundAxis(m.icp, m.icp_normals, opt.round_axis_tolerance, &m.axis);
  return m;
}

// The cluster seen now.
struct IcpTarget {
  const std::vector<Eigen::Vector3d>& pts;
  const GridIndex& index;
  NormalField& normals;
};

// The increment D (on the right of P) that one ICP iteration solves, from its
// correspondences (model point p, target point q and normal n, and the target's edge
// direction m, all in P's frame). `radius`: the model's (IcpModel::radius). False: the
// solve failed.
struct Correspondence {
  Eigen::Vector3d p, q, n, m;
  double w;
};
bool solveIncrement(const std::vector<Correspondence>& cs, const RefinementOptions& opt, double radius, Pose* D,
                    double* dt, double* dr) {
  double x[6] = {0, 0, 0, 0, 0, 0};
  if (opt.planar && opt.solver == RefinementOptions::Solver::kGaussNewton) {
    bool ok;
    if (opt.edge_in_plane) {
      std::vector<EdgeTerm> terms;
      terms.reserve(cs.size());
      for (const auto& c : cs) terms.push_back({c.p, c.q, c.n, c.m, c.w});
      ok = solvePlanarGaussNewton(terms, opt.loss_scale, opt.solver_iterations, opt.solver_step_tolerance, radius, x);
    } else {
      std::vector<PlanarTerm> terms;
      terms.reserve(cs.size());
      for (const auto& c : cs) terms.push_back({c.p, c.q, c.n, c.w});
      ok = solvePlanarGaussNewton(terms, opt.loss_scale, opt.solver_iterations, opt.solver_step_tolerance, radius, x);
    }
    if (!ok) return false;
  } else {
    // One loss object for every residual (owned here, not by the problem): allocating one
    // per correspondence showed in the profile.
    ceres::HuberLoss huber(opt.loss_scale);
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (const auto& c : cs) {
      ceres::CostFunction* cost;
      if (!opt.planar)
        cost = new ceres::AutoDiffCostFunction<FullResidual, 1, 6>(new FullResidual(c.p, c.q, c.n));
      else if (opt.edge_in_plane)
        cost = new CeresTerm<EdgeTerm>(EdgeTerm{c.p, c.q, c.n, c.m, c.w});
      else
        cost = new CeresTerm<PlanarTerm>(PlanarTerm{c.p, c.q, c.n, c.w});
      problem.AddResidualBlock(cost, &huber, x);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = opt.solver_iterations;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
  }
  *D = Pose::Identity();
  if (opt.planar) {
    *D = makePose(x[0], x[1], 0, 0, 0, x[2]);
    *dt = std::hypot(x[0], x[1]);
    *dr = std::abs(x[2]);
  } else {
    const Eigen::Vector3d aa(x[0], x[1], x[2]);
    if (aa.norm() > 0) D->linear() = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
    D->translation() = Eigen::Vector3d(x[3], x[4], x[5]);
    *dt = D->translation().norm();
    *dr = aa.norm();
  }
  return true;
}

// ICP of one hypothesis from P0. Coarse to fine: the correspondence distance halves (down
// to the final one) only once ICP has converged at the current distance. A fixed
// schedule that shrinks with the iteration count cuts off the correspondences a
// hypothesis still far off in a weakly constrained direction needs, and leaves it
// stalled a few mm off (which is how a correct hypothesis once lost to a half-turned one
// on an asymmetric object). With coarse_subsample the coarse distances use the fitness
// subsample only (they only bring the pose into the final distance's basin).
// How far one increment D (translation dt, turn dr) moved the model, for the convergence
// test (RefinementOptions::convergence_displacement): translation + turn x the model's
// radius; for a round model, how far it moved the model's axis (the turn about the axis
// leaves a surface of revolution where it is), over kRoundAxisShare: the axis is held to a
// tenth of the limit. On seed 7 (the tuning set, 836 object views; docs/latency.md) the
// axis held to the limit itself stopped round objects after a median 7 iterations and put
// their position errors up (cups' median 0.157 -> 0.185 mm); held to a tenth, 0.144 mm.
constexpr double kRoundAxisShare = 0.1;
double stepDisplacement(const IcpModel& model, const Pose& D, double dt, double dr) {
  if (!model.round) return dt + dr * model.radius;
  return (D * model.axis - model.axis).head<2>().norm() / kRoundAxisShare;
}

struct IcpRun {
  Pose P;
  int iterations = 0, correspondences = 0;
};
enum class IcpStages { kAll, kCoarse, kFinal };
IcpRun runIcp(const Pose& P0, const IcpModel& model, IcpTarget& target, const RefinementOptions& opt,
              IcpStages stages = IcpStages::kAll, int max_iterations = -1) {
  const double min_normal_dot = std::cos(opt.max_normal_angle_deg * M_PI / 180.0);
  IcpRun run;
  run.P = P0;
  Pose& P = run.P;
  int it = 0;
  double maxd = stages == IcpStages::kFinal ? opt.final_correspondence_distance : opt.initial_correspondence_distance;
  if (max_iterations < 0) max_iterations = opt.max_iterations;
  std::vector<Correspondence> cs;
  int at_distance = 0;
  // Each model point's last match (per point list): reused while it must still be the
  // nearest, else the next search starts bounded by it.
  NearestMemo memo_fit(model.fit.size()), memo_icp(model.icp.size());
  // The candidates of NearestMemo pay only once the steps are small: a model point keeps
  // its nearest target point while it has moved less than about half the spacing of the
  // cluster's points; while the last step moved the model by more than kCandidateStep, each
  // point is searched for plainly. On the real D435 views (docs/latency.md, 2026-12-25)
  // k-nearest searches at every step made the ICP 20% slower; 0.5 mm was the one value
  // tried. Either search gives the same answer.
  constexpr double kCandidateStep = 0.5e-3;
  bool keep_candidates = false;
  for (; it < max_iterations; ++it) {
    const bool final_distance = maxd <= opt.final_correspondence_distance;
    if (final_distance && stages == IcpStages::kCoarse) break;
    const bool coarse = opt.coarse_subsample && !final_distance;
    const std::vector<Eigen::Vector3d>& pts = coarse ? model.fit : model.icp;
    const std::vector<Eigen::Vector3d>& pts_normals = coarse ? model.fit_normals : model.icp_normals;
    NearestMemo& memo = coarse ? memo_fit : memo_icp;
    // Work in P's frame: the solved increment is applied on the right.
    const Pose Pinv = P.inverse();
    const double w = opt.final_point_to_point_weight >= 0 && final_distance ? opt.final_point_to_point_weight
                                                                              : opt.point_to_point_weight;
    cs.clear();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3d& p = pts[i];
      double d2;
      const int j = keep_candidates ? memo.nearest(target.index, i, P * p, maxd, &d2)
                                    : memo.nearestOnce(target.index, i, P * p, maxd, &d2);
      if (j < 0) continue;
      // A model point on a face the camera does not see now is matched to the nearest
      // point of another face (a side to the top's edge): its normal tells.
      const Eigen::Vector3d& nt = target.normals.normal(j);
      if (std::abs((P.linear() * pts_normals[i]).dot(nt)) < min_normal_dot) continue;
      Correspondence c;
      c.p = p;
      c.q = Pinv * target.pts[j];
      c.n = Pinv.linear() * nt;
      if (opt.symmetric_normals) {
        // Model normal in P's frame is pts_normals[i] (the increment acts on the right).
        const Eigen::Vector3d nm = c.n.dot(pts_normals[i]) < 0 ? Eigen::Vector3d(-pts_normals[i]) : pts_normals[i];
        c.n = (c.n + nm).normalized();
      }
      c.m = opt.planar && opt.edge_in_plane ? Eigen::Vector3d(Pinv.linear() * target.normals.edge(j))
                                            : Eigen::Vector3d::Zero();
      c.w = w;
      cs.push_back(c);
    }
    if (cs.size() < 10) break;
    run.correspondences = static_cast<int>(cs.size());
    Pose D;
    double dt, dr;
    if (!solveIncrement(cs, opt, model.radius, &D, &dt, &dr)) break;
    P = P * D;
    keep_candidates = dt + dr * model.radius < kCandidateStep;
    ++at_distance;
    const double limit = !final_distance && opt.coarse_convergence_displacement > 0 ? opt.coarse_convergence_displacement
                                                                                   : opt.convergence_displacement;
    const bool converged = (limit > 0 ? stepDisplacement(model, D, dt, dr) < limit
                                      : dt < opt.convergence_translation && dr < opt.convergence_rotation) ||
                           (!final_distance && opt.coarse_max_iterations > 0 && at_distance >= opt.coarse_max_iterations);
    if (converged) {
      at_distance = 0;
      if (final_distance) {
        ++it;
        break;
      }
      maxd = std::max(opt.final_correspondence_distance, 0.5 * maxd);
    }
  }
  run.iterations = it;
  return run;
}

// The table frame of the top views: z = up, origin at the current box.
Pose topViewFrame(const Pose& current_box, const Eigen::Vector3d& up) {
  Pose table_frame = Pose::Identity();
  Eigen::Vector3d x = current_box.linear().col(0) - current_box.linear().col(0).dot(up) * up;
  if (x.norm() < 1e-6) x = up.unitOrthogonal();
  x.normalize();
  table_frame.linear().col(0) = x;
  table_frame.linear().col(1) = up.cross(x);
  table_frame.linear().col(2) = up;
  table_frame.translation() = current_box.translation();
  return table_frame;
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
  if (solver_iterations < 1) return fail("solver_iterations must be >= 1");
  if (!(solver_step_tolerance >= 0)) return fail("solver_step_tolerance must be >= 0 (0: every solver step)");
  if (!std::isfinite(screen_fitness_margin)) return fail("screen_fitness_margin must be finite (<= 0: no screening)");
  if (!std::isfinite(prune_fitness_margin)) return fail("prune_fitness_margin must be finite (<= 0: no pruning)");
  if (!std::isfinite(coarse_convergence_displacement))
    return fail("coarse_convergence_displacement must be finite (<= 0: convergence_displacement)");
  if (coarse_max_iterations < 0) return fail("coarse_max_iterations must be >= 0 (0: no limit)");
  if (!std::isfinite(round_axis_tolerance)) return fail("round_axis_tolerance must be finite (<= 0: no round models)");
  if (std::string turn_why; !turn_cue.IsValid(&turn_why)) return fail(turn_why.c_str());
  return true;
}

RefinementModel RefinementModel::prepare(const Landmark& demo, const RefinementOptions& options, std::string* why) {
  RefinementModel m;
  std::string reason;
  if (!options.IsValid(&reason)) {
    if (why) *why = reason;
    return m;
  }
  if (demo.points.size() < 10) {
    if (why)
      *why = "too few points to refine landmark '" + demo.name + "' (model " + std::to_string(demo.points.size()) + ")";
    return m;
  }
  auto model = std::make_shared<IcpModel>(prepareModel(demo, options));
  // The tree refers to the points it indexes: built where they stay.
  model->fit_index = std::make_unique<const GridIndex>(model->fit);
  m.model_ = std::move(model);
  return m;
}

bool RefinementModel::preparedFor(const RefinementOptions& o) const {
  if (!model_) return false;
  const RefinementOptions& s = model_->shaped_by;
  return s.planar == o.planar && s.max_model_points == o.max_model_points && s.normal_radius == o.normal_radius &&
         s.keep_constraining_points == o.keep_constraining_points &&
         s.max_constraining_points == o.max_constraining_points && s.edge_threshold == o.edge_threshold &&
         s.round_axis_tolerance == o.round_axis_tolerance;
}

std::size_t RefinementModel::points() const { return model_ ? model_->full.size() : 0; }
std::size_t RefinementModel::icpPoints() const { return model_ ? model_->icp.size() : 0; }
bool RefinementModel::round() const { return model_ && model_->round; }

RefinementResult refineLandmark(const Landmark& demo, const Pose& current_box, const Eigen::Vector3d& current_dims,
                                const std::vector<Eigen::Vector3f>& target, const Eigen::Vector3d& up,
                                double table_offset, double demo_height, const RefinementOptions& opt) {
  return refineLandmark(RefinementModel(), demo, current_box, current_dims, target, up, table_offset, demo_height, opt);
}

namespace {

// One yaw hypothesis: where ICP starts and how that start scores.
struct Hypothesis {
  int index = 0;
  Pose start;
  Fit start_fit;
  int iterations = 0;  // ICP iterations that led to `start` (0: the box found now, turned)
};

// The hypotheses worth the full solve (RefinementOptions::screen_fitness_margin): those
// whose start fits nearly as well as the best start, or agrees clearly better from above.
// The others are returned in *screened_out.
std::vector<Hypothesis> screenHypotheses(const std::vector<Hypothesis>& all, const RefinementOptions& opt,
                                         std::vector<Hypothesis>* screened_out) {
  if (opt.screen_fitness_margin <= 0 || all.size() < 2) return all;
  const Hypothesis& fittest = *std::max_element(all.begin(), all.end(), [](const Hypothesis& a, const Hypothesis& b) {
    return a.start_fit.fitness < b.start_fit.fitness;
  });
  std::vector<Hypothesis> kept;
  for (const Hypothesis& h : all) {
    const bool fits = h.start_fit.fitness >= fittest.start_fit.fitness - opt.screen_fitness_margin;
    // Agreement decides before the fitness (better()): a start that agrees better from
    // above than the fittest one by more than its noise is kept whatever its fitness.
    const bool agrees = h.start_fit.agreement > fittest.start_fit.agreement + opt.agreement_tolerance;
    (fits || agrees ? kept : *screened_out).push_back(h);
  }
  return kept;
}

// The hypotheses worth the final distance (RefinementOptions::prune_fitness_margin): each
// is refined at the coarse distances; those that moved too far (max_offset; counted in
// *far) or whose coarse fit is clearly worse than the best one's (a top-view agreement
// lower by more than agreement_tolerance, which better() ranks below whatever the fitness,
// or a fitness lower by more than the margin; counted in *pruned) stop there. The others
// are returned starting at their coarse pose.
template <class Score, class Eligible>
std::vector<Hypothesis> prunedAtCoarse(const std::vector<Hypothesis>& hyps, const IcpModel& model, IcpTarget& target,
                                       const Score& score, const Eligible& eligible, const RefinementOptions& opt,
                                       int* far, int* pruned) {
  std::vector<Hypothesis> coarse;
  for (const Hypothesis& h : hyps) {
    const IcpRun run = runIcp(h.start, model, target, opt, IcpStages::kCoarse);
    if (!eligible(run.P)) {
      ++*far;
      continue;
    }
    Hypothesis c = h;
    c.start = run.P, c.start_fit = score(run.P), c.iterations = run.iterations;
    coarse.push_back(c);
  }
  if (coarse.empty()) return coarse;
  const Hypothesis* best = &coarse[0];
  for (const Hypothesis& c : coarse)
    if (better(c.start_fit, best->start_fit, opt.agreement_tolerance)) best = &c;
  std::vector<Hypothesis> kept;
  for (const Hypothesis& c : coarse) {
    const bool worse = c.start_fit.agreement < best->start_fit.agreement - opt.agreement_tolerance ||
                       c.start_fit.fitness < best->start_fit.fitness - opt.prune_fitness_margin;
    if (worse)
      ++*pruned;
    else
      kept.push_back(c);
  }
  return kept;
}

// What is seen now, as every hypothesis's ICP and score use it: the cluster's points (in
// double), a stride subsample for the fitness (max_model_points), the k-d tree, the
// normals (computed once per point when first matched, shared by all hypotheses), the
// top view in the table frame at the box found now. Built once per call.
class CurrentView {
 public:
  CurrentView(const std::vector<Eigen::Vector3f>& target_f, const Pose& current_box, const Eigen::Vector3d& up,
              const RefinementOptions& opt)
      : pts_(toDouble(target_f)), sample_(strideSample(pts_, opt.max_model_points)), index_(pts_),
        normals_(pts_, index_, up, opt.normal_radius, opt.planar && opt.edge_in_plane, opt.edge_threshold),
        icp_{pts_, index_, normals_}, table_from_(topViewFrame(current_box, up).inverse()),
        top_(table_from_, opt.top_view_cell, pts_), opt_(opt) {}
  CurrentView(const CurrentView&) = delete;
  CurrentView& operator=(const CurrentView&) = delete;
  IcpTarget& icpTarget() { return icp_; }
  // The fit of the model placed at P (see evaluate()).
  Fit score(const IcpModel& model, const Pose& P) const {
    return evaluate(model.fit, *model.fit_index, model.full, P, index_, sample_, opt_.inlier_distance, top_, opt_);
  }
  // The top-view agreement of the model placed at P at another height tolerance (the turn
  // cue's, turn_cue.h).
  double agreementAt(const IcpModel& model, const Pose& P, double tolerance) const {
    TopView model_top = TopView::emptyLike(top_);
    for (const auto& p : model.full) model_top.add(P * p);
    int common = 0;
    double agreement = 0;
    TopView::compare(model_top, top_, tolerance, &common, &agreement);
    return agreement;
  }

 private:
  static std::vector<Eigen::Vector3d> toDouble(const std::vector<Eigen::Vector3f>& v) {
    std::vector<Eigen::Vector3d> out;
    out.reserve(v.size());
    for (const auto& q : v) out.push_back(q.cast<double>());
    return out;
  }
  static std::vector<Eigen::Vector3d> strideSample(const std::vector<Eigen::Vector3d>& v, int n) {
    std::vector<Eigen::Vector3d> out;
    const std::size_t stride = std::max<std::size_t>(1, v.size() / static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < v.size(); i += stride) out.push_back(v[i]);
    return out;
  }
  const std::vector<Eigen::Vector3d> pts_;
  const std::vector<Eigen::Vector3d> sample_;
  const GridIndex index_;
  NormalField normals_;
  IcpTarget icp_;
  const Pose table_from_;
  TopView top_;
  const RefinementOptions& opt_;
};

// Where the hypotheses start: the box found now, at the demonstration's height above the
// table in planar mode, turned by every yaw its footprint cannot tell apart (a half turn,
// quarter turns when the demonstration's or today's footprint is near square), each
// scored at its start. Hypothesis 0 is the box itself.
std::vector<Hypothesis> startingHypotheses(const Landmark& demo, const Pose& current_box,
                                           const Eigen::Vector3d& current_dims, const Eigen::Vector3d& up,
                                           double table_offset, double demo_height, const IcpModel& model,
                                           const CurrentView& view, const RefinementOptions& opt) {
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
  std::vector<Hypothesis> all;
  for (int h = 0; h < nyaw; ++h) {
    Hypothesis hyp;
    hyp.index = h;
    hyp.start = base * makePose(0, 0, 0, 0, 0, h * 2 * M_PI / nyaw);
    hyp.start_fit = view.score(model, hyp.start);
    all.push_back(hyp);
  }
  return all;
}

// The best start by better(); the first on ties. `all` is not empty.
const Hypothesis& bestStart(const std::vector<Hypothesis>& all, double tol) {
  const Hypothesis* best = &all[0];
  for (const Hypothesis& h : all)
    if (better(h.start_fit, best->start_fit, tol)) best = &h;
  return *best;
}

// A round model's yaw hypotheses (RefinementOptions::round_axis_tolerance) are the same
// object turned about its axis: of `hyps` (not empty), the best start (bestStart) alone;
// the others go to the front of *rest, tried only when that one moves too far.
std::vector<Hypothesis> oneOfEquivalent(const std::vector<Hypothesis>& hyps, const RefinementOptions& opt,
                                        std::vector<Hypothesis>* rest) {
  if (hyps.size() < 2) return hyps;
  const Hypothesis& chosen = bestStart(hyps, opt.agreement_tolerance);
  std::vector<Hypothesis> others;
  for (const Hypothesis& h : hyps)
    if (&h != &chosen) others.push_back(h);
  rest->insert(rest->begin(), others.begin(), others.end());
  return {chosen};
}

// The best eligible refined hypothesis (none: have = false).
struct BestFit {
  bool have = false;
  Fit fit;
  Pose pose = Pose::Identity();
  int hypothesis = 0, iterations = 0, correspondences = 0;
  double offset = 0;
  bool turned = false;  // chosen by the turn cue over the fit better() preferred
};

// Where a refined pose may end (RefinementOptions::max_offset): within max_move of the box
// found now, in the table plane. The box centre moves from the object-fixed place by up to
// half of what the view hides, so a move that large is plausible: half the change of the
// footprint's extent (demonstration box against the box now, per side), plus max_offset
// for noise.
struct Eligibility {
  Eligibility(const Landmark& demo, const Pose& current_box, const Eigen::Vector3d& current_dims,
              const Eigen::Vector3d& up, const RefinementOptions& opt)
      : origin(current_box.translation()), up(up), guard(opt.max_offset > 0),
        max_move(opt.max_offset + 0.5 * std::hypot(demo.dimensions.x() - current_dims.x(),
                                                   demo.dimensions.y() - current_dims.y())) {}
  double offset(const Pose& P) const {
    const Eigen::Vector3d moved = P.translation() - origin;
    return (moved - moved.dot(up) * up).norm();
  }
  bool operator()(const Pose& P) const { return !guard || offset(P) <= max_move; }
  Eigen::Vector3d origin, up;
  bool guard;
  double max_move;
};

// The hook of the turn cue (turn_cue.h): among the refined hypotheses within its reach
// (TurnCueOptions::max_offset_factor times the guard), one about a half turn from *best that
// the fine top view prefers replaces it.
void preferTurn(const std::vector<BestFit>& fits, const IcpModel& model, const CurrentView& view,
                const Eigen::Vector3d& up, const RefinementOptions& opt, BestFit* best) {
  std::vector<TurnCandidate> candidates;
  int at = -1;
  for (const BestFit& f : fits) {
    if (f.hypothesis == best->hypothesis) at = static_cast<int>(candidates.size());
    candidates.push_back({f.pose, view.agreementAt(model, f.pose, opt.turn_cue.height_tolerance)});
  }
  const int chosen = preferByTurnCue(candidates, at, up, opt.turn_cue);
  if (chosen != at) *best = fits[static_cast<std::size_t>(chosen)], best->turned = true;
}

// ICP of each hypothesis, screened in first (screen_fitness_margin); when none of them
// ends eligible, the screened-out ones too. With prune_fitness_margin, the hypotheses run
// the coarse distances first and only the unpruned go on (prunedAtCoarse). Counts the
// solved and far hypotheses into *res.
BestFit solveHypotheses(const std::vector<Hypothesis>& all, const IcpModel& model, CurrentView& view,
                        const Eligibility& eligible, const RefinementOptions& opt, RefinementResult* res) {
  BestFit best;
  std::vector<BestFit> fits;  // the refined hypotheses within the turn cue's reach
  const auto consider = [&](const Hypothesis& hyp, const IcpRun& run) {
    const Fit f = view.score(model, run.P);
    BestFit candidate;
    candidate.have = true;
    candidate.offset = eligible.offset(run.P);
    candidate.fit = f, candidate.pose = run.P;
    candidate.hypothesis = hyp.index, candidate.iterations = run.iterations, candidate.correspondences = run.correspondences;
    // The turn cue may look farther than the guard (TurnCueOptions::max_offset_factor).
    if (opt.turn_cue.enabled && (!eligible.guard || candidate.offset <= opt.turn_cue.max_offset_factor * eligible.max_move))
      fits.push_back(candidate);
    if (!eligible(run.P)) {
      ++res->far_hypotheses;
      return;
    }
    if (!best.have || better(f, best.fit, opt.agreement_tolerance)) best = candidate;
  };
  const auto score = [&](const Pose& P) { return view.score(model, P); };
  int pruned = 0;
  const auto solve = [&](const std::vector<Hypothesis>& hyps) {
    res->solved_hypotheses += static_cast<int>(hyps.size());
    if (opt.prune_fitness_margin <= 0 || hyps.size() < 2) {
      for (const Hypothesis& hyp : hyps) consider(hyp, runIcp(hyp.start, model, view.icpTarget(), opt));
      return;
    }
    for (const Hypothesis& hyp :
         prunedAtCoarse(hyps, model, view.icpTarget(), score, eligible, opt, &res->far_hypotheses, &pruned)) {
      IcpRun run = runIcp(hyp.start, model, view.icpTarget(), opt, IcpStages::kFinal, opt.max_iterations - hyp.iterations);
      run.iterations += hyp.iterations;
      consider(hyp, run);
    }
  };
  std::vector<Hypothesis> screened_out;
  std::vector<Hypothesis> first;
  if (opt.turn_cue.enabled) {
    // The turn cue compares refined turns, so with it every hypothesis is refined.
    first = all;
  } else {
    first = screenHypotheses(all, opt, &screened_out);
    if (model.round) first = oneOfEquivalent(first, opt, &screened_out);
  }
  solve(first);
  if (!best.have) solve(screened_out);
  if (best.have && opt.turn_cue.enabled) preferTurn(fits, model, view, eligible.up, opt, &best);
  return best;
}

// The outcome: the best refined pose unless it scores worse than the best start (less
// top-view agreement beyond its tolerance, or no gain in agreement and a fitness lower by
// more than reject_tolerance), or no hypothesis was eligible; then the best start.
void decide(const BestFit& best, const Hypothesis& start, const Eligibility& eligible, const std::string& name,
            const RefinementOptions& opt, RefinementResult* res) {
  res->initial_fitness = start.start_fit.fitness;
  res->initial_rmse = start.start_fit.rmse;
  res->initial_agreement = start.start_fit.agreement;
  res->fitness = best.fit.fitness;
  res->rmse = best.fit.rmse;
  res->agreement = best.fit.agreement;
  res->pose = start.start;
  res->refined = false;
  char buf[200];
  if (!best.have) {
    res->rejected_far = true;
    std::snprintf(buf, sizeof buf,
                  "refinement rejected: every hypothesis moved the landmark more than %.1f mm from the box found now "
                  "(max_offset %.1f mm + half the change of the box's extent)",
                  1000 * eligible.max_move, 1000 * opt.max_offset);
    res->message = "landmark '" + name + "': " + buf;
    return;
  }
  res->best_hypothesis = best.hypothesis;
  res->iterations = best.iterations;
  res->correspondences = best.correspondences;
  const Fit& initial = start.start_fit;
  const bool less_agreement = best.fit.agreement < initial.agreement - opt.agreement_tolerance;
  const bool no_gain = best.fit.agreement <= initial.agreement;
  if (less_agreement || (no_gain && best.fit.fitness < initial.fitness - opt.reject_tolerance)) {
    std::snprintf(buf, sizeof buf, "refinement rejected: top-view agreement %.3f, fitness %.3f < initial %.3f, %.3f",
                  best.fit.agreement, best.fit.fitness, initial.agreement, initial.fitness);
    res->message = "landmark '" + name + "': " + buf;
    return;
  }
  res->pose = best.pose;
  res->refined = true;
  res->offset = best.offset;
}

}  // namespace

RefinementResult refineLandmark(const RefinementModel& prepared, const Landmark& demo, const Pose& current_box,
                                const Eigen::Vector3d& current_dims, const std::vector<Eigen::Vector3f>& target_f,
                                const Eigen::Vector3d& up_in, double table_offset, double demo_height,
                                const RefinementOptions& opt) {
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
  const RefinementModel own = prepared.preparedFor(opt) ? RefinementModel() : RefinementModel::prepare(demo, opt);
  const IcpModel& model = (own.empty() ? prepared : own).data();
  CurrentView view(target_f, current_box, up, opt);
  const std::vector<Hypothesis> all =
      startingHypotheses(demo, current_box, current_dims, up, table_offset, demo_height, model, view, opt);
  res.hypotheses = static_cast<int>(all.size());
  res.round_model = model.round;
  const Eligibility eligible(demo, current_box, current_dims, up, opt);
  const BestFit best = solveHypotheses(all, model, view, eligible, opt, &res);
  // A fit the turn cue chose is weighed against its own turn's start: the best start by
  // better() is the turn the cue overruled.
  const Hypothesis& start = best.turned ? all[static_cast<std::size_t>(best.hypothesis)]
                                        : bestStart(all, opt.agreement_tolerance);
  decide(best, start, eligible, demo.name, opt, &res);
  return res;
}

}  // namespace pbd::perception
