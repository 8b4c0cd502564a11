// The collision world: primitives, the cloud as an OctoMap, the other arm, margins, the
// clearance constraint's gradient, and collision-aware IK.
#include "pbd/planning/collision.h"

#include <algorithm>
#include <random>

#include "util/test_util.h"

namespace pbd::planning {
namespace {

using ::testing::HasSubstr;

class CollisionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_THAT(RobotModel::fromUrdfFile(PBD_SOURCE_DIR "/robots/pr2/pr2.urdf", &robot_), IsOk());
    ASSERT_THAT(ChainModel::extract(robot_, "torso_lift_link", "r_wrist_roll_link", &chain_), IsOk());
    world_ = std::make_unique<CollisionWorld>(robot_);
    // Left arm out of the way (raised to its side), as the benchmark has it.
    ASSERT_THAT(world_->setJointPositions({{"l_shoulder_pan_joint", 1.4}, {"l_shoulder_lift_joint", -0.3}}), IsOk());
    checker_ = std::make_unique<ArmCollisionChecker>(*world_, chain_);
  }
  // A point given in the torso frame, in the root frame (the world's).
  Eigen::Vector3d inRoot(const Eigen::Vector3d& p_torso) const { return world_->linkPose("torso_lift_link") * p_torso; }
  Pose boxPose(const Eigen::Vector3d& p_torso) const {
    Pose p = Pose::Identity();
    p.translation() = inRoot(p_torso);
    return p;
  }

  RobotModel robot_;
  ChainModel chain_;
  std::unique_ptr<CollisionWorld> world_;
  std::unique_ptr<ArmCollisionChecker> checker_;
};

TEST_F(CollisionTest, OptionsValidation) {
  std::string why;
  EXPECT_TRUE(CollisionOptions().IsValid(&why)) << why;
  CollisionOptions o;
  o.octomap_resolution = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("octomap_resolution"));
  EXPECT_LE(CollisionOptions().octomap_resolution, 0.02);
  EXPECT_GE(CollisionOptions().octomap_resolution, 0.01);
}

TEST_F(CollisionTest, UnknownJointIsRefused) {
  EXPECT_THAT(world_->setJointPositions({{"r_elbow_joint", 0.1}}), IsErrorWith(HasSubstr("'r_elbow_joint'")));
}

TEST_F(CollisionTest, ArmStraightForwardIsFree) {
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  std::string what;
  EXPECT_FALSE(checker_->inCollision(q, true, &what)) << what;
  EXPECT_GT(checker_->minimumDistance(q), 0.01);
}

TEST_F(CollisionTest, BoxOnTheForearmCollidesUntilRemovedOrIgnored) {
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  // At q = 0 the forearm runs along x from the elbow (0.5 m in front of the torso).
  ASSERT_THAT(world_->addBox("cup", boxPose({0.65, -0.188, 0.0}), Eigen::Vector3d(0.05, 0.05, 0.05)), IsOk());
  std::string what;
  EXPECT_TRUE(checker_->inCollision(q, false, &what));
  EXPECT_THAT(what, HasSubstr("cup"));
  EXPECT_THAT(what, HasSubstr("r_forearm"));
  EXPECT_LT(checker_->minimumDistance(q), 0.0);
  // The object being grasped may be touched.
  checker_->setIgnoredObject("cup");
  EXPECT_FALSE(checker_->inCollision(q, false));
  checker_->setIgnoredObject("");
  EXPECT_TRUE(checker_->inCollision(q, false));
  EXPECT_TRUE(world_->removeObject("cup"));
  EXPECT_FALSE(checker_->inCollision(q, false));
}

TEST_F(CollisionTest, MarginCatchesNearMisses) {
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  // The upper arm's capsule (r 0.085 about x, x 0.311 .. 0.499 in the torso frame at q = 0)
  // and a plate 5 mm below it.
  ASSERT_THAT(world_->addBox("plate", boxPose({0.40, -0.188, -0.10}), Eigen::Vector3d(0.05, 0.05, 0.02)), IsOk());
  EXPECT_FALSE(checker_->inCollision(q, false));
  EXPECT_TRUE(checker_->inCollision(q, true));
  std::string what;
  EXPECT_NEAR(checker_->minimumDistance(q, &what), 0.005, 1e-4);
  EXPECT_THAT(what, HasSubstr("r_upper_arm_link"));
}

