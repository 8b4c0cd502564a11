#include "pbd/registration/similarity.h"

#include <cmath>
#include <limits>

#include "util/test_util.h"

namespace pbd::registration {
namespace {

using ::testing::HasSubstr;

Landmark box(const std::string& name, double w, double l, double h) {
  return makeObjectLandmark(name, makePose(0.6, 0, 0.8), {w, l, h});
}

TEST(SimilarityOptions, DefaultsAreThePr2PbdOnesAndValid) {
  SimilarityOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  EXPECT_EQ(o.norm, DimensionNorm::kL2);
  EXPECT_DOUBLE_EQ(o.object_threshold, 0.075);
  EXPECT_TRUE(o.sort_dimensions);
  o.object_threshold = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("object_threshold"));
  o.object_threshold = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(ObjectSimilarity, L1AndL2Norms) {
  SimilarityOptions o;
  o.sort_dimensions = false;
  const Landmark a = box("a", 0.10, 0.10, 0.10), b = box("b", 0.13, 0.14, 0.10);
  o.norm = DimensionNorm::kL2;
  EXPECT_NEAR(similarity(a, b, o).distance, 0.05, 1e-12);
  o.norm = DimensionNorm::kL1;
  EXPECT_NEAR(similarity(a, b, o).distance, 0.07, 1e-12);
  // The same pair is past a 0.06 threshold in L1 but not in L2.
  o.object_threshold = 0.06;
  EXPECT_FALSE(similarity(a, b, o).compatible);
  o.norm = DimensionNorm::kL2;
  EXPECT_TRUE(similarity(a, b, o).compatible);
}

TEST(ObjectSimilarity, ScoreFallsWithDistanceAndThresholdRejects) {
  SimilarityOptions o;  // L2, 0.075
  const Landmark a = box("a", 0.10, 0.10, 0.10);
  const Similarity same = similarity(a, box("b", 0.10, 0.10, 0.10), o);
  EXPECT_TRUE(same.compatible);
  EXPECT_DOUBLE_EQ(same.distance, 0.0);
  EXPECT_DOUBLE_EQ(same.score, 1.0);
  const Similarity near = similarity(a, box("c", 0.13, 0.10, 0.10), o);
  EXPECT_TRUE(near.compatible);
  EXPECT_NEAR(near.score, 1.0 - 0.03 / 0.075, 1e-12);
  const Similarity at = similarity(a, box("d", 0.175, 0.10, 0.10), o);  // exactly at the threshold
  EXPECT_TRUE(at.compatible);
  const Similarity past = similarity(a, box("e", 0.18, 0.10, 0.10), o);
  EXPECT_FALSE(past.compatible);
  EXPECT_EQ(past.score, 0.0);
  EXPECT_TRUE(std::isinf(past.distance));
}

TEST(ObjectSimilarity, BoxTurnedBy90DegreesStillMatches) {
  SimilarityOptions o;
  const Landmark demo = box("sponge", 0.10, 0.07, 0.03);
  const Landmark turned = box("seen", 0.07, 0.10, 0.03);  // width and length swapped
  EXPECT_DOUBLE_EQ(similarity(demo, turned, o).distance, 0.0);
  o.sort_dimensions = false;
  EXPECT_NEAR(similarity(demo, turned, o).distance, std::sqrt(2.0) * 0.03, 1e-12);
}

TEST(MarkerSimilarity, SameIdIsInfiniteOtherIdIsNone) {
  SimilarityOptions o;
  const Landmark m7 = makeMarkerLandmark("tag", makePose(1, 0, 0.8), 7);
  const Similarity same = similarity(m7, makeMarkerLandmark("seen tag", makePose(0, 1, 0.8), 7), o);
  EXPECT_TRUE(same.compatible);
  EXPECT_TRUE(std::isinf(same.score));
  EXPECT_DOUBLE_EQ(boundedScore(same.score), 1.0);
  const Similarity other = similarity(m7, makeMarkerLandmark("other", makePose(1, 0, 0.8), 8), o);
  EXPECT_FALSE(other.compatible);
  EXPECT_EQ(other.score, 0.0);
}

TEST(BaseSimilarity, BaseAlwaysMatchesBase) {
  const Similarity s = similarity(baseLandmark(), baseLandmark(), SimilarityOptions{});
  EXPECT_TRUE(s.compatible);
  EXPECT_TRUE(std::isinf(s.score));
}

TEST(Similarity, TypesNeverMix) {
  SimilarityOptions o;
  const Landmark object = box("cup", 0.08, 0.08, 0.1);
  const Landmark marker = makeMarkerLandmark("tag", makePose(0.6, 0, 0.8), 0);
  EXPECT_FALSE(similarity(object, marker, o).compatible);
  EXPECT_FALSE(similarity(marker, object, o).compatible);
  EXPECT_FALSE(similarity(baseLandmark(), object, o).compatible);
  EXPECT_FALSE(similarity(marker, baseLandmark(), o).compatible);
}

TEST(Similarity, EveryTypeHasAFunction) {
  for (LandmarkType t : {LandmarkType::kBase, LandmarkType::kObject, LandmarkType::kMarker})
    EXPECT_NE(similarityFunctionFor(t), nullptr) << toString(t);
}

}  // namespace
}  // namespace pbd::registration
