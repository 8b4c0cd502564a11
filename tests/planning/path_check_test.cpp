// The path check's resolution bound (jointReach, pathSamples) and the two-arm check.
#include "pbd/planning/path_check.h"

#include <random>

#include "pbd/planning/kinematics.h"
#include "util/test_util.h"

namespace pbd::planning {
namespace {

class PathCheckTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_THAT(RobotModel::fromUrdfFile(PBD_SOURCE_DIR "/robots/pr2/pr2.urdf", &robot_), IsOk());
    ASSERT_THAT(ChainModel::extract(robot_, "torso_lift_link", "r_wrist_roll_link", &right_), IsOk());
    ASSERT_THAT(ChainModel::extract(robot_, "torso_lift_link", "l_wrist_roll_link", &left_), IsOk());
  }
  RobotModel robot_;
  ChainModel right_, left_;
};

// The bound holds: between two samples no vertex of a shape's bounding box moves more
// than the step, measured by forward kinematics on random moves.
TEST_F(PathCheckTest, NoShapePointMovesMoreThanTheStepBetweenSamples) {
  const Eigen::VectorXd reach = jointReach(right_);
  ASSERT_EQ(reach.size(), right_.numJoints());
  for (int j = 0; j + 1 < reach.size(); ++j) EXPECT_GE(reach[j], reach[j + 1] - 1e-12) << "joint " << j;
  std::mt19937_64 rng(3);
  ChainData a(right_), b(right_);
  double worst = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q0(7), q1(7);
    for (int j = 0; j < 7; ++j) {
      q0[j] = std::uniform_real_distribution<double>(-1.5, 1.5)(rng);
      q1[j] = q0[j] + std::uniform_real_distribution<double>(-0.8, 0.8)(rng);
    }
    const double step = 0.01;
    const int n = pathSamples(reach, q1 - q0, step);
    for (int i = 0; i < n; ++i) {
      forwardKinematics(right_, a, q0 + (q1 - q0) * (static_cast<double>(i) / n));
      forwardKinematics(right_, b, q0 + (q1 - q0) * (static_cast<double>(i + 1) / n));
      for (const auto& s : right_.attachedShapes()) {
        if (s.frame < 0) continue;
        const Pose pa = a.frames[static_cast<std::size_t>(s.frame)] * s.offset;
        const Pose pb = b.frames[static_cast<std::size_t>(s.frame)] * s.offset;
        const Eigen::Vector3d h = s.shape.type == ShapeType::kBox ? Eigen::Vector3d(0.5 * s.shape.box_size)
                                                                  : Eigen::Vector3d::Constant(s.shape.radius);
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3d v((c & 1 ? 1 : -1) * h.x(), (c & 2 ? 1 : -1) * h.y(), (c & 4 ? 1 : -1) * h.z());
          worst = std::max(worst, (pa * v - pb * v).norm() / step);
        }
      }
    }
  }
  EXPECT_LE(worst, 1.0);  // at most one step
  EXPECT_GT(worst, 0.2);  // and not a bound so loose that most samples are wasted
}

TEST_F(PathCheckTest, AMoveThroughABoxIsFoundAndNamedAndAClearOneIsNot) {
  CollisionWorld world(robot_);
  ASSERT_THAT(world.setJointPositions({{"l_shoulder_pan_joint", 1.4}}), IsOk());
  // The right wrist in front of the torso at two elbow angles; a box where the hand passes.
  Eigen::VectorXd from = Eigen::VectorXd::Zero(7), to = Eigen::VectorXd::Zero(7);
  from[0] = -0.6;
  to[0] = 0.3;
  ChainData mid(right_);
  forwardKinematics(right_, mid, (from + to) / 2);
  Pose box = world.linkPose("torso_lift_link") * mid.tip;
  ASSERT_THAT(world.addBox("crate", box, Eigen::Vector3d(0.05, 0.05, 0.05)), IsOk());
  ArmCollisionChecker r(world, right_), l(world, left_);
  std::vector<std::string> left_links, right_links;
  for (const auto& s : left_.attachedShapes()) left_links.push_back(s.link);
  for (const auto& s : right_.attachedShapes()) right_links.push_back(s.link);
  r.setExcludedLinks(left_links);
  l.setExcludedLinks(right_links);
  Eigen::VectorXd lq = Eigen::VectorXd::Zero(7);
  lq[0] = 1.4;
  const std::array<Eigen::VectorXd, 2> reach = {jointReach(right_), jointReach(left_)};
  ASSERT_FALSE(r.inCollision(from, true));
  ASSERT_FALSE(r.inCollision(to, true));
  const PathCheckResult hit = checkTwoArmPath({&r, &l}, reach, {from, lq}, {to, lq}, PathCheckOptions{});
  EXPECT_EQ(hit.outcome, PathOutcome::kWorld) << toString(hit.outcome);
  EXPECT_EQ(hit.arm, 0);
  EXPECT_EQ(hit.pair.other, "crate");
  EXPECT_GT(hit.s, 0.0);
  EXPECT_LT(hit.s, 1.0);
  r.setIgnoredObjects({"crate"});
  const PathCheckResult clear = checkTwoArmPath({&r, &l}, reach, {from, lq}, {to, lq}, PathCheckOptions{});
  EXPECT_TRUE(clear.clear()) << clear.pair.text();
  EXPECT_GE(clear.samples, pathSamples(reach[0], to - from, 0.01));
}

