// The ICP's nearest-neighbour searches (pbd/perception/detail/nearest_index.h): the tree's
// k nearest and the reuse of a model point's last answer must give what a search over
// every point gives.
#include "pbd/perception/detail/nearest_index.h"

#include <gtest/gtest.h>

#include <random>

namespace pbd::perception::detail {
namespace {

// Points on two faces of a 6 cm box, 2 mm apart with 0.5 mm of noise: a cluster as the
// ICP sees it (a top and a side).
std::vector<Eigen::Vector3d> boxCorner(std::mt19937* rng) {
  std::normal_distribution<double> noise(0, 0.0005);
  std::vector<Eigen::Vector3d> pts;
  for (double u = 0; u <= 0.06; u += 0.002)
    for (double v = 0; v <= 0.06; v += 0.002) {
      pts.emplace_back(u + noise(*rng), v + noise(*rng), 0.06 + noise(*rng));
      pts.emplace_back(u + noise(*rng), noise(*rng), v + noise(*rng));
    }
  return pts;
}

// The nearest point within the radius by looking at every point (-1: none).
int bruteNearest(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& q, double radius) {
  int best = -1;
  double bd = radius * radius;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double d = (pts[i] - q).squaredNorm();
    if (d < bd) bd = d, best = static_cast<int>(i);
  }
  return best;
}

TEST(NearestIndex, KNearestAreTheNearestInOrder) {
  std::mt19937 rng(3);
  const std::vector<Eigen::Vector3d> pts = boxCorner(&rng);
  const GridIndex index(pts);
  std::uniform_real_distribution<double> at(-0.01, 0.07);
  std::vector<GridIndex::Neighbour> found;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d q(at(rng), at(rng), at(rng));
    const double radius = 0.008;
    index.nearestK(q, radius, -1, 7, &found);
    std::vector<double> all;
    for (const auto& p : pts)
      if ((p - q).squaredNorm() < radius * radius) all.push_back((p - q).squaredNorm());
    std::sort(all.begin(), all.end());
    ASSERT_EQ(found.size(), std::min<std::size_t>(all.size(), 7)) << "trial " << trial;
    for (std::size_t k = 0; k < found.size(); ++k) {
      EXPECT_DOUBLE_EQ(found[k].d2, all[k]) << "trial " << trial << " k " << k;
      EXPECT_DOUBLE_EQ((pts[found[k].i] - q).squaredNorm(), found[k].d2);
    }
  }
}

// The fitness's inlier test: a point within the radius exists exactly when the nearest
// search finds one, for queries near the surface, off it and at the radius's edge.
TEST(NearestIndex, AnyWithinAnswersWhetherTheNearestSearchFindsAPoint) {
  std::mt19937 rng(5);
  const std::vector<Eigen::Vector3d> pts = boxCorner(&rng);
  const GridIndex index(pts);
  std::uniform_real_distribution<double> at(-0.02, 0.08), off(-0.008, 0.008);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  int found = 0, missed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    // Every other query a few mm from a cluster point (near the radius), the others anywhere.
    const Eigen::Vector3d q = trial % 4 < 2 ? Eigen::Vector3d(pts[pick(rng)] + Eigen::Vector3d(off(rng), off(rng), off(rng)))
                                            : Eigen::Vector3d(at(rng), at(rng), at(rng));
    const double radius = trial % 2 ? 0.006 : 0.003;
    const bool brute = bruteNearest(pts, q, radius) >= 0;
    EXPECT_EQ(index.anyWithin(q, radius), brute) << "trial " << trial;
    EXPECT_EQ(index.anyWithin(q, radius), index.nearest(q, radius, nullptr) >= 0) << "trial " << trial;
    (brute ? found : missed)++;
  }
  // Both answers were asked for often enough to mean something.
  EXPECT_GT(found, 40);
  EXPECT_GT(missed, 40);
  // A point exactly at the radius is not within it (the nearest search's strict test).
  const Eigen::Vector3d edge = pts[0] + Eigen::Vector3d(0, 0, 0.5);
  const double exact = (pts[0] - edge).norm();
  EXPECT_EQ(index.anyWithin(edge, exact), bruteNearest(pts, edge, exact) >= 0);
}

// Model points drifting as ICP moves them (small steps, a few larger jumps, the radius
// halving as ICP's correspondence distance does): every answer is the brute-force nearest,
// and most answers need no tree search.
TEST(NearestIndex, ReusedAnswersAreTheNearestPoint) {
  std::mt19937 rng(11);
  const std::vector<Eigen::Vector3d> pts = boxCorner(&rng);
  const GridIndex index(pts);
  std::uniform_real_distribution<double> at(-0.005, 0.065), step(-0.0002, 0.0002), jump(-0.004, 0.004);
  std::vector<Eigen::Vector3d> model(300);
  for (auto& m : model) m = Eigen::Vector3d(at(rng), at(rng), at(rng));
  NearestMemo memo(model.size());
  double radius = 0.03;
  std::size_t queries = 0;
  for (int it = 0; it < 60; ++it) {
    if (it == 20 || it == 40) radius *= 0.5;
    const bool jumps = it % 15 == 7;
    const Eigen::Vector3d drift(step(rng), step(rng), step(rng));
    for (std::size_t i = 0; i < model.size(); ++i) {
      model[i] += drift + (jumps ? Eigen::Vector3d(jump(rng), jump(rng), jump(rng)) : Eigen::Vector3d::Zero());
      double d2 = -1;
      const int j = memo.nearest(index, i, model[i], radius, &d2);
      ++queries;
      ASSERT_EQ(j, bruteNearest(pts, model[i], radius)) << "iteration " << it << " point " << i;
      if (j >= 0) {
        EXPECT_DOUBLE_EQ(d2, (pts[j] - model[i]).squaredNorm());
      }
    }
  }
  EXPECT_LT(memo.searches(), queries / 2) << memo.searches() << " searches for " << queries << " queries";
}

}  // namespace
}  // namespace pbd::perception::detail
