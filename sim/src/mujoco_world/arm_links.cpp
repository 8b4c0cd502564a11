#include "mujoco_world/arm_links.h"

#include <cmath>

#include "pbd/sim/sim_robot.h"

namespace pbd::sim::mujoco {

std::vector<ArmLinkShape> armLinkShapes(const SimRobot& robot) {
  std::vector<ArmLinkShape> out;
  for (Arm arm : kArms) {
    for (const planning::ChainModel::AttachedShape& s : robot.armChain(arm).attachedShapes()) {
      if (s.link.find("gripper") != std::string::npos) continue;
      out.push_back({static_cast<std::size_t>(arm), s.link, s.frame, s.offset, s.shape});
    }
  }
  return out;
}

void appendArmLinkPoses(const std::vector<ArmLinkShape>& shapes, std::size_t arm, const Pose& torso,
                        const planning::ChainData& data, std::vector<Pose>* out) {
  for (const ArmLinkShape& s : shapes) {
    if (s.arm != arm) continue;
    const Pose frame = s.frame < 0 ? Pose::Identity() : data.frames[static_cast<std::size_t>(s.frame)];
    out->push_back(torso * frame * s.offset);
  }
}

Eigen::Vector3d lowestPoint(const planning::CollisionShape& shape, const Pose& pose) {
  const Eigen::Vector3d c = pose.translation();
  const Eigen::Matrix3d& r = pose.linear();
  const Eigen::Vector3d down(0, 0, -1);
  switch (shape.type) {
    case planning::ShapeType::kBox: {
      // The corner on the down side of each face pair.
      Eigen::Vector3d p = c;
      for (int k = 0; k < 3; ++k) p -= std::copysign(0.5 * shape.box_size[k], r(2, k)) * r.col(k);
      return p;
    }
    case planning::ShapeType::kSphere: return c + shape.radius * down;
    case planning::ShapeType::kCylinder:
    case planning::ShapeType::kCapsule: {
      const Eigen::Vector3d axis = r.col(2);
      // The lower end of the axis.
      const Eigen::Vector3d end = c - std::copysign(0.5 * shape.length, axis.z()) * axis;
      if (shape.type == planning::ShapeType::kCapsule) return end + shape.radius * down;
      // A cylinder's rim: the downward direction within the end disk's plane.
      const Eigen::Vector3d in_disk = down - down.dot(axis) * axis;
      const double n = in_disk.norm();
      return n < 1e-9 ? end : Eigen::Vector3d(end + shape.radius * in_disk / n);
    }
    case planning::ShapeType::kMesh: break;
  }
  return c;
}

std::vector<std::size_t> shapesIntoTable(const std::vector<ArmLinkShape>& shapes, const std::vector<Pose>& poses,
                                         const Table& table, double depth) {
  std::vector<std::size_t> out;
  const Pose to_table = table.pose.inverse();
  for (std::size_t k = 0; k < shapes.size() && k < poses.size(); ++k) {
    const Eigen::Vector3d p = to_table * lowestPoint(shapes[k].shape, poses[k]);
    const bool over = std::abs(p.x()) <= 0.5 * table.size.x() && std::abs(p.y()) <= 0.5 * table.size.y();
    if (over && p.z() < -depth) out.push_back(k);
  }
  return out;
}

}  // namespace pbd::sim::mujoco
