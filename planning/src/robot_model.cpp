// URDF -> RobotModel (urdfdom), and chain extraction.
#include "pbd/planning/robot_model.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

#include "pbd/core/data_dir.h"

namespace pbd::planning {

std::string defaultPr2UrdfPath() { return dataDir(DataKind::kRobots) + "/pr2/pr2.urdf"; }


const char* toString(JointType type) {
  switch (type) {
    case JointType::kFixed: return "fixed";
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "?";
}

namespace {

// urdfdom reports what is wrong through console_bridge and returns null. This handler
// collects those messages so the Status can carry them (they name the element).
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/, int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

// console_bridge's handler is process-global: one parse at a time.
std::mutex& parseMutex() {
  static std::mutex m;
  return m;
}

Pose toPose(const urdf::Pose& p) {
  Pose out = Pose::Identity();
  out.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  out.linear() = q.normalized().toRotationMatrix();
  return out;
}

Status shapeFrom(const urdf::Collision& c, const std::string& link, CollisionShape* out) {
  if (!c.geometry) return Status::Error("URDF: link '" + link + "': <collision> has no <geometry>");
  out->origin = toPose(c.origin);
  switch (c.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*c.geometry);
      out->type = ShapeType::kBox;
      out->box_size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      if (!(b.dim.x > 0 && b.dim.y > 0 && b.dim.z > 0))
        return Status::Error("URDF: link '" + link + "': <box> size must be positive");
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& s = static_cast<const urdf::Sphere&>(*c.geometry);
      out->type = ShapeType::kSphere;
      out->radius = s.radius;
      if (!(s.radius > 0)) return Status::Error("URDF: link '" + link + "': <sphere> radius must be positive");
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(*c.geometry);
      // pbd's convention for capsules (URDF has none): see robot_model.h.
      out->type = c.name == "capsule" ? ShapeType::kCapsule : ShapeType::kCylinder;
      out->radius = cy.radius;
      out->length = cy.length;
      if (!(cy.radius > 0 && cy.length >= 0))
        return Status::Error("URDF: link '" + link + "': <cylinder> radius must be positive, length >= 0");
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*c.geometry);
      out->type = ShapeType::kMesh;
      out->mesh_filename = m.filename;
      break;
    }
  }
  return Status::Ok();
}

std::string joinMessages(const std::vector<std::string>& messages) {
  std::string out;
  for (const auto& m : messages) {
    if (!out.empty()) out += "; ";
    out += m;
  }
  return out;
}

// Refuses a document whose joints do not make the links a tree: a link that is the child of
// two joints, or joints that lead from a link back to itself. urdfdom (3.0.1, Debian 12) links
// each parent to its children by shared_ptr while building the tree, so a loop is a reference
// cycle it never frees, even when it then rejects the document (fuzz_urdf's LeakSanitizer
// finding); this check runs before urdfdom sees such a document. A document this cannot read
// (not XML, no <robot>, a joint without parent or child) is left to urdfdom's own messages.
Status checkJointsFormATree(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) return Status::Ok();
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return Status::Ok();
  struct Parent {
    std::string link, joint;
  };
  std::map<std::string, Parent> parent_of;  // child link -> its parent link and joint
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
    const TiXmlElement* parent = j->FirstChildElement("parent");
    const TiXmlElement* child = j->FirstChildElement("child");
    const char* name = j->Attribute("name");
    const char* parent_link = parent != nullptr ? parent->Attribute("link") : nullptr;
    const char* child_link = child != nullptr ? child->Attribute("link") : nullptr;
    if (parent_link == nullptr || child_link == nullptr) continue;
    const std::string joint = name != nullptr ? name : "";
    const auto [it, inserted] = parent_of.emplace(child_link, Parent{parent_link, joint});
    if (!inserted) {
      return Status::Error("URDF: link '" + std::string(child_link) + "' is the child of two joints, '" +
                           it->second.joint + "' and '" + joint + "' (a robot's links must form a tree)");
    }
  }
  for (const auto& [start, first] : parent_of) {
    std::string link = first.link;
    for (std::size_t hops = 0; hops <= parent_of.size(); ++hops) {
      if (link == start) {
        return Status::Error("URDF: the joints lead from link '" + start + "' back to itself (joint '" + first.joint +
                             "' is on the loop; a robot's links must form a tree)");
      }
      const auto up = parent_of.find(link);
      if (up == parent_of.end()) break;
      link = up->second.link;
    }
  }
  return Status::Ok();
}

}  // namespace

