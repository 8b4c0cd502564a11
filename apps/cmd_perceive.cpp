// `pbd perceive CLOUD... [--json] [--svg FILE]`: the table and the object landmarks.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "perception_cli.h"
#include "pbd/perception/svg.h"
#include "pbd/ros/config.h"
#if PBD_HAVE_ROS
#include "pbd/ros/bag.h"
#endif

namespace pbd::cli {
namespace {

struct PerceiveFlags {
  std::vector<std::string> clouds;
  std::string bag, topic;  // --bag FILE [--topic T]: a PointCloud2 from a rosbag instead
  bool json = false;
  std::string svg, png;
  CloudFrameFlags frame;
};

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
  if (f.bag.empty() == f.clouds.empty()) {
    std::cerr << "pbd perceive: error: give cloud file(s) or --bag FILE, not " << (f.bag.empty() ? "neither" : "both")
              << "\n";
    return kExitFailure;
  }
  if (!f.topic.empty() && f.bag.empty()) {
    std::cerr << "pbd perceive: error: --topic " << f.topic << " needs --bag FILE\n";
    return kExitFailure;
  }
  const std::vector<std::string> inputs = f.bag.empty() ? f.clouds : std::vector<std::string>{f.bag};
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
    if (f.json) {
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
      nlohmann::json lms = nlohmann::json::array();
      for (const auto& o : r.objects) {
        lms.push_back({{"name", o.landmark.name},
                       {"type", "object"},
                       {"pose", poseJson(o.landmark.pose)},
                       {"dimensions", vecJson(o.landmark.dimensions)},
                       {"model_points", o.landmark.points.size()},
                       {"cloud_points", o.source_points}});
      }
      j["landmarks"] = lms;
      j["timings_ms"] = {{"load", load_ms},         {"crop", r.timings.crop_ms},     {"plane", r.timings.plane_ms},
                         {"voxel", r.timings.voxel_ms}, {"cluster", r.timings.cluster_ms}, {"boxes", r.timings.boxes_ms},
                         {"segmentation_total", r.timings.total_ms}};
      all.push_back(j);
    } else {
      std::printf("%s: %zu points (%zu finite), frame %s\n", path.c_str(), r.input_points, r.finite_points,
                  r.frame.c_str());
      std::printf("  table: normal (%.3f, %.3f, %.3f), offset %.3f m, %zu inliers, polygon of %zu vertices\n",
                  r.table.normal.x(), r.table.normal.y(), r.table.normal.z(), r.table.offset, r.table.inliers,
                  r.table.polygon.size());
      std::printf("  %zu object landmark(s):\n", r.objects.size());
      for (const auto& o : r.objects) {
        const auto& l = o.landmark;
        std::printf("    %-9s size %.3f x %.3f x %.3f m  %s  (%zu model points)\n", l.name.c_str(), l.dimensions.x(),
                    l.dimensions.y(), l.dimensions.z(), formatPose(l.pose).c_str(), l.points.size());
      }
      std::printf("  load %.1f ms, segmentation %.1f ms\n", load_ms, r.timings.total_ms);
    }
  }
  if (f.json) std::cout << (all.size() == 1 ? all[0] : all).dump(2) << "\n";
  return failures ? kExitFailure : kExitOk;
}

}  // namespace

void registerPerceiveCommand(CLI::App& app) {
  auto flags = std::make_shared<PerceiveFlags>();
  auto* cmd = app.add_subcommand("perceive", "Segment a cloud: the table plane and one object landmark per cluster");
  cmd->add_option("CLOUD", flags->clouds, "Cloud file(s): .pcd, .ply, or a 16-bit depth .png (mm)");
  cmd->add_option("--bag", flags->bag, "Read the cloud from this rosbag (sensor_msgs/PointCloud2) instead");
  cmd->add_option("--topic", flags->topic, "With --bag: the PointCloud2 topic (default: the bag's only one)");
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
