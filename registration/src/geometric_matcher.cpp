// The geometry-aware matcher.
//
// Why: the paper's greedy registration (Sec. II-D) looks only at descriptors, so three
// identical cups (or a distractor of nearly the same size) are paired at random, and
// every pose relative to the wrong cup lands on the wrong object -- the landmark offsets
// behind all 17 of the paper's failed executions. What tells identical objects apart is
// where they are relative to each other (and to markers and the robot) at
// demonstration time.
//
// What: among the descriptor-compatible one-to-one assignments (same type, within the
// similarity threshold), prefer the one whose landmarks keep the demonstration's
// relative placement. "Placement is preserved" is made concrete as: there is one rigid
// motion of the scene, T = (yaw about the gravity axis z, translation), under which the
// landmark sits within `inlier_tolerance` of where its partner is seen. Preserving all
// pairwise distances and their handedness (no mirror images) is the same thing as such
// a T existing; restricting T to yaw keeps the table horizontal, as it is for a robot
// standing on the floor. A landmark that moved far is simply an outlier of T, so one
// moved landmark cannot break the solution (consensus, MSAC-style scoring).
//
// How (hypothesize, score, assign):
//  1. Hypotheses for T:
//     - identity: the scene stands where it stood relative to the robot base l0 (the
//       base is a landmark too; option use_base_relation);
//     - one per marker correspondence (same id): the marker's full pose change, projected
//       to yaw + translation ("the relation to markers");
//     - one per pair of anchor correspondences (a->ja, b->jb) whose pairwise distance
//       agrees, |d(a,b) - d(ja,jb)| <= 2 * inlier_tolerance: the T aligning the two.
//  2. Score each T by sum over action landmarks of rho(r), r = distance from T(p_a) to
//     the nearest seen landmark whose descriptor agrees (within descriptor_tolerance:
//     the same object measured twice; merely compatible ones are no evidence),
//     rho(r) = 1 - (r/tol)^2 inside tol, else 0;
//     plus rho(r_base) for the base l0, r_base = RMS of |T(p_a) - p_a| (how far T moves
//     the scene relative to the robot).
//  3. The best few T are refined (least squares on their inliers) and each gets a full
//     one-to-one Kuhn-Munkres assignment on cost = min(1, (r/tol)^2) +
//     (d/descriptor_tolerance)^2 + r/displacement_scale, r the residual under T, d
//     the descriptor distance. Truncating the first term at tol matters: for a landmark
//     that moved, a box of the wrong size at the old spot is no better than any other
//     place, so the descriptor decides; the last, linear term (3 m for a whole
//     descriptor tolerance) decides only where the descriptors cannot: between identical objects and
//     look-alikes each moved on its own, the nearer is the likelier. The assignment pairing the most landmarks, then
//     with the most placement-consistent landmarks (base included), then keeping the
//     base relation, then with the lowest cost, wins; a placement-consistent landmark
//     is one within tol whose descriptor agrees (as in 2), and the landmarks a
//     hypothesis was made from (a marker, an anchor pair) do not count for it: they
//     agree by construction.
//
// How the search is bounded (n action landmarks, m seen, k = max_candidates_per_anchor,
// A = max_anchors, P = prescore_landmarks, R = rescored_hypotheses,
// H = assigned_hypotheses):
//  - pair hypotheses come only from the A anchors with the fewest candidates, and for
//    each anchor only from its k most similar candidates: at most A(A-1)/2 * k^2
//    hypotheses (28 * 576 = 16128 with the defaults), plus 1 + (marker correspondences);
//    the pairwise-distance test discards most of them before a T is even computed;
//  - each hypothesis is scored on at most P landmarks (spread evenly over L_a), each a
//    constant-time lookup in a uniform grid of the seen landmarks (cell = tolerance),
//    so scoring is O(#hypotheses * P) whatever n is;
//  - only the R best are rescored on all n landmarks (O(R * n)) and refined, and only
//    the H best of those get the sparse Kuhn-Munkres assignment over the compatible
//    pairs (solveSparseAssignment).
// Exact for small scenes (with n <= A and every candidate list <= k, every pair of
// anchors and candidates is tried); a heuristic with a fixed budget beyond that. When no
// hypothesis exists (one landmark, no markers, use_base_relation off) geometry says
// nothing and the result is the Hungarian assignment on descriptors.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include <Eigen/Geometry>

