// The MuJoCo model builder alone (sim/src/mujoco_world/model.h): a known world's MJCF
// text, compiled by MuJoCo, has the bodies, geoms, joints, actuators, equalities and
// exclusions the header describes, with the masses, sizes and poses the world and the
// options give; bad joints are named. No stepping: nothing here runs the physics.
#include "mujoco_world/model.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <memory>

#include "mujoco_world/physics.h"
#include "util/test_util.h"

namespace pbd::sim::mujoco {
namespace {

using ::testing::HasSubstr;
constexpr double kTableZ = 0.7;

WorldObject object(const std::string& name, Shape shape, const Eigen::Vector3d& size, double x, double y) {
  WorldObject o;
  o.body.id = name;
  o.body.kind = toString(shape);
  o.body.shape = shape;
  o.body.size = size;
  o.body.pose = makePose(x, y, kTableZ + 0.5 * size.z());
  return o;
}

// One of each shape, a box with a handle, a lunchbox with a hinged lid (o7, o8) and a
// jar with a threaded lid (o9, o10).
World knownWorld() {
  World w;
  w.name = "known";
  w.table.pose = makePose(0.8, 0.0, kTableZ);
  w.table.size = Eigen::Vector2d(0.7, 1.2);
  w.objects.push_back(object("box", Shape::kBox, {0.05, 0.05, 0.05}, 0.6, 0.3));          // o0
  w.objects.push_back(object("can", Shape::kCylinder, {0.06, 0.06, 0.1}, 0.6, 0.1));      // o1
  w.objects.push_back(object("cup", Shape::kCup, {0.08, 0.08, 0.1}, 0.6, -0.1));          // o2
  w.objects.push_back(object("bowl", Shape::kBowl, {0.15, 0.15, 0.06}, 0.6, -0.3));       // o3
  w.objects.push_back(object("bin", Shape::kBin, {0.2, 0.15, 0.1}, 0.9, 0.3));            // o4
  WorldObject pan_lid = object("pan lid", Shape::kCylinder, {0.2, 0.2, 0.01}, 0.9, 0.0);  // o5
  pan_lid.body.handle_size = Eigen::Vector3d(0.03, 0.03, 0.02);
  pan_lid.body.handle_offset = Eigen::Vector3d(0.0, 0.0, 0.015);
  w.objects.push_back(pan_lid);
  w.objects.push_back(object("block", Shape::kBox, {0.03, 0.03, 0.03}, 1.0, -0.2));  // o6
  WorldObject lunchbox = object("lunchbox", Shape::kBox, {0.2, 0.12, 0.06}, 0.9, -0.3);  // o7
  WorldObject lid = object("lunchbox lid", Shape::kBox, {0.2, 0.12, 0.01}, 0.9, -0.3);   // o8
  lid.body.pose = makePose(0.9, -0.3, kTableZ + 0.065);
  ObjectJoint hinge;
  hinge.type = ObjectJoint::Type::kHinge;
  hinge.parent = "lunchbox";
  hinge.anchor = Eigen::Vector3d(-0.1, 0.0, 0.03);
  hinge.axis = Eigen::Vector3d::UnitY();
  hinge.range = Eigen::Vector2d(-2.0, 0.0);
  lid.joint = hinge;
  w.objects.push_back(lunchbox);
  w.objects.push_back(lid);
  WorldObject jar = object("jar", Shape::kCylinder, {0.08, 0.08, 0.12}, 1.05, 0.1);       // o9
  WorldObject jar_lid = object("jar lid", Shape::kCylinder, {0.08, 0.08, 0.02}, 1.05, 0.1);  // o10
  jar_lid.body.pose = makePose(1.05, 0.1, kTableZ + 0.13);
  ObjectJoint thread;
  thread.type = ObjectJoint::Type::kScrew;
  thread.parent = "jar";
  thread.anchor = Eigen::Vector3d(0.0, 0.0, 0.06);
  thread.range = Eigen::Vector2d(0.0, 4.0 * M_PI);
  thread.pitch = 0.004;
  jar_lid.joint = thread;
  w.objects.push_back(jar);
  w.objects.push_back(jar_lid);
  return w;
}

const std::array<Pose, 2> kHands = {makePose(0.5, -0.2, 1.0, 0.0, M_PI / 2, 0.0),
                                    makePose(0.5, 0.2, 1.1, 0.0, M_PI / 2, 0.3)};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

class MujocoModelTest : public ::testing::Test {
 protected:
  void build(const World& w, const MujocoWorldOptions& options = {}) {
    ASSERT_THAT(buildModelXml(w, options, kHands, {}, &xml), IsOk());
    mjModel* compiled = nullptr;
    ASSERT_THAT(compileModel(w.name, xml, &compiled), IsOk());
    m.reset(compiled);
  }
  int id(mjtObj type, const std::string& name) const { return mj_name2id(m.get(), type, name.c_str()); }
  // The number of names of `type` starting with `prefix`.
  int countNamed(mjtObj type, int n, const std::string& prefix) const {
    int count = 0;
    for (int i = 0; i < n; ++i)
      if (const char* name = mj_id2name(m.get(), type, i); name && std::string(name).rfind(prefix, 0) == 0) ++count;
    return count;
  }
  double bodyMass(const std::string& name) const { return m->body_mass[id(mjOBJ_BODY, name)]; }

