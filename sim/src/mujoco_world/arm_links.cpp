#include "mujoco_world/arm_links.h"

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

}  // namespace pbd::sim::mujoco