#include "internal.h"
#include "pbd/registration/assignment.h"
#include "pbd/registration/registration.h"

namespace pbd::registration {
namespace {

using internal::Candidate;

// p -> R_z(yaw) p + t.
struct PlanarMotion {
  double yaw = 0.0;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  // How many landmark pairs the hypothesis was made from (1 for the identity: the base,
  // which it keeps by construction; 1 for a marker's, 2 for an anchor pair's): those
  // agree with it by construction, so only the landmarks beyond them are evidence for it
  // (RANSAC's minimal sample).
  int sample = 0;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {c * p.x() - s * p.y() + t.x(), s * p.x() + c * p.y() + t.y(), p.z() + t.z()};
  }
};

// Least-squares yaw + translation mapping points a onto points b (2-D Procrustes in xy,
// mean offset in z). With one point it is a pure translation.
PlanarMotion fitPlanarMotion(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  PlanarMotion m;
  if (a.empty()) return m;
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) ca += a[k], cb += b[k];
  ca /= static_cast<double>(a.size());
  cb /= static_cast<double>(b.size());
  double sxx = 0.0, sxy = 0.0;  // sum of dot and cross products of the centred xy vectors
  for (std::size_t k = 0; k < a.size(); ++k) {
    const Eigen::Vector2d u = (a[k] - ca).head<2>(), v = (b[k] - cb).head<2>();
    sxx += u.dot(v);
    sxy += u.x() * v.y() - u.y() * v.x();
  }
  m.yaw = (a.size() >= 2 && (std::abs(sxx) + std::abs(sxy)) > 1e-12) ? std::atan2(sxy, sxx) : 0.0;
  m.t = Eigen::Vector3d::Zero();
  m.t = cb - m.apply(ca);
  return m;
}

// Uniform xy grid over the seen landmarks: the ones within `radius` of a point in
// constant time for a scene of constant density.
class SeenGrid {
 public:
  SeenGrid(const std::vector<Eigen::Vector3d>& points, double cell) : points_(points), cell_(cell) {
    for (std::size_t j = 0; j < points.size(); ++j) cells_[key(cellOf(points[j].x()), cellOf(points[j].y()))].push_back(static_cast<int>(j));
  }
  template <typename F>
  void forEachNear(const Eigen::Vector3d& p, F&& f) const {
    const long cx = cellOf(p.x()), cy = cellOf(p.y());
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy) {
        const auto it = cells_.find(key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (int j : it->second) f(j, (points_[static_cast<std::size_t>(j)] - p).norm());
      }
  }

 private:
  long cellOf(double x) const { return static_cast<long>(std::floor(x / cell_)); }
  // Shifted unsigned: a cell left of the origin has a negative x index, and
  // shifting a negative value is undefined before C++20 (UBSan: "left shift of negative
  // value", MarkerRelationDisambiguates under scripts/test.sh --sanitize). Same bits.
  static long long key(long x, long y) {
    const auto high = static_cast<unsigned long long>(static_cast<long long>(x)) << 32;
    return static_cast<long long>(high ^ (static_cast<unsigned long long>(y) & 0xffffffffULL));
  }
  const std::vector<Eigen::Vector3d>& points_;
  double cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

// What every stage reads: the two landmark lists, their positions, the compatible
// candidates per action landmark, and which pairs agree as one object measured twice.
struct MatchProblem {
  const std::vector<Landmark>& action;
  const std::vector<Landmark>& seen;
  const GeometricOptions& g;
  std::size_t n = 0, m = 0;
  std::vector<std::vector<Candidate>> candidates;
  std::vector<Eigen::Vector3d> pa, pe;
  // agrees[i * m + j]: constant-time descriptor check inside the grid lookups. Only a
  // pair whose descriptors agree as one object measured twice does (within
  // descriptor_tolerance; markers and the base by id) is evidence for a scene motion:
  // merely compatible pairs (within the rejection threshold) let three cups of
  // different sizes, moved apart, "keep their placement" under a half turn of the
  // whole scene that put each landmark on another cup (task 6 of the benchmark).
  std::vector<char> agrees;

