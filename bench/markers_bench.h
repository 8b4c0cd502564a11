// bench/markers_bench.h -- `pbd bench markers`: AprilTag detection time and pose error.
//
// Measures on frames from the simulated RGB-D camera (sim/tag_renderer.h):
//  - detection time per 640x480 frame on one core (apriltag threads = 1, the
//    detector's default decimation), tags at 0.5-1.5 m, 0-60 deg tilt;
//  - the pose error of tags at 1.0 m (0-60 deg tilt) with and without depth
//    refinement, measured on the same detections in the same run.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "pbd/core/status.h"

namespace pbd::bench {

struct MarkersBenchOptions {
  int timing_frames = 60;  // frames for the timing part
  int pose_frames = 100;   // frames at pose_distance_m for the accuracy part
  std::uint64_t seed = 1;
  double pose_distance_m = 1.0;
  double tag_size_m = 0.10;
  double max_tilt_deg = 60.0;
};

struct MarkersBenchResult {
  // Timing (ms per frame, apriltag detection alone and the whole detect() call).
  int timing_frames = 0;
  double detect_ms_median = 0.0, detect_ms_mean = 0.0, detect_ms_p95 = 0.0;
  double total_ms_median = 0.0;   // detect + pose + depth refinement
  double decimate1_ms_median = 0.0;  // for reference: quad_decimate 1 on the same frames
  // CPU time of the detecting thread (robust to other jobs on the machine).
  double detect_cpu_ms_median = 0.0, detect_cpu_ms_p95 = 0.0, decimate1_cpu_ms_median = 0.0;
  double quad_decimate = 0.0;
  int timing_detected = 0, timing_tags = 0;
  // Accuracy at pose_distance_m.
  int pose_frames = 0, pose_detected = 0, pose_depth_refined = 0;
  double with_depth_median_position_mm = 0.0, with_depth_p90_position_mm = 0.0;
  double with_depth_median_rotation_deg = 0.0;
  double corners_only_median_position_mm = 0.0, corners_only_p90_position_mm = 0.0;
  double corners_only_median_rotation_deg = 0.0;
  double depth_gain_position = 0.0;  // corners-only median / with-depth median
};

Status runMarkersBench(const MarkersBenchOptions& options, MarkersBenchResult* result,
                       const std::function<void(const std::string&)>& progress = {});
std::string markersBenchJson(const MarkersBenchOptions& options, const MarkersBenchResult& result);
std::string markersBenchTable(const MarkersBenchOptions& options, const MarkersBenchResult& result);

}  // namespace pbd::bench
