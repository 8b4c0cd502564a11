#include "pbd/execution/trajectory.h"

#include <random>

#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

// PR2-like arm limits: velocities from the PR2 URDF's <limit velocity> of the
// shoulder pan .. wrist roll joints, accelerations a plausible controller setting.
ArmJointLimits pr2LikeLimits() {
  ArmJointLimits l;
  l.max_velocity.resize(7);
  l.max_velocity << 2.088, 2.082, 3.27, 3.3, 3.6, 3.078, 3.6;
  l.max_acceleration = Eigen::VectorXd::Constant(7, 4.0);
  l.continuous = {false, false, false, false, true, false, true};
  return l;
}

std::array<std::vector<Eigen::VectorXd>, 2> randomKeyframes(std::mt19937& rng, int k) {
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  std::array<std::vector<Eigen::VectorXd>, 2> c;
  for (int arm = 0; arm < 2; ++arm)
    for (int i = 0; i < k; ++i) {
      Eigen::VectorXd q(7);
      for (int j = 0; j < 7; ++j) q[j] = u(rng);
      c[arm].push_back(q);
    }
  // One segment where the left arm stays still and one where both do.
  c[1][2] = c[1][1];
  c[0][3] = c[0][2];
  c[1][3] = c[1][2];
  return c;
}

class TrajectoryProfiles : public ::testing::TestWithParam<TimingOptions::Profile> {};

TEST_P(TrajectoryProfiles, LimitsHoldOnEverySampleAndArmsArriveTogether) {
  std::mt19937 rng(11);
  TimingOptions o;
  o.profile = GetParam();
  const std::array<ArmJointLimits, 2> limits = {pr2LikeLimits(), pr2LikeLimits()};
  for (int trial = 0; trial < 10; ++trial) {
    const auto c = randomKeyframes(rng, 6);
    SynchronizedTrajectory traj;
    std::string error;
    ASSERT_TRUE(timeTrajectory(c, limits, o, &traj, &error)) << error;
    ASSERT_EQ(traj.numKeyframes(), 6);
    double peak_ratio = 0.0;
    const double dt = 1e-3;
    for (double t = 0.0; t <= traj.duration(); t += dt) {
      const auto s = traj.sample(t);
      for (int arm = 0; arm < 2; ++arm)
        for (int j = 0; j < 7; ++j) {
          const double v = std::abs(s.velocity[arm][j]) / (o.velocity_scale * limits[arm].max_velocity[j]);
          const double a = std::abs(s.acceleration[arm][j]) / (o.acceleration_scale * limits[arm].max_acceleration[j]);
          ASSERT_LE(v, 1.0 + 1e-9) << "velocity limit exceeded, arm " << arm << " joint " << j << " t=" << t;
          ASSERT_LE(a, 1.0 + 1e-9) << "acceleration limit exceeded, arm " << arm << " joint " << j << " t=" << t;
          peak_ratio = std::max({peak_ratio, v, a});
        }
    }
    // Time-optimal for the path: some joint really reaches a limit.
    EXPECT_GT(peak_ratio, 0.97);
    // Both arms reach keyframe k at the same instant, at rest.
    for (int k = 0; k < traj.numKeyframes(); ++k) {
      const auto s = traj.sample(traj.keyframeTime(k));
      for (int arm = 0; arm < 2; ++arm) {
        EXPECT_TRUE(s.position[arm].isApprox(traj.keyframe(arm, k), 1e-12) || traj.keyframe(arm, k).norm() < 1e-12);
        EXPECT_LT(s.velocity[arm].cwiseAbs().maxCoeff(), 1e-9);
      }
    }
    // Velocity integrates to position (the profile is consistent).
    for (int arm = 0; arm < 2; ++arm) {
      Eigen::VectorXd q = traj.sample(0).position[arm];
      for (double t = 0.0; t < traj.duration(); t += 1e-4) q += 1e-4 * traj.sample(t + 0.5e-4).velocity[arm];
      EXPECT_LT((q - traj.keyframe(arm, traj.numKeyframes() - 1)).cwiseAbs().maxCoeff(), 1e-4);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, TrajectoryProfiles,
                         ::testing::Values(TimingOptions::Profile::kQuintic, TimingOptions::Profile::kTrapezoidal));

TEST(Trajectory, StillSegmentsTakeTheMinimumDuration) {
  TimingOptions o;
  o.min_segment_duration = 0.3;
  std::array<std::vector<Eigen::VectorXd>, 2> c;
  for (int arm = 0; arm < 2; ++arm) c[arm] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7)};
  SynchronizedTrajectory traj;
  std::string error;
  ASSERT_TRUE(timeTrajectory(c, {pr2LikeLimits(), pr2LikeLimits()}, o, &traj, &error)) << error;
  EXPECT_DOUBLE_EQ(traj.duration(), 0.3);
}