  MatchProblem(const std::vector<Landmark>& a, const std::vector<Landmark>& e, const MatcherOptions& options)
      : action(a), seen(e), g(options.geometric), n(a.size()), m(e.size()),
        candidates(internal::compatibleCandidates(a, e, options.similarity, false)), pa(n), pe(m), agrees(n * m, 0) {
    for (std::size_t i = 0; i < n; ++i) pa[i] = action[i].pose.translation();
    for (std::size_t j = 0; j < m; ++j) pe[j] = seen[j].pose.translation();
    for (std::size_t i = 0; i < n; ++i)
      for (const Candidate& c : candidates[i])
        if (!std::isfinite(c.distance) || c.distance <= g.descriptor_tolerance)
          agrees[i * m + static_cast<std::size_t>(c.seen)] = 1;
  }
  bool agree(std::size_t i, int j) const { return agrees[i * m + static_cast<std::size_t>(j)] != 0; }
  bool isBase(std::size_t i) const { return action[i].type == LandmarkType::kBase; }
};

// The scene standing where it stood relative to the robot base: it keeps the base, its
// own sample.
PlanarMotion identityMotion() {
  PlanarMotion identity;
  identity.sample = 1;
  return identity;
}

// 1a. One hypothesis per marker correspondence: the marker's pose change, projected to
// yaw + translation.
void addMarkerHypotheses(const MatchProblem& p, std::vector<PlanarMotion>* hypotheses) {
  for (std::size_t i = 0; i < p.n; ++i) {
    if (p.action[i].type != LandmarkType::kMarker) continue;
    for (const Candidate& c : p.candidates[i]) {
      // phi_e * phi_a^-1 moves the demonstrated marker onto the seen one.
      const Pose delta = p.seen[static_cast<std::size_t>(c.seen)].pose * p.action[i].pose.inverse();
      const Eigen::Matrix3d r = delta.linear();
      PlanarMotion h;
      h.sample = 1;
      h.yaw = std::atan2(r(1, 0), r(0, 0));
      h.t = p.pe[static_cast<std::size_t>(c.seen)] - PlanarMotion{h.yaw, Eigen::Vector3d::Zero()}.apply(p.pa[i]);
      hypotheses->push_back(h);
    }
  }
}

// The at most max_anchors object landmarks with the fewest candidates, each with its
// max_candidates_per_anchor most similar candidates sorted first (the rest of a row stays
// unsorted).
std::vector<std::size_t> chooseAnchors(MatchProblem& p) {
  std::vector<std::size_t> anchors;
  for (std::size_t i = 0; i < p.n; ++i)
    if (!p.isBase(i) && !p.candidates[i].empty()) anchors.push_back(i);
  std::stable_sort(anchors.begin(), anchors.end(),
                   [&](std::size_t a, std::size_t b) { return p.candidates[a].size() < p.candidates[b].size(); });
  if (anchors.size() > static_cast<std::size_t>(p.g.max_anchors)) anchors.resize(static_cast<std::size_t>(p.g.max_anchors));
  const std::size_t k_max = static_cast<std::size_t>(p.g.max_candidates_per_anchor);
  for (std::size_t a : anchors) {
    auto& row = p.candidates[a];
    const auto mid = row.begin() + static_cast<std::ptrdiff_t>(std::min(k_max, row.size()));
    std::partial_sort(row.begin(), mid, row.end(), internal::moreSimilar);
  }
  return anchors;
}

// 1b. One hypothesis per pair of anchor correspondences whose pairwise distance agrees
// within 2 inlier_tolerance: the motion aligning the two.
void addAnchorPairHypotheses(MatchProblem& p, std::vector<PlanarMotion>* hypotheses) {
  const std::vector<std::size_t> anchors = chooseAnchors(p);
  const std::size_t k_max = static_cast<std::size_t>(p.g.max_candidates_per_anchor);
  for (std::size_t x = 0; x < anchors.size(); ++x)
    for (std::size_t y = x + 1; y < anchors.size(); ++y) {
      const std::size_t a = anchors[x], b = anchors[y];
      const double dab = (p.pa[a] - p.pa[b]).norm();
      if ((p.pa[a] - p.pa[b]).head<2>().norm() < p.g.min_anchor_baseline) continue;
      const std::size_t ka = std::min(k_max, p.candidates[a].size()), kb = std::min(k_max, p.candidates[b].size());
      for (std::size_t u = 0; u < ka; ++u)
        for (std::size_t v = 0; v < kb; ++v) {
          const auto ja = static_cast<std::size_t>(p.candidates[a][u].seen);
          const auto jb = static_cast<std::size_t>(p.candidates[b][v].seen);
          if (ja == jb) continue;  // one-to-one already in the hypotheses
          if (std::abs((p.pe[ja] - p.pe[jb]).norm() - dab) > 2.0 * p.g.inlier_tolerance) continue;
          PlanarMotion h = fitPlanarMotion({p.pa[a], p.pa[b]}, {p.pe[ja], p.pe[jb]});
          h.sample = 2;
          hypotheses->push_back(h);
        }
    }
}

// 1. Hypotheses: the identity (with use_base_relation), the markers', the anchor pairs'.
std::vector<PlanarMotion> makeHypotheses(MatchProblem& p) {
  std::vector<PlanarMotion> hypotheses;
  if (p.g.use_base_relation) hypotheses.push_back(identityMotion());
  addMarkerHypotheses(p, &hypotheses);
  addAnchorPairHypotheses(p, &hypotheses);
  return hypotheses;
}

struct Scored {
  PlanarMotion motion;
  double score = 0.0;
};

// 2. Scoring and refinement of a scene motion against the seen landmarks.
class MotionScorer {
 public:
  explicit MotionScorer(const MatchProblem& p) : p_(p), grid_(p.pe, p.g.inlier_tolerance), tol_(p.g.inlier_tolerance) {
    for (std::size_t i = 0; i < p.n; ++i)
      if (!p.isBase(i)) scene_points_.push_back(p.pa[i]);
    base_counts_ = p.g.use_base_relation && !scene_points_.empty();
  }

