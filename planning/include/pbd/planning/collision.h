// pbd/planning/collision.h -- the collision world and collision-aware IK (FCL + OctoMap).
//
// The world, in the robot's root frame (base_footprint for the PR2): the scene cloud as an
// OctoMap (occupied voxels only) wrapped as an FCL octree, known objects (the table,
// recognized objects) as primitives, and the robot's own links placed by its joint state.
// An ArmCollisionChecker checks one arm chain's moving links against all of that (the
// other arm and the body included) with a clearance margin, and is also the IkConstraint
// "signed distance >= margin" that collision-aware IK keeps inside the optimization.
// FCL and OctoMap types stay in collision.cpp.
#pragma once

#include "pbd/planning/config.h"

#if !PBD_WITH_COLLISION
#error "pbd was configured with PBD_WITH_COLLISION=OFF: the collision world is not built"
#endif

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/planning/ik.h"
#include "pbd/planning/robot_model.h"

namespace pbd::planning {

struct CollisionOptions {
  // Edge of an OctoMap voxel (m). 1.5 cm: small enough for tabletop objects, large enough
  // to build one 640x480 cloud well within 50 ms.
  double octomap_resolution = 0.015;
  // Required clearance (m) between the arm and everything else.
  double margin = 0.01;
  // Clearance (m) between the two arms, at most `margin`. Default 0.005: the margin covers
  // the error of the objects' boxes as the Kinect sees them (several mm) and the path
  // check's sampling; the two arms are placed by the same joint encoders and kinematic
  // model, with no perception between them, so between the arms only the sampling is
  // left, and path_check.h samples the arms' own pair at half the step, which moves a
  // point of one arm relative to the other by at most 2 x 5 mm between samples: 5 mm
  // keeps the fitted link primitives of pr2.urdf from intersecting between samples.
  double arm_margin = 0.005;
  // Shapes farther than margin + activation_distance from everything make inactive
  // constraints (their exact distance is not computed: it would not change the step).
  double activation_distance = 0.05;
  // Inside the optimization the constraint asks for margin + push. The acceptance test
  // grows each arm primitive by the margin (exact for spheres and capsules; a grown box
  // exceeds the rounded one by up to 0.73 margin at its corners), so an optimizer that
  // stopped exactly at the margin would often be refused: the push keeps its iterates
  // clear of that band.
  double push = 0.01;

  bool IsValid(std::string* error = nullptr) const;
};

class CollisionWorld {
 public:
  // Precondition: options.IsValid(). The robot must outlive the world.
  explicit CollisionWorld(const RobotModel& robot, CollisionOptions options = {});
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  const RobotModel& robot() const { return robot_; }
  const CollisionOptions& options() const { return options_; }

  // Robot joint positions by name (mimic joints follow their driver); joints not named
  // keep their value (initially 0, clamped into limits). Unknown names are an error.
  Status setJointPositions(const std::map<std::string, double>& positions);
  double jointPosition(const std::string& joint) const;
  // T_root_link for the current joint positions; identity for an unknown link.
  Pose linkPose(const std::string& link) const;

  // Known objects, in the root frame. Names are unique (an existing name is replaced).
  Status addBox(const std::string& name, const Pose& pose, const Eigen::Vector3d& size);
  Status addCylinder(const std::string& name, const Pose& pose, double radius, double length);
  bool removeObject(const std::string& name);
  void clearObjects();
  std::vector<std::string> objectNames() const;

  // The scene cloud (root frame) becomes the OctoMap: every point marks its voxel occupied
  // (no free-space ray casting: one snapshot, only obstacles matter). Points inside a known
  // object (grown by one voxel) are dropped: the primitive stands for them, and the
  // object being grasped can then be ignored as a whole. Non-finite points are skipped.
  // Returns the number of occupied voxels. Known objects must be added first.
  int setPointCloud(const std::vector<Eigen::Vector3f>& points);
  void clearPointCloud();
  int occupiedVoxels() const;

  // Changes whenever the world changes (checkers rebuild their view lazily).
  unsigned long version() const { return version_; }

