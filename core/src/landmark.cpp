#include "pbd/core/landmark.h"

#include "pbd/core/landmark_extent.h"

#include <cmath>
#include <utility>

namespace pbd {

const char* toString(LandmarkType type) {
  switch (type) {
    case LandmarkType::kBase: return "base";
    case LandmarkType::kObject: return "object";
    case LandmarkType::kMarker: return "marker";
  }
  return "unknown";
}

std::optional<LandmarkType> landmarkTypeFromString(std::string_view text) {
  if (text == "base") return LandmarkType::kBase;
  if (text == "object") return LandmarkType::kObject;
  if (text == "marker") return LandmarkType::kMarker;
  return std::nullopt;
}

VerticalExtent verticalExtent(const Landmark& l) {
  const double half = 0.5 * l.pose.linear().row(2).cwiseAbs().dot(l.dimensions);
  const double z = l.pose.translation().z();
  return {z - half, z + half};
}

Landmark baseLandmark() {
  Landmark l;
  l.name = std::string(kBaseLandmarkName);
  l.type = LandmarkType::kBase;
  return l;
}

Landmark makeObjectLandmark(std::string name, const Pose& pose, const Eigen::Vector3d& dimensions,
                            std::vector<Eigen::Vector3f> points) {
  Landmark l;
  l.name = std::move(name);
  l.type = LandmarkType::kObject;
  l.pose = pose;
  l.dimensions = dimensions;
  l.points = std::move(points);
  return l;
}

Landmark makeMarkerLandmark(std::string name, const Pose& pose, int marker_id) {
  Landmark l;
  l.name = std::move(name);
  l.type = LandmarkType::kMarker;
  l.pose = pose;
  l.marker_id = marker_id;
  return l;
}

bool isValidLandmark(const Landmark& landmark, std::string* why) {
  auto fail = [&](const std::string& reason) {
    if (why) *why = "landmark '" + landmark.name + "': " + reason;
    return false;
  };
  if (landmark.name.empty()) {
    if (why) *why = "a landmark has an empty name";
    return false;
  }
  const bool is_base_name = landmark.name == kBaseLandmarkName;
  if (landmark.type == LandmarkType::kBase) {
    if (!is_base_name) return fail("only the robot base may have type 'base'");
    if (!landmark.pose.isApprox(Pose::Identity())) return fail("the robot base pose must be the identity");
    return true;
  }
  if (is_base_name) return fail("the name 'base' is reserved for the robot base");
  std::string reason;
  if (!isRigidTransform(landmark.pose, 1e-6, &reason)) return fail(reason);
  if (landmark.type == LandmarkType::kObject) {
    if (!landmark.dimensions.allFinite() || (landmark.dimensions.array() <= 0.0).any())
      return fail("object dimensions must be positive and finite");
  } else if (landmark.type == LandmarkType::kMarker) {
    if (landmark.marker_id < 0) return fail("marker id must be >= 0");
  }
  for (const auto& p : landmark.points)
    if (!p.allFinite()) return fail("model point with a NaN or infinite coordinate");
  return true;
}

}  // namespace pbd
