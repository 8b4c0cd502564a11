// pbd_perception_bench: segmentation per 640x480 frame, ICP per object (pbd's planar
// point-to-plane, its steps in closed form and with Ceres, vs PCL's ICP and GICP), end to
// end per frame (with pbd's default ICP). CPU ms of one thread
// (one core), on a generated set (sim/, Kinect v1 noise). Not a test: it reports.
//   pbd_perception_bench [--views N] [--seed S] [--reps R] [--fine-model-grid G] [--no-ceres] [--json]
// --fine-model-grid G: SegmentationOptions::fine_model_grid (0: voxel models for every
// object, as before fine models); --no-ceres: skip pbd's ICP with Ceres steps (the slow
// row); --json: the table as JSON on stdout. pbd's ICP is timed as the executor runs it:
// each demonstrated object's model prepared once (perception::RefinementModel, its time
// the "model_preparation" row), then one refineLandmark call per object view.
#include <CLI/CLI.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "pbd/datasets/localization_eval.h"
#include "pbd/core/stopwatch.h"
#include "pbd/datasets/object_views.h"
#include "pbd/perception/cloud.h"
#include "pbd/perception/refinement.h"
#include "pbd/perception/segmentation.h"

namespace {

struct Series {
  std::vector<double> ms, pos, yaw;
  void print(const char* name) const {
    using pbd::datasets::percentile;
    std::printf("%-26s %5zu %9.2f %9.2f %10.2f %10.2f %9.2f\n", name, ms.size(), percentile(ms, 0.5), percentile(ms, 0.9),
                1000 * percentile(pos, 0.5), 1000 * percentile(pos, 0.9), percentile(yaw, 0.5));
  }
  nlohmann::json json() const {
    using pbd::datasets::percentile;
    nlohmann::json j = {{"count", ms.size()}, {"median_ms", percentile(ms, 0.5)}, {"p90_ms", percentile(ms, 0.9)}, {"max_ms", percentile(ms, 1.0)}};
    if (!pos.empty()) {
      j["median_position_error_m"] = percentile(pos, 0.5);
      j["p90_position_error_m"] = percentile(pos, 0.9);
    }
    if (!yaw.empty()) j["median_yaw_error_deg"] = percentile(yaw, 0.5);
    return j;
  }
};

pbd::Pose alignPcl(pcl::Registration<pcl::PointXYZ, pcl::PointXYZ>& reg, const std::vector<Eigen::Vector3f>& model,
                   const std::vector<Eigen::Vector3f>& target, const pbd::Pose& guess) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr src(new pcl::PointCloud<pcl::PointXYZ>), tgt(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : model) src->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  for (const auto& p : target) tgt->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  reg.setInputSource(src);
  reg.setInputTarget(tgt);
  reg.setMaxCorrespondenceDistance(0.03);
  reg.setMaximumIterations(30);
  reg.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> out;
  reg.align(out, guess.matrix().cast<float>());
  pbd::Pose P;
  P.matrix() = reg.getFinalTransformation().cast<double>();
  // Re-orthonormalize (float round-off).
  Eigen::Quaterniond q(P.linear());
  P.linear() = q.normalized().toRotationMatrix();
  return P;
}

}  // namespace

