// The arm links in the MuJoCo model: every collision shape of an arm chain's links
// (robots/pr2/pr2.urdf, ChainModel::attachedShapes) other than the gripper's, each a
// kinematic (mocap) body that follows the arm's joints. The gripper's links are left out:
// the hand bodies (model.h) are the gripper. Internal to pbd::sim.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"
#include "pbd/sim/depth_camera.h"

namespace pbd::sim {
class SimRobot;
}

namespace pbd::sim::mujoco {

// One arm link shape: its arm (0 = right), the link it belongs to, the movable joint of
// the arm chain it rides on (ChainModel::AttachedShape::frame) and the shape frame there
// (the shape's URDF origin included).
struct ArmLinkShape {
  std::size_t arm = 0;
  std::string link;
  int frame = -1;
  Pose offset = Pose::Identity();
  planning::CollisionShape shape;
};

// The shapes of both arms of `robot`, the right arm's first, in each chain's order;
// every link whose name has "gripper" in it left out (the chain already leaves meshes
// out; pbd's PR2 has none).
std::vector<ArmLinkShape> armLinkShapes(const SimRobot& robot);

// Appends where each shape of arm `arm` is in base_link (its shape frame: a cylinder's or
// capsule's axis along z), in the order of `shapes`: `torso` is T_base_torso (the chain's
// base), `data` the arm chain's forward kinematics at its joints now.
void appendArmLinkPoses(const std::vector<ArmLinkShape>& shapes, std::size_t arm, const Pose& torso,
                        const planning::ChainData& data, std::vector<Pose>* out);

// The lowest point (in base_link) of `shape` with its shape frame at `pose` (a cylinder's
// or capsule's axis along the frame's z; a box's full extents about its centre). Meshes
// count as their frame's origin.
Eigen::Vector3d lowestPoint(const planning::CollisionShape& shape, const Pose& pose);

// The indices into `shapes` of the shapes (at `poses`, in that order) whose lowest point
// lies over the table top and more than `depth` m below it.
std::vector<std::size_t> shapesIntoTable(const std::vector<ArmLinkShape>& shapes, const std::vector<Pose>& poses,
                                         const Table& table, double depth);

}  // namespace pbd::sim::mujoco
