#include "perception_cli.h"

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "pbd/sim/pr2_camera.h"

namespace pbd::cli {
namespace {
std::vector<double> parseNumbers(const std::string& text, const std::string& flag) {
  std::string s = text;
  for (char& c : s)
    if (c == ',') c = ' ';
  std::istringstream in(s);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  if (!in.eof()) throw std::invalid_argument(flag + ": '" + text + "' is not a list of numbers");
  return v;
}
}  // namespace

void addCloudFrameFlags(CLI::App* cmd, CloudFrameFlags* f) {
  cmd->add_option("--frame", f->frame,
                  "Frame of the input cloud: 'camera' (no robot: the dominant plane's normal is up) or 'base' "
                  "(already in base_link)")
      ->check(CLI::IsMember({"camera", "base"}));
  cmd->add_option("--camera-pose", f->camera_pose,
                  "Camera-to-base extrinsics 'x y z roll pitch yaw' (m, rad): the cloud's frame in base_link");
  cmd->add_option("--pr2-head", f->pr2_head,
                  "Use the PR2 head Kinect extrinsics for 'torso,pan,tilt' (m, rad, rad), e.g. 0.2,0,0.8");
  cmd->add_option("--intrinsics", f->intrinsics,
                  "Camera intrinsics: a file (pbd JSON or ROS camera_info YAML) or 'fx,fy,cx,cy[,units_per_metre]' "
                  "(default Kinect v1: 525,525,319.5,239.5,1000)");
  cmd->add_option("--voxel", f->voxel, "Voxel size of object points, m (default 0.004)");
  cmd->add_option("--cluster-tolerance", f->tolerance, "Euclidean cluster tolerance, m (default 0.012)");
  cmd->add_option("--plane-distance", f->plane_distance, "Table plane inlier distance, m (default 0.015)");
  cmd->add_option("--concave-angle", f->concave_angle,
                  "Split clusters at concave edges sharper than this, deg (default 25)");
  cmd->add_option("--color-threshold", f->color_threshold,
                  "Do not join neighbouring voxels whose mean RGB differ by more than this (0-255; default off)");
  cmd->add_flag("--no-concave-split", f->no_concave_split, "Euclidean clusters only (the paper's segmentation)");
  addSplitMethodFlag(cmd, &f->split_method);
  addFineModelFlag(cmd, &f->fine_model_grid);
  cmd->add_option("--min-height", f->min_height, "Min object point height above the table, m (default 0.01)");
}

std::optional<Pose> extrinsicsFromFlags(const CloudFrameFlags& f) {
  const int given = (f.frame == "base") + !f.camera_pose.empty() + !f.pr2_head.empty();
  if (given > 1) throw std::invalid_argument("give at most one of --frame base, --camera-pose, --pr2-head");
  if (f.frame == "base") return Pose::Identity();
  if (!f.camera_pose.empty()) {
    const auto v = parseNumbers(f.camera_pose, "--camera-pose");
    if (v.size() != 6) throw std::invalid_argument("--camera-pose needs 6 numbers: x y z roll pitch yaw");
    return makePose(v[0], v[1], v[2], v[3], v[4], v[5]);
  }
  if (!f.pr2_head.empty()) {
    const auto v = parseNumbers(f.pr2_head, "--pr2-head");
    if (v.size() != 3) throw std::invalid_argument("--pr2-head needs 3 numbers: torso,pan,tilt");
    return sim::pr2HeadKinectPose({v[0], v[1], v[2]});
  }
  return std::nullopt;
}

std::optional<perception::CameraIntrinsics> intrinsicsFromFlags(const CloudFrameFlags& f) {
  if (f.intrinsics.empty()) return std::nullopt;
  const std::filesystem::path path(f.intrinsics);
  const std::string ext = path.extension().string();
  std::error_code ec;
  if (ext == ".json" || ext == ".yaml" || ext == ".yml" || std::filesystem::is_regular_file(path, ec)) {
    perception::CameraIntrinsics k;
    if (Status s = perception::loadIntrinsics(f.intrinsics, &k); !s) throw std::invalid_argument(s.message());
    return k;
  }
  const auto v = parseNumbers(f.intrinsics, "--intrinsics");
  if (v.size() != 4 && v.size() != 5) throw std::invalid_argument("--intrinsics needs fx,fy,cx,cy[,units_per_metre]");
  perception::CameraIntrinsics k;
  k.fx = v[0], k.fy = v[1], k.cx = v[2], k.cy = v[3];
  if (v.size() == 5) k.depth_scale = v[4];
  // Image size from the principal point of a centred camera (640x480 for Kinect v1).
  k.width = static_cast<int>(std::lround(2 * k.cx + 1));
  k.height = static_cast<int>(std::lround(2 * k.cy + 1));
  std::string why;
  if (!k.IsValid(&why)) throw std::invalid_argument("--intrinsics: " + why);
  return k;
}

perception::SegmentationOptions segmentationOptionsFromFlags(const CloudFrameFlags& f) {
  perception::SegmentationOptions o;
  if (f.voxel > 0) o.voxel_size = f.voxel;
  if (f.tolerance > 0) o.cluster_tolerance = f.tolerance;
  if (f.plane_distance > 0) o.plane_distance = f.plane_distance;
  if (f.min_height >= 0) o.min_object_height = f.min_height;
  if (f.concave_angle > 0) o.concave_angle_deg = f.concave_angle;
  if (f.no_concave_split) o.split_concave = false;
  if (f.color_threshold > 0) o.color_threshold = f.color_threshold;
  applySplitMethod(f.split_method, &o);
  applyFineModel(f.fine_model_grid, &o);
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  return o;
}

void addSplitMethodFlag(CLI::App* cmd, std::string* method) {
  cmd->add_option("--split-method", *method,
                  "How touching objects are split: 'faces' (smooth faces merged where they meet convexly; default) "
                  "or 'voxels' (the earlier voxel-level concave-edge test)")
      ->check(CLI::IsMember({"faces", "voxels"}));
}

void applySplitMethod(const std::string& method, perception::SegmentationOptions* o) {
  if (method == "voxels") o->split_method = perception::SegmentationOptions::SplitMethod::kVoxelEdges;
  if (method == "faces") o->split_method = perception::SegmentationOptions::SplitMethod::kConvexFaces;
}

void addFineModelFlag(CLI::App* cmd, double* grid) {
  cmd->add_option("--fine-model-grid", *grid,
                  "Model points (what ICP aligns) of objects up to 15 cm long: their input points averaged on this "
                  "grid, m (default 0.001); 0: the 4 mm voxel centroids, as for longer objects")
      ->check(CLI::Validator(
          [](std::string& text) {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            if (end == text.c_str() || *end != '\0') return "'" + text + "' is not a number";
            return v >= 0 ? std::string() : "must be >= 0 m (0: voxel models), got " + text;
          },
          "METRES>=0"));
}

void applyFineModel(double grid, perception::SegmentationOptions* o) {
  if (grid >= 0) o->fine_model_grid = grid;
}

void addMarkerFlags(CLI::App* app, MarkerFlags* f) {
  app->add_option("--family", f->families, "Tag family (repeatable; default tag36h11)");
  app->add_option("--tag-size", f->tag_size, "Edge of the black border square, metres, for every id")->capture_default_str();
  app->add_option("--tag-sizes", f->tag_sizes, "Per-id sizes: ID=METRES,ID=METRES,...");
  app->add_option("--decimate", f->decimate, "apriltag quad_decimate (1 finds smaller tags, slower)")->capture_default_str();
  app->add_option("--min-margin", f->min_margin, "Drop tags with a lower decision margin")->capture_default_str();
  app->add_option("--max-reprojection", f->max_reprojection, "Drop tags with a larger RMS reprojection error (px)")
      ->capture_default_str();
  app->add_flag("--no-depth-refinement", f->no_depth_refinement, "Marker pose from the corners only");
  app->add_flag("--rotation-from-depth", f->rotation_from_depth,
                "Take the tag's rotation from the depth plane too (default: distance only)");
}

Status markerOptionsFromFlags(const MarkerFlags& f, perception::MarkerDetectorOptions* o) {
  if (!f.families.empty()) o->families = f.families;
  o->default_tag_size_m = f.tag_size;
  std::stringstream ss(f.tag_sizes);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    try {
      if (eq == std::string::npos) throw std::invalid_argument(item);
      std::size_t used_id = 0, used_size = 0;
      const std::string id_text = item.substr(0, eq), size_text = item.substr(eq + 1);
      const int id = std::stoi(id_text, &used_id);
      const double size = std::stod(size_text, &used_size);
      if (used_id != id_text.size() || used_size != size_text.size()) throw std::invalid_argument(item);
      o->tag_sizes_m[id] = size;
    } catch (const std::exception&) {
      return Status::Error("--tag-sizes: '" + item + "' is not ID=METRES");
    }
  }
  o->quad_decimate = f.decimate;
  o->min_decision_margin = f.min_margin;
  o->max_reprojection_error_px = f.max_reprojection;
  o->refine_with_depth = !f.no_depth_refinement;
  o->rotation_from_depth = f.rotation_from_depth;
  return Status::Ok();
}

