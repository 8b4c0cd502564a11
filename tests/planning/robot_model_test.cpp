// The project's PR2 description against the official one, chain extraction, malformed URDFs.
#include "pbd/planning/robot_model.h"

#include <cmath>
#include <map>
#include <random>

#include "pbd/planning/kinematics.h"
#include "util/test_util.h"

namespace pbd::planning {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const std::string kPbdUrdf = PBD_SOURCE_DIR "/robots/pr2/pr2.urdf";
const std::string kOfficialUrdf = "pr2_description/expanded/pr2_kinect1.urdf";

RobotModel loadPbd() {
  RobotModel m;
  Status st = RobotModel::fromUrdfFile(kPbdUrdf, &m);
  EXPECT_THAT(st, IsOk());
  return m;
}

TEST(RobotModelTest, LoadsThePr2) {
  RobotModel m = loadPbd();
  EXPECT_EQ(m.name(), "pr2");
  EXPECT_EQ(m.rootLink(), "base_footprint");
  ASSERT_NE(m.findJoint("r_forearm_roll_joint"), nullptr);
  EXPECT_EQ(m.findJoint("r_forearm_roll_joint")->type, JointType::kContinuous);
  EXPECT_TRUE(std::isinf(m.findJoint("r_wrist_roll_joint")->limits.upper));
  EXPECT_EQ(m.findJoint("torso_lift_joint")->type, JointType::kPrismatic);
  ASSERT_NE(m.findLink("head_mount_kinect_rgb_optical_frame"), nullptr);
  // Capsules survive the trip through URDF.
  const Link* upper = m.findLink("r_upper_arm_link");
  ASSERT_NE(upper, nullptr);
  ASSERT_EQ(upper->collisions.size(), 1u);
  EXPECT_EQ(upper->collisions[0].type, ShapeType::kCapsule);
  // Mimic joints of the gripper.
  ASSERT_TRUE(m.findJoint("r_gripper_r_finger_joint")->mimic.has_value());
  EXPECT_EQ(m.findJoint("r_gripper_r_finger_joint")->mimic->joint, "r_gripper_l_finger_joint");
}

TEST(RobotModelTest, ArmChainHasSevenJointsAndContinuousRolls) {
  RobotModel m = loadPbd();
  ChainModel c;
  ASSERT_THAT(ChainModel::extract(m, "torso_lift_link", "r_wrist_roll_link", &c), IsOk());
  ASSERT_EQ(c.numJoints(), 7);
  EXPECT_EQ(c.jointNames().front(), "r_shoulder_pan_joint");
  EXPECT_EQ(c.jointNames().back(), "r_wrist_roll_joint");
  EXPECT_TRUE(c.isContinuous(4));
  EXPECT_TRUE(c.isContinuous(6));
  EXPECT_FALSE(c.isContinuous(3));
  EXPECT_DOUBLE_EQ(c.lowerLimits()[3], -2.3213);
  // The gripper hangs off the tip: its palm and fingers move with the chain.
  int gripper_shapes = 0;
  for (const auto& s : c.attachedShapes())
    if (s.link.find("r_gripper") == 0) ++gripper_shapes;
  EXPECT_GE(gripper_shapes, 5);
}

TEST(RobotModelTest, SoftLimitsNarrowTheChain) {
  RobotModel m = loadPbd();
  ChainModel hard, soft;
  ASSERT_THAT(ChainModel::extract(m, "torso_lift_link", "r_wrist_roll_link", &hard), IsOk());
  ASSERT_THAT(ChainModel::extract(m, "torso_lift_link", "r_wrist_roll_link", &soft, ChainModel::Limits::kSoft), IsOk());
  // r_elbow_flex_joint: hard -2.3213 .. 0, soft -2.1213 .. -0.15 (official safety controller).
  EXPECT_DOUBLE_EQ(hard.upperLimits()[3], 0.0);
  EXPECT_DOUBLE_EQ(soft.lowerLimits()[3], -2.1213);
  EXPECT_DOUBLE_EQ(soft.upperLimits()[3], -0.15);
  EXPECT_TRUE(std::isinf(soft.upperLimits()[4]));  // continuous forearm roll
}

TEST(RobotModelTest, ChainErrorsNameTheLinks) {
  RobotModel m = loadPbd();
  ChainModel c;
  EXPECT_THAT(ChainModel::extract(m, "torso_lift_link", "r_wrist_rol_link", &c),
              IsErrorWith(HasSubstr("'r_wrist_rol_link'")));
  EXPECT_THAT(ChainModel::extract(m, "no_such_base", "r_wrist_roll_link", &c),
              IsErrorWith(HasSubstr("'no_such_base'")));
  EXPECT_THAT(ChainModel::extract(m, "l_shoulder_pan_link", "r_wrist_roll_link", &c),
              IsErrorWith(HasSubstr("not a descendant")));
  EXPECT_THAT(ChainModel::extract(m, "r_gripper_palm_link", "r_gripper_r_finger_link", &c),
              IsErrorWith(HasSubstr("mimic")));
}

// Joint positions for every movable joint, uniform within limits (continuous: [-pi, pi]).
std::map<std::string, double> randomJointPositions(const RobotModel& m, std::mt19937& rng) {
  std::map<std::string, double> q;
  for (const auto& j : m.joints()) {
    if (!j.movable()) continue;
    double lo = j.limits.lower, hi = j.limits.upper;
    if (j.type == JointType::kContinuous) lo = -M_PI, hi = M_PI;
    q[j.name] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

Eigen::VectorXd chainPositions(const ChainModel& c, const std::map<std::string, double>& all) {
  Eigen::VectorXd q(c.numJoints());
  for (int i = 0; i < c.numJoints(); ++i) q[i] = all.at(c.jointNames()[static_cast<std::size_t>(i)]);
  return q;
}

// The acceptance check: FK of pbd's model matches the official description's, to
// 1e-6 m, on random configurations, for a chain from the root to every link pbd keeps.
TEST(RobotModelTest, ForwardKinematicsMatchesOfficialDescription) {
  PBD_REQUIRE_SHARED_DATA(kOfficialUrdf);
  RobotModel ours = loadPbd();
  RobotModel official;
  ASSERT_THAT(RobotModel::fromUrdfFile(test::sharedDataDir() + "/" + kOfficialUrdf, &official), IsOk());

  std::mt19937 rng(20140712);
  int chains = 0;
  for (const auto& link : ours.links()) {
    ChainModel a, b;
    if (!ChainModel::extract(ours, "base_footprint", link.name, &a).ok()) continue;  // behind a mimic joint
    ASSERT_THAT(ChainModel::extract(official, "base_footprint", link.name, &b), IsOk()) << link.name;
    ASSERT_EQ(a.jointNames(), b.jointNames()) << link.name;
    ChainData da(a), db(b);
    for (int trial = 0; trial < 200; ++trial) {
      auto q = randomJointPositions(official, rng);
      forwardKinematics(a, da, chainPositions(a, q));
      forwardKinematics(b, db, chainPositions(b, q));
      ASSERT_TRUE(test::PoseNear(db.tip, da.tip, 1e-6, 1e-6)) << link.name << " trial " << trial;
    }
    ++chains;
  }
  EXPECT_GE(chains, 30);  // 44 links, those behind the mimic finger joints excluded
}

TEST(RobotModelTest, JointLimitsMatchOfficialDescription) {
  PBD_REQUIRE_SHARED_DATA(kOfficialUrdf);
  RobotModel ours = loadPbd();
  RobotModel official;
  ASSERT_THAT(RobotModel::fromUrdfFile(test::sharedDataDir() + "/" + kOfficialUrdf, &official), IsOk());
  for (const auto& j : ours.joints()) {
    const Joint* o = official.findJoint(j.name);
    ASSERT_NE(o, nullptr) << j.name;
    EXPECT_EQ(j.type, o->type) << j.name;
    EXPECT_EQ(j.parent_link, o->parent_link) << j.name;
    EXPECT_EQ(j.child_link, o->child_link) << j.name;
    if (!j.movable()) continue;
    EXPECT_TRUE((j.axis - o->axis).norm() < 1e-12) << j.name;
    if (j.type != JointType::kContinuous) {
      EXPECT_NEAR(j.limits.lower, o->limits.lower, 1e-9) << j.name;
      EXPECT_NEAR(j.limits.upper, o->limits.upper, 1e-9) << j.name;
    }
    EXPECT_NEAR(j.limits.velocity, o->limits.velocity, 1e-9) << j.name;
    EXPECT_NEAR(j.limits.effort, o->limits.effort, 1e-9) << j.name;
    EXPECT_EQ(j.mimic.has_value(), o->mimic.has_value()) << j.name;
    EXPECT_EQ(j.limits.has_soft_limits, o->limits.has_soft_limits) << j.name;
    if (j.limits.has_soft_limits) {
      EXPECT_NEAR(j.limits.soft_lower, o->limits.soft_lower, 1e-9) << j.name;
      EXPECT_NEAR(j.limits.soft_upper, o->limits.soft_upper, 1e-9) << j.name;
    }
  }
}

// ---- malformed URDFs: refused, and the message names the element.

const char* kTwoLinks = R"(<?xml version="1.0"?>
<robot name="r">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>)";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

TEST(RobotModelTest, WellFormedSmallUrdfParses) {
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(kTwoLinks, &m), IsOk());
  EXPECT_EQ(m.rootLink(), "a");
}

// Joints that do not make the links a tree are refused before urdfdom reads them: urdfdom
// never frees the links of a loop (fuzz_urdf's LeakSanitizer finding).
TEST(RobotModelTest, RefusesJointsThatLeadALinkBackToItself) {
  const std::string loop = replaced(kTwoLinks, "</robot>", R"(<joint name="back" type="fixed">
    <parent link="b"/><child link="a"/>
  </joint>
</robot>)");
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(loop, &m), IsErrorWith(AllOf(HasSubstr("back to itself"), HasSubstr("tree"))));
}

