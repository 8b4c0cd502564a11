// `pbd perceive-markers`, `pbd dataset markers`, `pbd eval-markers`, `pbd bench markers`:
// AprilTag marker landmarks (perception/markers.h) and their evaluation.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "commands.h"
#include "pbd/perception/marker_dataset.h"
#include "pbd/perception/markers.h"
#include "pbd/sim/marker_views.h"
#ifdef PBD_WITH_BENCH_MARKERS
#include "markers_bench.h"
#endif

namespace pbd::cli {
namespace {

[[noreturn]] void fail(const std::string& command, const std::string& message) {
  std::cerr << "pbd " << command << ": error: " << message << "\n";
  throw CLI::RuntimeError(kExitFailure);
}

// "x,y,z,qx,qy,qz,qw" -> pose.
Status parseCameraPose(const std::string& text, Pose* pose) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      return Status::Error("--camera-pose: '" + tok + "' is not a number");
    }
  }
  if (v.size() != 7) return Status::Error("--camera-pose wants 7 comma-separated numbers x,y,z,qx,qy,qz,qw");
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!isValidQuaternion(q)) return Status::Error("--camera-pose: the quaternion is not of unit length");
  *pose = poseFromPositionQuaternion({v[0], v[1], v[2]}, q);
  return Status::Ok();
}

// "3=0.05,7=0.2" -> per-id sizes.
Status parseTagSizes(const std::string& text, std::map<int, double>* sizes) {
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    try {
      if (eq == std::string::npos) throw std::invalid_argument(item);
      (*sizes)[std::stoi(item.substr(0, eq))] = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      return Status::Error("--tag-sizes: '" + item + "' is not ID=METRES");
    }
  }
  return Status::Ok();
}

nlohmann::json poseJson(const Pose& p) {
  const PositionQuaternion pq = toPositionQuaternion(p);
  return {{"position", {pq.position.x(), pq.position.y(), pq.position.z()}},
          {"orientation_xyzw", {pq.orientation.x(), pq.orientation.y(), pq.orientation.z(), pq.orientation.w()}}};
}

std::string fixed(double v, int precision) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

// Detector settings shared by perceive-markers and eval-markers.
struct DetectorFlags {
  std::vector<std::string> families;
  double tag_size = perception::MarkerDetectorOptions{}.default_tag_size_m;
  std::string tag_sizes;
  double decimate = perception::MarkerDetectorOptions{}.quad_decimate;
  double min_margin = perception::MarkerDetectorOptions{}.min_decision_margin;
  double max_reprojection = perception::MarkerDetectorOptions{}.max_reprojection_error_px;
  bool no_depth_refinement = false;
  bool rotation_from_depth = false;

  void add(CLI::App* app) {
    app->add_option("--family", families, "Tag family (repeatable; default tag36h11)");
    app->add_option("--tag-size", tag_size, "Edge of the black border square, metres, for every id")->capture_default_str();
    app->add_option("--tag-sizes", tag_sizes, "Per-id sizes: ID=METRES,ID=METRES,...");
    app->add_option("--decimate", decimate, "apriltag quad_decimate (1 finds smaller tags, slower)")->capture_default_str();
    app->add_option("--min-margin", min_margin, "Drop tags with a lower decision margin")->capture_default_str();
    app->add_option("--max-reprojection", max_reprojection, "Drop tags with a larger RMS reprojection error (px)")
        ->capture_default_str();
    app->add_flag("--no-depth-refinement", no_depth_refinement, "Pose from the corners only");
    app->add_flag("--rotation-from-depth", rotation_from_depth,
                  "Take the tag's rotation from the depth plane too (default: distance only)");
  }
  Status options(perception::MarkerDetectorOptions* o) const {
    if (!families.empty()) o->families = families;
    o->default_tag_size_m = tag_size;
    if (!tag_sizes.empty())
      if (Status s = parseTagSizes(tag_sizes, &o->tag_sizes_m); !s) return s;
    o->quad_decimate = decimate;
    o->min_decision_margin = min_margin;
    o->max_reprojection_error_px = max_reprojection;
    o->refine_with_depth = !no_depth_refinement;
    o->rotation_from_depth = rotation_from_depth;
    return Status::Ok();
  }
};

CLI::App* subcommandOrAdd(CLI::App& parent, const std::string& name, const std::string& description) {
  for (CLI::App* s : parent.get_subcommands([](CLI::App*) { return true; }))
    if (s->get_name() == name) return s;
  CLI::App* s = parent.add_subcommand(name, description);
  s->require_subcommand(1);
  return s;
}