TEST_F(CollisionTest, CloudVoxelsCollideAndKnownObjectsHideTheirPoints) {
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  // A dense block of points around the forearm.
  std::vector<Eigen::Vector3f> cloud;
  for (double x = 0.6; x <= 0.7; x += 0.005)
    for (double y = -0.22; y <= -0.16; y += 0.005)
      for (double z = -0.03; z <= 0.03; z += 0.005) cloud.push_back(inRoot({x, y, z}).cast<float>());
  EXPECT_GT(world_->setPointCloud(cloud), 0);
  std::string what;
  EXPECT_TRUE(checker_->inCollision(q, false, &what));
  EXPECT_THAT(what, HasSubstr("octomap"));
  EXPECT_LT(checker_->minimumDistance(q), 0.0);
  // The same points inside a known object: dropped from the map; the primitive stands.
  ASSERT_THAT(world_->addBox("block", boxPose({0.65, -0.19, 0.0}), Eigen::Vector3d(0.1, 0.06, 0.06)), IsOk());
  EXPECT_EQ(world_->setPointCloud(cloud), 0);
  checker_->setIgnoredObject("block");
  EXPECT_FALSE(checker_->inCollision(q, false));
  // Non-finite points are skipped.
  EXPECT_EQ(world_->setPointCloud({Eigen::Vector3f(NAN, 0, 0)}), 0);
}

TEST_F(CollisionTest, OtherArmIsAnObstacle) {
  // Both arms straight forward and turned towards each other cross in front of the torso.
  ASSERT_THAT(world_->setJointPositions({{"l_shoulder_pan_joint", -0.6}, {"l_shoulder_lift_joint", 0.0}}), IsOk());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[0] = 0.6;
  std::string what;
  EXPECT_TRUE(checker_->inCollision(q, false, &what));
  EXPECT_THAT(what, HasSubstr(" and l_"));
}

TEST_F(CollisionTest, AHandOnlyObjectIsIgnoredByTheHandAloneNotByTheForearm) {
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  ChainData data(chain_);
  forwardKinematics(chain_, data, q);
  // A slab under the fingertips (the tool point 0.18 m along the wrist roll link's x).
  Pose under_tips = world_->linkPose("torso_lift_link") * data.tip;
  under_tips.translation() += under_tips.linear() * Eigen::Vector3d(0.17, 0, 0);
  under_tips.linear().setIdentity();
  ASSERT_THAT(world_->addBox("table", under_tips, Eigen::Vector3d(0.04, 0.04, 0.04)), IsOk());
  std::string what;
  ASSERT_TRUE(checker_->inCollision(q, true, &what));
  EXPECT_THAT(what, HasSubstr("finger"));
  checker_->setHandOnlyObjects({"table"});
  EXPECT_FALSE(checker_->inCollision(q, true, &what)) << what;
  // Under the forearm, the same object is an obstacle whatever the hand may touch.
  ASSERT_THAT(world_->addBox("table", boxPose({0.65, -0.188, 0.0}), Eigen::Vector3d(0.05, 0.05, 0.05)), IsOk());
  EXPECT_TRUE(checker_->inCollision(q, true, &what));
  EXPECT_THAT(what, HasSubstr("r_forearm"));
}

TEST_F(CollisionTest, TheOtherArmNeedsOnlyTheArmMargin) {
  // The left arm turned towards the right one until its nearest link is 7 mm away:
  // within the 1 cm margin, beyond the arms' 5 mm.
  std::vector<std::string> left_links, not_left;
  ChainModel left;
  ASSERT_THAT(ChainModel::extract(robot_, "torso_lift_link", "l_wrist_roll_link", &left), IsOk());
  for (const auto& s : left.attachedShapes()) left_links.push_back(s.link);
  for (const auto& l : robot_.links())
    if (std::find(left_links.begin(), left_links.end(), l.name) == left_links.end()) not_left.push_back(l.name);
  ArmCollisionChecker to_left(*world_, chain_);
  to_left.setExcludedLinks(not_left);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  double crossing = -0.6, apart = 1.4;  // shoulder pan: arms crossing / apart
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (crossing + apart);
    ASSERT_THAT(world_->setJointPositions({{"l_shoulder_pan_joint", mid}, {"l_shoulder_lift_joint", 0.0}}), IsOk());
    (to_left.minimumDistance(q) < 0.007 ? crossing : apart) = mid;
  }
  ASSERT_THAT(world_->setJointPositions({{"l_shoulder_pan_joint", apart}, {"l_shoulder_lift_joint", 0.0}}), IsOk());
  ASSERT_NEAR(to_left.minimumDistance(q), 0.007, 5e-4);
  std::string what;
  EXPECT_TRUE(checker_->inCollision(q, true, &what));
  EXPECT_THAT(what, HasSubstr(" and l_"));
  checker_->setOtherArmLinks(left_links);
  EXPECT_FALSE(checker_->inCollision(q, true, &what)) << what;
  // 3 mm is nearer than the arms' margin.
  crossing = -0.6;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (crossing + apart);
    ASSERT_THAT(world_->setJointPositions({{"l_shoulder_pan_joint", mid}, {"l_shoulder_lift_joint", 0.0}}), IsOk());
    (to_left.minimumDistance(q) < 0.003 ? crossing : apart) = mid;
  }
  ASSERT_THAT(world_->setJointPositions({{"l_shoulder_pan_joint", apart}, {"l_shoulder_lift_joint", 0.0}}), IsOk());
  EXPECT_TRUE(checker_->inCollision(q, true, &what));
  EXPECT_THAT(what, HasSubstr(" and l_"));
}

