// pbd/perception/detail/nearest_index.h -- the nearest-neighbour searches of the ICP
// (refinement.cpp): a static 3-d tree over a cluster's points, and the reuse of each
// model point's last answer while it must still be the answer. Not a public interface:
// it is a header so that tests/perception/nearest_index_test.cpp can check it.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace pbd::perception::detail {

// A static 3-d tree (median splits over an index array) for nearest-neighbour and
// radius queries on a few thousand points. The points are copied in tree order (node k
// at position k), so a query reads memory near where it already is instead of through
// the index array.
class GridIndex {
 public:
  explicit GridIndex(const std::vector<Eigen::Vector3d>& pts) : pts_(pts), idx_(pts.size()), axis_(pts.size(), 0) {
    for (std::size_t i = 0; i < idx_.size(); ++i) idx_[i] = static_cast<int>(i);
    build(0, static_cast<int>(idx_.size()));
    node_.resize(idx_.size());
    for (std::size_t k = 0; k < idx_.size(); ++k) node_[k] = pts_[idx_[k]];
  }
  // Index of the nearest point within `radius`, or -1.
  int nearest(const Eigen::Vector3d& q, double radius, double* dist2) const { return nearest(q, radius, -1, dist2); }
  // The same, the search bounded from the start by the distance to point `hint` (when
  // within the radius; -1: none): a point near the answer (last iteration's match) prunes
  // most of the tree at once. The answer is the same nearest point.
  int nearest(const Eigen::Vector3d& q, double radius, int hint, double* dist2) const {
    int best = -1;
    double bd = radius * radius;
    if (hint >= 0) {
      const double d = (pts_[hint] - q).squaredNorm();
      if (d <= bd) bd = d, best = hint;
    }
    search(0, static_cast<int>(idx_.size()), q, &best, &bd);
    if (dist2) *dist2 = bd;
    return best;
  }
  // The k points nearest to q within `radius`, nearest first, into `out` (at most k:
  // squared distance, index). The search starts bounded by `hint` as nearest() does (when
  // it is within the radius, it is one of them until k nearer ones are found).
  struct Neighbour {
    double d2;
    int i;
  };
  void nearestK(const Eigen::Vector3d& q, double radius, int hint, int k, std::vector<Neighbour>* out) const {
    out->clear();
    if (hint >= 0) {
      const double d = (pts_[hint] - q).squaredNorm();
      if (d <= radius * radius) out->push_back({d, hint});
    }
    searchK(0, static_cast<int>(idx_.size()), q, radius * radius, hint, static_cast<std::size_t>(k), out);
  }
  const Eigen::Vector3d& point(int i) const { return pts_[i]; }
  // Whether nearest(q, radius, ...) would find a point (one strictly nearer than
  // `radius`), by a search that stops at the first such point instead of looking on for
  // the nearest: for counts of inliers, which need no distance.
  bool anyWithin(const Eigen::Vector3d& q, double radius) const {
    return any(0, static_cast<int>(idx_.size()), q, radius * radius);
  }
  template <class F>
  void within(const Eigen::Vector3d& q, double radius, F f) const {
    range(0, static_cast<int>(idx_.size()), q, radius * radius, f);
  }

 private:
  // Node = the median element of [lo, hi); its split axis is stored per position.
  void build(int lo, int hi) {
    if (hi - lo <= 1) return;
    // Split on the axis of largest spread.
    Eigen::Vector3d mn = pts_[idx_[lo]], mx = mn;
    for (int i = lo; i < hi; ++i) mn = mn.cwiseMin(pts_[idx_[i]]), mx = mx.cwiseMax(pts_[idx_[i]]);
    int axis;
    (mx - mn).maxCoeff(&axis);
    const int mid = (lo + hi) / 2;
    std::nth_element(idx_.begin() + lo, idx_.begin() + mid, idx_.begin() + hi,
                     [&](int a, int b) { return pts_[a][axis] < pts_[b][axis]; });
    axis_[mid] = static_cast<std::int8_t>(axis);
    build(lo, mid);
    build(mid + 1, hi);
  }
  void search(int lo, int hi, const Eigen::Vector3d& q, int* best, double* bd) const {
    if (lo >= hi) return;
    const int mid = (lo + hi) / 2;
    const Eigen::Vector3d& p = node_[mid];
    const double d = (p - q).squaredNorm();
    if (d < *bd) *bd = d, *best = idx_[mid];
    if (hi - lo == 1) return;
    const int a = axis_[mid];
    const double diff = q[a] - p[a];
    if (diff < 0) {
      search(lo, mid, q, best, bd);
      if (diff * diff < *bd) search(mid + 1, hi, q, best, bd);
    } else {
      search(mid + 1, hi, q, best, bd);
      if (diff * diff < *bd) search(lo, mid, q, best, bd);
    }
  }
  // search() for the k nearest: `out` sorted, pruned by the k-th distance once k are
  // found (by r2 before). `skip`: a point already in `out` (the hint).
  void searchK(int lo, int hi, const Eigen::Vector3d& q, double r2, int skip, std::size_t k,
               std::vector<Neighbour>* out) const {
    if (lo >= hi) return;
    const int mid = (lo + hi) / 2;
    const Eigen::Vector3d& p = node_[mid];
    const double d = (p - q).squaredNorm();
    const auto bound = [&] { return out->size() < k ? r2 : out->back().d2; };
    if (idx_[mid] != skip && d < bound()) {
      // Insert after the points as near (the first found of equals stays first, as in search()).
      auto at = std::upper_bound(out->begin(), out->end(), d, [](double v, const Neighbour& n) { return v < n.d2; });
      out->insert(at, {d, idx_[mid]});
      if (out->size() > k) out->pop_back();
    }
    if (hi - lo == 1) return;
    const int a = axis_[mid];
    const double diff = q[a] - p[a];
    if (diff < 0) {
      searchK(lo, mid, q, r2, skip, k, out);
      if (diff * diff < bound()) searchK(mid + 1, hi, q, r2, skip, k, out);
    } else {
      searchK(mid + 1, hi, q, r2, skip, k, out);
      if (diff * diff < bound()) searchK(lo, mid, q, r2, skip, k, out);
    }
  }
  bool any(int lo, int hi, const Eigen::Vector3d& q, double r2) const {
    if (lo >= hi) return false;
    const int mid = (lo + hi) / 2;
    const Eigen::Vector3d& p = node_[mid];
    if ((p - q).squaredNorm() < r2) return true;
    if (hi - lo == 1) return false;
    const int a = axis_[mid];
    const double diff = q[a] - p[a];
    if (diff < 0) return any(lo, mid, q, r2) || (diff * diff < r2 && any(mid + 1, hi, q, r2));
    return any(mid + 1, hi, q, r2) || (diff * diff < r2 && any(lo, mid, q, r2));
  }
  template <class F>
  void range(int lo, int hi, const Eigen::Vector3d& q, double r2, F& f) const {
    if (lo >= hi) return;
    const int mid = (lo + hi) / 2;
    const Eigen::Vector3d& p = node_[mid];
    if ((p - q).squaredNorm() <= r2) f(idx_[mid]);
    if (hi - lo == 1) return;
    const int a = axis_[mid];
    const double diff = q[a] - p[a];
    if (diff < 0 || diff * diff <= r2) range(lo, mid, q, r2, f);
    if (diff >= 0 || diff * diff <= r2) range(mid + 1, hi, q, r2, f);
  }
  const std::vector<Eigen::Vector3d>& pts_;
  std::vector<int> idx_;
  std::vector<std::int8_t> axis_;
  std::vector<Eigen::Vector3d> node_;
};

