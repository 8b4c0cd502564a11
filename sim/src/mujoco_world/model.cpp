#include "mujoco_world/model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pbd::sim::mujoco {
namespace {

// Numbers with 10 significant digits: the model's text is compared byte for byte (the
// model builder's test and the dumps before and after a change), so the format is fixed.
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

// Gripper geometry in the tool frame (robots/pr2/pr2.urdf, gripper_v0; see mujoco_world.h).
constexpr double kPalmCentreX = 0.0774 - 0.18;  // palm box centre, from the wrist's 0.0774
const Eigen::Vector3d kPalmHalf(0.048, 0.0505, 0.0242);
constexpr double kPalmFrontX = kPalmCentreX + 0.048;   // -0.0546
constexpr double kFingerTipX = 0.199 - 0.18;           // tip box ends 0.199 m ahead of the wrist
constexpr double kFingerHalfZ = 0.0112;                // l_finger_tip_link box: 22.4 mm high
constexpr double kPadHalfY = 0.0075;                   // 15 mm thick (y), our choice

// MuJoCo's dry joint friction (frictionloss) is a soft constraint: under a steady load
// below the friction it still creeps, at a speed set by its impedance (MuJoCo docs,
// Computation: soft constraints, regularisation (1 - d) / d). Measured on a 7 cm lid on
// its thread, its weight driving it: 1.4 deg/s with the default d = 0.9 .. 0.95, 0.01
// deg/s with d = 0.9999.
const char* const kHardFriction = "solimpfriction=\"0.9999 0.9999 0.001\"";

// The hands' contact bits (model.h: they touch objects, not the arm links).
const char* const kHandContact = " contype=\"1\" conaffinity=\"1\"";

Pose rotationAbout(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double angle) {
  Pose r = Pose::Identity();
  r.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  r.translation() = point - r.linear() * point;
  return r;
}

// The MJCF text, section by section (buildModelXml). Each writer returns a section's
// elements, one a line; `section` wraps them.
struct Writer {
  const World& w;
  const MujocoWorldOptions& options;
  const std::array<Pose, 2>& hand_poses;
  const ArmLinks& arm;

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
    h << "<body name=\"mocap_" << t << "\" mocap=\"true\" " << frameAttrs(hand_poses[a]) << "/>\n";
    h << "<body name=\"hand_" << t << "\" " << frameAttrs(hand_poses[a]) << ">\n";
    h << "  <freejoint name=\"hand_" << t << "\"/>\n";
    h << "  <inertial pos=\"" << num(kPalmCentreX) << " 0 0\" mass=\"" << num(options.hand_mass)
      << "\" diaginertia=\"0.001 0.001 0.001\"/>\n";
    h << "  <geom name=\"palm_" << t << "\" type=\"box\" size=\"" << vec(kPalmHalf) << "\" pos=\"" << num(kPalmCentreX)
      << " 0 0\" friction=\"" << num(options.object_friction) << " 0.005 0.0001\"" << kHandContact << "/>\n";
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
        << pad_friction << kHandContact << "/>\n";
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
  std::string hingedBody(std::size_t c, const WorldObject& parent) const {
    const WorldObject& child = w.objects[c];
    const ObjectJoint& j = *child.joint;
    const Pose zero = hingeZero(parent, child);
    const std::string name = objectName(c);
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

  // MuJoCo 2.2 has no helical joint: a thread is a massless-ish "nut" body in the parent
  // on a hinge (turn) and a slide (advance) along the axis, coupled by a joint equality
  // (advancing pitch per turn). Both point into the parent (-z of the thread's frame):
  // turning clockwise looking down the axis (a right-hand thread) tightens, moving the
  // nut in. The lid stays a free body, welded to the nut while it is on the thread.
  std::string nutBody(std::size_t c, const ObjectJoint& j) const {
    const std::string n = objectName(c);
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

  // The compiler, the solver options, the buffers' sizes, the contacts' default.
  std::string header() const {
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
    // An arm link adds 10: a forearm sweeping through a cup meets a few of its walls.
    const int nconmax = 40 * (static_cast<int>(w.objects.size()) + 2) + 10 * static_cast<int>(arm.shapes.size()) + 50;
    x << "<size nconmax=\"" << nconmax << "\" njmax=\"" << 3 * nconmax + 50 << "\"/>\n";
    // Stiffer contacts than MuJoCo's default (solref 0.02): a 30 N squeeze sinks the
    // fingers ~3 mm into a box with 0.02, a fraction of a mm with 0.005 (measured,
    // tests/sim/mujoco_world_test.cpp). MuJoCo raises a time constant below 2 steps.
    // The contact bits (model.h): what does not say otherwise is an object's.
    x << "<default><geom solref=\"0.005 1\" contype=\"1\" conaffinity=\"3\"/></default>\n";
    return x.str();
  }

  // The worldbody's elements: the floor, the table, each free object (a jointed one
  // inside its parent's body) and the hands.
  std::string worldBody() const {
    std::ostringstream x;
    x << "<geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\" pos=\"0 0 0\" friction=\"" << num(options.table_friction)
      << " 0.005 0.0001\"/>\n";
    const Pose table_centre = w.table.pose * Eigen::Translation3d(0, 0, -0.5 * w.table.thickness);
    x << "<geom name=\"table\" type=\"box\" size=\"" << num(0.5 * w.table.size.x()) << " " << num(0.5 * w.table.size.y())
      << " " << num(0.5 * w.table.thickness) << "\" " << frameAttrs(table_centre) << " friction=\""
      << num(options.table_friction) << " 0.005 0.0001\"/>\n";
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const WorldObject& o = w.objects[i];
      if (o.joint && o.joint->type == ObjectJoint::Type::kHinge) continue;  // inside its parent's body
      const std::string name = objectName(i);
      x << "<body name=\"" << name << "\" " << frameAttrs(o.body.pose) << ">\n";
      x << "<freejoint name=\"" << name << "\"/>\n";
      x << objectGeoms(o, name);
      for (std::size_t c = 0; c < w.objects.size(); ++c) {
        const WorldObject& child = w.objects[c];
        if (!child.joint || child.joint->parent != o.name()) continue;
        x << (child.joint->type == ObjectJoint::Type::kHinge ? hingedBody(c, o) : nutBody(c, *child.joint));
      }
      x << "</body>\n";
    }
    for (std::size_t a = 0; a < 2; ++a) x << handXml(a);
    for (std::size_t k = 0; k < arm.shapes.size(); ++k) x << armLinkXml(k);
    return x.str();
  }

  // Arm link shape k: a mocap body where the arm's joints put it, one geom (a URDF
  // cylinder as MuJoCo's cylinder, a capsule as its capsule: both along z, MuJoCo's size
  // being the radius and the half length).
  std::string armLinkXml(std::size_t k) const {
    const ArmLinkShape& s = arm.shapes[k];
    const planning::CollisionShape& c = s.shape;
    std::string type, size;
    switch (c.type) {
      case planning::ShapeType::kBox: type = "box", size = vec(0.5 * c.box_size); break;
      case planning::ShapeType::kSphere: type = "sphere", size = num(c.radius); break;
      case planning::ShapeType::kCylinder: type = "cylinder", size = num(c.radius) + " " + num(0.5 * c.length); break;
      case planning::ShapeType::kCapsule: type = "capsule", size = num(c.radius) + " " + num(0.5 * c.length); break;
      case planning::ShapeType::kMesh: return "";  // armLinkShapes never gives one
    }
    const std::string name = armLinkName(k);
    return "<body name=\"" + name + "\" mocap=\"true\" " + frameAttrs(arm.poses[k]) + ">\n  <geom name=\"" + name +
           ":" + kArmTag[s.arm] + ":" + s.link + "\" type=\"" + type + "\" size=\"" + size + "\" friction=\"" +
           num(options.object_friction) + " 0.005 0.0001\" contype=\"2\" conaffinity=\"0\"/>\n</body>\n";
  }

  // The body pairs that do not collide.
  std::string contactExclusions() const {
    std::ostringstream x;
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
      x << "<exclude body1=\"" << objectName(objectIndex(w, j->parent)) << "\" body2=\"" << objectName(i)
        << "\"/>\n";
    }
    return x.str();
  }