  std::string xml;
  ModelPtr m;
};

TEST_F(MujocoModelTest, AKnownWorldHasTheBodiesGeomsJointsAndActuatorsTheHeaderDescribes) {
  build(knownWorld());
  // The world body; 10 free objects (the hinged lid sits inside the lunchbox's body), the
  // hinged lid, the jar's nut; per hand a mocap body, the hand and two fingers.
  EXPECT_EQ(m->nbody, 1 + 10 + 1 + 1 + 2 * 4);
  // Floor and table; box 1, can 6 (a 12-sided prism of 6 boxes), cup and bowl 3 (a
  // hexagon bottom) + 16 walls each, bin 1 + 4, pan lid 6 + its handle, block 1,
  // lunchbox and its lid 1 each, jar and its lid 6 each; per hand a palm and two pads.
  EXPECT_EQ(m->ngeom, 2 + 1 + 6 + 19 + 19 + 5 + 7 + 1 + 2 + 12 + 2 * 3);
  EXPECT_EQ(countNamed(mjOBJ_GEOM, m->ngeom, "o2:wall"), 16);
  EXPECT_EQ(countNamed(mjOBJ_GEOM, m->ngeom, "o4:wall"), 4);
  EXPECT_EQ(countNamed(mjOBJ_GEOM, m->ngeom, "o1#"), 5);  // and "o1" itself
  EXPECT_GE(id(mjOBJ_GEOM, "o5:handle"), 0);
  // Free joints: 10 objects and 2 hands; the lid's hinge; the nut's turn and advance; 4
  // finger slides.
  EXPECT_EQ(m->njnt, 12 + 1 + 2 + 4);
  EXPECT_EQ(m->nq, 12 * 7 + 1 + 2 + 4);
  EXPECT_EQ(m->nu, 4);
  EXPECT_EQ(m->nmocap, 2);
  // The hands' welds, the jar's thread (a joint equality) and its nut-lid weld.
  EXPECT_EQ(m->neq, 4);
  // The fingers of each hand, and the jar with its lid.
  EXPECT_EQ(m->nexclude, 3);
  for (const char* name : {"o0", "o8", "o9", "o10", "o10:nut", "mocap_r", "hand_l", "lf_r", "rf_l"})
    EXPECT_GE(id(mjOBJ_BODY, name), 0) << name;
  for (const char* name : {"o8", "o10:turn", "o10:advance", "hand_r", "lf_l"})
    EXPECT_GE(id(mjOBJ_JOINT, name), 0) << name;
  for (const char* name : {"lf_r", "rf_r", "lf_l", "rf_l"}) EXPECT_GE(id(mjOBJ_ACTUATOR, name), 0) << name;
}

TEST_F(MujocoModelTest, JointsNestInTheirParentsAndTheThreadStartsOff) {
  build(knownWorld());
  const int lunchbox = id(mjOBJ_BODY, "o7"), lid = id(mjOBJ_BODY, "o8");
  EXPECT_EQ(m->body_parentid[lid], lunchbox);
  const int hinge = id(mjOBJ_JOINT, "o8");
  EXPECT_EQ(m->jnt_type[hinge], mjJNT_HINGE);
  EXPECT_NEAR(m->jnt_range[2 * hinge], -2.0, 1e-9);
  EXPECT_NEAR(m->jnt_range[2 * hinge + 1], 0.0, 1e-9);
  EXPECT_EQ(m->body_parentid[id(mjOBJ_BODY, "o10:nut")], id(mjOBJ_BODY, "o9"));
  // The threaded lid stays a free body of the world, welded only once it catches.
  EXPECT_EQ(m->body_parentid[id(mjOBJ_BODY, "o10")], 0);
  const int weld = id(mjOBJ_EQUALITY, "o10:on");
  ASSERT_GE(weld, 0);
  EXPECT_EQ(m->eq_active[weld], 0);
  // The turn reaches 5 x kThreadRelease below the thread's start.
  const int turn = id(mjOBJ_JOINT, "o10:turn");
  EXPECT_NEAR(m->jnt_range[2 * turn], -5.0 * kThreadRelease, 1e-9);
  EXPECT_NEAR(m->jnt_range[2 * turn + 1], 4.0 * M_PI, 1e-8);
  // The nut where threadStart says: 2 turns of 4 mm above the anchor, in the jar.
  const int nut = id(mjOBJ_BODY, "o10:nut");
  const Pose start = threadStart(*knownWorld().objects[10].joint);
  EXPECT_NEAR(start.translation().z(), 0.06 + 0.008, 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->body_pos[3 * nut + k], start.translation()[k], 1e-9) << k;
}

TEST_F(MujocoModelTest, MassesSizesAndPosesComeFromTheWorldAndTheOptions) {
  MujocoWorldOptions options;
  options.density = 800.0;
  options.timestep = 0.001;
  options.grip_force = 12.0;
  build(knownWorld(), options);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.001);
  // density x volume: the 5 cm box; the can's 12-sided prism (12 x apothem x half side x
  // height, the apothem r cos 15 deg).
  EXPECT_NEAR(bodyMass("o0"), 800.0 * 0.05 * 0.05 * 0.05, 1e-9);
  const double a = 0.03 * std::cos(M_PI / 12), half_side = a * std::tan(M_PI / 12);
  EXPECT_NEAR(bodyMass("o1"), 800.0 * 12.0 * a * half_side * 0.1, 1e-9);
  const int box = id(mjOBJ_GEOM, "o0");
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->geom_size[3 * box + k], 0.025, 1e-12) << k;
  const int table = id(mjOBJ_GEOM, "table");
  EXPECT_NEAR(m->geom_size[3 * table], 0.35, 1e-12);
  EXPECT_NEAR(m->geom_pos[3 * table + 2], kTableZ - 0.015, 1e-12);
  // The box's body on the table, the mocap bodies at the hands' poses.
  EXPECT_NEAR(m->body_pos[3 * id(mjOBJ_BODY, "o0") + 2], kTableZ + 0.025, 1e-12);
  for (std::size_t arm = 0; arm < 2; ++arm) {
    const int mocap = id(mjOBJ_BODY, std::string("mocap_") + kArmTag[arm]);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->body_pos[3 * mocap + k], kHands[arm].translation()[k], 1e-9);
  }
  // The fingers' force limit.
  const int finger = id(mjOBJ_ACTUATOR, "lf_r");
  EXPECT_NEAR(m->actuator_forcerange[2 * finger + 1], 12.0, 1e-12);
}

