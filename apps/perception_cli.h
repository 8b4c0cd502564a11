// Shared helpers of the perception subcommands (perceive, eval-*, dataset objects):
// flags for extrinsics / intrinsics / segmentation options, JSON of poses.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/datasets/localization_eval.h"
#include "pbd/perception/cloud.h"
#include "pbd/perception/markers.h"
#include "pbd/perception/segmentation.h"
#include "pbd/perception/segmentation_eval.h"

namespace pbd::cli {

struct CloudFrameFlags {
  std::string frame = "camera";  // camera | base
  std::string camera_pose;       // "x y z roll pitch yaw"
  std::string pr2_head;          // "torso,pan,tilt"
  std::string intrinsics;        // a .json / .yaml file (camera_model.h) or "fx,fy,cx,cy[,depth_scale]"
  double voxel = -1, tolerance = -1, plane_distance = -1, min_height = -1, concave_angle = -1, color_threshold = -1;
  bool no_concave_split = false;
  std::string split_method;  // "" (default) | faces | voxels
  double fine_model_grid = -1;  // < 0: the default
};
void addCloudFrameFlags(CLI::App* cmd, CloudFrameFlags* flags);
// Resolves the flags: T_base_cloud (nullopt: camera frame, no robot), intrinsics.
// Throws std::invalid_argument with a message on a malformed flag.
std::optional<Pose> extrinsicsFromFlags(const CloudFrameFlags& flags);
// --intrinsics naming a file (ending .json, .yaml or .yml, or an existing file) is
// loaded with perception::loadIntrinsics; otherwise it is a list of numbers.
std::optional<perception::CameraIntrinsics> intrinsicsFromFlags(const CloudFrameFlags& flags);
perception::SegmentationOptions segmentationOptionsFromFlags(const CloudFrameFlags& flags);
// --split-method: adds the flag to `cmd` and maps its value ("faces" | "voxels").
void addSplitMethodFlag(CLI::App* cmd, std::string* method);
void applySplitMethod(const std::string& method, perception::SegmentationOptions* options);
// --fine-model-grid: adds the flag to `cmd` (a negative value is a usage error); `grid` left
// at a value < 0 (the flag not given) keeps the default.
void addFineModelFlag(CLI::App* cmd, double* grid);
void applyFineModel(double grid, perception::SegmentationOptions* options);

// AprilTag detector settings of the marker commands (perceive --image, eval-markers).
struct MarkerFlags {
  std::vector<std::string> families;
  double tag_size = perception::MarkerDetectorOptions{}.default_tag_size_m;
  std::string tag_sizes;  // "ID=METRES,ID=METRES"
  double decimate = perception::MarkerDetectorOptions{}.quad_decimate;
  double min_margin = perception::MarkerDetectorOptions{}.min_decision_margin;
  double max_reprojection = perception::MarkerDetectorOptions{}.max_reprojection_error_px;
  bool no_depth_refinement = false;
  bool rotation_from_depth = false;
};
void addMarkerFlags(CLI::App* cmd, MarkerFlags* flags);
// Fills the detector options from the flags; errors name the flag.
Status markerOptionsFromFlags(const MarkerFlags& flags, perception::MarkerDetectorOptions* options);

nlohmann::json poseJson(const Pose& pose);
// A box-centre or ICP statistics block of `pbd eval-localization --json` (and of its merged
// shards, cmd_merge_results.cpp).
nlohmann::json errorStatsJson(const datasets::ErrorStats& stats, double detection_rate);
nlohmann::json vecJson(const Eigen::Vector3d& v);

// `pbd eval-segmentation --json` (cmd_eval_segmentation.cpp), shared with the merge of its
// shards (cmd_merge_results.cpp) so that a merged report is computed as one run's.
// addSegmentationCounts adds a scene's counts to a total. segmentationReportJson is the
// report: the totals at both ground-truth levels (their point precision and recall set
// from their point counts), and `scenes`, the per-scene blocks in file order, whose
// segmentation_ms give the median. segmentationCountsJson is what a shard carries of a
// total (every summed field, point counts included); segmentationCountsFromJson reads it
// back (throws nlohmann::json::exception on a missing or mistyped field).
void addSegmentationCounts(const perception::SceneScore& scene, perception::SceneScore* total);
nlohmann::json segmentationReportJson(perception::SceneScore total, perception::SceneScore total_parts,
                                      const nlohmann::json& scenes);
nlohmann::json segmentationCountsJson(const perception::SceneScore& total);
perception::SceneScore segmentationCountsFromJson(const nlohmann::json& counts);

}  // namespace pbd::cli

namespace pbd::cli {
// Progress on stderr for long runs: "\r[k/N] what" on a terminal, one line every ~5% otherwise.
void printProgress(const char* command, int done, int total, const std::string& what);
}  // namespace pbd::cli
