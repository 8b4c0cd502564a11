#include "pbd/registration/scene_generator.h"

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

}  // namespace
}  // namespace pbd::registration
