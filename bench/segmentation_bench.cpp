// pbd_segmentation_bench: CPU ms per stage of segmentTabletop on recorded or generated
// 640x480 frames (segmentation <= 30 ms per frame). Not a test: it reports.
//   pbd_segmentation_bench [--reps R] [--limit N] [--dump FILE] [--times FILE] [--fine-model-grid G]
//                          [--no-occluded-insides] [--no-occluded-pieces] [--no-table-corners] PATH...
// PATH: a directory written by `pbd dataset objects` (each view segmented in base_link
// with its camera-to-base transform, as eval-localization does), or a directory / file of
// .pcd clouds (segmented in the camera frame, as eval-segmentation does).
// Each frame is segmented R times; a stage's time for the frame is the median of its R
// times (CPU time of this thread, CLOCK_THREAD_CPUTIME_ID, so other processes on the
// machine inflate it little); the report gives the median and p90 over frames.
// --dump writes one line per frame with a fingerprint of the output (landmark count,
// poses, dimensions, a hash of the per-point classes), to compare two builds' outputs;
// --times one line per frame: its object voxels and each stage's ms (in the table's order);
// --fine-model-grid G sets SegmentationOptions::fine_model_grid (0: voxel models only, the
// segmentation before fine models).
// --no-occluded-insides, --no-occluded-pieces, --no-table-corners: SegmentationOptions::
// join_occluded_insides, join_occluded_pieces, table_under_corners off (their cost and effect, measured in one build).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "pbd/datasets/localization_eval.h"
#include "pbd/datasets/object_views.h"
#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"

namespace {

namespace fs = std::filesystem;
using pbd::datasets::percentile;
using pbd::perception::SegmentationResult;
using pbd::perception::SegmentationTimings;

struct Frame {
  std::string name, path;
  std::optional<pbd::Pose> T_base_camera;
};

// FNV-1a over the per-point classes: equal hashes = (almost surely) equal labellings.
std::uint64_t classHash(const std::vector<int>& c) {
  std::uint64_t h = 1469598103934665603ull;
  for (int v : c) {
    for (int b = 0; b < 4; ++b) {
      h ^= static_cast<std::uint64_t>((static_cast<std::uint32_t>(v) >> (8 * b)) & 255u);
      h *= 1099511628211ull;
    }
  }
  return h;
}

std::string fingerprint(const SegmentationResult& r) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "ok=%d objects=%zu near=%zu hash=%016llx", r.status.ok() ? 1 : 0, r.objects.size(),
                r.near_table_points, static_cast<unsigned long long>(classHash(r.point_class)));
  s += buf;
  for (const auto& o : r.objects) {
    const Eigen::Vector3d t = o.landmark.pose.translation();
    const Eigen::Vector3d d = o.landmark.dimensions;
    std::snprintf(buf, sizeof buf, " [%.5f %.5f %.5f | %.5f %.5f %.5f | %zu %zu]", t.x(), t.y(), t.z(), d.x(), d.y(),
                  d.z(), o.points.size(), o.source_points);
    s += buf;
  }
  return s;
}

struct Stage {
  const char* name;
  double SegmentationTimings::*field;
};
const Stage kStages[] = {
    {"crop", &SegmentationTimings::crop_ms},
    {"plane (ransac+classify)", &SegmentationTimings::plane_ms},
    {"  ransac", &SegmentationTimings::ransac_ms},
    {"  classify (above plane)", &SegmentationTimings::classify_ms},
    {"voxel", &SegmentationTimings::voxel_ms},
    {"cluster", &SegmentationTimings::cluster_ms},
    {"  neighbours", &SegmentationTimings::neighbours_ms},
    {"  normals", &SegmentationTimings::normals_ms},
    {"  split (faces)", &SegmentationTimings::split_ms},
    {"boxes (+near table)", &SegmentationTimings::boxes_ms},
    {"  near-table recovery", &SegmentationTimings::near_table_ms},
    {"total", &SegmentationTimings::total_ms},
};
constexpr int kNumStages = sizeof(kStages) / sizeof(kStages[0]);

}  // namespace

