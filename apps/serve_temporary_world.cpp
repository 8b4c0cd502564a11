// TEMPORARY world for `pbd serve` (see serve_temporary_world.h).
#include "serve_temporary_world.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "serve_json.h"

namespace pbd::serve {

TemporaryTabletopWorld::TemporaryTabletopWorld()
    : table_top_(makePose(0.75, 0.0, 0.72)), table_size_(0.7, 1.2, 0.72) {
  const double top = table_top_.translation().z();
  boxes_.push_back({"box 1", makePose(0.62, -0.22, top + 0.06, 0, 0, 0.3), Eigen::Vector3d(0.06, 0.06, 0.12)});
  boxes_.push_back({"box 2", makePose(0.66, 0.18, top + 0.025, 0, 0, -0.2), Eigen::Vector3d(0.10, 0.15, 0.05)});
}

std::string TemporaryTabletopWorld::snapshotJson() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json doc;
  doc["frame"] = "base_link";
  doc["table"] = {{"pose", poseToJson(table_top_)}, {"size", vectorToJson(table_size_)}};
  doc["objects"] = nlohmann::json::array();
  for (const Box& b : boxes_)
    doc["objects"].push_back({{"name", b.name}, {"pose", poseToJson(b.pose)}, {"size", vectorToJson(b.size)}});
  return doc.dump();
}

Status TemporaryTabletopWorld::moveObject(const std::string& name, const Pose& pose) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (Box& b : boxes_) {
    if (b.name != name) continue;
    std::string why;
    if (!isRigidTransform(pose, 1e-6, &why)) return Status::Error("object '" + name + "': pose is not rigid: " + why);
    const Eigen::Vector3d p = table_top_.inverse() * pose.translation();
    if (std::abs(p.x()) > table_size_.x() / 2 || std::abs(p.y()) > table_size_.y() / 2)
      return Status::Error("object '" + name + "': position " + formatPose(pose) + " is not above the table");
    if (p.z() < -1e-6) return Status::Error("object '" + name + "': position is below the table top");
    b.pose = pose;
    return Status::Ok();
  }
  std::string names;
  for (const Box& b : boxes_) names += (names.empty() ? "'" : ", '") + b.name + "'";
  return Status::Error("no object called '" + name + "' (objects: " + names + ")");
}

std::vector<TemporaryTabletopWorld::Box> TemporaryTabletopWorld::boxes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return boxes_;
}

Status TemporaryTabletopWorld::perceive(std::vector<Landmark>* landmarks) {
  std::lock_guard<std::mutex> lock(mutex_);
  landmarks->clear();
  for (const Box& b : boxes_) landmarks->push_back(makeObjectLandmark(b.name, b.pose, b.size));
  return Status::Ok();
}

}  // namespace pbd::serve
