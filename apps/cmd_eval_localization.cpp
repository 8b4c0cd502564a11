// `pbd eval-localization DIR [--json]`: landmark localization, box centre (the paper) vs ICP.
// With --bop DIR or --views FILE instead: recorded views with ground-truth poses
// (cmd_eval_localization_bop.cpp). The generated views' clouds are the files the ground-truth JSONs name ("cloud"): PCD, or rosbag
// (.bag, a recorded sensor_msgs/PointCloud2, read through the ROS bridge when built).
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <string>

#include "cmd_eval_localization_bop.h"
#include "commands.h"
#include "perception_cli.h"
#include "shard.h"
#include "pbd/datasets/localization_eval.h"
#include "pbd/perception/cloud.h"
#include "pbd/ros/config.h"
#if PBD_HAVE_ROS
#include "pbd/ros/bag.h"
#endif

namespace pbd::cli {

namespace {

// The --icp-* options of the refinement (perception/refinement.h), defaults shown.
void addIcpFlags(CLI::App* cmd, perception::RefinementOptions* icp) {
  cmd->add_option("--icp-normal-radius", icp->normal_radius, "ICP: PCA radius of model and target normals, m")
      ->capture_default_str();
  cmd->add_option("--icp-max-model-points", icp->max_model_points,
                  "ICP: model points used (a stride subsample above this; side-face and border points are kept too)")
      ->capture_default_str();
  cmd->add_option("--icp-max-constraining-points", icp->max_constraining_points,
                  "ICP: at most this many of the kept side-face and border points (0: all)")
      ->capture_default_str();
  cmd->add_option("--icp-final-distance", icp->final_correspondence_distance,
                  "ICP: the last (smallest) correspondence distance, m")
      ->capture_default_str();
  cmd->add_option("--icp-solver", icp->solver, "ICP: planar step solver")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, perception::RefinementOptions::Solver>{
              {"gauss-newton", perception::RefinementOptions::Solver::kGaussNewton},
              {"ceres", perception::RefinementOptions::Solver::kCeres}},
          CLI::ignore_case))
      ->default_str("gauss-newton");
  cmd->add_option("--icp-solver-iterations", icp->solver_iterations,
                  "ICP: solver steps per ICP iteration (correspondences fixed)")
      ->capture_default_str();
  cmd->add_option("--icp-solver-step-tolerance", icp->solver_step_tolerance,
                  "ICP: solver steps of one iteration stop once a step moves the model by less than this, m (0: all steps)")
      ->capture_default_str();
  cmd->add_flag("--icp-coarse-subsample", icp->coarse_subsample,
                "ICP: only the fitness subsample at the coarse correspondence distances (faster, less accurate)");
  cmd->add_option("--icp-coarse-convergence", icp->coarse_convergence_displacement,
                  "ICP: convergence displacement above the final distance, m (0: as at the final one)")
      ->capture_default_str();
  cmd->add_option("--icp-coarse-max-iterations", icp->coarse_max_iterations,
                  "ICP: at most this many iterations at each distance above the final one (0: no limit)")
      ->capture_default_str();
  cmd->add_option("--icp-prune-margin", icp->prune_fitness_margin,
                  "ICP: hypotheses whose fit after the coarse distances is this far below the best's stop there (0: none)")
      ->capture_default_str();
  cmd->add_option("--icp-round-tolerance", icp->round_axis_tolerance,
                  "ICP: a model is round (one yaw hypothesis solved, the turn about its axis free) when its side "
                  "normals meet one vertical axis within this fraction of their distance from it (0: none is)")
      ->capture_default_str();
  cmd->add_option("--icp-screen-margin", icp->screen_fitness_margin,
                  "ICP: yaw hypotheses whose starting fitness is this far below the best start get no ICP (0: all do)")
      ->capture_default_str();
  cmd->add_option("--icp-top-view-tolerance", icp->top_view_tolerance,
                  "ICP: height difference up to which the model's and the cluster's top views agree in a cell, m")
      ->capture_default_str();
  cmd->add_flag("--icp-turn-cue", icp->turn_cue.enabled,
                "ICP: a second look at fits a half turn apart by a finer top view (perception/turn_cue.h; off by default)");
  cmd->add_option("--icp-turn-cue-tolerance", icp->turn_cue.height_tolerance,
                  "ICP turn cue: height difference up to which two top views agree in a cell, m")
      ->capture_default_str();
  cmd->add_option("--icp-turn-cue-margin", icp->turn_cue.margin,
                  "ICP turn cue: a fit a half turn away replaces the best when it agrees better by more than this")
      ->capture_default_str();
  cmd->add_option("--icp-turn-cue-offset-factor", icp->turn_cue.max_offset_factor,
                  "ICP turn cue: also fits up to this times the max_offset guard from the box found now")
      ->capture_default_str();
  cmd->add_option("--icp-agreement-tolerance", icp->agreement_tolerance,
                  "ICP: top-view agreements closer than this count as equal (then the fitness decides)")
      ->capture_default_str();
}

