// pbd/datasets/object_views.h -- generated sets of object views with ground truth.
//
// A set directory holds, per view, `<name>.pcd` (the simulated Kinect's organized cloud,
// 640x480, camera optical frame, binary_compressed) and `<name>.json` (ground truth):
//   { "format": "pbd-object-view", "version": 1, "cloud": "<name>.pcd",
//     "group", "arrangement", "viewpoint", "demonstration_view": "<name of the group's view 0>",
//     "frame": "head_mount_kinect_rgb_optical_frame", "T_base_camera": <pose>,
//     "head": {"torso_lift", "pan", "tilt"}, "T_world_base": <pose>,
//     "intrinsics": {"width","height","fx","fy","cx","cy"}, "noise": "...",
//     "table": {"pose": <pose>, "size": [x, y], "thickness"},
//     "objects": [ {"id", "kind", "shape", "size": [x,y,z], "wall", "pose": <pose>,
//                   "yaw_symmetry", "visible_pixels"} ] }
// Poses are {"position": [x,y,z], "orientation": {"x","y","z","w"}} in base_link;
// an object's pose is the centre of its bounding box, z up.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd::datasets {

struct GtObject {
  std::string id, kind, shape;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Pose pose = Pose::Identity();
  int yaw_symmetry = 0;  // 0 continuous, 2 rectangle, 4 square
  int visible_pixels = 0;
};

struct GtView {
  std::string name, cloud_path, json_path, demonstration_view;
  int group = 0, arrangement = 0, viewpoint = 0;
  Pose T_base_camera = Pose::Identity();
  Pose table_pose = Pose::Identity();
  Eigen::Vector2d table_size = Eigen::Vector2d::Zero();
  std::vector<GtObject> objects;
};

using Progress = std::function<void(int done, int total, const std::string& what)>;

// Renders and writes `views` views (planObjectViews(seed, views)) into `dir` (created).
Status writeObjectViews(std::uint64_t seed, int views, const std::string& dir, const Progress& progress = {});

Status readGtView(const std::string& json_path, GtView* view);
// Every <name>.json in `dir` with format pbd-object-view, sorted by name.
Status readGtViews(const std::string& dir, std::vector<GtView>* views);

}  // namespace pbd::datasets
