// `pbd perceive CLOUD... [--json] [--svg FILE]`: the table and the object landmarks.
// `pbd perceive --image IMG [--depth DEPTH] --intrinsics FILE`: one RGB-D frame: the
// marker landmarks (AprilTags in the image, depth-refined) beside the object landmarks
// (tabletop segmentation of the depth image's cloud), both in the same frame.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.h"
#include "perception_cli.h"
#include "pbd/core/format.h"
#include "pbd/perception/svg.h"
#include "pbd/ros/config.h"
#if PBD_HAVE_ROS
#include "pbd/ros/bag.h"
#endif

namespace pbd::cli {
namespace {

struct PerceiveFlags {
  std::vector<std::string> clouds;
  std::string image, depth;
  std::string bag, topic;  // --bag FILE [--topic T]: a PointCloud2 from a rosbag instead
  bool json = false;
  std::string svg, png;
  CloudFrameFlags frame;
  MarkerFlags markers;
};

std::string size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

nlohmann::json objectLandmarksJson(const perception::SegmentationResult& r) {
  nlohmann::json lms = nlohmann::json::array();
  for (const auto& o : r.objects) {
    lms.push_back({{"name", o.landmark.name},
                   {"type", "object"},
                   {"pose", poseJson(o.landmark.pose)},
                   {"dimensions", vecJson(o.landmark.dimensions)},
                   {"model_points", o.landmark.points.size()},
                   {"cloud_points", o.source_points}});
  }
  return lms;
}

nlohmann::json segmentationJson(const std::string& path, const perception::PointCloud& cloud,
                                const perception::SegmentationResult& r, double load_ms) {
  nlohmann::json j;
  j["file"] = path;
  j["frame"] = r.frame;
  j["points"] = r.input_points;
  j["finite_points"] = r.finite_points;
  j["organized"] = cloud.organized();
  nlohmann::json poly = nlohmann::json::array();
  for (const auto& p : r.table.polygon) poly.push_back(vecJson(p));
  j["table"] = {{"normal", vecJson(r.table.normal)},
                {"offset", r.table.offset},
                {"inliers", r.table.inliers},
                {"frame", poseJson(r.table.frame)},
                {"polygon", poly}};
  j["landmarks"] = objectLandmarksJson(r);
  j["timings_ms"] = {{"load", load_ms},         {"crop", r.timings.crop_ms},     {"plane", r.timings.plane_ms},
                     {"voxel", r.timings.voxel_ms}, {"cluster", r.timings.cluster_ms}, {"boxes", r.timings.boxes_ms},
                     {"segmentation_total", r.timings.total_ms}};
  return j;
}

void printObjects(const perception::SegmentationResult& r) {
  std::printf("  %zu object landmark(s):\n", r.objects.size());
  for (const auto& o : r.objects) {
    const auto& l = o.landmark;
    std::printf("    %-9s size %.3f x %.3f x %.3f m  %s  (%zu model points)\n", l.name.c_str(), l.dimensions.x(),
                l.dimensions.y(), l.dimensions.z(), formatPose(l.pose).c_str(), l.points.size());
  }
}

void printSegmentation(const std::string& path, const perception::SegmentationResult& r, double load_ms) {
  std::printf("%s: %zu points (%zu finite), frame %s\n", path.c_str(), r.input_points, r.finite_points, r.frame.c_str());
  std::printf("  table: normal (%.3f, %.3f, %.3f), offset %.3f m, %zu inliers, polygon of %zu vertices\n",
              r.table.normal.x(), r.table.normal.y(), r.table.normal.z(), r.table.offset, r.table.inliers,
              r.table.polygon.size());
  printObjects(r);
  std::printf("  load %.1f ms, segmentation %.1f ms\n", load_ms, r.timings.total_ms);
}

// One RGB-D frame: markers from the image, objects from the depth (when given).
int runPerceiveFrame(const PerceiveFlags& f) {
  using namespace perception;
  const auto error = [](const std::string& m) {
    std::cerr << "pbd perceive: error: " << m << "\n";
    return kExitFailure;
  };
  if (!f.clouds.empty()) return error("give either CLOUD file(s) or --image IMG [--depth DEPTH], not both");
  if (!f.png.empty()) return error("--png paints an organized cloud: it is for CLOUD input, not --image");
  if (f.frame.intrinsics.empty())
    return error("--image needs --intrinsics FILE (the camera the image was taken with: pbd JSON or ROS camera_info "
                 "YAML)");
  std::optional<Pose> T;
  CameraIntrinsics K;
  SegmentationOptions seg;
  MarkerDetectorOptions mopt;
  try {
    T = extrinsicsFromFlags(f.frame);
    K = *intrinsicsFromFlags(f.frame);
    seg = segmentationOptionsFromFlags(f.frame);
  } catch (const std::exception& e) {
    return error(e.what());
  }
  if (Status s = markerOptionsFromFlags(f.markers, &mopt); !s) return error(s.message());
  if (T) mopt.base_T_camera = *T;
  Image image;
  if (Status s = readImage(f.image, false, &image); !s) return error(s.message());
  if (K.width != image.width || K.height != image.height)
    return error("image '" + f.image + "' is " + size(image.width, image.height) + " but intrinsics '" +
                 f.frame.intrinsics + "' are for " + size(K.width, K.height));
  DepthImage depth;
  PointCloud cloud;
  if (!f.depth.empty()) {
    if (Status s = readDepthPng(f.depth, &depth); !s) return error(s.message());
    if (depth.width != image.width || depth.height != image.height)
      return error("image '" + f.image + "' is " + size(image.width, image.height) + " but depth '" + f.depth +
                   "' is " + size(depth.width, depth.height) + ": the depth must be registered to the image");
    if (Status s = loadDepthImage(f.depth, K, &cloud); !s) return error(s.message());
  }
  std::unique_ptr<MarkerDetector> det;
  if (Status s = MarkerDetector::Create(mopt, &det); !s) return error(s.message());
  MarkerDetectionResult markers;
  if (Status s = det->detect(image, K, f.depth.empty() ? nullptr : &depth, &markers); !s) return error(s.message());
  const std::vector<Landmark> marker_landmarks = markerLandmarks(markers);

  // Objects: the tabletop segmentation of the depth's cloud. A frame without a table
  // (a tag on a board) has markers but no objects: that is an answer, not an error.
  SegmentationResult objects;
  std::string objects_note;
  if (f.depth.empty()) {
    objects_note = "no --depth: object landmarks need the depth image";
  } else {
    objects = segmentTabletop(cloud, T, seg, f.depth);
    if (!objects.status.ok()) objects_note = objects.status.message();
  }
  if (!f.svg.empty() && objects_note.empty()) {
    std::ofstream svg(f.svg);
    svg << topViewSvg(objects, f.depth);
    if (!svg) return error("cannot write SVG '" + f.svg + "'");
  }
  const std::string frame = T ? "base_link" : "camera";
  if (f.json) {
    nlohmann::json lms = objects_note.empty() ? objectLandmarksJson(objects) : nlohmann::json::array();
    for (const auto& l : marker_landmarks)
      lms.push_back({{"name", l.name}, {"type", "marker"}, {"marker_id", l.marker_id}, {"pose", poseJson(l.pose)}});
    nlohmann::json dj = nlohmann::json::array();
    for (const auto& d : markers.detections) {
      nlohmann::json corners = nlohmann::json::array();
      for (const auto& c : d.corners) corners.push_back({c.x(), c.y()});
      nlohmann::json e = {{"family", d.family},       {"id", d.id},
                          {"kept", d.kept},           {"drop_reason", d.drop_reason},
                          {"hamming", d.hamming},     {"decision_margin", d.decision_margin},
                          {"corners_px", corners},    {"tag_size_m", d.tag_size_m},
                          {"pose_valid", d.pose_valid}};
      if (d.pose_valid) {
        e["pose"] = poseJson(d.base_T_tag);
        e["camera_T_tag"] = poseJson(d.camera_T_tag);
        e["reprojection_error_px"] = d.reprojection_error_px;
        e["alternative_reprojection_error_px"] = d.alternative_reprojection_error_px;
        e["final_reprojection_error_px"] = d.final_reprojection_error_px;
        e["depth_refined"] = d.depth_refined;
        e["depth_pixels"] = d.depth_pixels;
        e["depth_plane_rms_m"] = d.depth_plane_rms_m;
        e["depth_note"] = d.depth_note;
      }
      dj.push_back(e);
    }
    nlohmann::json out = {{"image", f.image},         {"depth", f.depth},  {"frame", frame},
                          {"landmarks", lms},         {"markers", dj},     {"objects_note", objects_note},
                          {"timings_ms", {{"marker_detect", markers.detect_ms}, {"marker_pose", markers.pose_ms},
                                          {"segmentation_total", objects.timings.total_ms}}}};
    if (objects_note.empty())
      out["table"] = {{"normal", vecJson(objects.table.normal)}, {"offset", objects.table.offset},
                      {"inliers", objects.table.inliers}};
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("%s%s%s: %s, poses in %s\n", f.image.c_str(), f.depth.empty() ? "" : " + ", f.depth.c_str(),
              size(image.width, image.height).c_str(), frame.c_str());
  if (objects_note.empty()) {
    std::printf("  table: normal (%.3f, %.3f, %.3f), offset %.3f m, %zu inliers\n", objects.table.normal.x(),
                objects.table.normal.y(), objects.table.normal.z(), objects.table.offset, objects.table.inliers);
    printObjects(objects);
  } else {
    std::printf("  0 object landmark(s): %s\n", objects_note.c_str());
  }
  std::printf("  %zu marker landmark(s) (%zu tag(s) decoded):\n", marker_landmarks.size(), markers.detections.size());
  for (const auto& d : markers.detections) {
    if (d.kept) {
      std::printf("    %-9s id %d (%s)  %s\n      margin %.1f, reprojection %.2f px (other solution %.2f px), %s\n",
                  markerLandmarkName(d.id).c_str(), d.id, d.family.c_str(), formatPose(d.base_T_tag).c_str(),
                  d.decision_margin, d.reprojection_error_px, d.alternative_reprojection_error_px,
                  (d.depth_refined ? "depth-refined (" + std::to_string(d.depth_pixels) + " px, plane rms " +
                                         fixed(d.depth_plane_rms_m * 1000.0, 1) + " mm)"
                                   : "corners only: " + d.depth_note)
                      .c_str());
    } else {
      std::printf("    dropped id %d (%s): %s\n", d.id, d.family.c_str(), d.drop_reason.c_str());
    }
  }
  std::printf("  markers %.1f ms, segmentation %.1f ms\n", markers.detect_ms + markers.pose_ms, objects.timings.total_ms);
  return kExitOk;
}

Status loadBag(const PerceiveFlags& f, perception::PointCloud* cloud) {
#if PBD_HAVE_ROS
  ros::BagCloudOptions options;
  options.topic = f.topic;
  return ros::readBagCloud(f.bag, options, cloud);
#else
  (void)cloud;
  return Status::Error(f.bag + ": this pbd was built without ROS (PBD_WITH_ROS), so it cannot read rosbags");
#endif
}

int runPerceive(const PerceiveFlags& f) {
  if (!f.image.empty() && !f.bag.empty()) {
    std::cerr << "pbd perceive: error: give --image IMG or --bag FILE, not both\n";
    return kExitFailure;
  }
  if (!f.image.empty()) return runPerceiveFrame(f);
  if (!f.depth.empty()) {
    std::cerr << "pbd perceive: error: --depth is the depth of --image IMG; a depth PNG alone is a CLOUD argument\n";
    return kExitFailure;
  }
  if (f.clouds.empty() && f.bag.empty()) {
    std::cerr << "pbd perceive: error: give CLOUD file(s), --bag FILE or --image IMG [--depth DEPTH] --intrinsics FILE\n";
    return kExitFailure;
  }
  if (!f.clouds.empty() && !f.bag.empty()) {
    std::cerr << "pbd perceive: error: give cloud file(s) or --bag FILE, not both\n";
    return kExitFailure;
  }
  if (!f.topic.empty() && f.bag.empty()) {
    std::cerr << "pbd perceive: error: --topic " << f.topic << " needs --bag FILE\n";
    return kExitFailure;
  }
  const std::vector<std::string> inputs = f.bag.empty() ? f.clouds : std::vector<std::string>{f.bag};
  using namespace perception;
  std::optional<Pose> T;
  std::optional<CameraIntrinsics> K;
  SegmentationOptions opt;
  try {
    T = extrinsicsFromFlags(f.frame);
    K = intrinsicsFromFlags(f.frame);
    opt = segmentationOptionsFromFlags(f.frame);
  } catch (const std::exception& e) {
    std::cerr << "pbd perceive: error: " << e.what() << "\n";
    return kExitFailure;
  }
  nlohmann::json all = nlohmann::json::array();
  int failures = 0;
  for (std::size_t c = 0; c < inputs.size(); ++c) {
    const std::string& path = inputs[c];
    if (inputs.size() > 1) std::cerr << "[" << c + 1 << "/" << inputs.size() << "] " << path << "\n";
    const auto t0 = std::chrono::steady_clock::now();
    PointCloud cloud;
    Status s = f.bag.empty() ? loadCloud(path, &cloud, K) : loadBag(f, &cloud);
    const double load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!s.ok()) {
      std::cerr << "pbd perceive: error: " << s.message() << "\n";
      ++failures;
      continue;
    }
    SegmentationResult r = segmentTabletop(cloud, T, opt, path);
    if (!r.status.ok()) {
      std::cerr << "pbd perceive: error: " << r.status.message() << "\n";
      ++failures;
      continue;
    }
    if (!f.svg.empty()) {
      std::string out = f.svg;
      if (inputs.size() > 1) {
        const auto dot = out.rfind('.');
        out = out.substr(0, dot) + "_" + std::to_string(c + 1) + (dot == std::string::npos ? "" : out.substr(dot));
      }
      std::ofstream svg(out);
      svg << topViewSvg(r, path);
      if (!svg) {
        std::cerr << "pbd perceive: error: cannot write SVG '" << out << "'\n";
        ++failures;
      }
    }
    if (!f.png.empty()) {
      std::string out = f.png;
      if (inputs.size() > 1) {
        const auto dot = out.rfind('.');
        out = out.substr(0, dot) + "_" + std::to_string(c + 1) + (dot == std::string::npos ? "" : out.substr(dot));
      }
      const Status ws = writeSegmentationImage(out, cloud, r);
      if (!ws.ok()) {
        std::cerr << "pbd perceive: error: " << ws.message() << "\n";
        ++failures;
      }
    }
    if (f.json)
      all.push_back(segmentationJson(path, cloud, r, load_ms));
    else
      printSegmentation(path, r, load_ms);
  }
  if (f.json) std::cout << (all.size() == 1 ? all[0] : all).dump(2) << "\n";
  return failures ? kExitFailure : kExitOk;
}

}  // namespace

void registerPerceiveCommand(CLI::App& app) {
  auto flags = std::make_shared<PerceiveFlags>();
  auto* cmd = app.add_subcommand(
      "perceive",
      "Landmarks seen now: the table plane and one object landmark per cluster of a cloud; with --image, the marker "
      "(AprilTag) landmarks beside the object landmarks of the same RGB-D frame");
  cmd->add_option("CLOUD", flags->clouds, "Cloud file(s): .pcd, .ply, or a 16-bit depth .png (mm)");
  cmd->add_option("--bag", flags->bag, "Read the cloud from this rosbag (sensor_msgs/PointCloud2) instead");
  cmd->add_option("--topic", flags->topic, "With --bag: the PointCloud2 topic (default: the bag's only one)");
  cmd->add_option("--image", flags->image, "Colour or grey image of an RGB-D frame (PNG, JPG): marker landmarks");
  cmd->add_option("--depth", flags->depth,
                  "Depth registered to --image (16-bit PNG, mm): object landmarks and marker depth refinement");
  addMarkerFlags(cmd, &flags->markers);
  cmd->add_flag("--json", flags->json, "Print JSON");
  cmd->add_option("--svg", flags->svg, "Write a top view of the table, clusters and boxes to this SVG file");
  cmd->add_option("--png", flags->png, "Organized clouds: write the image with table and object points painted");
  addCloudFrameFlags(cmd, &flags->frame);
  cmd->callback([flags] {
    const int rc = runPerceive(*flags);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace pbd::cli