// Reads a view's cloud: a PCD, or a rosbag's PointCloud2 on `topic` (the bag's only one when
// empty) through the ROS bridge when built.
std::function<Status(const std::string&, perception::PointCloud*)> cloudLoader(const std::string& topic) {
  return [topic](const std::string& path, perception::PointCloud* cloud) -> Status {
    if (std::filesystem::path(path).extension() != ".bag") return perception::loadPcd(path, cloud);
#if PBD_HAVE_ROS
    ros::BagCloudOptions bo;
    bo.topic = topic;
    return ros::readBagCloud(path, bo, cloud);
#else
    (void)cloud;
    return Status::Error(path + ": this pbd was built without ROS (PBD_WITH_ROS), so it cannot read rosbags");
#endif
  };
}

// The --json report of a generated set (and the data of a shard's partial).
nlohmann::json reportJson(const std::string& dir, const datasets::LocalizationReport& r, bool full, bool with_records) {
  nlohmann::json j;
  j["directory"] = dir;
  j["views"] = r.views;
  j["groups"] = r.groups;
  j["object_views_scored"] = r.icp.count;
  j["objects_present"] = r.objects_present;
  j["objects_found"] = r.objects_found;
  j["false_landmarks"] = r.false_landmarks;
  j["tall_objects_present"] = r.tall_present;
  j["tall_objects_found"] = r.tall_found;
  j["tall_detection_rate"] = r.tallDetectionRate();
  j["box_center"] = errorStatsJson(r.box_center, r.detectionRate());
  j["icp"] = errorStatsJson(r.icp, r.detectionRate());
  j["icp"]["refinements"] = r.refinements;
  j["icp"]["rejected"] = r.refinements_rejected;
  j["icp"]["rejected_far"] = r.refinements_rejected_far;
  j["icp"]["mode"] = full ? "6dof" : "planar";
  j["median_icp_ms"] = r.median_icp_ms;
  j["p90_icp_ms"] = r.p90_icp_ms;
  j["max_icp_ms"] = r.max_icp_ms;
  j["median_model_ms"] = r.median_model_ms;
  j["max_model_ms"] = r.max_model_ms;
  j["median_segmentation_ms"] = r.median_segmentation_ms;
  if (with_records) {
    nlohmann::json recs = nlohmann::json::array();
    for (const auto& x : r.records)
      recs.push_back({{"view", x.view}, {"object", x.object}, {"kind", x.kind},
                      {"box_position_error_m", x.box_position_error}, {"icp_position_error_m", x.icp_position_error},
                      {"box_yaw_error_deg", x.box_yaw_error_deg}, {"icp_yaw_error_deg", x.icp_yaw_error_deg},
                      {"box_yaw_signed_deg", x.box_yaw_signed_deg}, {"icp_yaw_signed_deg", x.icp_yaw_signed_deg},
                      {"refined", x.refined}, {"fitness", x.fitness}, {"initial_fitness", x.initial_fitness},
                      {"icp_ms", x.icp_ms}, {"yaw_symmetry", x.yaw_symmetry},
                      {"viewpoint_change_deg", x.viewpoint_change_deg}, {"object_turn_deg", x.object_turn_deg},
                      {"iterations", x.iterations}, {"hypotheses", x.hypotheses},
                      {"best_hypothesis", x.best_hypothesis}, {"correspondences", x.correspondences},
                      {"icp_offset_m", x.icp_offset}, {"far_hypotheses", x.far_hypotheses},
                      {"rejected_far", x.rejected_far}});
    j["records"] = recs;
  }
  return j;
}

// The table printed without --json.
void printReport(const std::string& dir, const datasets::LocalizationReport& r, bool full, bool no_icp) {
  std::printf("%s: %d views in %d groups; %d object views scored (demonstration -> later views)\n", dir.c_str(),
              r.views, r.groups, r.icp.count);
  std::printf("detection: %d / %d objects found (%.1f%%), objects >= 4 cm tall %d / %d (%.1f%%), %d false landmarks\n",
              r.objects_found, r.objects_present, 100 * r.detectionRate(), r.tall_found, r.tall_present,
              100 * r.tallDetectionRate(), r.false_landmarks);
  if (no_icp) {
    std::printf("(--no-icp: no localization errors) segmentation median %.1f ms per frame\n", r.median_segmentation_ms);
    return;
  }
  std::printf("%-22s %12s %12s\n", "", "box centre", full ? "ICP (6-DoF)" : "ICP (planar)");
  std::printf("%-22s %12.2f %12.2f\n", "median position (mm)", 1000 * r.box_center.median_position, 1000 * r.icp.median_position);
  std::printf("%-22s %12.2f %12.2f\n", "p90 position (mm)", 1000 * r.box_center.p90_position, 1000 * r.icp.p90_position);
  std::printf("%-22s %12.2f %12.2f\n", "max position (mm)", 1000 * r.box_center.max_position, 1000 * r.icp.max_position);
  std::printf("%-22s %12.2f %12.2f\n", "median yaw (deg)", r.box_center.median_yaw_deg, r.icp.median_yaw_deg);
  std::printf("%-22s %12.2f %12.2f\n", "p90 yaw (deg)", r.box_center.p90_yaw_deg, r.icp.p90_yaw_deg);
  std::printf("%-22s %12.2f %12.2f\n", "max yaw (deg)", r.box_center.max_yaw_deg, r.icp.max_yaw_deg);
  std::printf("ICP: %d refinements, %d rejected (%d of them moved beyond max_offset); %.1f ms per object (median; p90 %.1f, max %.1f); segmentation median %.1f ms per frame\n",
              r.refinements, r.refinements_rejected, r.refinements_rejected_far, r.median_icp_ms, r.p90_icp_ms,
              r.max_icp_ms, r.median_segmentation_ms);
}

}  // namespace

