// pbd/planning/robot_model.h -- a robot's kinematic tree from URDF, and chains cut out of it.
//
// Pinocchio-style split: the models (RobotModel, ChainModel) are immutable once built and
// may be shared between threads; everything a computation writes lives in a separate
// per-caller workspace (ChainData, see kinematics.h). URDF parsing (urdfdom) stays inside
// the .cpp: this header speaks Eigen and the standard library only.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd::planning {

// The PR2 description pbd ships: <robots>/pr2/pr2.urdf, with <robots> found by
// pbd::dataDir(DataKind::kRobots) (core/data_dir.h: $PBD_ROBOTS_DIR, the install, the checkout).
std::string defaultPr2UrdfPath();

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };
// "fixed", "revolute", "continuous", "prismatic".
const char* toString(JointType type);

struct JointLimits {
  // Position limits (rad or m). A continuous joint has -inf / +inf.
  double lower = 0.0;
  double upper = 0.0;
  double velocity = 0.0;  // rad/s or m/s (0 when the URDF gives none)
  double effort = 0.0;    // Nm or N
  // The <safety_controller> soft limits, when the URDF gives them (revolute and prismatic
  // joints): the band the controllers keep the joint in.
  bool has_soft_limits = false;
  double soft_lower = 0.0;
  double soft_upper = 0.0;
};

struct JointMimic {
  std::string joint;  // the driving joint
  double multiplier = 1.0;
  double offset = 0.0;
};

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  std::string parent_link;
  std::string child_link;
  // T_parent_joint: the joint frame in the parent link's frame (URDF <origin>); the child
  // link's frame is the joint frame moved by the joint's motion.
  Pose origin = Pose::Identity();
  // Unit axis in the joint frame (unused for fixed joints).
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  JointLimits limits;
  std::optional<JointMimic> mimic;

  bool movable() const { return type != JointType::kFixed; }
};

enum class ShapeType { kBox, kSphere, kCylinder, kCapsule, kMesh };

// One collision element of a link. Cylinders and capsules have their axis along the
// shape frame's z (as URDF cylinders). A capsule is a URDF <collision name="capsule">
// holding a <cylinder>: `length` is its segment, the hemispherical ends add `radius`.
struct CollisionShape {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  // kBox: full extents
  double radius = 0.0;                                 // kSphere, kCylinder, kCapsule
  double length = 0.0;                                 // kCylinder, kCapsule
  std::string mesh_filename;                           // kMesh (not used for collision by pbd)
  Pose origin = Pose::Identity();                      // T_link_shape
};

struct Link {
  std::string name;
  std::string parent_joint;           // empty for the root
  std::vector<std::string> child_joints;
  std::vector<CollisionShape> collisions;
};

class RobotModel {
 public:
  // Parses URDF text. On error the message names the offending element, e.g.
  // "URDF: joint 'r_elbow_flex_joint': parent link 'r_upper_arm' does not exist".
  static Status fromUrdfString(const std::string& xml, RobotModel* out);
  // Reads and parses a URDF file; the message names the file.
  static Status fromUrdfFile(const std::string& path, RobotModel* out);

  const std::string& name() const { return name_; }
  const std::string& rootLink() const { return root_link_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  // nullptr when absent.
  const Link* findLink(std::string_view name) const;
  const Joint* findJoint(std::string_view name) const;

  // The motion of a joint at position q (mimic not applied): T_joint_child.
  static Pose jointMotion(const Joint& joint, double q);

 private:
  std::string name_;
  std::string root_link_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
};

// A serial chain from `base` to `tip` (any two links where base is an ancestor of tip),
// reduced to its movable joints: fixed joints are folded into the constant transforms.
class ChainModel {
 public:
  // One movable joint: T_prev_joint (from the previous movable joint's child frame, or the
  // chain base, to this joint's frame), then the motion about/along `axis`.
  struct Segment {
    std::string joint_name;
    JointType type = JointType::kRevolute;
    Pose fixed = Pose::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  };
  // A collision shape that moves with the chain: attached to the child frame of movable
  // joint `frame` (or to the chain base when frame == -1).
  struct AttachedShape {
    std::string link;
    int frame = -1;
    Pose offset = Pose::Identity();  // T_frame_shape
    CollisionShape shape;
  };

  // Which position limits the chain's joints get: the hard <limit>s, or where a joint has a
  // <safety_controller>, its soft limits intersected with them (what TRAC-IK and MoveIt use).
  enum class Limits { kHard, kSoft };

  // Errors name the missing link, or say why the two links do not form a chain (tip not a
  // descendant of base, a mimic joint inside the chain).
  static Status extract(const RobotModel& robot, const std::string& base_link, const std::string& tip_link,
                        ChainModel* out, Limits limits = Limits::kHard);

  const std::string& baseLink() const { return base_link_; }
  const std::string& tipLink() const { return tip_link_; }
  int numJoints() const { return static_cast<int>(segments_.size()); }
  const std::vector<Segment>& segments() const { return segments_; }
  // T_lastjoint_tip (identity offset chain when the chain has no movable joint: T_base_tip).
  const Pose& tipOffset() const { return tip_offset_; }
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  // The links of the chain after each movable joint (the joint's child link).
  const std::vector<std::string>& segmentLinks() const { return segment_links_; }
  const Eigen::VectorXd& lowerLimits() const { return lower_; }
  const Eigen::VectorXd& upperLimits() const { return upper_; }
  const Eigen::VectorXd& velocityLimits() const { return velocity_; }
  bool isContinuous(int i) const { return segments_[static_cast<std::size_t>(i)].type == JointType::kContinuous; }
  // Every collision shape of the chain's links and of the links rigidly (or through
  // joints that are not part of the chain, e.g. fingers, held at their position nearest
  // 0 within limits) attached to them, beyond the base.
  const std::vector<AttachedShape>& attachedShapes() const { return attached_; }

  // True when q has numJoints() entries, all finite and within limits (+- tolerance).
  bool withinLimits(const Eigen::Ref<const Eigen::VectorXd>& q, double tolerance = 1e-9) const;

 private:
  std::string base_link_;
  std::string tip_link_;
  std::vector<Segment> segments_;
  Pose tip_offset_ = Pose::Identity();
  std::vector<std::string> joint_names_;
  std::vector<std::string> segment_links_;
  Eigen::VectorXd lower_, upper_, velocity_;
  std::vector<AttachedShape> attached_;
};

}  // namespace pbd::planning
