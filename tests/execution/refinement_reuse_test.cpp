// ReusingRefiner: a kept refinement answers the same view of the same demonstrated
// landmark (and, with reuse_new_views, a new view of the object unmoved); anything else
// goes to the inner refiner.
#include "pbd/execution/refinement_reuse.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pbd {
namespace {

// Answers with the seen pose moved 1 cm along x (or an error when told to), counting calls.
class CountingRefiner : public ObjectRefiner {
 public:
  Status refine(const Landmark&, const Landmark& seen, Pose* refined) override {
    ++calls;
    if (fail) return Status::Error("too little of the object seen");
    *refined = seen.pose;
    refined->translation().x() += 0.01;
    return Status::Ok();
  }
  int calls = 0;
  bool fail = false;
};

Landmark box(const std::string& name, double x, double yaw_deg = 0.0) {
  Landmark l;
  l.name = name;
  l.type = LandmarkType::kObject;
  l.pose = Pose::Identity();
  l.pose.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  l.pose.translation() = Eigen::Vector3d(x, 0.1, 0.8);
  l.dimensions = Eigen::Vector3d(0.10, 0.06, 0.15);
  l.points = {Eigen::Vector3f(0.01f, 0.02f, 0.03f), Eigen::Vector3f(-0.02f, 0.01f, 0.0f)};
  return l;
}

TEST(RefinementReuseTest, TheSameViewIsAnsweredFromTheKeptRefinement) {
  CountingRefiner inner;
  ReusingRefiner reuse(inner);
  const Landmark demonstrated = box("snack box", 0.5);
  Pose first, second;
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &first).ok());
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &second).ok());
  EXPECT_EQ(inner.calls, 1);
  EXPECT_TRUE(first.isApprox(second));
  EXPECT_NEAR(second.translation().x(), 0.61, 1e-12);
  EXPECT_EQ(reuse.stats().reused, 1);
  EXPECT_EQ(reuse.stats().refined, 1);
}

// A new noisy frame of the unmoved box: 1.5 mm and 1 degree off, one side a voxel longer,
// one point more.
Landmark jitteredBox() {
  Landmark jittered = box("box 1", 0.6015, 1.0);
  jittered.dimensions.x() += 0.003;
  jittered.points.push_back(Eigen::Vector3f(0.0f, 0.0f, 0.05f));
  return jittered;
}

TEST(RefinementReuseTest, ANewViewIsRefinedByDefault) {
  CountingRefiner inner;
  ReusingRefiner reuse(inner);
  const Landmark demonstrated = box("snack box", 0.5);
  Pose p;
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  ASSERT_TRUE(reuse.refine(demonstrated, jitteredBox(), &p).ok());
  EXPECT_EQ(inner.calls, 2);
  EXPECT_NEAR(p.translation().x(), 0.6115, 1e-12);
  // The same box pose and size with other points is another view too.
  Landmark other_points = box("box 1", 0.6015, 1.0);
  other_points.dimensions.x() += 0.003;
  ASSERT_TRUE(reuse.refine(demonstrated, other_points, &p).ok());
  EXPECT_EQ(inner.calls, 3);
  EXPECT_EQ(reuse.stats().reused, 0);
}

TEST(RefinementReuseTest, WithNewViewsAnUnmovedObjectInANewFrameKeepsItsRefinement) {
  CountingRefiner inner;
  RefinementReuseOptions o;
  o.reuse_new_views = true;
  ReusingRefiner reuse(inner, o);
  const Landmark demonstrated = box("snack box", 0.5);
  Pose first, again;
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &first).ok());
  ASSERT_TRUE(reuse.refine(demonstrated, jitteredBox(), &again).ok());
  EXPECT_EQ(inner.calls, 1);
  EXPECT_TRUE(first.isApprox(again));
}

TEST(RefinementReuseTest, WithNewViewsAMovedTurnedOrResizedObjectIsRefinedAnew) {
  CountingRefiner inner;
  RefinementReuseOptions o;
  o.reuse_new_views = true;
  ReusingRefiner reuse(inner, o);
  const Landmark demonstrated = box("snack box", 0.5);
  Pose p;
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.61), &p).ok());  // moved 1 cm
  EXPECT_EQ(inner.calls, 2);
  EXPECT_NEAR(p.translation().x(), 0.62, 1e-12);
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.61, 5.0), &p).ok());  // turned 5 degrees
  EXPECT_EQ(inner.calls, 3);
  Landmark bigger = box("box 1", 0.61, 5.0);
  bigger.dimensions.z() += 0.02;
  ASSERT_TRUE(reuse.refine(demonstrated, bigger, &p).ok());
  EXPECT_EQ(inner.calls, 4);
}

TEST(RefinementReuseTest, ALandmarkDemonstratedAnewIsRefinedAnew) {
  CountingRefiner inner;
  ReusingRefiner reuse(inner);
  Landmark demonstrated = box("snack box", 0.5);
  Pose p;
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  demonstrated.points.push_back(Eigen::Vector3f(0.03f, 0.0f, 0.0f));  // other demonstration points
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  ASSERT_TRUE(reuse.refine(box("cup", 0.3), box("box 1", 0.6), &p).ok());  // another landmark
  EXPECT_EQ(inner.calls, 3);
}

TEST(RefinementReuseTest, ARefusalIsKeptAsARefusal) {
  CountingRefiner inner;
  inner.fail = true;
  ReusingRefiner reuse(inner);
  const Landmark demonstrated = box("snack box", 0.5);
  Pose p = Pose::Identity();
  EXPECT_FALSE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  const Status again = reuse.refine(demonstrated, box("box 1", 0.6), &p);
  EXPECT_FALSE(again.ok());
  EXPECT_EQ(again.message(), "too little of the object seen");
  EXPECT_EQ(inner.calls, 1);
  EXPECT_TRUE(p.isApprox(Pose::Identity()));  // nothing written on a refusal
}

TEST(RefinementReuseTest, WithNewViewsZeroTolerancesReuseTheSameViewOnly) {
  CountingRefiner inner;
  RefinementReuseOptions o;
  o.reuse_new_views = true;
  o.position_tolerance = o.yaw_tolerance = o.size_tolerance = 0.0;
  ReusingRefiner reuse(inner, o);
  const Landmark demonstrated = box("snack box", 0.5);
  Pose p;
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6), &p).ok());
  ASSERT_TRUE(reuse.refine(demonstrated, box("box 1", 0.6 + 1e-6), &p).ok());
  EXPECT_EQ(inner.calls, 2);
}

TEST(RefinementReuseTest, InvalidOptionsAreRefusedByName) {
  CountingRefiner inner;
  RefinementReuseOptions o;
  o.position_tolerance = -1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("position_tolerance"), std::string::npos);
  ReusingRefiner reuse(inner, o);
  Pose p;
  const Status s = reuse.refine(box("snack box", 0.5), box("box 1", 0.6), &p);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("position_tolerance"), std::string::npos);
  EXPECT_EQ(inner.calls, 0);
}

}  // namespace
}  // namespace pbd
