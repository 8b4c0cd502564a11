#include "pbd/sim/mujoco_world.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>

#include "pbd/core/option_check.h"
#include "pbd/planning/kinematics.h"

namespace pbd::sim {
namespace {

// MuJoCo's default warning handler prints to stdout and appends to MUJOCO_LOG.TXT in the working
// directory; on stdout it corrupted `pbd benchmark tasks --json` (an unstable step's "Nan, Inf or
// huge value in QACC" in the middle of the JSON). Warnings go to stderr, beside the progress.
void warnOnStderr(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

constexpr std::size_t kLeftFinger = 0, kRightFinger = 1;

std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}
std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
// MuJoCo quaternions are w x y z.
std::string quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}
std::string frameAttrs(const Pose& p) {
  return "pos=\"" + vec(p.translation()) + "\" quat=\"" + quat(p.linear()) + "\"";
}

const char* kArmTag[2] = {"r", "l"};

// MuJoCo's box-box collider sometimes adds a phantom contact as deep as a box is wide
// for faces resting flush (seen here at creation: a 5 mm bottom plate on the table top
// reported at -0.296 m, flinging a bowl off the table; reported upstream as
// google-deepmind/mujoco#3476 for 3.x). Real penetrations stay below a few mm with our
// stiff contacts, so contacts deeper than kPhantomDepth are dropped. The collision table
// is process-wide: installed once, it applies to every MuJoCo model in the process.
constexpr mjtNum kPhantomDepth = 0.02;
mjfCollision g_box_box = nullptr;

int boxBoxWithoutPhantoms(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2, mjtNum margin) {
  const int n = g_box_box(m, d, con, g1, g2, margin);
  int kept = 0;
  for (int i = 0; i < n; ++i)
    if (con[i].dist > -kPhantomDepth) con[kept++] = con[i];
  return kept;
}

void installPhantomFilter() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_box_box = mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_BOX];
    mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_BOX] = boxBoxWithoutPhantoms;
  });
}

// Gripper geometry in the tool frame (robots/pr2/pr2.urdf, gripper_v0; see the header).
constexpr double kPalmCentreX = 0.0774 - 0.18;  // palm box centre, from the wrist's 0.0774
const Eigen::Vector3d kPalmHalf(0.048, 0.0505, 0.0242);
constexpr double kPalmFrontX = kPalmCentreX + 0.048;   // -0.0546
constexpr double kFingerTipX = 0.199 - 0.18;           // tip box ends 0.199 m ahead of the wrist
constexpr double kFingerHalfZ = 0.0112;                // l_finger_tip_link box: 22.4 mm high
constexpr double kPadHalfY = 0.0075;                   // 15 mm thick (y), our choice

// A lid that unscrewed this far past its thread's start (rad, ~6 deg: 0.06 mm of travel
// at a 4 mm pitch) is off the thread; the gap to catching it again (angle >= lo) keeps
// the two from alternating while the hand holds the lid at the start.
constexpr double kThreadRelease = 0.1;
// A free lid catches its thread only upright (its axis within this of the thread's).
constexpr double kThreadMaxTilt = 10.0 * M_PI / 180.0;

// MuJoCo's dry joint friction (frictionloss) is a soft constraint: under a steady load
// below the friction it still creeps, at a speed set by its impedance (MuJoCo docs,
// Computation: soft constraints, regularisation (1 - d) / d). Measured on a 7 cm lid on
// its thread, its weight driving it: 1.4 deg/s with the default d = 0.9 .. 0.95, 0.01
// deg/s with d = 0.9999.
const char* const kHardFriction = "solimpfriction=\"0.9999 0.9999 0.001\"";

Pose rotationAbout(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double angle) {
  Pose r = Pose::Identity();
  r.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  r.translation() = point - r.linear() * point;
  return r;
}

}  // namespace

bool MujocoWorldOptions::IsValid(std::string* error) const {
  if (!(tool_offset >= 0.0 && tool_offset < 0.5)) return optionInvalid(error, "tool_offset must be in [0, 0.5) m");
  if (!(timestep > 0.0 && timestep <= 0.01)) return optionInvalid(error, "timestep must be in (0, 0.01] s");
  if (!(density > 0.0 && density < 1e5)) return optionInvalid(error, "density must be in (0, 1e5) kg/m^3");
  if (!(object_friction > 0.0 && table_friction > 0.0 && finger_friction > 0.0))
    return optionInvalid(error, "object_friction, table_friction and finger_friction must be positive");
  if (!(grip_force > 0.0)) return optionInvalid(error, "grip_force must be positive (N)");
  if (!(finger_gain > 0.0)) return optionInvalid(error, "finger_gain must be positive (N/m)");
  if (!(max_opening > 0.0 && max_opening < 0.5)) return optionInvalid(error, "max_opening must be in (0, 0.5) m");
  if (!(hand_mass > 0.0)) return optionInvalid(error, "hand_mass must be positive (kg)");
  if (!(weld_time_constant >= 2.0 * timestep))
    return optionInvalid(error, "weld_time_constant must be at least 2 timesteps");
  if (!(wall_segments >= 6 && wall_segments <= 64)) return optionInvalid(error, "wall_segments must be in [6, 64]");
  if (!(settle_time > 0.0 && settle_time <= 10.0)) return optionInvalid(error, "settle_time must be in (0, 10] s");
  if (!(drop_time >= 0.0)) return optionInvalid(error, "drop_time must be >= 0 s");
  if (!(finger_speed > 0.0)) return optionInvalid(error, "finger_speed must be positive (m/s)");
  if (!(initial_settle >= 0.0 && initial_settle <= 10.0))
    return optionInvalid(error, "initial_settle must be in [0, 10] s");
  if (!(joint_damping >= 0.0)) return optionInvalid(error, "joint_damping must be >= 0 (N m s/rad)");
  if (!(hinge_friction >= 0.0 && thread_friction >= 0.0))
    return optionInvalid(error, "hinge_friction and thread_friction must be >= 0 (N m)");
  if (!(thread_capture > 0.0 && thread_capture < 0.05))
    return optionInvalid(error, "thread_capture must be in (0, 0.05) m");
  return true;
}

struct MujocoWorld::Impl {
  SimRobot& robot;
  MujocoWorldOptions options;
  double control_period = 0.01;
  mutable std::mutex mutex;
  World world;
  std::string xml;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  long steps = 0;
  // Debug trace of the threads (PBD_MUJOCO_TRACE=<period s>, see traceThreads); 0 = off.
  double trace_period = 0.0;
  double next_trace = 0.0;

  // Ids in the current model.
  struct ObjectIds {
    int body = -1;
    // The free joint's addresses; -1 for a hinged object (a body inside its parent's).
    int qpos = -1, dof = -1;
    std::vector<int> bottom_geoms;  // cups and bowls: the bottom disc ("inside" when resting on it)
    // Hinge: the hinge's addresses. Screw: the nut's turn (hinge) joint.
    int joint_qpos = -1, joint_dof = -1;
    // Screws: the nut's slide, the nut-lid weld, the parent's index, where the thread's
    // start is in the parent's frame (z along the axis, pointing out of the parent).
    int slide_qpos = -1, slide_dof = -1, weld = -1;
    std::size_t parent = 0;
    Pose thread_start = Pose::Identity();
    double last_turn = 0.0, turned = 0.0;
  };
  std::vector<ObjectIds> objects;  // parallel to world.objects
  std::map<int, std::size_t> object_of_body;
  int table_geom = -1, floor_geom = -1;
  struct HandIds {
    int mocap = -1;   // mocap index
    int body = -1;
    int qpos = -1, dof = -1;
    std::array<int, 2> finger_body = {-1, -1};
    std::array<int, 2> finger_qpos = {-1, -1};
    std::array<int, 2> finger_dof = {-1, -1};
    std::array<int, 2> actuator = {-1, -1};
  };
  std::array<HandIds, 2> hands;