  // Whether the base relation is scored (use_base_relation and some object to move).
  bool baseCounts() const { return base_counts_; }

  // The base's own residual under T: how far T moves the scene relative to l0 (RMS).
  double baseResidual(const PlanarMotion& h) const {
    double sum = 0.0;
    for (const auto& q : scene_points_) sum += (h.apply(q) - q).squaredNorm();
    return scene_points_.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(scene_points_.size()));
  }

  // Sum of rho(r) over the landmarks of `subset` (and the base): see the file comment, 2.
  double score(const PlanarMotion& h, const std::vector<std::size_t>& subset) const {
    double total = 0.0;
    if (base_counts_) {
      const double rb = baseResidual(h);
      if (rb < tol_) total += 1.0 - (rb / tol_) * (rb / tol_);
    }
    for (std::size_t i : subset) {
      if (p_.isBase(i)) continue;
      double best = tol_;
      nearestAgreeing(h, i, &best);
      if (best < tol_) total += 1.0 - (best / tol_) * (best / tol_);
    }
    return total;
  }

  // Refinement: re-fit T on the landmarks it explains (nearest agreeing within tol).
  PlanarMotion refine(PlanarMotion h) const {
    for (int iteration = 0; iteration < 3; ++iteration) {
      std::vector<Eigen::Vector3d> from, to;
      for (std::size_t i = 0; i < p_.n; ++i) {
        if (p_.isBase(i)) continue;
        double best = tol_;
        const int best_j = nearestAgreeing(h, i, &best);
        if (best_j >= 0) from.push_back(p_.pa[i]), to.push_back(p_.pe[static_cast<std::size_t>(best_j)]);
      }
      if (from.size() < 2) break;  // too few to pin a rotation down: keep the hypothesis
      const int sample = h.sample;
      h = fitPlanarMotion(from, to);
      h.sample = sample;
    }
    return h;
  }

 private:
  // The nearest seen landmark agreeing with action landmark i within *best of T(p_i)
  // (its distance into *best), or -1.
  int nearestAgreeing(const PlanarMotion& h, std::size_t i, double* best) const {
    int best_j = -1;
    grid_.forEachNear(h.apply(p_.pa[i]), [&](int j, double r) {
      if (r < *best && p_.agree(i, j)) *best = r, best_j = j;
    });
    return best_j;
  }

  const MatchProblem& p_;
  const SeenGrid grid_;
  const double tol_;
  std::vector<Eigen::Vector3d> scene_points_;
  bool base_counts_ = false;
};

