#include "pbd/registration/scene_generator.h"

#include <algorithm>
#include <set>

#include "util/test_util.h"

namespace pbd::registration {
namespace {

TEST(SceneGenerator, SameSeedSameSceneAndTheTruthIsOneToOne) {
  SceneOptions o;
  o.action_landmarks = 9;
  o.distractors = 12;
  o.lookalikes = true;
  o.markers = 2;
  const Scene a = generateScene(o, 7), b = generateScene(o, 7), c = generateScene(o, 8);
  ASSERT_EQ(a.action.size(), 9u);
  ASSERT_EQ(a.seen.size(), 21u);
  ASSERT_EQ(a.truth.size(), 9u);
  std::set<int> partners(a.truth.begin(), a.truth.end());
  EXPECT_EQ(partners.size(), 9u);
  for (std::size_t i = 0; i < a.action.size(); ++i) {
    std::string why;
    EXPECT_TRUE(isValidLandmark(a.action[i], &why)) << why;
    const Landmark& partner = a.seen[static_cast<std::size_t>(a.truth[i])];
    EXPECT_EQ(partner.type, a.action[i].type);
    if (partner.type == LandmarkType::kMarker) {
      EXPECT_EQ(partner.marker_id, a.action[i].marker_id);
    }
    EXPECT_EQ(a.seen[i].name, b.seen[i].name);
    EXPECT_TRUE(a.seen[i].pose.isApprox(b.seen[i].pose));
  }
  EXPECT_EQ(a.truth, b.truth);
  EXPECT_FALSE(a.seen[0].pose.isApprox(c.seen[0].pose));
  int markers = 0;
  for (const auto& l : a.action) markers += l.type == LandmarkType::kMarker;
  EXPECT_EQ(markers, 2);
}

TEST(SceneGenerator, ObjectsStayRoughlyInPlaceUnlessMovedFar) {
  SceneOptions o;
  o.action_landmarks = 8;
  o.distractors = 0;
  o.moved_far_probability = 0.0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Scene s = generateScene(o, seed);
    EXPECT_FALSE(s.has_moved_far);
    for (std::size_t i = 0; i < s.action.size(); ++i) {
      const double moved = (s.action[i].pose.translation() -
                            s.seen[static_cast<std::size_t>(s.truth[i])].pose.translation()).norm();
      EXPECT_LT(moved, 0.1) << "seed " << seed << ", landmark " << i;  // sigma 1.5 cm per axis
    }
  }
  o.moved_far_probability = 1.0;
  const Scene s = generateScene(o, 3);
  EXPECT_TRUE(s.has_moved_far);
  double farthest = 0.0;
  for (std::size_t i = 0; i < s.action.size(); ++i)
    farthest = std::max(farthest, (s.action[i].pose.translation() -
                                   s.seen[static_cast<std::size_t>(s.truth[i])].pose.translation()).norm());
  EXPECT_GE(farthest, 0.2);
}

// Every generated scene has one right answer: the object that moved far (which no
// geometry locates) has no distractor of its size. Without noise, measured sizes are the
// true ones, so the rule can be checked on the seen landmarks directly.
TEST(SceneGenerator, RejectsScenesWhereTheMovedObjectHasAnIndistinguishableTwin) {
  SceneOptions o;
  o.action_landmarks = 2;
  o.distractors = 4;
  o.lookalikes = true;
  o.lookalike_distractor_probability = 0.5;
  o.moved_far_probability = 1.0;
  o.size_noise = 0.0;
  o.turned_probability = 0.0;
  auto sorted = [](Eigen::Vector3d v) {
    std::sort(v.data(), v.data() + 3);
    return v;
  };
  // Index of the moved object's partner among the seen, and whether a non-partner seen
  // object has its size within 1 mm on every edge.
  auto hasTwinOfMoved = [&](const Scene& s) {
    std::size_t moved = 0;
    double farthest = -1.0;
    for (std::size_t i = 0; i < s.action.size(); ++i) {
      const double d = (s.action[i].pose.translation() - s.seen[static_cast<std::size_t>(s.truth[i])].pose.translation()).norm();
      if (d > farthest) farthest = d, moved = i;
    }
    const Landmark& partner = s.seen[static_cast<std::size_t>(s.truth[moved])];
    for (std::size_t j = 0; j < s.seen.size(); ++j) {
      if (std::find(s.truth.begin(), s.truth.end(), static_cast<int>(j)) != s.truth.end()) continue;
      if ((sorted(s.seen[j].dimensions) - sorted(partner.dimensions)).cwiseAbs().maxCoeff() < 0.001) return true;
    }
    return false;
  };
  int rejected = 0, twins_kept = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const Scene s = generateScene(o, seed);
    ASSERT_TRUE(s.has_moved_far);
    EXPECT_FALSE(s.ambiguous) << "seed " << seed;
    EXPECT_FALSE(hasTwinOfMoved(s)) << "seed " << seed;
    rejected += s.rejected_draws;
  }
  EXPECT_GT(rejected, 0);  // with half the distractors copying one of two objects, many draws are ill-posed
  o.unique_answer = false;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const Scene s = generateScene(o, seed);
    EXPECT_EQ(s.rejected_draws, 0);
    EXPECT_EQ(s.ambiguous, hasTwinOfMoved(s)) << "seed " << seed;
    twins_kept += s.ambiguous;
  }
  EXPECT_GT(twins_kept, 0);
}

}  // namespace
}  // namespace pbd::registration