  // The threads (a joint equality and the nut-lid weld each) and the hands' welds to
  // their mocap bodies.
  std::string equalities() const {
    std::ostringstream x;
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const WorldObject& o = w.objects[i];
      if (!o.joint || o.joint->type != ObjectJoint::Type::kScrew) continue;
      const std::string n = objectName(i);
      // The thread: the nut advances pitch per turn, written turn = 2pi / pitch x slide:
      // the other way round (slide = pitch/2pi x turn, the residual in m) MuJoCo's soft
      // constraint lets the slide run mm ahead of the turn (measured: a falling probe
      // body's slide off by 70x), in radians it holds.
      x << "<joint name=\"" << n << ":thread\" joint1=\"" << n << ":turn\" joint2=\"" << n << ":advance\" polycoef=\"0 "
        << num(2.0 * M_PI / o.joint->pitch) << " 0 0 0\" solref=\"0.005 1\"/>\n";
      // The lid on the nut while it is on the thread (switched by the thread bookkeeping,
      // threads.cpp; the relative pose set when it catches). As stiff as the contacts.
      x << "<weld name=\"" << n << ":on\" body1=\"" << n << ":nut\" body2=\"" << n
        << "\" active=\"false\" solref=\"0.005 1\"/>\n";
    }
    for (const char* t : kArmTag)
      x << "<weld body1=\"mocap_" << t << "\" body2=\"hand_" << t << "\" solref=\""
        << num(options.weld_time_constant) << " 1\"/>\n";
    return x.str();
  }