// Each model point's nearest target point, searched for in the tree only when the answer
// can be outside the few candidates of the last search. A search at q0 keeps the k nearest
// points (nearest at d1) and a lower bound D on the distance of every other point (the
// (k+1)-th nearest's, or the search radius when there are fewer). At q, by the triangle
// inequality, the nearest candidate is at most d1 + |q - q0| away and every other point at
// least D - |q - q0|, so while |q - q0| < (D - d1) / 2 the nearest point is the nearest of
// the candidates. With no point within the search radius R of q0, none is within
// R - |q - q0| of q. The answer is the search's (the same point, the same radius test):
// only the searches are fewer. ICP's late iterations move each model point by far less
// than the spacing of the cluster's points.
class NearestMemo {
 public:
  static constexpr int kCandidates = 6;
  explicit NearestMemo(std::size_t n) : memo_(n), candidates_(n * kCandidates) {}
  // Tree searches made so far (the other queries were answered from the candidates).
  std::size_t searches() const { return searches_; }
  // The same answer by a plain search bounded by the last match, keeping no candidates:
  // for a point that moves more per query than the candidates would cover (a k-nearest
  // search costs several times a bounded 1-nearest one, and its candidates would not be
  // used). The next nearest() call searches.
  int nearestOnce(const GridIndex& index, std::size_t i, const Eigen::Vector3d& q, double radius, double* dist2) {
    Entry& e = memo_[i];
    ++searches_;
    e.searched = false;
    const int j = index.nearest(q, radius, e.hint, dist2);
    if (j >= 0) e.hint = j;
    return j;
  }
  // Index of the target point nearest to q within `radius` (-1: none), for model point i.
  int nearest(const GridIndex& index, std::size_t i, const Eigen::Vector3d& q, double radius, double* dist2) {
    Entry& e = memo_[i];
    if (e.searched) {
      const double moved = (q - e.at).norm();
      if (e.count > 0 && 2 * moved < e.bound - e.first) {
        const int* c = &candidates_[i * kCandidates];
        int best = c[0];
        double bd = (index.point(best) - q).squaredNorm();
        for (int k = 1; k < e.count; ++k) {
          const double d = (index.point(c[k]) - q).squaredNorm();
          if (d < bd) bd = d, best = c[k];
        }
        *dist2 = bd;
        return bd <= radius * radius ? best : -1;
      }
      if (e.count == 0 && moved + radius < e.bound) return -1;
    }
    ++searches_;
    index.nearestK(q, radius, e.hint, kCandidates + 1, &found_);
    e.searched = true;
    e.at = q;
    e.count = static_cast<int>(std::min<std::size_t>(found_.size(), kCandidates));
    for (int k = 0; k < e.count; ++k) candidates_[i * kCandidates + k] = found_[k].i;
    e.bound = found_.size() > static_cast<std::size_t>(kCandidates) ? std::sqrt(found_[kCandidates].d2) : radius;
    if (found_.empty()) {
      *dist2 = radius * radius;
      return -1;
    }
    e.first = std::sqrt(found_[0].d2);
    e.hint = found_[0].i;
    *dist2 = found_[0].d2;
    return found_[0].i;
  }

 private:
  struct Entry {
    bool searched = false;
    int count = 0;  // candidates kept at the last search
    int hint = -1;  // the last nearest point found (bounds the next search)
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
    double first = 0, bound = 0;  // d1 and D of that search
  };
  std::vector<Entry> memo_;
  std::vector<int> candidates_;
  std::vector<GridIndex::Neighbour> found_;
  std::size_t searches_ = 0;
};

}  // namespace pbd::perception::detail