Status RobotModel::fromUrdfString(const std::string& xml, RobotModel* out) {
  if (Status tree = checkJointsFormATree(xml); !tree.ok()) return tree;
  urdf::ModelInterfaceSharedPtr parsed;
  std::vector<std::string> messages;
  {
    std::lock_guard<std::mutex> lock(parseMutex());
    CapturingOutputHandler handler;
    console_bridge::useOutputHandler(&handler);
    try {
      parsed = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      handler.messages.push_back(e.what());
      parsed.reset();
    }
    console_bridge::restorePreviousOutputHandler();
    messages = std::move(handler.messages);
  }
  // urdfdom skips some bad elements (an unparsable <collision>, say) with an error message
  // and still returns a model: pbd refuses those documents too, rather than lose geometry.
  if (!parsed || !messages.empty()) {
    return Status::Error("URDF: " + (messages.empty() ? std::string("not a valid URDF document") : joinMessages(messages)));
  }

  RobotModel model;
  model.name_ = parsed->getName();
  if (!parsed->getRoot()) return Status::Error("URDF: robot '" + model.name_ + "' has no root link");
  model.root_link_ = parsed->getRoot()->name;

  // Deterministic order: by name (urdfdom keeps std::maps).
  for (const auto& [name, link] : parsed->links_) {
    Link l;
    l.name = name;
    if (link->parent_joint) l.parent_joint = link->parent_joint->name;
    for (const auto& j : link->child_joints) l.child_joints.push_back(j->name);
    for (const auto& c : link->collision_array) {
      if (!c) continue;
      CollisionShape shape;
      Status st = shapeFrom(*c, name, &shape);
      if (!st.ok()) return st;
      l.collisions.push_back(shape);
    }
    model.links_.push_back(std::move(l));
  }
  for (const auto& [name, joint] : parsed->joints_) {
    Joint j;
    j.name = name;
    j.parent_link = joint->parent_link_name;
    j.child_link = joint->child_link_name;
    j.origin = toPose(joint->parent_to_joint_origin_transform);
    const std::string where = "URDF: joint '" + name + "'";
    switch (joint->type) {
      case urdf::Joint::FIXED: j.type = JointType::kFixed; break;
      case urdf::Joint::REVOLUTE: j.type = JointType::kRevolute; break;
      case urdf::Joint::CONTINUOUS: j.type = JointType::kContinuous; break;
      case urdf::Joint::PRISMATIC: j.type = JointType::kPrismatic; break;
      default:
        return Status::Error(where + ": joint type (planar, floating or unknown) is not supported");
    }
    if (j.movable()) {
      Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
      if (!(axis.norm() > 1e-9) || !axis.allFinite()) return Status::Error(where + ": <axis> is zero or not finite");
      j.axis = axis.normalized();
    }
    if (joint->limits) {
      j.limits.lower = joint->limits->lower;
      j.limits.upper = joint->limits->upper;
      j.limits.velocity = joint->limits->velocity;
      j.limits.effort = joint->limits->effort;
    }
    if (joint->safety && (j.type == JointType::kRevolute || j.type == JointType::kPrismatic)) {
      j.limits.has_soft_limits = true;
      j.limits.soft_lower = joint->safety->soft_lower_limit;
      j.limits.soft_upper = joint->safety->soft_upper_limit;
    }
    if (j.type == JointType::kContinuous) {
      j.limits.lower = -std::numeric_limits<double>::infinity();
      j.limits.upper = std::numeric_limits<double>::infinity();
    } else if (j.movable() && !(j.limits.lower <= j.limits.upper)) {
      std::ostringstream os;
      os << where << ": <limit> lower " << j.limits.lower << " > upper " << j.limits.upper;
      return Status::Error(os.str());
    }
    if (joint->mimic) {
      j.mimic = JointMimic{joint->mimic->joint_name, joint->mimic->multiplier, joint->mimic->offset};
      if (!parsed->getJoint(j.mimic->joint))
        return Status::Error(where + ": <mimic> names joint '" + j.mimic->joint + "', which does not exist");
    }
    model.joints_.push_back(std::move(j));
  }
  *out = std::move(model);
  return Status::Ok();
}