TEST(Trajectory, ContinuousJointsTakeTheShortWay) {
  std::array<std::vector<Eigen::VectorXd>, 2> c;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(7), b = Eigen::VectorXd::Zero(7);
  a[4] = 3.0;   // forearm roll, continuous
  b[4] = -3.0;  // 0.283 rad the short way, 6 rad the long way
  a[0] = 0.5;   // shoulder pan, not continuous: must not wrap
  b[0] = -0.5;
  c[0] = {a, b};
  c[1] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7)};
  SynchronizedTrajectory traj;
  std::string error;
  ASSERT_TRUE(timeTrajectory(c, {pr2LikeLimits(), pr2LikeLimits()}, TimingOptions{}, &traj, &error)) << error;
  EXPECT_NEAR(traj.keyframe(0, 1)[4], 3.0 + (2 * M_PI - 6.0), 1e-12);
  EXPECT_DOUBLE_EQ(traj.keyframe(0, 1)[0], -0.5);
  EXPECT_NEAR(shortestAngularDistance(3.0, -3.0), 2 * M_PI - 6.0, 1e-12);
  EXPECT_NEAR(shortestAngularDistance(-3.0, 3.0), -(2 * M_PI - 6.0), 1e-12);
  EXPECT_NEAR(shortestAngularDistance(0.0, M_PI), M_PI, 1e-12);
}

TEST(Trajectory, MinimalDurationFormulas) {
  using P = TimingOptions::Profile;
  // Trapezoid, triangular case: d = 1, a = 4: 2 sqrt(1/4) = 1 s (peak velocity 2 < v_max 3).
  EXPECT_NEAR(minimalDuration(1.0, 3.0, 4.0, P::kTrapezoidal), 1.0, 1e-12);
  // Trapezoid with cruise: d = 4, v = 1, a = 1: 4/1 + 1/1 = 5 s.
  EXPECT_NEAR(minimalDuration(4.0, 1.0, 1.0, P::kTrapezoidal), 5.0, 1e-12);
  // Quintic, velocity bound: 1.875 d / v.
  EXPECT_NEAR(minimalDuration(2.0, 1.0, 100.0, P::kQuintic), 3.75, 1e-12);
  EXPECT_EQ(minimalDuration(0.0, 1.0, 1.0, P::kQuintic), 0.0);
}

TEST(Trajectory, InconsistentInputIsRefusedWithAReason) {
  std::array<std::vector<Eigen::VectorXd>, 2> c;
  c[0] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7)};
  c[1] = {Eigen::VectorXd::Zero(7)};
  SynchronizedTrajectory traj;
  std::string error;
  const std::array<ArmJointLimits, 2> limits = {pr2LikeLimits(), pr2LikeLimits()};
  EXPECT_FALSE(timeTrajectory(c, limits, TimingOptions{}, &traj, &error));
  EXPECT_THAT(error, HasSubstr("same number"));
  c[1] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(6)};
  EXPECT_FALSE(timeTrajectory(c, limits, TimingOptions{}, &traj, &error));
  EXPECT_THAT(error, HasSubstr("left arm, keyframe 1: 6 joint values for 7 joints"));
  c[1] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, std::nan(""))};
  EXPECT_FALSE(timeTrajectory(c, limits, TimingOptions{}, &traj, &error));
  EXPECT_THAT(error, HasSubstr("not finite"));
  auto bad = limits;
  bad[0].max_velocity[2] = 0.0;
  c[1] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7)};
  EXPECT_FALSE(timeTrajectory(c, bad, TimingOptions{}, &traj, &error));
  EXPECT_THAT(error, HasSubstr("right arm joint 2: velocity limit"));
  TimingOptions o;
  o.velocity_scale = 1.5;
  EXPECT_FALSE(timeTrajectory(c, limits, o, &traj, &error));
  EXPECT_THAT(error, HasSubstr("velocity_scale"));
}

