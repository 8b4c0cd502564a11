// pbd/core/landmark.h -- landmarks, the reference frames an action's poses can be relative to.
//
// The paper (Alexandrova et al., RSS 2014, Sec. II-A) defines a landmark as
// (phi, type, descriptor): phi in SE(3) is its last recorded pose in the robot base
// frame; the descriptor depends on the type: a bounding box (width, length, height)
// for a tabletop object, an id for a fiducial marker. The robot base l0 is always
// present and can never be deleted; pbd names it "base" and never stores it in an
// action's landmark list: it is implied (see findLandmark in action.h).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/core/se3.h"

namespace pbd {

enum class LandmarkType { kBase, kObject, kMarker };

// "base", "object", "marker".
const char* toString(LandmarkType type);
std::optional<LandmarkType> landmarkTypeFromString(std::string_view text);

// The name (and frame name) of the robot base landmark l0.
inline constexpr std::string_view kBaseLandmarkName = "base";

struct Landmark {
  // Unique within an action; also the reference frame name steps use.
  std::string name;
  LandmarkType type = LandmarkType::kObject;
  // phi: the landmark's last recorded pose in the robot base frame (base_link).
  Pose pose = Pose::Identity();
  // kObject: box extent along the landmark's own x (width), y (length), z (height), metres.
  // Zero for other types.
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  // kMarker: the fiducial id. -1 for other types.
  int marker_id = -1;
  // kObject: the segmented points of the object, in the landmark's own frame, kept as
  // its model for ICP refinement at execution (DESIGN.md, Execution step 3). May be empty.
  std::vector<Eigen::Vector3f> points;
};

// The robot base l0: type kBase, identity pose, name kBaseLandmarkName.
Landmark baseLandmark();
Landmark makeObjectLandmark(std::string name, const Pose& pose, const Eigen::Vector3d& dimensions,
                            std::vector<Eigen::Vector3f> points = {});
Landmark makeMarkerLandmark(std::string name, const Pose& pose, int marker_id);

// Checks one landmark on its own: non-empty name that is not "base" (unless type is
// kBase), rigid finite pose, positive finite dimensions for objects, id >= 0 for
// markers, finite points. The message names the landmark and the problem.
bool isValidLandmark(const Landmark& landmark, std::string* why);

}  // namespace pbd