Status RobotModel::fromUrdfFile(const std::string& path, RobotModel* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error("cannot read URDF file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  Status st = fromUrdfString(ss.str(), out);
  if (!st.ok()) return Status::Error(path + ": " + st.message());
  return st;
}

const Link* RobotModel::findLink(std::string_view name) const {
  for (const auto& l : links_)
    if (l.name == name) return &l;
  return nullptr;
}

const Joint* RobotModel::findJoint(std::string_view name) const {
  for (const auto& j : joints_)
    if (j.name == name) return &j;
  return nullptr;
}

Pose RobotModel::jointMotion(const Joint& joint, double q) {
  Pose m = Pose::Identity();
  switch (joint.type) {
    case JointType::kFixed: break;
    case JointType::kRevolute:
    case JointType::kContinuous: m.linear() = Eigen::AngleAxisd(q, joint.axis).toRotationMatrix(); break;
    case JointType::kPrismatic: m.translation() = q * joint.axis; break;
  }
  return m;
}

Status ChainModel::extract(const RobotModel& robot, const std::string& base_link, const std::string& tip_link,
                           ChainModel* out, Limits limits) {
  if (!robot.findLink(base_link))
    return Status::Error("chain: base link '" + base_link + "' is not a link of robot '" + robot.name() + "'");
  if (!robot.findLink(tip_link))
    return Status::Error("chain: tip link '" + tip_link + "' is not a link of robot '" + robot.name() + "'");

  // Walk up from the tip to the base.
  std::vector<const Joint*> path;  // base -> tip after the reverse
  std::string cur = tip_link;
  while (cur != base_link) {
    const Link* l = robot.findLink(cur);
    if (l->parent_joint.empty())
      return Status::Error("chain: tip link '" + tip_link + "' is not a descendant of base link '" + base_link + "'");
    const Joint* j = robot.findJoint(l->parent_joint);
    path.push_back(j);
    cur = j->parent_link;
  }
  std::reverse(path.begin(), path.end());

  ChainModel c;
  c.base_link_ = base_link;
  c.tip_link_ = tip_link;
  Pose acc = Pose::Identity();  // from the last movable joint's child frame (or base)
  std::vector<double> lo, hi, vel;
  // Frame of every link on the path: (index of the last movable joint, T_frame_link).
  std::map<std::string, std::pair<int, Pose>> path_links;
  for (const Joint* j : path) {
    if (j->mimic && j->movable())
      return Status::Error("chain: joint '" + j->name + "' mimics another joint; chains with mimic joints are not supported");
    acc = acc * j->origin;
    if (j->movable()) {
      Segment s;
      s.joint_name = j->name;
      s.type = j->type;
      s.fixed = acc;
      s.axis = j->axis;
      c.segments_.push_back(s);
      c.joint_names_.push_back(j->name);
      c.segment_links_.push_back(j->child_link);
      double l = j->limits.lower, h = j->limits.upper;
      if (limits == Limits::kSoft && j->limits.has_soft_limits) {
        l = std::max(l, j->limits.soft_lower);
        h = std::min(h, j->limits.soft_upper);
        if (!(l <= h))
          return Status::Error("chain: joint '" + j->name + "': soft limits do not overlap its hard limits");
      }
      lo.push_back(l);
      hi.push_back(h);
      vel.push_back(j->limits.velocity);
      acc = Pose::Identity();
    }
    path_links[j->child_link] = {static_cast<int>(c.segments_.size()) - 1, acc};
  }
  c.tip_offset_ = acc;
  const auto n = static_cast<Eigen::Index>(lo.size());
  c.lower_ = Eigen::Map<Eigen::VectorXd>(lo.data(), n);
  c.upper_ = Eigen::Map<Eigen::VectorXd>(hi.data(), n);
  c.velocity_ = Eigen::Map<Eigen::VectorXd>(vel.data(), n);

  // Shapes moving with the chain: the path links (after the first movable joint) and every
  // link hanging off them through joints outside the path.
  std::function<void(const std::string&, int, const Pose&)> attach = [&](const std::string& link_name, int frame,
                                                                          const Pose& T) {
    const Link* l = robot.findLink(link_name);
    for (const auto& shape : l->collisions) {
      if (shape.type == ShapeType::kMesh) continue;  // pbd collides primitives only
      c.attached_.push_back(AttachedShape{link_name, frame, T * shape.origin, shape});
    }
    for (const auto& jn : l->child_joints) {
      const Joint* j = robot.findJoint(jn);
      if (path_links.count(j->child_link)) continue;  // on the path: visited in its own right
      // Off-path movable joints (fingers) are held at the position nearest 0 within limits.
      const double q = std::clamp(0.0, j->limits.lower, j->limits.upper);
      attach(j->child_link, frame, T * j->origin * RobotModel::jointMotion(*j, j->movable() ? q : 0.0));
    }
  };
  for (const Joint* j : path) {
    const auto& [frame, T] = path_links[j->child_link];
    if (frame >= 0) attach(j->child_link, frame, T);
  }
  *out = std::move(c);
  return Status::Ok();
}

bool ChainModel::withinLimits(const Eigen::Ref<const Eigen::VectorXd>& q, double tolerance) const {
  if (q.size() != numJoints() || !q.allFinite()) return false;
  for (int i = 0; i < numJoints(); ++i)
    if (q[i] < lower_[i] - tolerance || q[i] > upper_[i] + tolerance) return false;
  return true;
}

}  // namespace pbd::planning
