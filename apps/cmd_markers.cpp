// `pbd dataset markers`, `pbd eval-markers`, `pbd bench markers`:
// AprilTag marker landmarks (perception/markers.h) and their evaluation. Markers in a
// frame of one's own: `pbd perceive --image` (cmd_perceive.cpp).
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
#include "perception_cli.h"
#include "pbd/core/format.h"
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

CLI::App* subcommandOrAdd(CLI::App& parent, const std::string& name, const std::string& description) {
  for (CLI::App* s : parent.get_subcommands([](CLI::App*) { return true; }))
    if (s->get_name() == name) return s;
  CLI::App* s = parent.add_subcommand(name, description);
  s->require_subcommand(1);
  return s;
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
  cmd->add_option("--placement", a->ranges.placement,
                  "What the tags lie on: board, table, object (top or side face of a box on a table), mixed")
      ->capture_default_str();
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
                                {"placement", a->ranges.placement},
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
      if (Status s = sim::renderScene(cam, sim::markerViewScene(view), render, rng(), &f); !s) fail(name, s.message());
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
      t.placement = view.placement;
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
    MarkerFlags flags;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DIR", a->dir, "Directory written by `pbd dataset markers`")->required();
  cmd->add_flag("--json", a->json, "Print JSON");
  cmd->add_flag("--no-depth", a->no_depth, "Ignore the depth images");
  addMarkerFlags(cmd, &a->flags);
  cmd->callback([a] {
    const char* name = "eval-markers";
    perception::MarkerDataset set;
    if (Status s = perception::loadMarkerDataset(a->dir, &set); !s) fail(name, s.message());
    perception::MarkerDetectorOptions opt;
    if (Status s = markerOptionsFromFlags(a->flags, &opt); !s) fail(name, s.message());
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
  registerDatasetMarkers(app);
  registerEvalMarkers(app);
#ifdef PBD_WITH_BENCH_MARKERS
  registerBenchMarkers(app);
#endif
}

}  // namespace pbd::cli