  // Hand state (survives setWorld).
  std::array<Pose, 2> target = {Pose::Identity(), Pose::Identity()};
  std::array<GripperState, 2> gripper = {GripperState::kOpen, GripperState::kOpen};
  // Where each hand's finger actuators are headed; their targets move there at
  // finger_speed (a slewed command, as the PR2's gripper controller does not jump).
  std::array<double, 2> finger_goal = {0.0, 0.0};
  struct Held {
    std::string object;
    double untouched = 0.0;  // s without a finger contact
  };
  std::array<std::optional<Held>, 2> held;
  std::vector<WorldEvent> events;
  // While a gripper closes or opens, its fingers moving an object is the squeeze or the
  // letting go, not a push: no push events then.
  bool gripper_settling = false;

  explicit Impl(SimRobot& r) : robot(r) {}
  ~Impl() { freeModel(); }

  void freeModel() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
    d = nullptr;
    m = nullptr;
  }

  Pose tool(Arm arm, const Eigen::VectorXd& q) const {
    const planning::ChainModel& chain = robot.armChain(arm);
    planning::ChainData data(chain);
    planning::forwardKinematics(chain, data, q);
    return robot.torsoPose() * data.tip * Eigen::Translation3d(options.tool_offset, 0, 0);
  }

  double fingerTarget(GripperState s) const {
    // Closed: a target 1 cm past the closed position, so a held object is squeezed
    // with the force limit whatever its width (not with gain x remaining travel).
    return s == GripperState::kOpen ? 0.5 * options.max_opening : -0.01;
  }

  // ---- the model -------------------------------------------------------------------

  // A round solid (radius r, half height hz, centred at z) as a 2k-sided prism (k = 6: 12
  // sides): the union of k boxes turned by 180/k deg, each spanning two opposite sides
  // (half extents: the apothem a = r cos(90/k deg) and half a side, a tan(90/k deg)). Why not MuJoCo's cylinder:
  // MuJoCo 2.2 finds one contact point between a cylinder and a box (its general convex
  // collider), so a can on the table balances on one point and topples; box-box contacts
  // give a face's corners. The boxes overlap twice over the prism's area, so each gets
  // half the density. Geom names: `name`, `name`#1 .. #(k-1).
  std::string prism(const std::string& name, double r, double hz, double z, int kBoxes = 6) const {
    const double a = r * std::cos(M_PI / (2 * kBoxes));
    const double half_side = a * std::tan(M_PI / (2 * kBoxes));
    std::ostringstream g;
    for (int i = 0; i < kBoxes; ++i) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI * i / kBoxes, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      g << "<geom name=\"" << name << (i == 0 ? "" : "#" + std::to_string(i)) << "\" type=\"box\" size=\"" << num(a)
        << " " << num(half_side) << " " << num(hz) << "\" pos=\"0 0 " << num(z) << "\" quat=\"" << quat(R)
        << "\" density=\"" << num(0.5 * options.density) << "\" friction=\"" << num(options.object_friction)
        << " 0.005 0.0001\"/>\n";
    }
    return g.str();
  }

  std::string objectGeoms(const WorldObject& o, const std::string& name) const {
    const SceneObject& b = o.body;
    const std::string common = " density=\"" + num(options.density) + "\" friction=\"" + num(options.object_friction) +
                               " 0.005 0.0001\"";
    std::ostringstream g;
    const double hz = 0.5 * b.size.z();
    const double r = 0.5 * b.size.x();
    const double wall = std::max(b.wall, 0.002);
    switch (b.shape) {
      case Shape::kBox:
        g << "<geom name=\"" << name << "\" type=\"box\" size=\"" << vec(0.5 * b.size) << "\"" << common << "/>\n";
        break;
      case Shape::kCylinder: g << prism(name, r, hz, 0.0); break;
      case Shape::kCup:
      case Shape::kBowl: {
        const bool cup = b.shape == Shape::kCup;
        // Bottom disc: a cup's full radius; a bowl's flat bottom half the rim radius.
        const double rb = cup ? r : 0.5 * r;
        // A hexagon (3 boxes) for the bottom: half the contacts of a 12-gon with the table.
        g << prism(name + ":bottom", rb, 0.5 * wall, -hz + 0.5 * wall, 3);
        const int n = options.wall_segments;
        // Each wall box spans its sector at the outer radius (the inner ends overlap).
        const double half_width = r * std::tan(M_PI / n) * 1.02;
        for (int i = 0; i < n; ++i) {
          const double theta = 2.0 * M_PI * i / n;
          Eigen::Matrix3d R;
          Eigen::Vector3d c;
          Eigen::Vector3d half;
          if (cup) {
            // Vertical wall from the bottom's top to the rim, `wall` thick radially.
            const double rm = r - 0.5 * wall;
            const double z0 = -hz + wall;
            c = Eigen::Vector3d(rm * std::cos(theta), rm * std::sin(theta), 0.5 * (z0 + hz));
            R = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
            half = Eigen::Vector3d(0.5 * wall, half_width, 0.5 * (hz - z0));
          } else {
            // Sloping from the bottom's top edge (rb, -hz + wall) to the rim (r, hz):
            // local x along the slope, z its normal. Starting on top of the bottom keeps
            // the walls off the table (else each wall adds contacts with it: 89 contacts
            // for the example's bowl at rest, a cost every step).
            const double z0 = -hz + wall;
            const double run = r - rb, rise = hz - z0;
            const double slope = std::atan2(rise, run);
            const double rm = 0.5 * (rb + r);
            const Eigen::Vector3d normal(-std::sin(slope) * std::cos(theta), -std::sin(slope) * std::sin(theta),
                                         std::cos(slope));
            // The box's outer face on the slope line, its thickness inwards.
            c = Eigen::Vector3d(rm * std::cos(theta), rm * std::sin(theta), 0.5 * (z0 + hz)) + 0.5 * wall * normal;
            R = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                Eigen::AngleAxisd(-slope, Eigen::Vector3d::UnitY()).toRotationMatrix();
            half = Eigen::Vector3d(0.5 * std::hypot(run, rise), half_width, 0.5 * wall);
          }
          g << "<geom name=\"" << name << ":wall" << i << "\" type=\"box\" size=\"" << vec(half) << "\" pos=\""
            << vec(c) << "\" quat=\"" << quat(R) << "\"" << common << "/>\n";
        }
        break;
      }
      case Shape::kBin: {
        // An open box: a bottom `wall` thick and four walls on it up to the rim.
        const Eigen::Vector3d h = 0.5 * b.size;
        g << "<geom name=\"" << name << ":bottom\" type=\"box\" size=\"" << vec(Eigen::Vector3d(h.x(), h.y(), 0.5 * wall))
          << "\" pos=\"0 0 " << num(-hz + 0.5 * wall) << "\"" << common << "/>\n";
        const double wall_half_z = 0.5 * (b.size.z() - wall), wall_z = -hz + wall + wall_half_z;
        for (int side = 0; side < 4; ++side) {
          const bool along_x = side < 2;  // walls at +-y run along x
          const double sign = side % 2 == 0 ? 1.0 : -1.0;
          const Eigen::Vector3d half = along_x ? Eigen::Vector3d(h.x(), 0.5 * wall, wall_half_z)
                                               : Eigen::Vector3d(0.5 * wall, h.y() - wall, wall_half_z);
          const Eigen::Vector3d c = along_x ? Eigen::Vector3d(0.0, sign * (h.y() - 0.5 * wall), wall_z)
                                            : Eigen::Vector3d(sign * (h.x() - 0.5 * wall), 0.0, wall_z);
          g << "<geom name=\"" << name << ":wall" << side << "\" type=\"box\" size=\"" << vec(half) << "\" pos=\""
            << vec(c) << "\"" << common << "/>\n";
        }
        break;
      }
    }
    // A knob or handle outside the body (a pan lid's knob), part of the same rigid body.
    if (b.hasHandle())
      g << "<geom name=\"" << name << ":handle\" type=\"box\" size=\"" << vec(0.5 * b.handle_size) << "\" pos=\""
        << vec(b.handle_offset) << "\"" << common << "/>\n";
    return g.str();
  }

  std::string handXml(std::size_t a) const {
    const std::string t = kArmTag[a];
    const double finger_mass = 0.1 * options.hand_mass;
    const double fx_half = 0.5 * (kFingerTipX - kPalmFrontX);
    const double fx_centre = 0.5 * (kFingerTipX + kPalmFrontX);
    const std::string pad_friction = " friction=\"" + num(options.finger_friction) + " 0.005 0.0001\"";
    std::ostringstream h;
    h << "<body name=\"mocap_" << t << "\" mocap=\"true\" " << frameAttrs(target[a]) << "/>\n";
    h << "<body name=\"hand_" << t << "\" " << frameAttrs(target[a]) << ">\n";
    h << "  <freejoint name=\"hand_" << t << "\"/>\n";
    h << "  <inertial pos=\"" << num(kPalmCentreX) << " 0 0\" mass=\"" << num(options.hand_mass)
      << "\" diaginertia=\"0.001 0.001 0.001\"/>\n";
    h << "  <geom name=\"palm_" << t << "\" type=\"box\" size=\"" << vec(kPalmHalf) << "\" pos=\"" << num(kPalmCentreX)
      << " 0 0\" friction=\"" << num(options.object_friction) << " 0.005 0.0001\"/>\n";
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? 1.0 : -1.0;  // the l finger at +y
      const std::string f = std::string(side == 0 ? "lf_" : "rf_") + t;
      h << "  <body name=\"" << f << "\">\n";
      h << "    <inertial pos=\"" << num(fx_centre) << " " << num(sign * kPadHalfY) << " 0\" mass=\"" << num(finger_mass)
        << "\" diaginertia=\"0.00005 0.00005 0.00005\"/>\n";
      // The closed stop is as stiff as the contacts (solreflimit 0.005, see the default
      // below): with MuJoCo's default 0.02 the 30 N squeeze on nothing drove each finger
      // 6.3 mm past it (the pads overlapping 12.7 mm; a push with the closed fingers ended
      // 7 mm short); with 0.005, 1 mm (1.9 mm overlap; measured, tests/sim/
      // mujoco_world_test.cpp). The PR2's fingers stop when their pads meet.
      h << "    <joint name=\"" << f << "\" type=\"slide\" axis=\"0 " << num(sign) << " 0\" limited=\"true\" range=\"0 "
        << num(0.5 * options.max_opening) << "\" solreflimit=\"0.005 1\" damping=\""
        << num(2.0 * std::sqrt(options.finger_gain * finger_mass)) << "\" ref=\"0\"/>\n";
      // The pad's inner face is at the joint position (y = +-q).
      h << "    <geom name=\"" << f << "\" type=\"box\" size=\"" << num(fx_half) << " " << num(kPadHalfY) << " "
        << num(kFingerHalfZ) << "\" pos=\"" << num(fx_centre) << " " << num(sign * kPadHalfY) << " 0\""
        << pad_friction << "/>\n";
      h << "  </body>\n";
    }
    h << "</body>\n";
    return h.str();
  }

  // The file pose of a hinged object at angle 0, in its parent's frame.
  static Pose hingeZero(const WorldObject& parent, const WorldObject& child) {
    const ObjectJoint& j = *child.joint;
    return rotationAbout(j.anchor, j.axis, -j.at) * parent.body.pose.inverse() * child.body.pose;
  }

  // A hinged object (a lunchbox lid): a body inside its parent's on a hinge joint, its
  // reference (angle 0) the file pose turned back by the file's angle. MuJoCo does not
  // collide a body with its parent (filterparent): the hinge's limits keep it out.
  std::string hingedBody(const World& w, std::size_t c, const WorldObject& parent) const {
    const WorldObject& child = w.objects[c];
    const ObjectJoint& j = *child.joint;
    const Pose zero = hingeZero(parent, child);
    const std::string name = "o" + std::to_string(c);
    std::ostringstream b;
    b << "<body name=\"" << name << "\" " << frameAttrs(zero) << ">\n";
    // Joint position and axis in the child's frame.
    b << "<joint name=\"" << name << "\" type=\"hinge\" pos=\"" << vec(zero.inverse() * j.anchor) << "\" axis=\""
      << vec(zero.linear().transpose() * j.axis) << "\" limited=\"true\" range=\"" << num(j.range[0]) << " "
      << num(j.range[1]) << "\" damping=\"" << num(options.joint_damping) << "\" frictionloss=\""
      << num(options.hinge_friction) << "\" " << kHardFriction << "/>\n";
    b << objectGeoms(child, name);
    b << "</body>\n";
    return b.str();
  }

  // Where a screw's thread starts (the lid's origin at angle 0), in the parent's frame,
  // z along the axis.
  static Pose threadStart(const ObjectJoint& j) {
    Pose p = Pose::Identity();
    p.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), j.axis).toRotationMatrix();
    p.translation() = j.anchor + j.axis * j.pitch * j.range[1] / (2.0 * M_PI);
    return p;
  }

  // MuJoCo 2.2 has no helical joint: a thread is a massless-ish "nut" body in the parent
  // on a hinge (turn) and a slide (advance) along the axis, coupled by a joint equality
  // (advancing pitch per turn). Both point into the parent (-z of the thread's frame):
  // turning clockwise looking down the axis (a right-hand thread) tightens, moving the
  // nut in. The lid stays a free body, welded to the nut while it is on the thread.
  std::string nutBody(std::size_t c, const ObjectJoint& j) const {
    const std::string n = "o" + std::to_string(c);
    std::ostringstream b;
    b << "<body name=\"" << n << ":nut\" " << frameAttrs(threadStart(j)) << ">\n";
    b << "<inertial pos=\"0 0 0\" mass=\"0.005\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n";
    b << "<joint name=\"" << n << ":turn\" type=\"hinge\" axis=\"0 0 -1\" limited=\"true\" range=\""
      << num(j.range[0] - 5.0 * kThreadRelease) << " " << num(j.range[1]) << "\" damping=\"" << num(options.joint_damping)
      << "\" frictionloss=\"" << num(options.thread_friction) << "\" " << kHardFriction << "/>\n";
    b << "<joint name=\"" << n << ":advance\" type=\"slide\" axis=\"0 0 -1\"/>\n";
    b << "</body>\n";
    return b.str();
  }

  std::string buildXml(const World& w) const {
    std::ostringstream x;
    x << "<mujoco model=\"pbd\">\n";
    x << "<compiler angle=\"radian\" inertiafromgeom=\"auto\"/>\n";
    // Elliptic friction cones with impratio > 1: MuJoCo's documented setting against
    // slip in grasps (MuJoCo docs, Modeling: "impratio ... elliptic cones").
    x << "<option timestep=\"" << num(options.timestep)
      << "\" gravity=\"0 0 -9.81\" cone=\"elliptic\" impratio=\"10\"/>\n";
    // Room for 40 contacts per body (a resting box has 4, a held one ~8 more, a cup's
    // hexagon bottom 12) and 3 constraint rows per contact (elliptic cones, condim 3)
    // plus the welds. Not more: MuJoCo 2.2 sizes its stack with njmax squared (dense
    // solver), and a generous njmax 4000 made every mj_makeData touch 650 MB (measured:
    // 100k page faults per trial).
    const int nconmax = 40 * (static_cast<int>(w.objects.size()) + 2) + 50;
    x << "<size nconmax=\"" << nconmax << "\" njmax=\"" << 3 * nconmax + 50 << "\"/>\n";
    // Stiffer contacts than MuJoCo's default (solref 0.02): a 30 N squeeze sinks the
    // fingers ~3 mm into a box with 0.02, a fraction of a mm with 0.005 (measured,
    // tests/sim/mujoco_world_test.cpp). MuJoCo raises a time constant below 2 steps.
    x << "<default><geom solref=\"0.005 1\"/></default>\n";
    x << "<worldbody>\n";
    x << "<geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\" pos=\"0 0 0\" friction=\"" << num(options.table_friction)
      << " 0.005 0.0001\"/>\n";
    const Pose table_centre = w.table.pose * Eigen::Translation3d(0, 0, -0.5 * w.table.thickness);
    x << "<geom name=\"table\" type=\"box\" size=\"" << num(0.5 * w.table.size.x()) << " " << num(0.5 * w.table.size.y())
      << " " << num(0.5 * w.table.thickness) << "\" " << frameAttrs(table_centre) << " friction=\""
      << num(options.table_friction) << " 0.005 0.0001\"/>\n";
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const WorldObject& o = w.objects[i];
      if (o.joint && o.joint->type == ObjectJoint::Type::kHinge) continue;  // inside its parent's body
      const std::string name = "o" + std::to_string(i);
      x << "<body name=\"" << name << "\" " << frameAttrs(o.body.pose) << ">\n";
      x << "<freejoint name=\"" << name << "\"/>\n";
      x << objectGeoms(o, name);
      for (std::size_t c = 0; c < w.objects.size(); ++c) {
        const WorldObject& child = w.objects[c];
        if (!child.joint || child.joint->parent != o.name()) continue;
        x << (child.joint->type == ObjectJoint::Type::kHinge ? hingedBody(w, c, o) : nutBody(c, *child.joint));
      }
      x << "</body>\n";
    }
    for (std::size_t a = 0; a < 2; ++a) x << handXml(a);
    x << "</worldbody>\n";
    x << "<contact>\n";
    for (const char* t : kArmTag)
      x << "<exclude body1=\"lf_" << t << "\" body2=\"rf_" << t << "\"/>\n";
    // A threaded lid and its parent do not touch: the thread holds the lid (seated at its
    // limit), as a cap's skirt around the neck does; our solid stand-ins would otherwise
    // press their faces together (two 12-sided prisms of 6 boxes: 36 box pairs, more
    // contacts than the buffer holds, measured: MuJoCo's "contact buffer is full").
    // The cost: a lid set down on its parent off the thread's axis (beyond thread_capture)
    // sinks into it instead of resting on it; not modelled.
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const auto& j = w.objects[i].joint;
      if (!j || j->type != ObjectJoint::Type::kScrew) continue;
      const std::size_t p = static_cast<std::size_t>(w.find(j->parent) - w.objects.data());
      x << "<exclude body1=\"o" << p << "\" body2=\"o" << i << "\"/>\n";
    }
    x << "</contact>\n";
    x << "<equality>\n";
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const WorldObject& o = w.objects[i];
      if (!o.joint || o.joint->type != ObjectJoint::Type::kScrew) continue;
      const std::string n = "o" + std::to_string(i);
      // The thread: the nut advances pitch per turn, written turn = 2pi / pitch x slide:
      // the other way round (slide = pitch/2pi x turn, the residual in m) MuJoCo's soft
      // constraint lets the slide run mm ahead of the turn (measured: a falling probe
      // body's slide off by 70x), in radians it holds.
      x << "<joint name=\"" << n << ":thread\" joint1=\"" << n << ":turn\" joint2=\"" << n << ":advance\" polycoef=\"0 "
        << num(2.0 * M_PI / o.joint->pitch) << " 0 0 0\" solref=\"0.005 1\"/>\n";
      // The lid on the nut while it is on the thread (switched in updateThreads; the
      // relative pose set when it catches). As stiff as the contacts.
      x << "<weld name=\"" << n << ":on\" body1=\"" << n << ":nut\" body2=\"" << n
        << "\" active=\"false\" solref=\"0.005 1\"/>\n";
    }
    for (const char* t : kArmTag)
      x << "<weld body1=\"mocap_" << t << "\" body2=\"hand_" << t << "\" solref=\""
        << num(options.weld_time_constant) << " 1\"/>\n";
    x << "</equality>\n";
    x << "<actuator>\n";
    for (const char* t : kArmTag)
      for (const char* f : {"lf_", "rf_"})
        x << "<position name=\"" << f << t << "\" joint=\"" << f << t << "\" kp=\"" << num(options.finger_gain)
          << "\" ctrllimited=\"true\" ctrlrange=\"-0.01 " << num(0.5 * options.max_opening)
          << "\" forcelimited=\"true\" forcerange=\"" << num(-options.grip_force) << " " << num(options.grip_force)
          << "\"/>\n";
    x << "</actuator>\n";
    x << "</mujoco>\n";
    return x.str();
  }

  // Compiles `w`; on success replaces the model (hands where `target` says).
  Status load(const World& w) {
    // One level of joints: a jointed object's parent is a free object.
    for (const WorldObject& o : w.objects) {
      if (!o.joint) continue;
      const WorldObject* parent = w.find(o.joint->parent);
      if (!parent)
        return Status::Error("scene '" + w.name + "': object '" + o.name() + "': its joint's parent '" +
                             o.joint->parent + "' is not an object of the scene");
      if (parent->joint)
        return Status::Error("scene '" + w.name + "': object '" + o.name() + "': its joint's parent '" +
                             o.joint->parent + "' has a joint itself (the MuJoCo world models one level)");
    }
    const std::string text = buildXml(w);
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "pbd_world.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(text.size())) != 0)
      return Status::Error("MuJoCo: cannot make the in-memory model file");
    const int idx = mj_findFileVFS(vfs.get(), file);
    std::memcpy(vfs->filedata[idx], text.data(), text.size());
    char error[1000] = "";
    mju_user_warning = warnOnStderr;
    mjModel* model = mj_loadXML(file, vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
    if (!model) return Status::Error("scene '" + w.name + "': MuJoCo rejected the model: " + error);
    freeModel();
    m = model;
    d = mj_makeData(m);
    xml = text;
    world = w;
    next_trace = 0.0;
    objects.assign(w.objects.size(), {});
    object_of_body.clear();
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const std::string name = "o" + std::to_string(i);
      ObjectIds& ids = objects[i];
      ids.body = mj_name2id(m, mjOBJ_BODY, name.c_str());
      const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      if (m->jnt_type[j] == mjJNT_FREE) {
        ids.qpos = m->jnt_qposadr[j];
        ids.dof = m->jnt_dofadr[j];
      } else {
        ids.joint_qpos = m->jnt_qposadr[j];
        ids.joint_dof = m->jnt_dofadr[j];
      }
      if (const auto& joint = w.objects[i].joint; joint && joint->type == ObjectJoint::Type::kScrew) {
        const int turn = mj_name2id(m, mjOBJ_JOINT, (name + ":turn").c_str());
        const int slide = mj_name2id(m, mjOBJ_JOINT, (name + ":advance").c_str());
        ids.joint_qpos = m->jnt_qposadr[turn];
        ids.joint_dof = m->jnt_dofadr[turn];
        ids.slide_qpos = m->jnt_qposadr[slide];
        ids.slide_dof = m->jnt_dofadr[slide];
        ids.weld = mj_name2id(m, mjOBJ_EQUALITY, (name + ":on").c_str());
        ids.thread_start = threadStart(*joint);
        ids.parent = static_cast<std::size_t>(w.find(joint->parent) - w.objects.data());
      }
      for (int k = 0; k < 6; ++k) {
        const std::string g = name + ":bottom" + (k == 0 ? "" : "#" + std::to_string(k));
        const int id = mj_name2id(m, mjOBJ_GEOM, g.c_str());
        if (id >= 0) ids.bottom_geoms.push_back(id);
      }
      object_of_body[ids.body] = i;
    }
    table_geom = mj_name2id(m, mjOBJ_GEOM, "table");
    floor_geom = mj_name2id(m, mjOBJ_GEOM, "floor");
    for (std::size_t a = 0; a < 2; ++a) {
      const std::string t = kArmTag[a];
      HandIds& h = hands[a];
      h.mocap = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, ("mocap_" + t).c_str())];
      h.body = mj_name2id(m, mjOBJ_BODY, ("hand_" + t).c_str());
      const int hj = mj_name2id(m, mjOBJ_JOINT, ("hand_" + t).c_str());
      h.qpos = m->jnt_qposadr[hj];
      h.dof = m->jnt_dofadr[hj];
      for (std::size_t f = 0; f < 2; ++f) {
        const std::string fname = std::string(f == kLeftFinger ? "lf_" : "rf_") + t;
        h.finger_body[f] = mj_name2id(m, mjOBJ_BODY, fname.c_str());
        const int fj = mj_name2id(m, mjOBJ_JOINT, fname.c_str());
        h.finger_qpos[f] = m->jnt_qposadr[fj];
        h.finger_dof[f] = m->jnt_dofadr[fj];
        h.actuator[f] = mj_name2id(m, mjOBJ_ACTUATOR, fname.c_str());
        d->qpos[h.finger_qpos[f]] = gripper[a] == GripperState::kOpen ? 0.5 * options.max_opening : 0.0;
        d->ctrl[h.actuator[f]] = fingerTarget(gripper[a]);
        finger_goal[a] = fingerTarget(gripper[a]);
      }
      setMocap(a, target[a]);
    }
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const auto& joint = w.objects[i].joint;
      if (joint && joint->type == ObjectJoint::Type::kHinge) d->qpos[objects[i].joint_qpos] = joint->at;
    }
    // A lid given on its thread starts on it (at the angle its height says).
    for (std::size_t i = 0; i < w.objects.size(); ++i)
      if (objects[i].weld >= 0) catchThread(i);
    mj_forward(m, d);
    held = {};
    events.clear();
    return Status::Ok();
  }

  void setMocap(std::size_t a, const Pose& p) {
    const int k = hands[a].mocap;
    const Eigen::Vector3d t = p.translation();
    const Eigen::Quaterniond q(p.linear());
    for (int i = 0; i < 3; ++i) d->mocap_pos[3 * k + i] = t[i];
    d->mocap_quat[4 * k + 0] = q.w();
    d->mocap_quat[4 * k + 1] = q.x();
    d->mocap_quat[4 * k + 2] = q.y();
    d->mocap_quat[4 * k + 3] = q.z();
  }

  Pose freePose(int qpos) const {
    const mjtNum* q = d->qpos + qpos;
    Pose p = Pose::Identity();
    p.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
    p.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
    return p;
  }

  void setFreePose(int qpos, int dof, const Pose& p) {
    mjtNum* q = d->qpos + qpos;
    const Eigen::Quaterniond r(p.linear());
    for (int i = 0; i < 3; ++i) q[i] = p.translation()[i];
    q[3] = r.w();
    q[4] = r.x();
    q[5] = r.y();
    q[6] = r.z();
    for (int i = 0; i < 6; ++i) d->qvel[dof + i] = 0.0;
  }

  // ---- threads ------------------------------------------------------------------------

  const ObjectJoint& jointOf(std::size_t i) const { return *world.objects[i].joint; }

  // Where the thread's start is now, in base_link.
  Pose threadStartNow(std::size_t i) const { return freePose(objects[objects[i].parent].qpos) * objects[i].thread_start; }

  // A free lid catches its thread when it is on the axis (within thread_capture),
  // upright on it, and at or past the thread's start (a lid comes down onto a neck until
  // its thread meets the neck's; the lid's chamfer centres it). It catches at the angle
  // its height says, its own turn about the axis kept (the weld's relative pose).
  void catchThread(std::size_t i) {
    ObjectIds& ids = objects[i];
    const ObjectJoint& j = jointOf(i);
    const Pose local = threadStartNow(i).inverse() * freePose(ids.qpos);
    const double tilt = std::acos(std::clamp(local.linear()(2, 2), -1.0, 1.0));
    const double angle = 2.0 * M_PI * -local.translation().z() / j.pitch;
    if (local.translation().head<2>().norm() > options.thread_capture || tilt > kThreadMaxTilt ||
        angle < j.range[0] || angle > j.range[1] + 2.0 * M_PI * options.thread_capture / j.pitch)
      return;
    const double a = std::min(angle, j.range[1]);
    d->qpos[ids.joint_qpos] = a;
    d->qpos[ids.slide_qpos] = j.pitch * a / (2.0 * M_PI);
    d->qvel[ids.joint_dof] = 0.0;
    d->qvel[ids.slide_dof] = 0.0;
    // The nut's frame at `a` is the start moved in by the advance and turned by -a about z:
    // the lid's pose relative to it keeps only its turn about the axis.
    const Eigen::Vector3d x = local.linear().col(0);
    const double yaw = std::atan2(x.y(), x.x()) + a;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    mjtNum* e = m->eq_data + ids.weld * mjNEQDATA;
    for (int k = 0; k < 3; ++k) e[k] = 0.0;      // anchor
    for (int k = 3; k < 6; ++k) e[k] = 0.0;      // relpose: on the axis
    e[6] = q.w();
    e[7] = q.x();
    e[8] = q.y();
    e[9] = q.z();
    m->eq_active[ids.weld] = 1;
    ids.last_turn = a;
  }

  // After each physics step: the thread's turn, the lid coming off past the start, a
  // free lid catching it.
  void updateThreads() {
    for (std::size_t i = 0; i < objects.size(); ++i) {
      ObjectIds& ids = objects[i];
      if (ids.weld < 0) continue;
      if (m->eq_active[ids.weld]) {
        const double a = d->qpos[ids.joint_qpos];
        ids.turned += a - ids.last_turn;
        ids.last_turn = a;
        if (a < jointOf(i).range[0] - kThreadRelease) m->eq_active[ids.weld] = 0;
      } else {
        catchThread(i);
      }
    }
  }

  // A debugging aid (off unless PBD_MUJOCO_TRACE is set): on stderr per threaded lid every
  // trace_period of physics: the parent's pose and contacts (the table's, a finger's), the
  // thread's state, the lid and the right hand (its mocap target and the hand body) in the
  // parent's frame at the thread's start (mm, deg; yaw about the axis, tilt from it), the
  // finger opening. It shows whether a hand turning a lid follows it up the thread, slips
  // on it, pulls it sideways or turns the parent with it (task 10's failure).
  void traceThreads() const {
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const ObjectIds& ids = objects[i];
      if (ids.weld < 0) continue;
      const Pose start = threadStartNow(i);
      auto describe = [&](const Pose& p) {
        const Pose l = start.inverse() * p;
        const Eigen::Vector3d x = l.linear().col(0), z = l.linear().col(2);
        const double tilt = std::acos(std::clamp(z.z(), -1.0, 1.0)) * 180.0 / M_PI;
        char b[160];
        std::snprintf(b, sizeof(b), "(%.1f %.1f %.1f) yaw %.1f tilt %.1f", 1e3 * l.translation().x(),
                      1e3 * l.translation().y(), 1e3 * l.translation().z(), std::atan2(x.y(), x.x()) * 180.0 / M_PI,
                      tilt);
        return std::string(b);
      };
      Pose mocap = Pose::Identity();
      const int k = hands[0].mocap;
      mocap.translation() = Eigen::Vector3d(d->mocap_pos[3 * k], d->mocap_pos[3 * k + 1], d->mocap_pos[3 * k + 2]);
      mocap.linear() = Eigen::Quaterniond(d->mocap_quat[4 * k], d->mocap_quat[4 * k + 1], d->mocap_quat[4 * k + 2],
                                          d->mocap_quat[4 * k + 3])
                           .toRotationMatrix();
      // The tool's x points down the axis when turning a lid from above; its y (the
      // fingers' closing direction) gives the hand's yaw.
      auto handYaw = [&](const Pose& p) {
        const Eigen::Vector3d y = (start.inverse() * p).linear().col(1);
        return std::atan2(y.y(), y.x()) * 180.0 / M_PI;
      };
      const Pose hand = freePose(hands[0].qpos);
      const Pose parent = freePose(objects[ids.parent].qpos);
      const Eigen::Vector3d px = parent.linear().col(0);
      std::fprintf(stderr, "thread trace t %.2f %s: parent at (%.1f %.1f %.1f) mm yaw %.1f tilt %.1f\n", d->time,
                   world.objects[ids.parent].name().c_str(), 1e3 * parent.translation().x(),
                   1e3 * parent.translation().y(), 1e3 * parent.translation().z(),
                   std::atan2(px.y(), px.x()) * 180.0 / M_PI,
                   std::acos(std::clamp(parent.linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI);
      auto name = [&](mjtObj type, int id) {
        const char* n = mj_id2name(m, type, id);
        return n ? n : "unnamed";
      };
      for (int c = 0; c < d->ncon; ++c) {
        const mjContact& con = d->contact[c];
        const int b1 = m->geom_bodyid[con.geom1], b2 = m->geom_bodyid[con.geom2];
        const int pb = objects[ids.parent].body;
        if (b1 != pb && b2 != pb) continue;
        const int other = b1 == pb ? b2 : b1;
        mjtNum f[6];
        mj_contactForce(m, d, c, f);
        std::fprintf(stderr, "thread trace   %s contact with body %s (geom %s) depth %.2f mm normal %.2f N\n",
                     world.objects[ids.parent].name().c_str(), name(mjOBJ_BODY, other),
                     name(mjOBJ_GEOM, b1 == pb ? con.geom2 : con.geom1), -1e3 * con.dist, f[0]);
      }
      std::fprintf(stderr,
                   "thread trace t %.2f %s: %s turn %.1f deg turned %.1f | lid %s | r target %s hyaw %.1f | r hand %s "
                   "hyaw %.1f | opening %.1f mm\n",
                   d->time, world.objects[i].name().c_str(), m->eq_active[ids.weld] ? "on" : "off",
                   d->qpos[ids.joint_qpos] * 180.0 / M_PI, ids.turned * 180.0 / M_PI,
                   describe(freePose(ids.qpos)).c_str(), describe(mocap).c_str(), handYaw(mocap),
                   describe(hand).c_str(), handYaw(hand),
                   1e3 * (d->qpos[hands[0].finger_qpos[0]] + d->qpos[hands[0].finger_qpos[1]]));
    }
  }

  // ---- contacts -----------------------------------------------------------------------

  // Which hand part a body is: {arm, part} with part 0 = palm, 1 = l finger, 2 = r finger.
  std::optional<std::pair<std::size_t, int>> handPart(int body) const {
    for (std::size_t a = 0; a < 2; ++a) {
      if (body == hands[a].body) return std::make_pair(a, 0);
      if (body == hands[a].finger_body[kLeftFinger]) return std::make_pair(a, 1);
      if (body == hands[a].finger_body[kRightFinger]) return std::make_pair(a, 2);
    }
    return std::nullopt;
  }

  std::optional<std::size_t> objectOf(int body) const {
    auto it = object_of_body.find(body);
    if (it == object_of_body.end()) return std::nullopt;
    return it->second;
  }

  // Objects each finger of `a` touches.
  std::array<std::vector<std::size_t>, 2> fingerContacts(std::size_t a) const {
    std::array<std::vector<std::size_t>, 2> out;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
      for (auto [fb, ob] : {std::make_pair(b1, b2), std::make_pair(b2, b1)}) {
        for (std::size_t f = 0; f < 2; ++f)
          if (fb == hands[a].finger_body[f])
            if (auto o = objectOf(ob)) out[f].push_back(*o);
      }
    }
    return out;
  }

  bool isHeld(std::size_t object) const {
    for (const auto& h : held)
      if (h && h->object == world.objects[object].name()) return true;
    return false;
  }

  // Body velocity in base_link: angular (0..2), linear (3..5). Free or hinged alike.
  std::array<mjtNum, 6> velocity(std::size_t object) const {
    std::array<mjtNum, 6> v;
    mj_objectVelocity(m, d, mjOBJ_BODY, objects[object].body, v.data(), 0);
    return v;
  }
  double speed(std::size_t object) const {
    const auto v = velocity(object);
    return std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
  }
  double angularSpeed(std::size_t object) const {
    const auto v = velocity(object);
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }

  // What `object` rests on: the contact partner (not a hand) with the largest normal force.
  std::string restingOn(std::size_t object) const {
    double best = 0.0;
    std::string on = "nothing (still moving)";
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
      int other_geom = -1;
      if (objectOf(b1) == object) other_geom = c.geom2;
      else if (objectOf(b2) == object) other_geom = c.geom1;
      if (other_geom < 0) continue;
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      if (std::abs(f[0]) <= best) continue;
      const int other_body = m->geom_bodyid[other_geom];
      std::string what;
      if (other_geom == table_geom) what = "table";
      else if (other_geom == floor_geom) what = "floor";
      else if (auto o = objectOf(other_body)) {
        const SceneObject& ob = world.objects[*o].body;
        const bool container = ob.shape == Shape::kCup || ob.shape == Shape::kBowl || ob.shape == Shape::kBin;
        const auto& bottom = objects[*o].bottom_geoms;
        const bool on_bottom = std::find(bottom.begin(), bottom.end(), other_geom) != bottom.end();
        what = container && on_bottom ? "inside " + ob.id : ob.id;
        if (container && !on_bottom) {
          // On a wall: inside when its centre is within the rim.
          const Pose op = bodyPose(*o);
          const Eigen::Vector3d local = op.inverse() * bodyPose(object).translation();
          const bool within = ob.shape == Shape::kBin
                                  ? std::abs(local.x()) < 0.5 * ob.size.x() && std::abs(local.y()) < 0.5 * ob.size.y()
                                  : std::hypot(local.x(), local.y()) < 0.5 * ob.size.x();
          if (within) what = "inside " + ob.id;
        }
      } else {
        continue;  // a hand
      }
      best = std::abs(f[0]);
      on = what;
    }
    return on;
  }

  // ---- stepping -----------------------------------------------------------------------

  // Steps `seconds` of physics, the mocap targets moving linearly (and by slerp) from
  // `from` to `target`.
  void advance(double seconds, const std::array<Pose, 2>& from) {
    const int n = std::max(1, static_cast<int>(std::lround(seconds / options.timestep)));
    std::array<Eigen::Quaterniond, 2> q0, q1;
    for (std::size_t a = 0; a < 2; ++a) {
      q0[a] = Eigen::Quaterniond(from[a].linear());
      q1[a] = Eigen::Quaterniond(target[a].linear());
    }
    for (int s = 1; s <= n; ++s) {
      const double u = static_cast<double>(s) / n;
      for (std::size_t a = 0; a < 2; ++a) {
        Pose p = Pose::Identity();
        p.translation() = (1.0 - u) * from[a].translation() + u * target[a].translation();
        p.linear() = q0[a].slerp(u, q1[a]).toRotationMatrix();
        setMocap(a, p);
        const double max_change = options.finger_speed * options.timestep;
        for (int act : hands[a].actuator)
          d->ctrl[act] += std::clamp(finger_goal[a] - d->ctrl[act], -max_change, max_change);
      }
      mj_step(m, d);
      checkStable();
      ++steps;
      updateThreads();
      if (trace_period > 0.0 && d->time >= next_trace) {
        traceThreads();
        next_trace = d->time + trace_period;
      }
    }
    track(n * options.timestep);
  }

  // MuJoCo checks qpos, qvel and qacc in every step (mj_checkPos, mj_checkVel, mj_checkAcc,
  // engine_forward.c): on a NaN, an Inf or a value beyond mjMAXVAL it warns, resets mjData to
  // the model's initial state (objects back where the model put them, d->time 0) and counts
  // the warning in d->warning. Unnoticed, the reset arrangement would be judged as a placement
  // ("placed off target"); it becomes an event, once per run of unstable steps, and what the
  // hands held is let go (the reset parted them).
  void checkStable() {
    static const std::pair<int, const char*> kChecks[] = {
        {mjWARN_BADQPOS, "QPOS"}, {mjWARN_BADQVEL, "QVEL"}, {mjWARN_BADQACC, "QACC"}};
    for (const auto& [warning, what] : kChecks) {
      mjWarningStat& w = d->warning[warning];
      if (w.number == 0) continue;
      const int dof = w.lastinfo;
      const char* body = dof >= 0 && dof < m->nv ? mj_id2name(m, mjOBJ_BODY, m->dof_bodyid[dof]) : nullptr;
      w.number = 0;
      held = {};
      if (!events.empty() && events.back().kind == WorldEvent::Kind::kPhysicsUnstable) continue;
      events.push_back({WorldEvent::Kind::kPhysicsUnstable, Arm::kRight, "",
                        std::string("NaN, Inf or huge value in ") + what + " at DOF " + std::to_string(dof) +
                            (body ? std::string(" (body '") + body + "')" : std::string()) + " in physics step " +
                            std::to_string(steps + 1) + "; MuJoCo reset the simulation"});
    }
  }

  // After stepping `dt`: drops and pushes from the contacts.
  void track(double dt) {
    for (std::size_t a = 0; a < 2; ++a) {
      auto& h = held[a];
      if (!h) continue;
      const WorldObject* o = world.find(h->object);
      const std::size_t index = static_cast<std::size_t>(o - world.objects.data());
      const auto touching = fingerContacts(a);
      const bool touched = std::count(touching[0].begin(), touching[0].end(), index) +
                               std::count(touching[1].begin(), touching[1].end(), index) >
                           0;
      h->untouched = touched ? 0.0 : h->untouched + dt;
      if (h->untouched > options.drop_time) {
        events.push_back({WorldEvent::Kind::kDropped, static_cast<Arm>(a), h->object, ""});
        h.reset();
      }
    }
    if (gripper_settling) return;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
      for (auto [hb, ob] : {std::make_pair(b1, b2), std::make_pair(b2, b1)}) {
        const auto part = handPart(hb);
        const auto o = objectOf(ob);
        if (!part || !o || isHeld(*o) || speed(*o) < 0.01) continue;
        const std::string& name = world.objects[*o].name();
        if (events.empty() || events.back().kind != WorldEvent::Kind::kPushed || events.back().object != name)
          events.push_back({WorldEvent::Kind::kPushed, static_cast<Arm>(part->first), name, ""});
      }
    }
  }

  // Steps with the hands still, in 20 ms chunks, until `done` (checked from `min_time`
  // on) or `limit` s have passed.
  template <typename Done>
  void stepUntil(double min_time, double limit, Done done) {
    const std::array<Pose, 2> still = target;
    const double chunk = 0.02;
    for (double t = 0.0; t < limit;) {
      advance(chunk, still);
      t += chunk;
      if (t >= min_time && done()) break;
    }
  }

  // An object at rest: under 5 mm/s and 0.05 rad/s.
  bool rests(std::size_t object) const { return speed(object) < 0.005 && angularSpeed(object) < 0.05; }

  // Until the fingers stop (and `watch`, when given, rests), at least 0.1 s.
  void settle(std::optional<std::size_t> watch, double limit) {
    stepUntil(0.1, limit, [&] {
      for (std::size_t a = 0; a < 2; ++a) {
        for (int dof : hands[a].finger_dof)
          if (std::abs(d->qvel[dof]) > 1e-3) return false;
        for (int act : hands[a].actuator)
          if (d->ctrl[act] != finger_goal[a]) return false;
      }
      return !watch || rests(*watch);
    });
  }

  // Until every object rests.
  void settleObjects(double limit) {
    stepUntil(0.0, limit, [&] {
      for (std::size_t i = 0; i < objects.size(); ++i)
        if (!rests(i)) return false;
      return true;
    });
  }

  // From the body's frame (d->xpos, xquat: mj_kinematics after the last step).
  Pose bodyPose(std::size_t i) const {
    const int b = objects[i].body;
    Pose p = Pose::Identity();
    p.translation() = Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
    p.linear() = Eigen::Quaterniond(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3])
                     .normalized()
                     .toRotationMatrix();
    return p;
  }

  void syncPoses() {
    mj_kinematics(m, d);
    for (std::size_t i = 0; i < objects.size(); ++i) {
      WorldObject& o = world.objects[i];
      o.body.pose = bodyPose(i);
      if (!o.joint) continue;
      JointState js;
      js.position = d->qpos[objects[i].joint_qpos];
      if (objects[i].weld >= 0) {
        js.engaged = m->eq_active[objects[i].weld] != 0;
        js.turned = objects[i].turned;
      }
      o.joint_state = js;
    }
  }

  // Steps one control period with the hands moving from their last targets to the tool
  // poses of `q`. The caller holds `mutex`.
  void followHands(const std::array<Eigen::VectorXd, 2>& q) {
    const std::array<Pose, 2> from = target;
    for (std::size_t a = 0; a < 2; ++a) target[a] = tool(static_cast<Arm>(a), q[a]);
    advance(control_period, from);
  }

  void onMotion(const std::array<Eigen::VectorXd, 2>& q) {
    std::lock_guard<std::mutex> lock(mutex);
    followHands(q);
  }

  void onGripper(Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q) {
    const std::size_t a = static_cast<std::size_t>(arm);
    std::lock_guard<std::mutex> lock(mutex);
    // Catch up with the hands first (a move by hand may not have been stepped long).
    followHands(q);
    gripper[a] = state;
    finger_goal[a] = fingerTarget(state);
    gripper_settling = true;
    if (state == GripperState::kClosed) {
      settle(std::nullopt, options.settle_time);
      gripper_settling = false;
      if (held[a]) return;
      const auto touching = fingerContacts(a);
      std::optional<std::size_t> both;
      for (std::size_t o : touching[kLeftFinger])
        if (std::find(touching[kRightFinger].begin(), touching[kRightFinger].end(), o) != touching[kRightFinger].end())
          both = o;
      if (both && !isHeld(*both)) {
        held[a] = Held{world.objects[*both].name(), 0.0};
        events.push_back({WorldEvent::Kind::kGrasped, arm, world.objects[*both].name(), ""});
      } else {
        events.push_back({WorldEvent::Kind::kGraspMissed, arm, "", ""});
      }
    } else {
      std::optional<std::size_t> released;
      std::string name;
      if (held[a]) {
        name = held[a]->object;
        const WorldObject* o = world.find(name);
        released = static_cast<std::size_t>(o - world.objects.data());
        held[a].reset();
      }
      settle(released, options.settle_time);
      gripper_settling = false;
      if (released) events.push_back({WorldEvent::Kind::kReleased, arm, name, restingOn(*released)});
    }
  }
};

