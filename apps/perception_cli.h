// Shared helpers of the perception subcommands (perceive, eval-*, dataset objects):
// flags for extrinsics / intrinsics / segmentation options, JSON of poses.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "pbd/core/se3.h"
#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"

namespace pbd::cli {

struct CloudFrameFlags {
  std::string frame = "camera";  // camera | base
  std::string camera_pose;       // "x y z roll pitch yaw"
  std::string pr2_head;          // "torso,pan,tilt"
  std::string intrinsics;        // "fx,fy,cx,cy[,depth_scale]"
  double voxel = -1, tolerance = -1, plane_distance = -1, min_height = -1, concave_angle = -1, color_threshold = -1;
  bool no_concave_split = false;
};
void addCloudFrameFlags(CLI::App* cmd, CloudFrameFlags* flags);
// Resolves the flags: T_base_cloud (nullopt: camera frame, no robot), intrinsics.
// Throws std::invalid_argument with a message on a malformed flag.
std::optional<Pose> extrinsicsFromFlags(const CloudFrameFlags& flags);
std::optional<perception::CameraIntrinsics> intrinsicsFromFlags(const CloudFrameFlags& flags);
perception::SegmentationOptions segmentationOptionsFromFlags(const CloudFrameFlags& flags);

nlohmann::json poseJson(const Pose& pose);
nlohmann::json vecJson(const Eigen::Vector3d& v);

}  // namespace pbd::cli

namespace pbd::cli {
// Progress on stderr for long runs: "\r[k/N] what" on a terminal, one line every ~5% otherwise.
void printProgress(const char* command, int done, int total, const std::string& what);
}  // namespace pbd::cli