void registerEvalLocalizationCommand(CLI::App& app) {
  struct Flags {
    std::string dir;
    bool json = false, full = false, records = false, no_icp = false;
    std::string topic;
    std::string split_method;
    double fine_model_grid = -1;
    perception::RefinementOptions icp;
    BopEvalFlags recorded;
    Shard shard;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = app.add_subcommand("eval-localization",
                                 "Landmark position/yaw error on a generated set (DIR) or on recorded views with "
                                 "ground-truth poses (--bop, --views): box centre (paper) vs ICP-refined");
  cmd->add_option("DIR", f->dir,
                  "Directory written by `pbd dataset objects` (or of the same ground-truth JSONs naming .bag clouds)");
  addBopEvalFlags(cmd, &f->recorded);
  cmd->add_flag("--json", f->json, "Print JSON");
  cmd->add_flag("--full-6dof", f->full, "ICP over all 6 degrees of freedom instead of table-constrained x, y, yaw");
  cmd->add_flag("--records", f->records, "Include every object view's errors in the JSON");
  addSplitMethodFlag(cmd, &f->split_method);
  addFineModelFlag(cmd, &f->fine_model_grid);
  addIcpFlags(cmd, &f->icp);
  cmd->add_flag("--no-icp", f->no_icp, "Segmentation and detection only (no ICP, no error statistics)");
  cmd->add_option("--topic", f->topic,
                  "PointCloud2 topic of views whose cloud is a rosbag (.bag); default: the bag's only one");
  addShardFlag(cmd, &f->shard, "groups (a demonstration view and its later views)");
  cmd->callback([f, cmd] {
    if (bopEvalRequested(f->recorded)) {
      if (!f->dir.empty()) {
        std::cerr << "pbd eval-localization: error: give DIR (a generated set) or --bop/--views, not both\n";
        throw CLI::RuntimeError(kExitFailure);
      }
      if (f->shard.sharded()) {
        std::cerr << "pbd eval-localization: error: --shard splits a generated set (DIR); --bop/--views runs whole\n";
        throw CLI::RuntimeError(kExitFailure);
      }
      perception::SegmentationOptions seg = datasets::recordedViewSegmentation();
      applySplitMethod(f->split_method, &seg);
      applyFineModel(f->fine_model_grid, &seg);
      perception::RefinementOptions icp = f->icp;
      icp.planar = !f->full;
      f->recorded.records = f->records;
      runBopEval(f->recorded, f->json, f->no_icp, icp, seg);
      return;
    }
    if (f->dir.empty()) {
      std::cerr << "pbd eval-localization: error: DIR (a generated set), --bop DIR or --views FILE is required\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    datasets::LocalizationEvalOptions opt;
    opt.refinement = f->icp;
    opt.refinement.planar = !f->full;
    opt.load_cloud = cloudLoader(f->topic);
    applySplitMethod(f->split_method, &opt.segmentation);
    applyFineModel(f->fine_model_grid, &opt.segmentation);
    opt.refine = !f->no_icp;
    int groups = 0;  // of the whole set, for a shard's partial
    if (f->shard.sharded())
      opt.keep_group = [f, &groups](int g, int n) { return groups = n, shardRange(n, f->shard).contains(g); };
    datasets::LocalizationReport r;
    const Status s = datasets::evaluateLocalization(f->dir, opt, &r, [](int d, int t, const std::string& w) {
      printProgress("pbd eval-localization", d, t, w);
    });
    if (!s.ok()) {
      std::cerr << "pbd eval-localization: error: " << s.message() << "\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    if (f->json || f->shard.sharded()) {
      nlohmann::json j = reportJson(f->dir, r, f->full, f->records || f->shard.sharded());
      if (f->shard.sharded()) j = partialJson("eval-localization", f->shard, groups, shardConfig(*cmd), j);
      std::cout << j.dump(2) << "\n";
      return;
    }
    printReport(f->dir, r, f->full, f->no_icp);
  });
}

}  // namespace pbd::cli