MujocoWorld::MujocoWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Status MujocoWorld::create(SimRobot& robot, World world, const MujocoWorldOptions& options,
                           std::unique_ptr<MujocoWorld>* out) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("MuJoCo world options: " + why);
  installPhantomFilter();
  auto impl = std::make_unique<Impl>(robot);
  impl->options = options;
  impl->control_period = robot.options().control_period;
  if (const char* trace = std::getenv("PBD_MUJOCO_TRACE")) impl->trace_period = std::max(0.0, std::atof(trace));
  for (Arm arm : kArms) {
    const std::size_t a = static_cast<std::size_t>(arm);
    const std::vector<double> q = robot.armJointPositions(arm);
    impl->target[a] = impl->tool(arm, Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())));
    impl->gripper[a] = robot.gripperState(arm);
  }
  if (Status s = impl->load(world); !s) return s;
  impl->settleObjects(options.initial_settle);
  impl->syncPoses();
  Impl* raw = impl.get();
  robot.setMotionListener([raw](const std::array<Eigen::VectorXd, 2>& q) { raw->onMotion(q); });
  robot.setGripperListener(
      [raw](Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q) { raw->onGripper(arm, state, q); });
  out->reset(new MujocoWorld(std::move(impl)));
  return Status::Ok();
}

MujocoWorld::~MujocoWorld() {
  impl_->robot.setMotionListener(nullptr);
  impl_->robot.setGripperListener(nullptr);
}