TEST(RobotModelTest, RefusesALinkThatIsTheChildOfTwoJoints) {
  const std::string two = replaced(kTwoLinks, "</robot>", R"(<link name="c"/>
  <joint name="second" type="fixed">
    <parent link="c"/><child link="b"/>
  </joint>
</robot>)");
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(two, &m),
              IsErrorWith(AllOf(HasSubstr("'b'"), HasSubstr("'j'"), HasSubstr("'second'"))));
}

// fuzz_urdf's input as found (the PR2 description mutated by libFuzzer): refused, and under
// LeakSanitizer nothing of it is left allocated.
TEST(RobotModelTest, RefusesTheFuzzersJointLoopInput) {
  const std::string xml = test::readFile(PBD_SOURCE_DIR "/tests/planning/fixtures/fuzz_urdf_joint_loop.urdf");
  ASSERT_FALSE(xml.empty());
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(xml, &m), IsErrorWith(HasSubstr("tree")));
}

TEST(RobotModelTest, RefusesJointWithMissingParentLink) {
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(replaced(kTwoLinks, "<parent link=\"a\"/>", "<parent link=\"zz\"/>"), &m),
              IsErrorWith(AllOf(HasSubstr("zz"), HasSubstr("j"))));
}

TEST(RobotModelTest, RefusesRevoluteJointWithoutLimits) {
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(
                  replaced(kTwoLinks, "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>", ""), &m),
              IsErrorWith(HasSubstr("j")));
}