// 2. Prescore every hypothesis on an even spread of at most P landmarks, keep the R best,
// refine and rescore them on all landmarks, and keep the H best; the identity (with
// use_base_relation) is always among them.
std::vector<Scored> selectMotions(const MatchProblem& p, const MotionScorer& scorer,
                                  const std::vector<PlanarMotion>& hypotheses) {
  const GeometricOptions& g = p.g;
  std::vector<std::size_t> all(p.n);
  std::iota(all.begin(), all.end(), 0);
  std::vector<std::size_t> subset;
  const std::size_t count = std::min(p.n, static_cast<std::size_t>(g.prescore_landmarks));
  for (std::size_t s = 0; s < count; ++s) subset.push_back(s * p.n / count);

  std::vector<Scored> scored(hypotheses.size());
  for (std::size_t h = 0; h < hypotheses.size(); ++h) scored[h] = {hypotheses[h], scorer.score(hypotheses[h], subset)};
  const std::size_t r_keep = std::min(scored.size(), static_cast<std::size_t>(g.rescored_hypotheses));
  // Stable: among equal scores the earlier hypothesis (identity, then markers) stays first.
  const auto higher = [](const Scored& a, const Scored& b) { return a.score > b.score; };
  std::stable_sort(scored.begin(), scored.end(), higher);
  scored.resize(r_keep);

  for (Scored& s : scored) {
    s.motion = scorer.refine(s.motion);
    s.score = scorer.score(s.motion, all);
  }
  std::stable_sort(scored.begin(), scored.end(), higher);
  scored.resize(std::min(scored.size(), static_cast<std::size_t>(g.assigned_hypotheses)));
  // The identity (the scene where it stood) always gets its assignment: when every
  // landmark moved it scores nothing in 2, yet it is the hypothesis that claims no
  // motion, the one a pair hypothesis with no evidence beyond its pair must not beat.
  if (g.use_base_relation) {
    const auto is_identity = [](const Scored& x) { return x.motion.yaw == 0.0 && x.motion.t.isZero(); };
    if (std::none_of(scored.begin(), scored.end(), is_identity)) scored.push_back(Scored{identityMotion(), 0.0});
  }
  return scored;
}

// One hypothesis's assignment and what decides between hypotheses.
struct Outcome {
  std::vector<int> seen_of_action;
  int matched = -1, inliers = -1;
  int evidence = -1;  // inliers beyond the hypothesis's own sample (see assignUnder)
  bool base_kept = false;
  double cost = 0.0;
};

// 3. Assignment: the one-to-one assignment under each kept motion, on the compatible
// pairs only, and the choice between them.
class MotionAssigner {
 public:
  MotionAssigner(const MatchProblem& p, const MotionScorer& scorer)
      : p_(p), scorer_(scorer), tol_(p.g.inlier_tolerance), rows_(p.n), residuals_(p.n) {
    // The geometric term is truncated at 1 (beyond the tolerance a landmark has moved,
    // and its old spot is no better evidence than any other place: only the broad
    // displacement term prefers nearer places); the descriptor term is not: a box
    // whose size is off by four times the expected disagreement is four times less
    // plausible as the same object (squared: sixteen), not "as implausible as any
    // other". A cap there let a box of the wrong size standing near the old spot of a
    // landmark that moved win against the right-size box elsewhere (bench registration:
    // every geometric failure on well-posed scenes was such a moved landmark). The
    // compatibility threshold already bounds d, so the largest pair cost is finite;
    // leaving a landmark unmatched costs more than n of the largest (under each motion,
    // the displacement term included: buildRows), so the most landmarks are paired first.
  }

  // The best outcome over `motions`: lexicographic on pairs, placement-consistent
  // landmarks beyond the sample, then -- when the evidence ties (two landmarks, one
  // moved: "the scene moved and both kept their relation" explains as much as "one
  // moved") -- the scene staying where it was relative to the robot, as it normally does;
  // then the cost.
  Outcome best(const std::vector<Scored>& motions) {
    Outcome winner;
    const auto key = [](const Outcome& x) { return std::make_tuple(x.matched, x.evidence, x.base_kept ? 1 : 0); };
    for (const Scored& s : motions) {
      Outcome o = assignUnder(s.motion);
      if (key(o) > key(winner) || (key(o) == key(winner) && o.cost < winner.cost - 1e-12)) winner = std::move(o);
    }
    return winner;
  }

