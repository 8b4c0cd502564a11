#include "serve_sim_world.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "pbd/core/format.h"
#include "serve_json.h"
#include "sim_pipeline.h"

namespace pbd::serve {

SimServeWorld::SimServeWorld(apps::SimRig& rig) : rig_(rig), nominal_(rig.world().world()) {}

std::string SimServeWorld::snapshotJson() const {
  sim::WorldSimulation& sim_world = rig_.world();
  const sim::World w = sim_world.world();
  nlohmann::json doc;
  doc["frame"] = "base_link";
  // The GUI draws legs down to the floor (z = 0 in base_link, the PR2's base
  // frame is on it).
  const Eigen::Vector3d size(w.table.size.x(), w.table.size.y(), w.table.pose.translation().z());
  doc["table"] = {{"pose", poseToJson(w.table.pose)}, {"size", vectorToJson(size)}};
  doc["objects"] = nlohmann::json::array();
  for (const sim::WorldObject& o : w.objects) {
    nlohmann::json held_by = nullptr;
    for (Arm arm : kArms)
      if (sim_world.held(arm) == o.name()) held_by = toString(arm);
    doc["objects"].push_back({{"name", o.name()},
                              {"pose", poseToJson(o.body.pose)},
                              {"size", vectorToJson(o.body.size)},
                              {"shape", o.body.kind},
                              {"held_by", held_by}});
  }
  return doc.dump();
}

Status SimServeWorld::moveObject(const std::string& name, const Pose& pose) {
  const sim::World w = rig_.world().world();
  if (!w.find(name)) {
    std::string names;
    for (const sim::WorldObject& o : w.objects) names += (names.empty() ? "'" : ", '") + o.name() + "'";
    return Status::Error("no object called '" + name + "' (objects: " + names + ")");
  }
  std::string why;
  if (!isRigidTransform(pose, 1e-6, &why)) return Status::Error("object '" + name + "': pose is not rigid: " + why);
  const Eigen::Vector3d p = w.table.pose.inverse() * pose.translation();
  if (std::abs(p.x()) > w.table.size.x() / 2 || std::abs(p.y()) > w.table.size.y() / 2)
    return Status::Error("object '" + name + "': position " + formatPose(pose) + " is not above the table");
  if (p.z() < -1e-6) return Status::Error("object '" + name + "': position is below the table top");
  return rig_.world().moveObject(name, pose);
}

LandmarkSource& SimServeWorld::landmarkSource() { return rig_.landmarks(); }

Status SimServeWorld::drawSituation(std::uint64_t seed, std::vector<std::pair<std::string, Pose>>* poses,
                                    std::string* sentence) const {
  bool any_range = false;
  for (const sim::WorldObject& o : nominal_.objects) any_range = any_range || !o.vary.none();
  if (!any_range)
    return Status::Error("scene '" + nominal_.name + "' gives no object a variation range (\"vary\" in the scene file)");
  for (Arm arm : kArms)
    if (const auto held = rig_.world().held(arm))
      return Status::Error("'" + *held + "' is in the " + toString(arm) + " hand; open it first");
  sim::World varied;
  if (Status s = sim::varyWorld(nominal_, seed, &varied); !s) return s;
  const sim::World now = rig_.world().world();
  poses->clear();
  std::string moved, kept;
  for (const sim::WorldObject& o : varied.objects) {
    const sim::WorldObject* before = now.find(o.name());
    const sim::WorldObject* nominal = nominal_.find(o.name());
    const bool varies = nominal && (!nominal->vary.none() || !nominal->vary_with.empty());
    if (!before || !varies) {
      kept += (kept.empty() ? "" : ", ") + o.name();
      continue;
    }
    poses->push_back({o.name(), o.body.pose});
    // What the sentence reports: where it is now against the scene file's pose.
    const Eigen::Vector3d d = o.body.pose.translation() - nominal->body.pose.translation();
    const double yaw = std::atan2(o.body.pose(1, 0), o.body.pose(0, 0)) -
                       std::atan2(nominal->body.pose(1, 0), nominal->body.pose(0, 0));
    const double yaw_deg = std::remainder(yaw, 2 * M_PI) * 180 / M_PI;
    const auto signedFixed = [](double v) { return (v >= 0 ? "+" : "") + fixed(v, 0); };
    moved += (moved.empty() ? "" : "; ") + o.name() + " " + signedFixed(100 * d.x()) + " cm, " +
             signedFixed(100 * d.y()) + " cm, " + signedFixed(yaw_deg) + " deg";
  }
  *sentence = "Situation " + std::to_string(seed) + " from the scene's ranges: " + moved +
              " (x, y, yaw from the scene file)." + (kept.empty() ? "" : " Not varied: " + kept + ".");
  return Status::Ok();
}

std::optional<Status> SimServeWorld::judgeSuccessNow() const {
  if (!nominal_.success) return std::nullopt;
  return sim::judgeSuccess(rig_.world().world(), *nominal_.success);
}

}  // namespace pbd::serve
