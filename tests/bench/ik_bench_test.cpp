// `pbd bench ik` holds pbd and KDL to the same tolerance, checked as KDL checks it.
#include "ik_bench.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "pbd/planning/robot_model.h"
#include "util/test_util.h"

namespace pbd::bench {
namespace {

// `pose` turned by the rotation vector `w` given in the base frame (as KDL's twist is).
Pose turned(const Pose& pose, const Eigen::Vector3d& w) {
  Pose p = pose;
  p.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * pose.linear();
  return p;
}

TEST(IkBenchTolerance, IsPerTwistComponentAsKdlChecksIt) {
  const double eps = 1e-5;
  const Pose target = makePose(0.5, -0.2, 0.3, 0.1, 0.2, 0.3);
  // 0.9e-5 rad about each axis: every component within, the angle (1.56e-5) is not.
  EXPECT_TRUE(withinTwistTolerance(turned(target, Eigen::Vector3d(0.9, 0.9, 0.9) * 1e-5), target, eps));
  // 1.1e-5 rad about one axis: one component beyond.
  EXPECT_FALSE(withinTwistTolerance(turned(target, Eigen::Vector3d(0, 1.1e-5, 0)), target, eps));
  // Translation likewise, component by component.
  Pose moved = target;
  moved.translation() += Eigen::Vector3d(0.9e-5, -0.9e-5, 0.9e-5);
  EXPECT_TRUE(withinTwistTolerance(moved, target, eps));
  moved.translation().x() += 0.2e-5;
  EXPECT_FALSE(withinTwistTolerance(moved, target, eps));
}

// With IkOptions' default rotation tolerance (1e-4 rad) pbd reports successes that are
// up to ten times off KDL's test; held to 1e-5 every success passes it.
TEST(IkBenchTolerance, PbdSuccessesMeetKdlsTestOnEveryTwistComponent) {
  IkBenchOptions o;
  o.urdf_path = planning::defaultPr2UrdfPath();
  o.queries = 300;
  o.cpu_budget = true;
  o.run_kdl = true;
  o.run_collision = false;
  IkBenchReport strict;
  ASSERT_THAT(runIkBench(o, &strict, nullptr), IsOk());
  EXPECT_GT(strict.pbd.successes, 280);
  EXPECT_EQ(strict.pbd.unverified, 0);
  EXPECT_EQ(strict.kdl.unverified, 0);
  const auto j = nlohmann::json::parse(formatJson(o, strict));
  EXPECT_EQ(j.at("protocol").at("pbd_orientation_tolerance").get<double>(), 1e-5);
  EXPECT_THAT(formatTable(o, strict), ::testing::HasSubstr("rotation angle <= 1e-05 rad"));

  o.pbd_orientation_tolerance = 1e-4;
  IkBenchReport loose;
  ASSERT_THAT(runIkBench(o, &loose, nullptr), IsOk());
  EXPECT_GT(loose.pbd.unverified, 0) << "the re-check does not see the looser rotation tolerance";
}

}  // namespace
}  // namespace pbd::bench