// The start is where the arm is: a hand resting 5 mm above a slab (within the 1 cm
// margin) may rise from it, not go deeper; once it has left, coming back is refused.
TEST_F(PathCheckTest, AStartWithinTheMarginMayBeLeftButNotDeepened) {
  CollisionWorld world(robot_);
  ASSERT_THAT(world.setJointPositions({{"l_shoulder_pan_joint", 1.4}}), IsOk());
  Eigen::VectorXd from = Eigen::VectorXd::Zero(7);
  from[1] = 0.3;  // the hand a little below the shoulder
  ChainData at(right_);
  forwardKinematics(right_, at, from);
  const Pose tip = world.linkPose("torso_lift_link") * at.tip;
  Pose slab = Pose::Identity();
  slab.translation() = tip.translation() - Eigen::Vector3d(0, 0, 0.5);
  ASSERT_THAT(world.addBox("slab", slab, Eigen::Vector3d(0.6, 0.6, 0.1)), IsOk());
  ArmCollisionChecker r(world, right_), l(world, left_);
  std::vector<std::string> left_links, right_links;
  for (const auto& s : left_.attachedShapes()) left_links.push_back(s.link);
  for (const auto& s : right_.attachedShapes()) right_links.push_back(s.link);
  r.setExcludedLinks(left_links);
  l.setExcludedLinks(right_links);
  // Raise the slab until the arm is 5 mm above it, measured against the slab alone.
  ArmCollisionChecker slab_only(world, right_);
  std::vector<std::string> body;
  for (const auto& link : robot_.links()) body.push_back(link.name);
  slab_only.setExcludedLinks(body);
  ASSERT_TRUE(r.marginContacts(from).empty());
  for (int i = 0; i < 4 && std::abs(slab_only.minimumDistance(from) - 0.005) > 2e-4; ++i) {
    std::string what;
    const double gap = slab_only.minimumDistance(from, &what);
    ASSERT_THAT(what, ::testing::HasSubstr("slab"));
    slab.translation().z() += gap - 0.005;
    ASSERT_THAT(world.addBox("slab", slab, Eigen::Vector3d(0.6, 0.6, 0.1)), IsOk());
  }
  ASSERT_NEAR(slab_only.minimumDistance(from), 0.005, 1e-3);
  ASSERT_TRUE(r.inCollision(from, true));
  ASSERT_FALSE(r.inCollision(from, false));
  Eigen::VectorXd lq = Eigen::VectorXd::Zero(7);
  lq[0] = 1.4;
  const std::array<Eigen::VectorXd, 2> reach = {jointReach(right_), jointReach(left_)};
  Eigen::VectorXd up = from, down = from;
  up[1] -= 0.3;    // shoulder lift: the hand rises
  down[1] += 0.2;  // and sinks into the slab
  const PathCheckResult rise = checkTwoArmPath({&r, &l}, reach, {from, lq}, {up, lq}, PathCheckOptions{});
  EXPECT_TRUE(rise.clear()) << rise.pair.text() << " at " << rise.s;
  EXPECT_GE(rise.start_contacts, 1);
  const PathCheckResult sink = checkTwoArmPath({&r, &l}, reach, {from, lq}, {down, lq}, PathCheckOptions{});
  EXPECT_EQ(sink.outcome, PathOutcome::kWorld);
  EXPECT_EQ(sink.pair.other, "slab");
  // The tolerance is for the move's own start only: afterwards it is cleared.
  EXPECT_TRUE(r.startContacts().empty());
  EXPECT_TRUE(r.inCollision(from, true));
  // Checker level: a start contact that was left is dropped, so coming back is a hit.
  r.setStartContacts(r.marginContacts(from));
  ASSERT_FALSE(r.startContacts().empty());
  EXPECT_FALSE(r.inCollision(from, true));  // still the start contact, no deeper
  EXPECT_FALSE(r.inCollision(up, true));    // left it
  EXPECT_TRUE(r.startContacts().empty());
  EXPECT_TRUE(r.inCollision(from, true));  // back: a new contact
  // Kept contacts (the action's start): never dropped, and never deeper.
  r.setKeptContacts(r.marginContacts(from));
  EXPECT_FALSE(r.inCollision(from, true));
  EXPECT_FALSE(r.inCollision(up, true));
  EXPECT_FALSE(r.inCollision(from, true));  // back at the start's depth: still kept
  Eigen::VectorXd lower = from;
  lower[1] += 0.02;
  EXPECT_TRUE(r.inCollision(lower, true));  // deeper than at the start
  EXPECT_LT(slab_only.minimumDistance(lower), 0.004);
}

}  // namespace
}  // namespace pbd::planning
