#include "markers_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <vector>

#include "pbd/core/statistics.h"
#include "pbd/perception/markers.h"
#include "pbd/sim/marker_views.h"

namespace pbd::bench {
namespace {

void toPerception(const sim::RenderedFrame& f, perception::Image* image, perception::DepthImage* depth) {
  image->width = depth->width = f.width;
  image->height = depth->height = f.height;
  image->channels = 1;
  image->data = f.grey;
  depth->depth_m = f.depth_m;
}

struct Frame {
  perception::Image image;
  perception::DepthImage depth;
  sim::MarkerView view;
};

Status makeFrames(int n, const sim::MarkerViewRanges& ranges, std::uint64_t seed, std::vector<Frame>* frames) {
  const sim::PinholeCamera cam;
  std::mt19937_64 rng(seed);
  for (int i = 0; i < n; ++i) {
    Frame f;
    f.view = sim::sampleMarkerView(cam, ranges, rng);
    sim::RenderedFrame r;
    if (Status s = sim::renderScene(cam, sim::markerViewScene(f.view), sim::TagRenderOptions{}, rng(), &r); !s) return s;
    toPerception(r, &f.image, &f.depth);
    frames->push_back(std::move(f));
  }
  return Status::Ok();
}

}  // namespace

Status runMarkersBench(const MarkersBenchOptions& o, MarkersBenchResult* out,
                       const std::function<void(const std::string&)>& progress) {
  if (o.timing_frames < 1 || o.pose_frames < 1) return Status::Error("bench markers: frame counts must be >= 1");
  const sim::PinholeCamera cam;
  const perception::CameraIntrinsics K = cam;
  MarkersBenchResult r;

  // --- timing: tags anywhere in the evaluation ranges ---
  sim::MarkerViewRanges ranges;
  ranges.tag_size_m = o.tag_size_m;
  ranges.max_tilt_deg = o.max_tilt_deg;
  if (Status s = sim::checkRanges(ranges); !s) return s;
  if (progress) progress("rendering " + std::to_string(o.timing_frames) + " timing frames");
  std::vector<Frame> frames;
  if (Status s = makeFrames(o.timing_frames, ranges, o.seed, &frames); !s) return s;
  perception::MarkerDetectorOptions dopt;
  dopt.default_tag_size_m = o.tag_size_m;
  dopt.threads = 1;  // one core
  r.quad_decimate = dopt.quad_decimate;
  std::unique_ptr<perception::MarkerDetector> det, det1;
  if (Status s = perception::MarkerDetector::Create(dopt, &det); !s) return s;
  auto dopt1 = dopt;
  dopt1.quad_decimate = 1.0;
  if (Status s = perception::MarkerDetector::Create(dopt1, &det1); !s) return s;
  std::vector<double> detect_ms, total_ms, d1_ms, cpu_ms, d1_cpu_ms;
  if (progress) progress("timing detection");
  for (const auto& f : frames) {
    perception::MarkerDetectionResult res;
    const auto t0 = std::chrono::steady_clock::now();
    if (Status s = det->detect(f.image, K, &f.depth, &res); !s) return s;
    total_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    detect_ms.push_back(res.detect_ms);
    cpu_ms.push_back(res.detect_cpu_ms);
    ++r.timing_tags;
    for (const auto* d : res.kept()) r.timing_detected += d->id == f.view.tag.id;
    perception::MarkerDetectionResult res1;
    if (Status s = det1->detect(f.image, K, nullptr, &res1); !s) return s;
    d1_ms.push_back(res1.detect_ms);
    d1_cpu_ms.push_back(res1.detect_cpu_ms);
  }
  r.timing_frames = o.timing_frames;
  r.detect_ms_median = median(detect_ms);
  r.detect_ms_p95 = percentile(detect_ms, 0.95);
  r.detect_ms_mean = mean(detect_ms);
  r.total_ms_median = median(total_ms);
  r.decimate1_ms_median = median(d1_ms);
  r.detect_cpu_ms_median = median(cpu_ms);
  r.detect_cpu_ms_p95 = percentile(cpu_ms, 0.95);
  r.decimate1_cpu_ms_median = median(d1_cpu_ms);

  // --- accuracy at a fixed distance ---
  ranges.min_distance_m = ranges.max_distance_m = o.pose_distance_m;
  if (Status s = sim::checkRanges(ranges); !s) return s;
  if (progress) progress("rendering " + std::to_string(o.pose_frames) + " frames at " + std::to_string(o.pose_distance_m) + " m");
  frames.clear();
  if (Status s = makeFrames(o.pose_frames, ranges, o.seed + 1000003, &frames); !s) return s;
  std::vector<double> pd, rd, pc, rc;
  for (const auto& f : frames) {
    perception::MarkerDetectionResult res;
    if (Status s = det->detect(f.image, K, &f.depth, &res); !s) return s;
    for (const auto* d : res.kept()) {
      if (d->id != f.view.tag.id) continue;
      ++r.pose_detected;
      r.pose_depth_refined += d->depth_refined;
      const PoseDistance e = poseDistance(f.view.tag.camera_T_tag, d->camera_T_tag);
      const PoseDistance c = poseDistance(f.view.tag.camera_T_tag, d->camera_T_tag_corners);
      pd.push_back(e.translation * 1000.0);
      rd.push_back(e.rotation * 180.0 / M_PI);
      pc.push_back(c.translation * 1000.0);
      rc.push_back(c.rotation * 180.0 / M_PI);
      break;
    }
  }
  r.pose_frames = o.pose_frames;
  r.with_depth_median_position_mm = median(pd);
  r.with_depth_p90_position_mm = percentile(pd, 0.9);
  r.with_depth_median_rotation_deg = median(rd);
  r.corners_only_median_position_mm = median(pc);
  r.corners_only_p90_position_mm = percentile(pc, 0.9);
  r.corners_only_median_rotation_deg = median(rc);
  r.depth_gain_position =
      r.with_depth_median_position_mm > 0 ? r.corners_only_median_position_mm / r.with_depth_median_position_mm : 0.0;
  *out = r;
  return Status::Ok();
}

std::string markersBenchJson(const MarkersBenchOptions& o, const MarkersBenchResult& r) {
  const nlohmann::json j = {
      {"benchmark", "markers"},
      {"seed", o.seed},
      {"tag_size_m", o.tag_size_m},
      {"image", "640x480 simulated Kinect v1"},
      {"timing",
       {{"frames", r.timing_frames},
        {"threads", 1},
        {"quad_decimate", r.quad_decimate},
        {"detect_ms_median", r.detect_ms_median},
        {"detect_ms_mean", r.detect_ms_mean},
        {"detect_ms_p95", r.detect_ms_p95},
        {"detect_plus_pose_and_depth_ms_median", r.total_ms_median},
        {"quad_decimate_1_detect_ms_median", r.decimate1_ms_median},
        {"detect_cpu_ms_median", r.detect_cpu_ms_median},
        {"detect_cpu_ms_p95", r.detect_cpu_ms_p95},
        {"quad_decimate_1_detect_cpu_ms_median", r.decimate1_cpu_ms_median},
        {"note", "*_ms: wall clock (includes waiting on a shared machine); *_cpu_ms: CPU time of the detecting thread"},
        {"target_ms", 20.0},
        {"tags", r.timing_tags},
        {"detected", r.timing_detected}}},
      {"pose_at_distance",
       {{"distance_m", o.pose_distance_m},
        {"max_tilt_deg", o.max_tilt_deg},
        {"frames", r.pose_frames},
        {"detected", r.pose_detected},
        {"depth_refined", r.pose_depth_refined},
        {"with_depth_median_position_error_mm", r.with_depth_median_position_mm},
        {"with_depth_p90_position_error_mm", r.with_depth_p90_position_mm},
        {"with_depth_median_rotation_error_deg", r.with_depth_median_rotation_deg},
        {"corners_only_median_position_error_mm", r.corners_only_median_position_mm},
        {"corners_only_p90_position_error_mm", r.corners_only_p90_position_mm},
        {"corners_only_median_rotation_error_deg", r.corners_only_median_rotation_deg},
        {"depth_gain_position_factor", r.depth_gain_position},
        {"target_position_error_mm", 5.0}}}};
  return j.dump(2);
}

std::string markersBenchTable(const MarkersBenchOptions& o, const MarkersBenchResult& r) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);
  s << "markers benchmark (640x480 simulated Kinect v1, tag " << o.tag_size_m << " m, seed " << o.seed << ")\n";
  s << "detection, 1 thread, quad_decimate " << r.quad_decimate << ": median " << r.detect_ms_median << " ms, mean "
    << r.detect_ms_mean << ", p95 " << r.detect_ms_p95 << " (target <= 20 ms); with pose+depth " << r.total_ms_median
    << " ms; quad_decimate 1: " << r.decimate1_ms_median << " ms; detected " << r.timing_detected << "/"
    << r.timing_tags << "\n";
  s << "  CPU time of the detecting thread: median " << r.detect_cpu_ms_median << " ms, p95 " << r.detect_cpu_ms_p95
    << "; quad_decimate 1: " << r.decimate1_cpu_ms_median << " ms\n";
  s << "pose at " << o.pose_distance_m << " m (tilt 0-" << o.max_tilt_deg << " deg), " << r.pose_detected << "/"
    << r.pose_frames << " detected, " << r.pose_depth_refined << " depth-refined:\n";
  s << "  with depth:   median " << r.with_depth_median_position_mm << " mm (p90 " << r.with_depth_p90_position_mm
    << "), " << r.with_depth_median_rotation_deg << " deg   (target <= 5 mm)\n";
  s << "  corners only: median " << r.corners_only_median_position_mm << " mm (p90 "
    << r.corners_only_p90_position_mm << "), " << r.corners_only_median_rotation_deg << " deg\n";
  s << "  depth refinement gain (position): x" << r.depth_gain_position << "\n";
  return s.str();
}

}  // namespace pbd::bench