TEST_F(CollisionTest, ClearanceGradientMatchesFiniteDifferences) {
  ASSERT_THAT(world_->addBox("plate", boxPose({0.40, -0.188, -0.12}), Eigen::Vector3d(0.3, 0.3, 0.02)), IsOk());
  std::vector<Eigen::Vector3f> cloud;
  for (double x = 0.55; x <= 0.75; x += 0.01) cloud.push_back(inRoot({x, -0.188, 0.1}).cast<float>());
  world_->setPointCloud(cloud);
  const int m = checker_->size(), n = chain_.numJoints();
  ChainData data(chain_);
  std::mt19937 rng(4);
  int checked = 0, accurate = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j) q[j] = std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    q[3] = std::min(q[3], 0.0);
    q[5] = std::min(q[5], 0.0);
    std::vector<double> v(static_cast<std::size_t>(m)), g(static_cast<std::size_t>(m * n)), vp(v), vm(v);
    forwardKinematics(chain_, data, q);
    checker_->evaluate(chain_, data, q, v.data(), g.data());
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6;
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      forwardKinematics(chain_, data, qp);
      checker_->evaluate(chain_, data, qp, vp.data(), nullptr);
      forwardKinematics(chain_, data, qm);
      checker_->evaluate(chain_, data, qm, vm.data(), nullptr);
      for (int k = 0; k < m; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        // Active, clear constraints only (away from where the nearest pair switches).
        if (v[kk] <= -0.05 + 1e-9 || v[kk] > 0.02) continue;
        const double fd = (vp[kk] - vm[kk]) / (2 * h);
        if (std::abs(vp[kk] + vm[kk] - 2 * v[kk]) > 1e-7) continue;  // a kink between the samples
        const double an = g[kk * static_cast<std::size_t>(n) + static_cast<std::size_t>(j)];
        // FCL's witness points come from GJK (not exact) and are not unique between
        // parallel faces (the distance has a kink there, and any witness gives a valid
        // subgradient), so the check is statistical.
        if (std::abs(fd - an) <= std::max(1e-3, 0.02 * std::abs(fd))) ++accurate;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 50);
  EXPECT_GE(accurate, 0.9 * checked) << accurate << " of " << checked;
}

TEST_F(CollisionTest, CollisionAwareIkAvoidsAnObstacleThePlainAnswerHits) {
  IkOptions o;
  o.time_budget = 0.5;  // correctness here, not speed
  IkSolver solver(chain_, o);
  // A target in front of the robot; the plain answer's elbow gets an obstacle on it.
  Eigen::VectorXd q_target(7);
  q_target << -0.4, 0.3, -1.2, -1.4, 0.5, -0.8, 0.3;
  ChainData data(chain_);
  forwardKinematics(chain_, data, q_target);
  const Pose target = data.tip;
  Eigen::VectorXd seed = Eigen::VectorXd::Zero(7);
  seed[3] = -1.0;
  seed[5] = -1.0;
  IkResult plain = solver.solve(target, seed);
  ASSERT_TRUE(plain.success);
  forwardKinematics(chain_, data, plain.q);
  const Eigen::Vector3d elbow = data.frames[3].translation();
  ASSERT_THAT(world_->addBox("post", boxPose(elbow), Eigen::Vector3d(0.04, 0.04, 0.04)), IsOk());
  ASSERT_TRUE(checker_->inCollision(plain.q, false));

  IkResult r = solveCollisionFree(solver, *checker_, target, seed);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_FALSE(checker_->inCollision(r.q, true));
  forwardKinematics(chain_, data, r.q);
  const PoseDistance d = poseDistance(target, data.tip);
  EXPECT_LE(d.translation, 1e-5);
  EXPECT_LE(d.rotation, 1e-4);
}

TEST_F(CollisionTest, CollisionAwareIkReportsCollisionWhenThePoseIsInsideAnObstacle) {
  IkOptions o;
  o.time_budget = 0.05;
  o.budget_clock = IkOptions::BudgetClock::kThreadCpuTime;  // robust on loaded machines
  IkSolver solver(chain_, o);
  Eigen::VectorXd q(7);
  q << -0.4, 0.3, -1.2, -1.4, 0.5, -0.8, 0.3;
  ChainData data(chain_);
  forwardKinematics(chain_, data, q);
  ASSERT_THAT(world_->addBox("wall", boxPose(data.tip.translation()), Eigen::Vector3d(0.3, 0.3, 0.3)), IsOk());
  IkResult r = solveCollisionFree(solver, *checker_, data.tip, Eigen::VectorXd::Zero(7));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, IkFailure::kCollision);
  EXPECT_THAT(r.message, HasSubstr("wall"));
}

}  // namespace
}  // namespace pbd::planning