void registerPerceiveMarkers(CLI::App& app) {
  auto* cmd = app.add_subcommand("perceive-markers", "Detect AprilTag marker landmarks in an image (and registered depth)");
  struct Args {
    std::string image, depth, intrinsics, camera_pose;
    bool json = false;
    DetectorFlags flags;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--image", args->image, "Colour or grey image (PNG, JPG, ...)")->required();
  cmd->add_option("--depth", args->depth, "Depth registered to the image: 16-bit PNG in millimetres");
  cmd->add_option("--intrinsics", args->intrinsics, "Camera intrinsics: pbd JSON or ROS camera_info YAML")->required();
  cmd->add_option("--camera-pose", args->camera_pose,
                  "Camera pose in the base frame x,y,z,qx,qy,qz,qw (default: identity, poses in the camera frame)");
  cmd->add_flag("--json", args->json, "Print JSON");
  args->flags.add(cmd);
  cmd->callback([args] {
    const char* name = "perceive-markers";
    perception::MarkerDetectorOptions opt;
    if (Status s = args->flags.options(&opt); !s) fail(name, s.message());
    const bool in_base = !args->camera_pose.empty();
    if (in_base)
      if (Status s = parseCameraPose(args->camera_pose, &opt.base_T_camera); !s) fail(name, s.message());
    perception::CameraIntrinsics k;
    if (Status s = perception::loadIntrinsics(args->intrinsics, &k); !s) fail(name, s.message());
    perception::Image image;
    if (Status s = perception::readImage(args->image, false, &image); !s) fail(name, s.message());
    perception::DepthImage depth;
    if (!args->depth.empty())
      if (Status s = perception::readDepthPng(args->depth, &depth); !s) fail(name, s.message());
    if (!args->depth.empty() && (depth.width != image.width || depth.height != image.height))
      fail(name, "image '" + args->image + "' is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                     " but depth '" + args->depth + "' is " + std::to_string(depth.width) + "x" +
                     std::to_string(depth.height) + ": the depth must be registered to the image");
    if (k.width != image.width || k.height != image.height)
      fail(name, "image '" + args->image + "' is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                     " but intrinsics '" + args->intrinsics + "' are for " + std::to_string(k.width) + "x" +
                     std::to_string(k.height));
    std::unique_ptr<perception::MarkerDetector> det;
    if (Status s = perception::MarkerDetector::Create(opt, &det); !s) fail(name, s.message());
    perception::MarkerDetectionResult res;
    if (Status s = det->detect(image, k, args->depth.empty() ? nullptr : &depth, &res); !s) fail(name, s.message());
    const std::string frame = in_base ? "base_link" : "camera";
    const auto landmarks = perception::markerLandmarks(res);
    if (args->json) {
      nlohmann::json lj = nlohmann::json::array(), dj = nlohmann::json::array();
      for (const auto& l : landmarks)
        lj.push_back({{"name", l.name}, {"type", "marker"}, {"marker_id", l.marker_id}, {"frame", frame}, {"pose", poseJson(l.pose)}});
      for (const auto& d : res.detections) {
        nlohmann::json corners = nlohmann::json::array();
        for (const auto& c : d.corners) corners.push_back({c.x(), c.y()});
        nlohmann::json e = {{"family", d.family},
                            {"id", d.id},
                            {"kept", d.kept},
                            {"drop_reason", d.drop_reason},
                            {"hamming", d.hamming},
                            {"decision_margin", d.decision_margin},
                            {"corners_px", corners},
                            {"tag_size_m", d.tag_size_m},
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
      const nlohmann::json out = {{"image", args->image}, {"depth", args->depth},      {"frame", frame},
                                  {"landmarks", lj},      {"detections", dj},          {"detect_ms", res.detect_ms},
                                  {"pose_ms", res.pose_ms}};
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << landmarks.size() << " marker landmark(s) in '" << args->image << "' (poses in " << frame << "; "
              << res.detections.size() << " tag(s) decoded, apriltag " << fixed(res.detect_ms, 1) << " ms)\n";
    for (const auto& d : res.detections) {
      if (d.kept) {
        std::cout << "  " << perception::markerLandmarkName(d.id) << "  marker id " << d.id << " (" << d.family << ")  "
                  << formatPose(d.base_T_tag) << "\n      margin " << fixed(d.decision_margin, 1) << ", reprojection "
                  << fixed(d.reprojection_error_px, 2) << " px (other solution " << fixed(d.alternative_reprojection_error_px, 2)
                  << " px), "
                  << (d.depth_refined ? "depth-refined (" + std::to_string(d.depth_pixels) + " px, plane rms " +
                                            fixed(d.depth_plane_rms_m * 1000.0, 1) + " mm)"
                                      : "corners only: " + d.depth_note)
                  << "\n";
      } else {
        std::cout << "  dropped id " << d.id << " (" << d.family << "): " << d.drop_reason << "\n";
      }
    }
  });
}

void registerDatasetMarkers(CLI::App& app) {
  CLI::App* group = subcommandOrAdd(app, "dataset", "Generate evaluation sets with ground truth");
  auto* cmd = group->add_subcommand("markers", "Simulated RGB-D frames of AprilTags with their true poses");
  struct Args {
    std::uint64_t seed = 1;
    int views = 100;
    std::string dir;
    sim::MarkerViewRanges ranges;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--seed", a->seed, "Random seed")->capture_default_str();
  cmd->add_option("--views", a->views, "Number of frames")->capture_default_str();
  cmd->add_option("--tag-size", a->ranges.tag_size_m, "Tag size (black border edge), metres")->capture_default_str();
  cmd->add_option("--min-distance", a->ranges.min_distance_m, "Metres")->capture_default_str();
  cmd->add_option("--max-distance", a->ranges.max_distance_m, "Metres")->capture_default_str();
  cmd->add_option("--min-tilt", a->ranges.min_tilt_deg, "Degrees")->capture_default_str();
  cmd->add_option("--max-tilt", a->ranges.max_tilt_deg, "Degrees")->capture_default_str();
  cmd->add_option("DIR", a->dir, "Output directory (created)")->required();
  cmd->callback([a] {
    const char* name = "dataset markers";
    if (a->views < 1) fail(name, "--views must be >= 1");
    if (Status s = sim::checkRanges(a->ranges); !s) fail(name, s.message());
    std::error_code ec;
    std::filesystem::create_directories(a->dir, ec);
    if (ec) fail(name, "cannot create '" + a->dir + "': " + ec.message());
    const sim::PinholeCamera cam;
    const sim::TagRenderOptions render;
    perception::MarkerDataset set;
    set.directory = a->dir;
    set.intrinsics.width = cam.width;
    set.intrinsics.height = cam.height;
    set.intrinsics.fx = cam.fx;
    set.intrinsics.fy = cam.fy;
    set.intrinsics.cx = cam.cx;
    set.intrinsics.cy = cam.cy;
    const nlohmann::json gen = {{"tool", "pbd dataset markers"},
                                {"seed", a->seed},
                                {"views", a->views},
                                {"family", a->ranges.family},
                                {"tag_size_m", a->ranges.tag_size_m},
                                {"distance_m", {a->ranges.min_distance_m, a->ranges.max_distance_m}},
                                {"tilt_deg", {a->ranges.min_tilt_deg, a->ranges.max_tilt_deg}},
                                {"render",
                                 {{"supersampling", render.supersampling},
                                  {"blur_sigma_px", render.blur_sigma_px},
                                  {"image_noise_sigma", render.image_noise_sigma},
                                  {"depth_noise", "Kinect v1: sigma(z)=0.0012+0.0019(z-0.4)^2 m (Nguyen et al. 2012), "
                                                  "correlated over " + fixed(render.depth_noise_correlation_px, 1) +
                                                      " px, 1/8 px disparity quantization, mm"}}}};
    set.generator_json = gen.dump();
    std::mt19937_64 rng(a->seed);
    for (int i = 0; i < a->views; ++i) {
      const sim::MarkerView view = sim::sampleMarkerView(cam, a->ranges, rng);
      sim::RenderedFrame f;
      if (Status s = sim::renderTags(cam, {view.tag}, render, rng(), &f); !s) fail(name, s.message());
      char stem[32];
      std::snprintf(stem, sizeof stem, "frame_%04d", i);
      perception::MarkerTruthFrame tf;
      tf.image = std::string(stem) + "_grey.png";
      tf.depth = std::string(stem) + "_depth.png";
      perception::Image image{f.width, f.height, 1, f.grey};
      perception::DepthImage depth{f.width, f.height, f.depth_m};
      if (Status s = perception::writeImage((std::filesystem::path(a->dir) / tf.image).string(), image); !s)
        fail(name, s.message());
      if (Status s = perception::writeDepthPng((std::filesystem::path(a->dir) / tf.depth).string(), depth); !s)
        fail(name, s.message());
      perception::MarkerTruthTag t;
      t.family = view.tag.family;
      t.id = view.tag.id;
      t.size_m = view.tag.size_m;
      t.camera_T_tag = view.tag.camera_T_tag;
      t.distance_m = view.distance_m;
      t.tilt_deg = view.tilt_deg;
      tf.tags.push_back(t);
      set.frames.push_back(tf);
      if ((i + 1) % 10 == 0 || i + 1 == a->views) std::cerr << "dataset markers: " << (i + 1) << "/" << a->views << " frames\n";
    }
    if (Status s = perception::writeMarkerDatasetIndex(set); !s) fail(name, s.message());
    std::cout << "wrote " << a->views << " frames to " << a->dir << " (intrinsics.json, truth.json)\n";
  });
}

void registerEvalMarkers(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval-markers", "Pose error and detection rate of marker landmarks on a generated set");
  struct Args {
    std::string dir;
    bool json = false;
    bool no_depth = false;
    DetectorFlags flags;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DIR", a->dir, "Directory written by `pbd dataset markers`")->required();
  cmd->add_flag("--json", a->json, "Print JSON");
  cmd->add_flag("--no-depth", a->no_depth, "Ignore the depth images");
  a->flags.add(cmd);
  cmd->callback([a] {
    const char* name = "eval-markers";
    perception::MarkerDataset set;
    if (Status s = perception::loadMarkerDataset(a->dir, &set); !s) fail(name, s.message());
    perception::MarkerDetectorOptions opt;
    if (Status s = a->flags.options(&opt); !s) fail(name, s.message());
    // The set knows its tag sizes: use them unless the user gave sizes.
    if (a->flags.tag_sizes.empty())
      for (const auto& f : set.frames)
        for (const auto& t : f.tags) opt.tag_sizes_m[t.id] = t.size_m;
    std::unique_ptr<perception::MarkerDetector> det;
    if (Status s = perception::MarkerDetector::Create(opt, &det); !s) fail(name, s.message());
    perception::MarkerEvalReport report;
    auto progress = [](int done, int total) {
      if (done % 20 == 0 || done == total) std::cerr << "eval-markers: " << done << "/" << total << " frames\n";
    };
    if (Status s = perception::evaluateMarkerDataset(set, det.get(), !a->no_depth, &report, progress); !s)
      fail(name, s.message());
    std::cout << (a->json ? perception::markerEvalReportJson(report) + "\n" : perception::markerEvalReportTable(report));
  });
}

#ifdef PBD_WITH_BENCH_MARKERS
void registerBenchMarkers(CLI::App& app) {
  CLI::App* bench = subcommandOrAdd(app, "bench", "Run a benchmark (prints a table, or JSON with --json)");
  auto* cmd = bench->add_subcommand("markers", "AprilTag detection ms/frame (one core) and pose error at 1 m");
  struct Args {
    bench::MarkersBenchOptions o;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_flag("--json", a->json, "Print JSON");
  cmd->add_option("--seed", a->o.seed)->capture_default_str();
  cmd->add_option("--timing-frames", a->o.timing_frames)->capture_default_str();
  cmd->add_option("--pose-frames", a->o.pose_frames)->capture_default_str();
  cmd->add_option("--distance", a->o.pose_distance_m, "Distance of the accuracy part, metres")->capture_default_str();
  cmd->add_option("--tag-size", a->o.tag_size_m)->capture_default_str();
  cmd->callback([a] {
    bench::MarkersBenchResult r;
    auto progress = [](const std::string& m) { std::cerr << "bench markers: " << m << "\n"; };
    if (Status s = bench::runMarkersBench(a->o, &r, progress); !s) fail("bench markers", s.message());
    std::cout << (a->json ? bench::markersBenchJson(a->o, r) + "\n" : bench::markersBenchTable(a->o, r));
  });
}
#endif

}  // namespace

void registerMarkerCommands(CLI::App& app) {
  registerPerceiveMarkers(app);
  registerDatasetMarkers(app);
  registerEvalMarkers(app);
#ifdef PBD_WITH_BENCH_MARKERS
  registerBenchMarkers(app);
#endif
}

}  // namespace pbd::cli