TEST_F(MujocoModelTest, TheTextIsTheSameForTheSameInput) {
  std::string again;
  build(knownWorld());
  ASSERT_THAT(buildModelXml(knownWorld(), {}, kHands, {}, &again), IsOk());
  EXPECT_EQ(xml, again);
  World moved = knownWorld();
  moved.objects[0].body.pose.translation().x() += 0.01;
  ASSERT_THAT(buildModelXml(moved, {}, kHands, {}, &again), IsOk());
  EXPECT_NE(xml, again);
}

TEST(MujocoModelErrors, AJointWhoseParentIsMissingOrJointedIsNamed) {
  World w = knownWorld();
  w.objects[8].joint->parent = "no such box";
  std::string xml = "untouched";
  EXPECT_THAT(buildModelXml(w, {}, kHands, {}, &xml),
              IsErrorWith(HasSubstr("scene 'known': object 'lunchbox lid': its joint's parent 'no such box' is not an "
                                    "object of the scene")));
  EXPECT_EQ(xml, "untouched");
  w = knownWorld();
  w.objects[8].joint->parent = "jar lid";  // itself on the jar's thread
  EXPECT_THAT(buildModelXml(w, {}, kHands, {}, &xml),
              IsErrorWith(HasSubstr("its joint's parent 'jar lid' has a joint itself")));
  EXPECT_EQ(xml, "untouched");
}

}  // namespace
}  // namespace pbd::sim::mujoco