 private:
  friend class ArmCollisionChecker;
  struct Impl;
  // The common end of addBox/addCylinder (shape already checked).
  Status addObject(const std::string& name, const CollisionShape& shape);
  const RobotModel& robot_;
  CollisionOptions options_;
  unsigned long version_ = 1;
  std::unique_ptr<Impl> impl_;
};

// What an arm touches: the arm's link and the other thing (an object's name, "octomap"
// for the voxels of the cloud, or a robot link).
struct CollisionPair {
  std::string arm_link;
  std::string other;
  // "r_forearm_link and obstacle table".
  std::string text() const { return arm_link + " and " + other; }
};

// A pair already within the margin where a move starts (the arm's link and what it is
// near: an object, "octomap", a body link, or a link of the other arm), with its signed
// distance there (m; negative: penetration depth). The start is where the robot is: a
// move may keep such a contact while it does not go deeper (setStartContacts).
struct StartContact {
  std::string arm_link;
  std::string other;
  bool other_arm = false;  // `other` is a link of the other arm (armsTouch), not the world
  double distance = 0.0;
};

// One arm chain of the world's robot against the world.
class ArmCollisionChecker : public IkConstraint {
 public:
  // The chain must be extracted from world.robot(); both must outlive the checker. The
  // arm's links (those moving with the chain) are checked against the world's objects,
  // its cloud and the robot's other links, except that the two links next to the chain
  // base (shoulder pan and lift on the PR2) are not checked against the body they are
  // mounted on.
  ArmCollisionChecker(const CollisionWorld& world, const ChainModel& chain);
  ~ArmCollisionChecker() override;

  // The object being grasped or held: ignored (a step closing on it may touch it).
  // Empty: none.
  void setIgnoredObject(const std::string& name);
  // Several objects ignored at once (a step that may touch an object and the table).
  void setIgnoredObjects(const std::vector<std::string>& names);
  // Objects only the hand may touch: the shapes after the chain's last joint (on the PR2
  // the wrist roll link, the palm and the fingers) ignore them, every other link keeps the
  // margin from them (a grasp low on an object standing on the table may bring the
  // fingertips to the table top, never the forearm). Empty: none.
  void setHandOnlyObjects(const std::vector<std::string>& names);
  // Links of the other arm, where the world places it: kept arm_margin clear of, not the
  // margin (CollisionOptions::arm_margin). Empty: every body link keeps the margin.
  void setOtherArmLinks(const std::vector<std::string>& links);
  // Robot links left out of the body this arm is checked against: the other arm's links
  // when a caller places that arm itself (armsTouch, path_check.h). Empty: none.
  void setExcludedLinks(const std::vector<std::string>& links);

  // IkConstraint: one value per arm shape, margin - signed distance (<= 0 is clear).
  int size() const override;
  void evaluate(const ChainModel& chain, const ChainData& data, const Eigen::VectorXd& q, double* values,
                double* gradient) override;
  bool feasible(const ChainModel& chain, const ChainData& data, const Eigen::VectorXd& q) override;

  // True when the arm at q is closer than the margin to something (with_margin) or
  // actually intersects something (!with_margin). `what` (optional) names the pair.
  bool inCollision(const Eigen::VectorXd& q, bool with_margin, std::string* what = nullptr);
  // The same, naming the pair as link and obstacle.
  bool inCollision(const Eigen::VectorXd& q, bool with_margin, CollisionPair* pair);
  // Whether this arm at q touches `other`'s arm at q_other (their real shapes; with_margin:
  // closer than CollisionOptions::arm_margin). Both checkers must be of the same world.
  bool armsTouch(const Eigen::VectorXd& q, ArmCollisionChecker& other, const Eigen::VectorXd& q_other, bool with_margin,
                 CollisionPair* pair);
  // Every pair of this arm at q within the margin of the world (the arm's shape grown by
  // the margin touching it), each with its signed distance; with `other` (placed at
  // q_other) also the pairs within the margin of the other arm.
  std::vector<StartContact> marginContacts(const Eigen::VectorXd& q, ArmCollisionChecker* other = nullptr,
                                           const Eigen::VectorXd* q_other = nullptr);
  // Contacts tolerated by inCollision and armsTouch with the margin: a listed pair within
  // the margin is not a hit while its signed distance stays at least its listed distance
  // less depth_tolerance (it does not go deeper). A listed pair found beyond the margin by
  // a call of inCollision (world pairs) or armsTouch (arm pairs) that found no hit has
  // left the contact and is dropped: coming back is a new contact. Each distance rises to
  // the largest seen, so a move that backs off may not come back in. Empty: none.
  void setStartContacts(std::vector<StartContact> contacts, double depth_tolerance = 1e-3);
  const std::vector<StartContact>& startContacts() const;
  // Pairs within the margin where the robot stands before an action: for the whole action
  // (every keyframe, in collision-aware IK too, and every move) each such pair needs only
  // its listed distance less depth_tolerance, not the margin. Never dropped. Empty: none.
  void setKeptContacts(std::vector<StartContact> contacts, double depth_tolerance = 1e-3);
  // Smallest signed distance (m; negative: penetration depth) of the arm at q to the world.
  double minimumDistance(const Eigen::VectorXd& q, std::string* what = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Collision-aware IK: first the plain solve (cheap); if its answer is not clear by the
// margin, the solve again with the clearance constraint inside the optimization, within
// what is left of the budget. A result's success means within tolerance and clear.
IkResult solveCollisionFree(IkSolver& solver, ArmCollisionChecker& checker, const Pose& target,
                            const Eigen::VectorXd& seed);

}  // namespace pbd::planning