  // The fingers' force-limited position actuators.
  std::string actuators() const {
    std::ostringstream x;
    for (const char* t : kArmTag)
      for (const char* f : {"lf_", "rf_"})
        x << "<position name=\"" << f << t << "\" joint=\"" << f << t << "\" kp=\"" << num(options.finger_gain)
          << "\" ctrllimited=\"true\" ctrlrange=\"-0.01 " << num(0.5 * options.max_opening)
          << "\" forcelimited=\"true\" forcerange=\"" << num(-options.grip_force) << " " << num(options.grip_force)
          << "\"/>\n";
    return x.str();
  }
};

// The model has one level of joints: a jointed object's parent is an object of the scene
// without a joint.
Status checkJoints(const World& w) {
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
  return Status::Ok();
}

// <tag>, the lines of `elements`, </tag>.
std::string section(const std::string& tag, const std::string& elements) {
  return "<" + tag + ">\n" + elements + "</" + tag + ">\n";
}

}  // namespace

std::string objectName(std::size_t index) { return "o" + std::to_string(index); }
std::string armLinkName(std::size_t k) { return "arm" + std::to_string(k); }

std::size_t objectIndex(const World& world, const std::string& name) {
  return static_cast<std::size_t>(world.find(name) - world.objects.data());
}

Pose threadStart(const ObjectJoint& j) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), j.axis).toRotationMatrix();
  p.translation() = j.anchor + j.axis * j.pitch * j.range[1] / (2.0 * M_PI);
  return p;
}

Status buildModelXml(const World& world, const MujocoWorldOptions& options, const std::array<Pose, 2>& hand_poses,
                     const ArmLinks& arm, std::string* xml) {
  if (Status s = checkJoints(world); !s) return s;
  const Writer writer{world, options, hand_poses, arm};
  *xml = writer.header() + section("worldbody", writer.worldBody()) + section("contact", writer.contactExclusions()) +
         section("equality", writer.equalities()) + section("actuator", writer.actuators()) + "</mujoco>\n";
  return Status::Ok();
}

}  // namespace pbd::sim::mujoco
