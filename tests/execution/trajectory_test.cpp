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

}  // namespace
}  // namespace pbd