World MujocoWorld::world() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->syncPoses();
  return impl_->world;
}

std::optional<std::string> MujocoWorld::held(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const auto& h = impl_->held[static_cast<std::size_t>(arm)];
  if (!h) return std::nullopt;
  return h->object;
}

std::vector<WorldEvent> MujocoWorld::events() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->events;
}

Pose MujocoWorld::toolPose(Arm arm, const Eigen::VectorXd& q) const { return impl_->tool(arm, q); }

Status MujocoWorld::setWorld(World world) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (Status s = impl_->load(world); !s) return s;
  impl_->settleObjects(impl_->options.initial_settle);
  impl_->syncPoses();
  return Status::Ok();
}

Status MujocoWorld::moveObject(const std::string& name, const Pose& pose) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const WorldObject* o = impl_->world.find(name);
  if (!o) return Status::Error("no object called '" + name + "' in scene '" + impl_->world.name + "'");
  for (Arm arm : kArms) {
    const auto& h = impl_->held[static_cast<std::size_t>(arm)];
    if (h && h->object == name)
      return Status::Error("object '" + name + "' is held by the " + std::string(toString(arm)) +
                           " gripper: open it first");
  }
  if (o->joint && o->joint->type == ObjectJoint::Type::kHinge)
    return Status::Error("object '" + name + "' is on a hinge of '" + o->joint->parent + "': move '" +
                         o->joint->parent + "' instead");
  const std::size_t i = static_cast<std::size_t>(o - impl_->world.objects.data());
  mj_kinematics(impl_->m, impl_->d);
  const Pose change = pose * impl_->freePose(impl_->objects[i].qpos).inverse();
  impl_->setFreePose(impl_->objects[i].qpos, impl_->objects[i].dof, pose);
  // A lid moved by itself leaves its thread (it may catch it again where it lands); a
  // lid on the thread of a moved object goes along.
  for (std::size_t c = 0; c < impl_->objects.size(); ++c) {
    Impl::ObjectIds& ids = impl_->objects[c];
    if (ids.weld < 0) continue;
    if (c == i) impl_->m->eq_active[ids.weld] = 0;
    else if (ids.parent == i && impl_->m->eq_active[ids.weld])
      impl_->setFreePose(ids.qpos, ids.dof, change * impl_->freePose(ids.qpos));
  }
  mj_forward(impl_->m, impl_->d);
  impl_->settleObjects(impl_->options.initial_settle);
  impl_->syncPoses();
  return Status::Ok();
}

double MujocoWorld::fingerOpening(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const auto& h = impl_->hands[static_cast<std::size_t>(arm)];
  return impl_->d->qpos[h.finger_qpos[0]] + impl_->d->qpos[h.finger_qpos[1]];
}

Pose MujocoWorld::handPose(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->freePose(impl_->hands[static_cast<std::size_t>(arm)].qpos);
}

double MujocoWorld::physicsTime() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->d->time;
}

long MujocoWorld::physicsSteps() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->steps;
}

std::string MujocoWorld::modelXml() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->xml;
}

void MujocoWorld::step(double seconds) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->advance(seconds, impl_->target);
}

}  // namespace pbd::sim