nlohmann::json vecJson(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json errorStatsJson(const datasets::ErrorStats& s, double detection_rate) {
  return {{"count", s.count},
          {"yaw_count", s.yaw_count},
          {"median_position_error_m", s.median_position},
          {"p90_position_error_m", s.p90_position},
          {"max_position_error_m", s.max_position},
          {"median_yaw_error_deg", s.median_yaw_deg},
          {"p90_yaw_error_deg", s.p90_yaw_deg},
          {"max_yaw_error_deg", s.max_yaw_deg},
          {"detection_rate", detection_rate}};
}

nlohmann::json poseJson(const Pose& pose) {
  const PositionQuaternion pq = toPositionQuaternion(pose);
  return {{"position", vecJson(pq.position)},
          {"orientation",
           {{"x", pq.orientation.x()}, {"y", pq.orientation.y()}, {"z", pq.orientation.z()}, {"w", pq.orientation.w()}}}};
}

}  // namespace pbd::cli

#include <unistd.h>

#include <cstdio>

namespace pbd::cli {
void printProgress(const char* command, int done, int total, const std::string& what) {
  static const bool tty = isatty(fileno(stderr));
  if (tty) {
    std::fprintf(stderr, "\r%s: [%d/%d] %-40s", command, done, total, what.c_str());
    if (done >= total) std::fprintf(stderr, "\n");
  } else {
    const int step = std::max(1, total / 20);
    if (done % step == 0 || done >= total) std::fprintf(stderr, "%s: [%d/%d] %s\n", command, done, total, what.c_str());
  }
  std::fflush(stderr);
}
}  // namespace pbd::cli