int main(int argc, char** argv) {
  int views = 24, reps = 5;
  std::uint64_t seed = 99;
  bool json = false, no_ceres = false;
  pbd::datasets::LocalizationEvalOptions opt;
  CLI::App app{"Segmentation, pbd's ICP against PCL's ICP and GICP, end to end, on a generated set",
               "pbd_perception_bench"};
  app.add_option("--views", views, "Generated views")->check(CLI::Range(2, 100000))->capture_default_str();
  app.add_option("--seed", seed, "Seed of the generated set")->capture_default_str();
  app.add_option("--reps", reps, "Segmentations per view (its time is their median)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--fine-model-grid", opt.segmentation.fine_model_grid,
                 "SegmentationOptions::fine_model_grid, m (0: voxel models)")
      ->capture_default_str();
  app.add_flag("--no-ceres", no_ceres, "Skip pbd's ICP with Ceres steps");
  app.add_flag("--json", json, "The table as JSON on stdout");
  CLI11_PARSE(app, argc, argv);
  if (std::string why; !opt.segmentation.IsValid(&why)) {
    std::fprintf(stderr, "pbd_perception_bench: %s\n", why.c_str());
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pbd-perception-bench-" + std::to_string(seed) + "-" + std::to_string(views));
  std::error_code ec;
  fs::remove_all(dir, ec);
  pbd::Status s = pbd::datasets::writeObjectViews(seed, views, dir.string());
  std::vector<pbd::datasets::GtView> gt;
  if (s.ok()) s = pbd::datasets::readGtViews(dir.string(), &gt);
  if (!s.ok()) {
    std::fprintf(stderr, "pbd_perception_bench: %s\n", s.message().c_str());
    return 1;
  }
  struct Demo {
    pbd::perception::ObjectCluster c;
    pbd::Pose X;
    double height;
    pbd::perception::RefinementModel model;  // prepared once, as the executor caches it
  };
  std::map<std::string, std::map<std::string, Demo>> demos;
  Series seg, load, prep, box, ours, ours_ceres, icp, gicp, e2e;
  pbd::perception::RefinementOptions ceres_opt = opt.refinement;
  ceres_opt.solver = pbd::perception::RefinementOptions::Solver::kCeres;
  const bool tty = isatty(fileno(stderr));
  for (const auto& v : gt) {
    // Progress: a rewritten line on a terminal, otherwise a line every 10 views.
    const std::size_t done = static_cast<std::size_t>(&v - gt.data());
    if (tty) std::fprintf(stderr, "\r[%zu/%zu] %s", done + 1, gt.size(), v.name.c_str());
    else if (done % 10 == 0) std::fprintf(stderr, "pbd_perception_bench: [%zu/%zu] %s\n", done + 1, gt.size(), v.name.c_str());
    double t0 = pbd::threadCpuMs();
    pbd::perception::PointCloud cloud;
    if (!pbd::perception::loadPcd(v.cloud_path, &cloud).ok()) return 1;
    const double load_ms = pbd::threadCpuMs() - t0;
    load.ms.push_back(load_ms);
    pbd::perception::SegmentationResult r;
    std::vector<double> seg_ms;
    for (int k = 0; k < reps; ++k) {
      t0 = pbd::threadCpuMs();
      r = pbd::perception::segmentTabletop(cloud, v.T_base_camera, opt.segmentation, v.name);
      seg_ms.push_back(pbd::threadCpuMs() - t0);
    }
    seg.ms.push_back(pbd::datasets::percentile(seg_ms, 0.5));
    if (!r.status.ok()) continue;
    double frame_ms = load_ms + seg.ms.back();
    const bool is_demo = v.name == v.demonstration_view;
    for (const auto& o : v.objects) {
      // Association as in eval-localization: the landmark whose centre is on the object.
      int best = -1;
      double bd = 1e9;
      for (std::size_t l = 0; l < r.objects.size(); ++l) {
        const Eigen::Vector3d p = o.pose.inverse() * r.objects[l].landmark.pose.translation();
        const double d = std::hypot(p.x(), p.y());
        if (d < bd && d < 0.5 * std::hypot(o.size.x(), o.size.y()) + 0.02) bd = d, best = static_cast<int>(l);
      }
      if (best < 0 || o.visible_pixels < opt.min_visible_pixels) continue;
      const auto& c = r.objects[best];
      const double height = r.table.normal.dot(c.landmark.pose.translation()) + r.table.offset;
      if (is_demo) {
        t0 = pbd::threadCpuMs();
        pbd::perception::RefinementModel model = pbd::perception::RefinementModel::prepare(c.landmark, opt.refinement);
        prep.ms.push_back(pbd::threadCpuMs() - t0);
        demos[v.name][o.id] = Demo{c, o.pose.inverse() * c.landmark.pose, height, model};
        continue;
      }
      auto g = demos.find(v.demonstration_view);
      if (g == demos.end() || !g->second.count(o.id)) continue;
      const Demo& d = g->second.at(o.id);
      double pos, yaw;
      pbd::datasets::landmarkError(c.landmark.pose, o, d.X, &pos, &yaw);
      box.ms.push_back(0), box.pos.push_back(pos);
      if (yaw >= 0) box.yaw.push_back(yaw);
      // One aligner's run: its CPU time and its pose's error against the truth.
      const auto timeAndScore = [&](Series* series, auto&& align) {
        const double start = pbd::threadCpuMs();
        const pbd::Pose P = align();
        series->ms.push_back(pbd::threadCpuMs() - start);
        pbd::datasets::landmarkError(P, o, d.X, &pos, &yaw);
        series->pos.push_back(pos);
        if (yaw >= 0) series->yaw.push_back(yaw);
      };
      const auto refineWith = [&](const pbd::perception::RefinementOptions& options) {
        return pbd::perception::refineLandmark(d.model, d.c.landmark, c.landmark.pose, c.landmark.dimensions, c.points,
                                               r.table.normal, r.table.offset, d.height, options)
            .pose;
      };
      timeAndScore(&ours, [&] { return refineWith(opt.refinement); });
      frame_ms += ours.ms.back();
      // The same ICP with Ceres solving each iteration's step (the solver before).
      // (The model prepared for opt.refinement is shaped as ceres_opt would shape it: only
      // the solver differs.)
      if (!no_ceres) timeAndScore(&ours_ceres, [&] { return refineWith(ceres_opt); });
      // PCL, from the same starting guess (the box now at the demonstration height;
      // PCL has no yaw hypotheses).
      pbd::Pose guess = c.landmark.pose;
      guess.translation() += (d.height - (r.table.normal.dot(guess.translation()) + r.table.offset)) * r.table.normal;
      pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> pcl_icp;
      timeAndScore(&icp, [&] { return alignPcl(pcl_icp, d.c.landmark.points, c.points, guess); });
      pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> pcl_gicp;
      timeAndScore(&gicp, [&] { return alignPcl(pcl_gicp, d.c.landmark.points, c.points, guess); });
    }
    e2e.ms.push_back(frame_ms);
  }
  if (tty) std::fprintf(stderr, "\n");
  fs::remove_all(dir, ec);
  const std::pair<const char*, const Series*> rows[] = {
      {"load PCD (compressed)", &load}, {"segmentation / frame", &seg}, {"pbd ICP model preparation", &prep},
      {"box centre (paper)", &box},
      {"pbd ICP (planar, GN)", &ours}, {"pbd ICP (planar, Ceres)", &ours_ceres}, {"PCL ICP (point-to-point)", &icp},
      {"PCL GICP", &gicp}, {"end to end / frame", &e2e}};
  const char* keys[] = {"load", "segmentation", "model_preparation", "box_center", "pbd_icp", "pbd_icp_ceres", "pcl_icp", "pcl_gicp", "end_to_end"};
  if (json) {
    nlohmann::json j = {{"views", gt.size()},
                        {"seed", seed},
                        {"reps", reps},
                        {"fine_model_grid_m", opt.segmentation.fine_model_grid},
                        {"unit", "CPU ms of one thread"}};
    for (std::size_t k = 0; k < std::size(rows); ++k) j[keys[k]] = rows[k].second->json();
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("pbd perception benchmark: %zu generated 640x480 views (seed %llu), CPU ms on one core\n", gt.size(),
              static_cast<unsigned long long>(seed));
  std::printf("%-26s %5s %9s %9s %10s %10s %9s\n", "", "n", "median ms", "p90 ms", "med pos mm", "p90 pos mm", "med yaw");
  for (const auto& [name, series] : rows) series->print(name);
  return 0;
}