TEST(RobotModelTest, RefusesZeroAxis) {
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(replaced(kTwoLinks, "0 0 1", "0 0 0"), &m),
              IsErrorWith(AllOf(HasSubstr("joint 'j'"), HasSubstr("axis"))));
}

TEST(RobotModelTest, RefusesInvertedLimits) {
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString(replaced(kTwoLinks, "lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""), &m),
              IsErrorWith(AllOf(HasSubstr("joint 'j'"), HasSubstr("lower"))));
}

TEST(RobotModelTest, RefusesBadGeometry) {
  RobotModel m;
  const std::string bad = replaced(kTwoLinks, "<link name=\"b\"/>",
                                   "<link name=\"b\"><collision><geometry><box size=\"1 x 1\"/></geometry></collision></link>");
  EXPECT_THAT(RobotModel::fromUrdfString(bad, &m), IsErrorWith(AllOf(HasSubstr("[b]"), HasSubstr("[x]"))));
}

TEST(RobotModelTest, RefusesNonXmlAndNamesFile) {
  RobotModel m;
  EXPECT_THAT(RobotModel::fromUrdfString("<robot name=\"x\"><link name=\"a\">", &m), IsErrorWith(HasSubstr("URDF")));
  EXPECT_THAT(RobotModel::fromUrdfFile("/nonexistent/robot.urdf", &m), IsErrorWith(HasSubstr("/nonexistent/robot.urdf")));
  test::TempDir dir;
  test::writeFile(dir.file("bad.urdf"), replaced(kTwoLinks, "<child link=\"b\"/>", ""));
  EXPECT_THAT(RobotModel::fromUrdfFile(dir.file("bad.urdf"), &m), IsErrorWith(AllOf(HasSubstr("bad.urdf"), HasSubstr("j"))));
}

}  // namespace
}  // namespace pbd::planning
