// pbd/perception/marker_dataset.h -- marker evaluation sets with ground truth, and
// the evaluation of MarkerDetector against them (`pbd dataset markers`, `pbd eval-markers`).
//
// A set is a directory:
//   intrinsics.json            the camera (camera_model.h's JSON format)
//   truth.json                 {"format": "pbd-markers-1", "generator": {...},
//                               "frames": [{"image": "...", "depth": "...",
//                                 "tags": [{"family", "id", "size_m", "distance_m", "tilt_deg", "placement",
//                                           "camera_T_tag": {"position": [x, y, z],
//                                                            "orientation_xyzw": [qx, qy, qz, qw]}}]}]}
//   frame_NNNN_grey.png        8-bit image
//   frame_NNNN_depth.png       16-bit depth in millimetres, registered to the image
// Poses follow markers.h's tag frame, in the camera's optical frame.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/perception/camera_model.h"
#include "pbd/perception/markers.h"

namespace pbd::perception {

struct MarkerTruthTag {
  std::string family = "tag36h11";
  int id = 0;
  double size_m = 0.0;
  Pose camera_T_tag = Pose::Identity();
  double distance_m = 0.0;
  double tilt_deg = 0.0;
  // What the tag lies on: "board", "table", "object_top", "object_side"
  // (sim/marker_views.h). Optional in truth.json (default "board", sets made before it).
  std::string placement = "board";
};

struct MarkerTruthFrame {
  std::string image;  // file names relative to the set's directory
  std::string depth;  // may be empty
  std::vector<MarkerTruthTag> tags;
};

struct MarkerDataset {
  std::string directory;
  CameraIntrinsics intrinsics;
  std::string generator_json = "{}";  // how the set was made, kept verbatim
  std::vector<MarkerTruthFrame> frames;
};

// Writes intrinsics.json and truth.json (the images are written by the caller).
Status writeMarkerDatasetIndex(const MarkerDataset& dataset);
// Reads both; errors name the file and the field.
Status loadMarkerDataset(const std::string& directory, MarkerDataset* dataset);

// One true tag and what the detector made of it.
struct MarkerEvalSample {
  double distance_m = 0.0;
  double tilt_deg = 0.0;
  std::string placement = "board";
  bool detected = false;
  bool depth_refined = false;
  double position_error_m = 0.0;  // final pose (depth-refined where that happened)
  double rotation_error_deg = 0.0;
  double corners_position_error_m = 0.0;  // the corner-only pose of the same detection
  double corners_rotation_error_deg = 0.0;
};

struct MarkerEvalBin {
  double lo = 0.0, hi = 0.0;  // [lo, hi)  (the last bin includes hi)
  int tags = 0;
  int detected = 0;
  double detection_rate = 0.0;
  double median_position_error_m = 0.0;
  double median_rotation_error_deg = 0.0;
  double corners_median_position_error_m = 0.0;
  double corners_median_rotation_error_deg = 0.0;
};

struct MarkerEvalReport {
  int frames = 0;
  int tags = 0;
  int detected = 0;
  int depth_refined = 0;
  int false_positives = 0;  // kept detections whose id is not in the frame's truth
  double detection_rate = 0.0;
  double median_position_error_m = 0.0;
  double p90_position_error_m = 0.0;
  double median_rotation_error_deg = 0.0;
  double p90_rotation_error_deg = 0.0;
  double corners_median_position_error_m = 0.0;  // same detections, pose from corners only
  double corners_median_rotation_error_deg = 0.0;
  double mean_detect_ms = 0.0;      // apriltag per frame, wall clock
  double mean_detect_cpu_ms = 0.0;  // apriltag per frame, CPU time of the detecting thread
  double mean_pose_ms = 0.0;    // pose + depth refinement per frame
  std::vector<MarkerEvalBin> by_distance;
  std::vector<MarkerEvalBin> by_tilt;
  std::map<std::string, MarkerEvalBin> by_placement;  // placement -> its tags (lo = hi = 0)
  std::vector<MarkerEvalSample> samples;
};

// Accumulates frames; bins are edges (n + 1 values).
class MarkerEvaluator {
 public:
  MarkerEvaluator(std::vector<double> distance_edges_m = {0.5, 0.75, 1.0, 1.25, 1.5},
                  std::vector<double> tilt_edges_deg = {0.0, 15.0, 30.0, 45.0, 60.0});
  void addFrame(const std::vector<MarkerTruthTag>& truth, const MarkerDetectionResult& result);
  MarkerEvalReport report() const;

 private:
  std::vector<double> distance_edges_, tilt_edges_;
  std::vector<MarkerEvalSample> samples_;
  int frames_ = 0, false_positives_ = 0;
  double detect_ms_ = 0.0, detect_cpu_ms_ = 0.0, pose_ms_ = 0.0;
};

// Runs `detector` on every frame of the set (with its depth when use_depth).
// `progress(done, total)` is called after each frame (may be empty).
Status evaluateMarkerDataset(const MarkerDataset& dataset, MarkerDetector* detector, bool use_depth,
                             MarkerEvalReport* report, const std::function<void(int, int)>& progress = {});

// The report as JSON (samples left out) and as a human-readable table.
std::string markerEvalReportJson(const MarkerEvalReport& report, int indent = 2);
std::string markerEvalReportTable(const MarkerEvalReport& report);

}  // namespace pbd::perception
