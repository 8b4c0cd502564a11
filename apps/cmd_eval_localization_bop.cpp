// `pbd eval-localization --bop DIR [--scenes ...] [--json] [--svg FILE]` (and --views FILE):
// object landmarks on recorded views with ground-truth poses (datasets/bop_eval.h).
#include "cmd_eval_localization_bop.h"

#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "perception_cli.h"
#include "pbd/datasets/bop_eval_svg.h"
#include "pbd/datasets/recorded_views.h"

namespace pbd::cli {
namespace {

nlohmann::json spreadJson(const datasets::SpreadStats& s) {
  return {{"count", s.count},
          {"yaw_count", s.yaw_count},
          {"median_position_m", s.median_position},
          {"p90_position_m", s.p90_position},
          {"median_yaw_deg", s.median_yaw_deg},
          {"p90_yaw_deg", s.p90_yaw_deg}};
}

nlohmann::json reportJson(const BopEvalFlags& f, const datasets::BopEvalOptions& opt, const datasets::BopEvalReport& r) {
  nlohmann::json j;
  j["dataset"] = f.bop.empty() ? f.views : f.bop;
  j["images"] = f.images;
  j["views"] = r.views;
  j["views_without_table"] = r.views_without_table;
  j["instances_present"] = r.present;
  j["found_alone"] = r.found_alone;
  j["found_merged"] = r.found_merged;
  j["missed"] = r.present - r.found_alone - r.found_merged;
  j["false_landmarks"] = r.false_landmarks;
  j["tall_present"] = r.tall_present;
  j["tall_found"] = r.tall_found;
  j["min_visible_fraction"] = opt.min_visible_fraction;
  j["demonstration_every"] = opt.demonstration_every;
  j["median_segmentation_ms"] = r.median_segmentation_ms;
  j["median_icp_ms"] = r.median_icp_ms;
  j["cpu_seconds"] = r.cpu_seconds;
  nlohmann::json groups = nlohmann::json::array();
  for (const auto& g : r.groups) {
    nlohmann::json o = {{"scene", g.scene_id},
                        {"landmark", g.group},
                        {"views_found", g.views_found},
                        {"yaw_scored", g.yaw_scored},
                        {"box_offset",
                         {{"median_position_m", g.box_offset.median_position},
                          {"p90_position_m", g.box_offset.p90_position},
                          {"max_position_m", g.box_offset.max_position},
                          {"median_yaw_deg", g.box_offset.median_yaw_deg},
                          {"p90_yaw_deg", g.box_offset.p90_yaw_deg},
                          {"median_along_ray_m", g.median_along_ray},
                          {"median_across_ray_m", g.median_across_ray},
                          {"median_vertical_m", g.median_vertical}}}};
    if (g.box_spread.count > 0) {
      o["box_spread"] = spreadJson(g.box_spread);
      o["icp_spread"] = spreadJson(g.icp_spread);
      o["demonstration_views"] = g.demonstration_views;
      o["icp_pairs"] = g.icp_pairs;
      o["icp_rejected"] = g.icp_rejected;
      o["icp_half_turned"] = g.icp_half_turned;
    }
    groups.push_back(o);
  }
  j["landmarks"] = groups;
  if (f.records) {
    nlohmann::json recs = nlohmann::json::array();
    for (const auto& x : r.records)
      recs.push_back({{"scene", x.scene_id}, {"image", x.im_id}, {"obj_id", x.obj_id}, {"copy", x.copy},
                      {"visible_fraction", x.visible_fraction}, {"gt_height_m", x.gt_height},
                      {"outcome", datasets::toString(x.outcome)}, {"landmark", x.group},
                      {"position_error_m", x.position_error}, {"along_ray_m", x.along_ray},
                      {"across_ray_m", x.across_ray}, {"vertical_m", x.vertical},
                      {"yaw_error_deg", x.yaw_error_deg}});
    j["records"] = recs;
    nlohmann::json pairs = nlohmann::json::array();
    auto mm = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
    for (const auto& p : r.icp_pairs)
      pairs.push_back({{"scene", p.scene_id}, {"landmark", p.group}, {"demonstration_image", p.demo_im_id},
                       {"image", p.im_id}, {"refined", p.refined}, {"rejected_far", p.rejected_far},
                       {"fitness", p.fitness}, {"agreement", p.agreement}, {"rmse_m", p.rmse},
                       {"box_error_object_m", mm(p.box_error)}, {"icp_error_object_m", mm(p.icp_error)},
                       {"box_yaw_error_deg", p.box_yaw_deg}, {"icp_yaw_error_deg", p.icp_yaw_deg},
                       {"demonstration_dimensions_m", mm(p.demo_dimensions)}, {"dimensions_m", mm(p.dimensions)},
                       {"demonstration_points", p.demo_points}, {"points", p.points},
                       {"icp_turn_error_deg", p.icp_turn_deg}, {"hypotheses", p.hypotheses},
                       {"best_hypothesis", p.best_hypothesis}, {"view_azimuth_deg", p.view_azimuth_deg}});
    j["icp_pairs"] = pairs;
  }
  return j;
}

void printTable(const BopEvalFlags& f, const datasets::BopEvalReport& r) {
  std::printf("%s: %d views (%d without a table plane); %d instances present (>= half visible): %d found alone, "
              "%d found merged with another, %d missed; %d false landmarks; >= 4 cm tall: %d / %d found\n",
              (f.bop.empty() ? f.views : f.bop).c_str(), r.views, r.views_without_table, r.present, r.found_alone,
              r.found_merged, r.present - r.found_alone - r.found_merged, r.false_landmarks, r.tall_found,
              r.tall_present);
  std::printf("%-6s %-16s %5s | %-27s | %-25s | %-25s | %s\n", "scene", "landmark", "views",
              "box offset mm: med p90 (yaw)", "box spread: mm med p90 deg", "ICP spread: mm med p90 deg", "pairs");
  for (const auto& g : r.groups) {
    char yaw[24] = "";
    if (g.yaw_scored) std::snprintf(yaw, sizeof yaw, "(%.1f deg)", g.box_offset.median_yaw_deg);
    std::printf("%-6d %-16s %5d | %6.1f %6.1f %-13s |", g.scene_id, g.group.c_str(), g.views_found,
                1000 * g.box_offset.median_position, 1000 * g.box_offset.p90_position, yaw);
    if (g.box_spread.count == 0) {
      std::printf(" %-25s | %-25s |\n", "(needs 2+ posed views)", "");
      continue;
    }
    auto spread = [&](const datasets::SpreadStats& s) {
      if (g.yaw_scored)
        std::printf(" %5.1f %5.1f %5.2f %5.2f     |", 1000 * s.median_position, 1000 * s.p90_position, s.median_yaw_deg,
                    s.p90_yaw_deg);
      else
        std::printf(" %5.1f %5.1f   -     -       |", 1000 * s.median_position, 1000 * s.p90_position);
    };
    spread(g.box_spread);
    spread(g.icp_spread);
    std::printf(" %d (%d demos, %d rejected, %d half-turned)\n", g.icp_pairs, g.demonstration_views, g.icp_rejected,
                g.icp_half_turned);
  }
  std::printf("segmentation median %.1f ms per view, ICP median %.1f ms per pair; %.1f s CPU in all\n",
              r.median_segmentation_ms, r.median_icp_ms, r.cpu_seconds);
}

}  // namespace

void addBopEvalFlags(CLI::App* cmd, BopEvalFlags* f) {
  cmd->add_option("--bop", f->bop, "A BOP dataset directory (camera.json, models/, test/<scene>/)");
  cmd->add_option("--views", f->views,
                  "A recorded-views file: PCD/PLY clouds with ground-truth poses (docs/own-recordings.md)");
  cmd->add_option("--scenes", f->scenes, "BOP scene ids to evaluate (default: all)");
  cmd->add_option("--split", f->split, "BOP split folder")->capture_default_str();
  cmd->add_option("--images", f->images,
                  "BOP image ids to read: all, even or odd (one half of each scene's views, to tune on one half and report the other)")
      ->capture_default_str();
  cmd->add_option("--min-height", f->min_height,
                  "Recorded views: min object point height above the table, m (default: the segmentation's, 0.01)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--svg", f->svg, "Write a plot of the box-centre and ICP spread per landmark (SVG)");
  cmd->add_option("--demo-every", f->demo_every,
                  "Multi-view consistency: every K-th view a landmark is found in is a demonstration; the other views are aligned to them in turn")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--min-visible", f->min_visible, "An instance counts when this fraction of it is visible")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
}

bool bopEvalRequested(const BopEvalFlags& f) { return !f.bop.empty() || !f.views.empty(); }

void runBopEval(const BopEvalFlags& f, bool json, bool no_icp, const perception::RefinementOptions& icp,
                const perception::SegmentationOptions& seg) {
  auto fail = [](const std::string& m) {
    std::cerr << "pbd eval-localization: error: " << m << "\n";
    throw CLI::RuntimeError(kExitFailure);
  };
  if (!f.bop.empty() && !f.views.empty()) fail("give --bop or --views, not both");
  datasets::BopDataset d;
  datasets::BopEvalOptions opt;
  if (!f.bop.empty()) {
    datasets::BopReadOptions ro;
    ro.split = f.split;
    ro.scenes = f.scenes;
    if (!datasets::parseImages(f.images, &ro.images))
      fail("--images must be all, even or odd, not '" + f.images + "'");
    if (Status s = datasets::readBopDataset(f.bop, ro, &d); !s.ok()) fail(s.message());
  } else {
    if (!f.scenes.empty()) fail("--scenes applies to --bop only");
    if (f.images != "all") fail("--images applies to --bop only");
    if (Status s = datasets::readRecordedViews(f.views, &d); !s.ok()) fail(s.message());
    opt.load_cloud = datasets::loadRecordedCloud;
  }
  opt.segmentation = seg;
  if (f.min_height > 0) opt.segmentation.min_object_height = f.min_height;
  opt.refinement = icp;
  opt.refine = !no_icp;
  opt.demonstration_every = f.demo_every;
  opt.min_visible_fraction = f.min_visible;
  datasets::BopEvalReport r;
  const Status s = datasets::evaluateBop(d, opt, &r, [](int done, int total, const std::string& what) {
    printProgress("pbd eval-localization", done, total, what);
  });
  if (!s.ok()) fail(s.message());
  if (!f.svg.empty()) {
    std::ofstream out(f.svg);
    out << datasets::spreadSvg(r, f.bop.empty() ? f.views : f.bop);
    if (!out) fail("cannot write --svg file '" + f.svg + "'");
  }
  if (json) {
    std::cout << reportJson(f, opt, r).dump(2) << "\n";
    return;
  }
  printTable(f, r);
}

}  // namespace pbd::cli