// A recorded path as vias: an arc (gentle bends) then a reversal (a sharp corner).
TEST(TrajectoryVias, PassThroughEveryViaWithinVelocityLimitsAndStopOnlyAtSharpCorners) {
  const std::array<ArmJointLimits, 2> limits = {pr2LikeLimits(), pr2LikeLimits()};
  TimingOptions o;
  std::array<std::vector<Eigen::VectorXd>, 2> c;
  for (int arm = 0; arm < 2; ++arm) c[arm] = {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7)};
  std::vector<std::array<std::vector<Eigen::VectorXd>, 2>> vias(1);
  // Right arm: joints 0 and 1 along a quarter circle of radius 0.5 (30 vias), then back
  // along joint 0 (the reversal), ending at keyframe 1.
  for (int i = 0; i <= 30; ++i) {
    const double a = 0.5 * M_PI * i / 30.0;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
    q[0] = 0.3 + 0.5 * std::sin(a);
    q[1] = 0.5 - 0.5 * std::cos(a);
    vias[0][0].push_back(q);
    vias[0][1].push_back(Eigen::VectorXd::Zero(7));  // the left arm rests
  }
  c[0][1] = vias[0][0].back();
  c[0][1][0] -= 0.4;  // from the arc's end straight back: a 90-degree turn
  SynchronizedTrajectory traj;
  std::string error;
  ASSERT_TRUE(timeTrajectory(c, vias, limits, o, &traj, &error)) << error;
  EXPECT_EQ(traj.numKeyframes(), 2);
  // Legs: to the path's start, the arc, the last piece after the corner.
  EXPECT_EQ(traj.numLegs(), 3);
  const auto points = traj.segmentWaypoints(0);
  ASSERT_EQ(points[0].size(), 33u);  // keyframe, 31 vias, keyframe
  // Every via is passed: some sample comes within 2 mrad of it.
  std::vector<double> nearest(31, 1e9);
  double peak_ratio = 0.0, speed_mid_arc = 0.0;
  const double dt = 0.001;
  for (double t = 0.0; t <= traj.duration(); t += dt) {
    const auto s = traj.sample(t);
    for (int v = 0; v < 31; ++v) nearest[v] = std::min(nearest[v], (s.position[0] - vias[0][0][v]).norm());
    for (int j = 0; j < 7; ++j)
      peak_ratio = std::max(peak_ratio, std::abs(s.velocity[0][j]) / (o.velocity_scale * limits[0].max_velocity[j]));
    if ((s.position[0] - vias[0][0][15]).norm() < 0.01) speed_mid_arc = std::max(speed_mid_arc, s.velocity[0].norm());
    EXPECT_LE(s.velocity[1].norm(), 1e-12) << "the resting arm stays";
  }
  for (int v = 0; v < 31; ++v) EXPECT_LT(nearest[v], 2e-3) << "via " << v;
  EXPECT_LE(peak_ratio, 1.0 + 1e-9) << "a joint exceeded its scaled velocity limit";
  EXPECT_GT(peak_ratio, 0.5) << "the path should run near the limit, not crawl";
  EXPECT_GT(speed_mid_arc, 0.1) << "no stop inside the arc";
  // At the corner (the arc's last via) the arm is at rest.
  double corner_speed = 1e9;
  for (double t = 0.0; t <= traj.duration(); t += dt) {
    const auto s = traj.sample(t);
    if ((s.position[0] - vias[0][0].back()).norm() < 1e-6) corner_speed = std::min(corner_speed, s.velocity[0].norm());
  }
  EXPECT_LT(corner_speed, 1e-3);
  // The end is keyframe 1 exactly, at rest.
  const auto end = traj.sample(traj.duration());
  EXPECT_LE((end.position[0] - c[0][1]).norm(), 1e-12);
  EXPECT_LE(end.velocity[0].norm(), 1e-9);
  // Vias for both arms must match in number.
  vias[0][1].pop_back();
  EXPECT_FALSE(timeTrajectory(c, vias, limits, o, &traj, &error));
  EXPECT_THAT(error, HasSubstr("same number of vias"));
}

TEST(TrajectoryVias, WithoutViasTheTimingIsThePlainOne) {
  std::mt19937 rng(5);
  const auto c = randomKeyframes(rng, 5);
  const std::array<ArmJointLimits, 2> limits = {pr2LikeLimits(), pr2LikeLimits()};
  SynchronizedTrajectory plain, with_empty;
  std::string error;
  ASSERT_TRUE(timeTrajectory(c, limits, TimingOptions{}, &plain, &error)) << error;
  ASSERT_TRUE(timeTrajectory(c, std::vector<std::array<std::vector<Eigen::VectorXd>, 2>>(4), limits, TimingOptions{},
                             &with_empty, &error))
      << error;
  EXPECT_EQ(plain.numLegs(), 4);
  for (int k = 0; k < plain.numKeyframes(); ++k) EXPECT_DOUBLE_EQ(plain.keyframeTime(k), with_empty.keyframeTime(k));
}

}  // namespace
}  // namespace pbd