 private:
  // The pair costs under `motion`: (r / tol)^2 with r truncated at tol, plus the weighted
  // squared descriptor distance, plus r / displacement_scale with r untruncated (the
  // nearer of two candidates whose sizes agree is the likelier). Sets unmatched_ above the
  // n largest of them.
  void buildRows(const PlanarMotion& motion) {
    const double cap = tol_;
    double largest = 0.0;
    for (std::size_t i = 0; i < p_.n; ++i) {
      rows_[i].clear();
      residuals_[i].clear();
      const bool is_base = p_.isBase(i);
      const Eigen::Vector3d q = is_base ? p_.pa[i] : motion.apply(p_.pa[i]);
      for (const Candidate& c : p_.candidates[i]) {
        const double moved = is_base ? 0.0 : (q - p_.pe[static_cast<std::size_t>(c.seen)]).norm();
        const double r = std::min(cap, moved);
        double d = static_cast<double>(c.distance) / p_.g.descriptor_tolerance;
        if (!std::isfinite(d)) d = 0.0;  // markers and the base: same id is all there is
        const double displacement = moved / p_.g.displacement_scale;  // 0 for an infinite scale
        const double cost = (r / cap) * (r / cap) + p_.g.descriptor_weight * d * d + displacement;
        rows_[i].push_back({c.seen, cost});
        residuals_[i].push_back(r);
        largest = std::max(largest, cost);
      }
    }
    unmatched_ = static_cast<double>(p_.n) * largest + 1.0;
  }

  Outcome assignUnder(const PlanarMotion& motion) {
    buildRows(motion);
    const std::vector<int> col = solveSparseAssignment(rows_, static_cast<int>(p_.m), unmatched_);
    Outcome o;
    o.seen_of_action = col;
    o.matched = 0;
    o.base_kept = scorer_.baseCounts() && scorer_.baseResidual(motion) < tol_;
    int landmark_inliers = 0;
    for (std::size_t i = 0; i < p_.n; ++i) {
      if (col[i] < 0) continue;
      ++o.matched;
      // The chosen edge of row i (rows list each column once).
      for (std::size_t k = 0; k < rows_[i].size(); ++k)
        if (rows_[i][k].col == col[i]) {
          if (!p_.isBase(i) && residuals_[i][k] < tol_ && p_.agree(i, col[i])) ++landmark_inliers;
          o.cost += rows_[i][k].cost;
          break;
        }
    }
    // The evidence: the landmarks (base included) beyond the hypothesis's own sample
    // (two cups paired with two seen ones whose distance agrees within 2 tol always
    // "keep their placement"; with three cups moved apart and a look-alike among the
    // clutter such a pair outvoted the sizes: the benchmark's task 6).
    o.inliers = (o.base_kept ? 1 : 0) + landmark_inliers;
    o.evidence = std::max(0, o.inliers - motion.sample);
    return o;
  }

  const MatchProblem& p_;
  const MotionScorer& scorer_;
  const double tol_;
  double unmatched_ = 0.0;
  std::vector<std::vector<AssignmentEdge>> rows_;
  std::vector<std::vector<double>> residuals_;
};

class GeometricMatcher final : public Matcher {
 public:
  const char* name() const override { return "geometric"; }

  // Hypothesize, score, refine, assign (the file comment).
  RegistrationResult match(const std::vector<Landmark>& action, const std::vector<Landmark>& seen,
                           const MatcherOptions& options) const override {
    MatchProblem problem(action, seen, options);
    const std::vector<PlanarMotion> hypotheses = makeHypotheses(problem);
    if (hypotheses.empty() || problem.m == 0) {
      // Geometry says nothing: descriptors alone, optimally.
      RegistrationResult result = makeHungarianMatcher()->match(action, seen, options);
      result.matcher = name();
      return result;
    }
    const MotionScorer scorer(problem);
    const std::vector<Scored> motions = selectMotions(problem, scorer, hypotheses);
    const Outcome best = MotionAssigner(problem, scorer).best(motions);
    RegistrationResult result = internal::assembleResult(name(), action, seen, best.seen_of_action, options);
    result.geometric_inliers = best.inliers;
    result.hypotheses_scored = static_cast<int>(hypotheses.size());
    return result;
  }
};

}  // namespace

std::unique_ptr<Matcher> makeGeometricMatcher() { return std::make_unique<GeometricMatcher>(); }

}  // namespace pbd::registration