int main(int argc, char** argv) {
  int reps = 5, limit = 0;
  std::string dump, times_path;
  std::vector<std::string> paths;
  pbd::perception::SegmentationOptions opt;
  CLI::App app{"CPU ms per stage of segmentTabletop on generated views or .pcd clouds", "pbd_segmentation_bench"};
  app.add_option("PATH", paths, "Directories written by `pbd dataset objects`, or .pcd files / directories of them")
      ->required();
  app.add_option("--reps", reps, "Segmentations per frame (a frame's time is their median)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--limit", limit, "At most this many frames per PATH (0: all)")->check(CLI::Range(0, 1000000));
  app.add_option("--dump", dump, "Write a fingerprint of each frame's output to this file");
  app.add_option("--times", times_path, "Write each frame's object voxels and stage times to this file");
  app.add_option("--fine-model-grid", opt.fine_model_grid, "SegmentationOptions::fine_model_grid, m (0: voxel models)")
      ->capture_default_str();
  app.add_flag("!--no-occluded-insides", opt.join_occluded_insides, "join_occluded_insides off");
  app.add_flag("!--no-occluded-pieces", opt.join_occluded_pieces, "join_occluded_pieces off");
  app.add_flag("!--no-table-corners", opt.table_under_corners, "table_under_corners off");
  CLI11_PARSE(app, argc, argv);
  if (std::string why; !opt.IsValid(&why)) {
    std::fprintf(stderr, "pbd_segmentation_bench: %s\n", why.c_str());
    return 2;
  }
  std::vector<Frame> frames;
  for (const auto& p : paths) {
    std::error_code ec;
    std::vector<pbd::datasets::GtView> gt;
    if (fs::is_directory(p, ec) && pbd::datasets::readGtViews(p, &gt).ok() && !gt.empty()) {
      std::size_t n = 0;
      for (const auto& v : gt)
        if (limit <= 0 || n++ < static_cast<std::size_t>(limit)) frames.push_back({v.name, v.cloud_path, v.T_base_camera});
      continue;
    }
    std::vector<std::string> files;
    if (fs::is_regular_file(p, ec)) {
      files.push_back(p);
    } else if (fs::is_directory(p, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(p, ec))
        if (e.path().extension() == ".pcd") files.push_back(e.path().string());
    }
    if (files.empty()) {
      std::fprintf(stderr, "pbd_segmentation_bench: '%s': no generated views and no .pcd files\n", p.c_str());
      return 1;
    }
    std::sort(files.begin(), files.end());
    if (limit > 0 && files.size() > static_cast<std::size_t>(limit)) files.resize(limit);
    for (const auto& f : files) frames.push_back({fs::path(f).stem().string(), f, std::nullopt});
  }
  std::ofstream out, times;
  if (!times_path.empty()) times.open(times_path);
  if (!dump.empty()) {
    out.open(dump);
    if (!out) {
      std::fprintf(stderr, "pbd_segmentation_bench: cannot write '%s'\n", dump.c_str());
      return 1;
    }
  }
  std::vector<std::vector<double>> per_stage(kNumStages);
  std::vector<double> voxels;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    std::fprintf(stderr, "\r%zu/%zu %s   ", f + 1, frames.size(), frames[f].name.c_str());
    pbd::perception::PointCloud cloud;
    const pbd::Status s = pbd::perception::loadCloud(frames[f].path, &cloud);
    if (!s.ok()) {
      std::fprintf(stderr, "\npbd_segmentation_bench: %s\n", s.message().c_str());
      return 1;
    }
    std::vector<std::vector<double>> ms(kNumStages);
    SegmentationResult r;
    for (int k = 0; k < reps; ++k) {
      r = pbd::perception::segmentTabletop(cloud, frames[f].T_base_camera, opt, frames[f].name);
      for (int st = 0; st < kNumStages; ++st) ms[st].push_back(r.timings.*(kStages[st].field));
    }
    for (int st = 0; st < kNumStages; ++st) per_stage[st].push_back(percentile(ms[st], 0.5));
    std::size_t nv = 0;
    for (const auto& o : r.objects) nv += o.points.size();
    voxels.push_back(static_cast<double>(nv));
    if (out) out << frames[f].name << " " << fingerprint(r) << "\n";
    if (times) {
      times << frames[f].name << " voxels " << nv;
      for (int st = 0; st < kNumStages; ++st) times << " " << per_stage[st].back();
      times << "\n";
    }
  }
  std::fprintf(stderr, "\n");
  std::printf("pbd segmentation benchmark: %zu frames, %d reps each (a frame's time = median of its reps),\n"
              "CPU ms of this thread; object voxels per frame median %.0f\n",
              frames.size(), reps, percentile(voxels, 0.5));
  std::printf("%-26s %9s %9s %9s\n", "stage", "median", "p90", "max");
  for (int st = 0; st < kNumStages; ++st)
    std::printf("%-26s %9.2f %9.2f %9.2f\n", kStages[st].name, percentile(per_stage[st], 0.5),
                percentile(per_stage[st], 0.9), percentile(per_stage[st], 1.0));
  return 0;
}
