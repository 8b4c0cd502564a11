#include "serve_json.h"

#include <cmath>

namespace pbd::serve {

nlohmann::json poseToJson(const Pose& pose) {
  const PositionQuaternion pq = toPositionQuaternion(pose);
  return {{"position", {pq.position.x(), pq.position.y(), pq.position.z()}},
          {"orientation",
           {{"x", pq.orientation.x()}, {"y", pq.orientation.y()}, {"z", pq.orientation.z()}, {"w", pq.orientation.w()}}}};
}

nlohmann::json vectorToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json landmarkToJson(const Landmark& l) {
  nlohmann::json j = {{"name", l.name}, {"type", toString(l.type)}, {"pose", poseToJson(l.pose)}};
  j["dimensions"] = vectorToJson(l.dimensions);
  j["marker_id"] = l.marker_id;
  j["num_points"] = l.points.size();
  return j;
}

namespace {
bool finiteNumber(const nlohmann::json& j, double* out) {
  if (!j.is_number()) return false;
  *out = j.get<double>();
  return std::isfinite(*out);
}
}  // namespace

bool poseFromJson(const nlohmann::json& j, const std::string& what, Pose* pose, std::string* why) {
  if (!j.is_object() || !j.contains("position") || !j.contains("orientation")) {
    *why = what + ": expected {\"position\": [x, y, z], \"orientation\": {\"x\", \"y\", \"z\", \"w\"}}";
    return false;
  }
  for (const auto& item : j.items()) {
    if (item.key() != "position" && item.key() != "orientation") {
      *why = what + ": unknown field '" + item.key() + "'";
      return false;
    }
  }
  const auto& p = j["position"];
  Eigen::Vector3d t;
  if (!p.is_array() || p.size() != 3) {
    *why = what + ".position: expected an array of 3 numbers";
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    if (!finiteNumber(p[static_cast<std::size_t>(i)], &t[i])) {
      *why = what + ".position[" + std::to_string(i) + "]: not a finite number";
      return false;
    }
  }
  const auto& o = j["orientation"];
  double q[4];
  const char* keys[4] = {"x", "y", "z", "w"};
  if (!o.is_object() || o.size() != 4) {
    *why = what + ".orientation: expected {\"x\", \"y\", \"z\", \"w\"}";
    return false;
  }
  for (int i = 0; i < 4; ++i) {
    if (!o.contains(keys[i]) || !finiteNumber(o[keys[i]], &q[i])) {
      *why = what + ".orientation." + keys[i] + ": missing or not a finite number";
      return false;
    }
  }
  Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  if (!isValidQuaternion(quat)) {
    *why = what + ".orientation: not a unit quaternion (norm " + std::to_string(quat.norm()) + ")";
    return false;
  }
  *pose = poseFromPositionQuaternion(t, quat.normalized());
  return true;
}

}  // namespace pbd::serve
