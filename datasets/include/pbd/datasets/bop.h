// pbd/datasets/bop.h -- recorded RGB-D views with ground-truth object poses in the BOP layout
// (the BOP 6D object pose benchmark, Hodan et al., ECCV 2018; its bop_toolkit's
// docs/bop_datasets_format.md defines the files).
//
// A dataset directory holds
//   camera.json            {"width", "height", "fx", "fy", "cx", "cy", "depth_scale"}
//   models/obj_NNNNNN.ply  the object models, in millimetres (a mesh, or vertices only)
//   <split>/<scene>/       one folder per scene (six digits), split "test" by default, with
//     scene_camera.json    per image id: "cam_K" (3x3 row-major), "depth_scale" (mm per
//                          depth unit), and where known "cam_R_w2c" (3x3 row-major) and
//                          "cam_t_w2c" (mm): the camera's pose in a world frame
//     scene_gt.json        per image id: a list of {"obj_id", "cam_R_m2c", "cam_t_m2c" (mm)}
//     depth/NNNNNN.png     16-bit depth, one image per id (rgb/ is not read)
// pbd converts to its units on reading: metres, poses as T_camera_model and T_camera_world.
// Every refusal names the file and the field (or the view and the instance).
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/camera.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/perception/cloud.h"

namespace pbd::datasets {

struct BopModel {
  int obj_id = 0;
  std::string path;
  std::vector<Eigen::Vector3d> vertices;    // metres, model frame
  std::vector<Eigen::Vector3i> triangles;   // empty for a model of points only
};

struct BopInstance {
  int obj_id = 0;
  // Index among the view's instances of the same obj_id, in scene_gt order: the same
  // physical object in every view of a scene (BOP lists a scene's instances in one order).
  int copy = 0;
  Pose T_camera_model = Pose::Identity();  // metres
};

struct BopView {
  int scene_id = 0, im_id = 0;
  std::string depth_path;  // BOP: the depth PNG; recorded views (recorded_views.h): the cloud
  CameraIntrinsics intrinsics;  // depth_scale in pbd's unit: depth units per metre
  std::optional<Pose> T_camera_world;
  std::vector<BopInstance> instances;
};

struct BopDataset {
  std::string root;
  std::map<int, BopModel> models;  // the models the views' instances name
  std::vector<BopView> views;      // by scene id, then image id
};

struct BopReadOptions {
  std::string split = "test";
  // Scene ids to read; empty: every scene folder of the split.
  std::vector<int> scenes;
  // Which image ids of each scene to read: every one, or only the even or the odd ones. A
  // split of one scene's views into two halves that interleave over the camera path, so
  // that parameters chosen on one half can be reported on the other (docs/localization-real.md).
  enum class Images { kAll, kEven, kOdd };
  Images images = Images::kAll;
  bool IsValid(std::string* error) const;
};

// "all", "even", "odd"; false for any other word.
bool parseImages(const std::string& word, BopReadOptions::Images* images);

Status readBopDataset(const std::string& dir, const BopReadOptions& options, BopDataset* dataset);

// The view's depth image as an organized cloud in the camera frame (metres); refuses an
// unreadable PNG, one that is not 16-bit, or one whose size is not camera.json's.
Status loadBopDepth(const BopView& view, perception::PointCloud* cloud);

// A model file (PLY: a mesh or vertices only) in metres; BOP models are in millimetres.
Status readBopModel(const std::string& path, int obj_id, BopModel* model, double metres_per_unit = 0.001);

}  // namespace pbd::datasets
