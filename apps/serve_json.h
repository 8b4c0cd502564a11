// apps/serve_json.h -- JSON helpers private to the `pbd serve` sources (.cpp only).
// Poses use the document format of docs/json-format.md.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "pbd/core/landmark.h"
#include "pbd/core/se3.h"

namespace pbd::serve {

nlohmann::json poseToJson(const Pose& pose);
nlohmann::json vectorToJson(const Eigen::Vector3d& v);
nlohmann::json landmarkToJson(const Landmark& landmark);
// Parses a pose; false with *why naming `what` and the problem (missing field, not a
// number, non-finite, quaternion not of unit length within 1e-3). The quaternion is
// normalized.
bool poseFromJson(const nlohmann::json& j, const std::string& what, Pose* pose, std::string* why);

}  // namespace pbd::serve
