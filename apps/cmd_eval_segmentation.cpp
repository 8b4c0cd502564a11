// `pbd eval-segmentation DIR [--json] [--shard I/N]`: tabletop segmentation scored against
// the mOSD labels.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "pbd/core/statistics.h"
#include "perception_cli.h"
#include "shard.h"
#include "pbd/perception/segmentation_eval.h"

namespace pbd::cli {

namespace {

void finishTotals(perception::SceneScore* t) {
  t->point_precision = t->cluster_points ? double(t->true_positive_points) / double(t->cluster_points) : 0.0;
  t->point_recall = t->object_points ? double(t->true_positive_points) / double(t->object_points) : 0.0;
}

nlohmann::json scoreJson(const perception::SceneScore& s) {
  return nlohmann::json{{"objects_present", s.objects_present}, {"objects_found", s.objects_found},
                        {"objects_found_once", s.objects_found_once},
                        {"over_segmented", s.over_segmented},   {"under_segmented", s.under_segmented},
                        {"clusters", s.clusters},               {"false_clusters", s.false_clusters},
                        {"short_object_clusters", s.short_object_clusters},
                        {"point_precision", s.point_precision}, {"point_recall", s.point_recall}};
}

// A scene's block of the report: its scores, its objects and its clusters.
nlohmann::json sceneJson(const perception::SceneScore& s) {
  auto js = scoreJson(s);
  js["name"] = s.name;
  js["segmentation_ms"] = s.segmentation_ms;
  js["objects"] = nlohmann::json::array();
  for (const auto& o : s.objects) {
    auto jo = nlohmann::json{{"label", o.label},         {"points", o.points},
                             {"height_m", o.height},     {"scored", o.eligible},
                             {"found", o.found},         {"over_segmented", o.over_segmented},
                             {"precision", o.precision}, {"recall", o.recall}};
    jo["clusters"] = nlohmann::json::array();
    for (const auto& share : o.clusters)
      jo["clusters"].push_back({{"landmark", "object" + std::to_string(share.cluster + 1)}, {"points", share.points}});
    js["objects"].push_back(jo);
  }
  js["clusters"] = nlohmann::json::array();
  for (const auto& c : s.cluster_scores)
    js["clusters"].push_back({{"landmark", "object" + std::to_string(c.cluster + 1)},
                              {"points", c.points},
                              {"label", c.label},
                              {"label_points", c.label_points},
                              {"table_points", c.table_points},
                              {"objects_covered", c.objects_covered},
                              {"false", c.false_cluster},
                              {"short_object", c.short_object}});
  return js;
}

}  // namespace

void addSegmentationCounts(const perception::SceneScore& sc, perception::SceneScore* total) {
  total->objects_present += sc.objects_present, total->objects_found += sc.objects_found;
  total->objects_found_once += sc.objects_found_once;
  total->over_segmented += sc.over_segmented, total->under_segmented += sc.under_segmented;
  total->clusters += sc.clusters, total->false_clusters += sc.false_clusters;
  total->short_object_clusters += sc.short_object_clusters;
  total->true_positive_points += sc.true_positive_points, total->cluster_points += sc.cluster_points;
  total->object_points += sc.object_points;
}

nlohmann::json segmentationCountsJson(const perception::SceneScore& t) {
  nlohmann::json j = scoreJson(t);
  j.erase("point_precision");
  j.erase("point_recall");
  j["true_positive_points"] = t.true_positive_points;
  j["cluster_points"] = t.cluster_points;
  j["object_points"] = t.object_points;
  return j;
}

perception::SceneScore segmentationCountsFromJson(const nlohmann::json& j) {
  perception::SceneScore t;
  t.objects_present = j.at("objects_present").get<int>();
  t.objects_found = j.at("objects_found").get<int>();
  t.objects_found_once = j.at("objects_found_once").get<int>();
  t.over_segmented = j.at("over_segmented").get<int>();
  t.under_segmented = j.at("under_segmented").get<int>();
  t.clusters = j.at("clusters").get<int>();
  t.false_clusters = j.at("false_clusters").get<int>();
  t.short_object_clusters = j.at("short_object_clusters").get<int>();
  t.true_positive_points = j.at("true_positive_points").get<std::size_t>();
  t.cluster_points = j.at("cluster_points").get<std::size_t>();
  t.object_points = j.at("object_points").get<std::size_t>();
  return t;
}

nlohmann::json segmentationReportJson(perception::SceneScore total, perception::SceneScore total_parts,
                                      const nlohmann::json& scenes) {
  finishTotals(&total);
  finishTotals(&total_parts);
  std::vector<double> ms;
  for (const auto& s : scenes) ms.push_back(s.at("segmentation_ms").get<double>());
  nlohmann::json j;
  j["overall"] = scoreJson(total);
  j["overall"]["ground_truth"] = "objects (mOSD labels merged by label / 10)";
  j["overall"]["scenes"] = scenes.size();
  j["overall"]["median_segmentation_ms"] = median(ms);
  j["overall_parts"] = scoreJson(total_parts);
  j["overall_parts"]["ground_truth"] = "parts (mOSD labels as stored)";
  j["scenes"] = scenes;
  return j;
}

void registerEvalSegmentationCommand(CLI::App& app) {
  struct Flags {
    std::string dir;
    bool json = false;
    CloudFrameFlags frame;
    Shard shard;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = app.add_subcommand("eval-segmentation",
                                 "Score segmentation on labelled clouds (mOSD): objects found, over/under-segmentation, "
                                 "point precision/recall");
  cmd->add_option("DIR", f->dir, "Directory of labelled .pcd files (searched recursively), or one file")->required();
  cmd->add_flag("--json", f->json, "Print JSON");
  addCloudFrameFlags(cmd, &f->frame);
  addShardFlag(cmd, &f->shard, "scenes (the .pcd files in path order)");
  cmd->callback([f, cmd] {
    using namespace perception;
    namespace fs = std::filesystem;
    std::vector<std::string> files;
    std::error_code ec;
    if (fs::is_regular_file(f->dir, ec)) {
      files.push_back(f->dir);
    } else if (fs::is_directory(f->dir, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(f->dir, ec))
        if (e.path().extension() == ".pcd") files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
      std::cerr << "pbd eval-segmentation: error: no .pcd files in '" << f->dir << "'\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    SegmentationOptions opt;
    std::optional<Pose> T;
    try {
      opt = segmentationOptionsFromFlags(f->frame);
      T = extrinsicsFromFlags(f->frame);
    } catch (const std::exception& e) {
      std::cerr << "pbd eval-segmentation: error: " << e.what() << "\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    // Both ground-truth levels (segmentation_eval.h): whole objects, the unit a
    // landmark stands for, and mOSD's parts as stored.
    SceneScore total, total_parts;
    std::vector<SceneScore> scenes, scenes_parts;
    std::vector<double> ms;
    int failures = 0;
    // A shard scores its block of the sorted files: the scenes of one smaller run.
    const UnitRange range = shardRange(static_cast<int>(files.size()), f->shard);
    for (int k = range.begin; k < range.end; ++k) {
      printProgress("pbd eval-segmentation", k - range.begin, range.end - range.begin, files[k]);
      PointCloud cloud;
      Status s = loadCloud(files[k], &cloud);
      SceneScore sc, sc_parts;
      if (s.ok()) {
        const SegmentationResult r = segmentTabletop(cloud, T, opt, files[k]);
        const std::string scene = fs::path(files[k]).stem().string();
        SegmentationScoreOptions objects_level;
        objects_level.merge_object_parts = true;
        s = scoreSegmentation(cloud, r, scene, objects_level, &sc);
        if (s.ok()) s = scoreSegmentation(cloud, r, scene, {}, &sc_parts);
      }
      if (!s.ok()) {
        std::cerr << "pbd eval-segmentation: error: " << s.message() << "\n";
        ++failures;
        continue;
      }
      ms.push_back(sc.segmentation_ms);
      addSegmentationCounts(sc, &total);
      addSegmentationCounts(sc_parts, &total_parts);
      scenes.push_back(sc);
      scenes_parts.push_back(sc_parts);
    }
    printProgress("pbd eval-segmentation", range.end - range.begin, range.end - range.begin, "done");
    if (f->json || f->shard.sharded()) {
      nlohmann::json scene_blocks = nlohmann::json::array();
      for (const auto& s : scenes) scene_blocks.push_back(sceneJson(s));
      nlohmann::json j = segmentationReportJson(total, total_parts, scene_blocks);
      if (f->shard.sharded())
        j = partialJson("eval-segmentation", f->shard, static_cast<int>(files.size()), shardConfig(*cmd),
                        {{"report", j},
                         {"counts", {{"overall", segmentationCountsJson(total)},
                                     {"overall_parts", segmentationCountsJson(total_parts)}}}});
      std::cout << j.dump(2) << "\n";
    } else {
      finishTotals(&total);
      finishTotals(&total_parts);
      const double median_ms = median(ms);
      std::printf("%-10s %8s %6s %5s %5s %6s %6s %6s %9s %7s %8s\n", "scene", "objects", "found", "once", "over",
                  "under", "false", "short", "precision", "recall", "ms");
      for (const auto& s : scenes)
        std::printf("%-10s %8d %6d %5d %5d %6d %6d %6d %8.1f%% %6.1f%% %8.1f\n", s.name.c_str(), s.objects_present,
                    s.objects_found, s.objects_found_once, s.over_segmented, s.under_segmented, s.false_clusters, s.short_object_clusters,
                    100 * s.point_precision, 100 * s.point_recall, s.segmentation_ms);
      std::printf("%-10s %8d %6d %5d %5d %6d %6d %6d %8.1f%% %6.1f%% %8.1f (median)\n", "overall",
                  total.objects_present, total.objects_found, total.objects_found_once, total.over_segmented, total.under_segmented, total.false_clusters,
                  total.short_object_clusters, 100 * total.point_precision, 100 * total.point_recall, median_ms);
      std::printf("%-10s %8d %6d %5d %5d %6d %6d %6d %8.1f%% %6.1f%%\n", "parts", total_parts.objects_present,
                  total_parts.objects_found, total_parts.objects_found_once, total_parts.over_segmented, total_parts.under_segmented,
                  total_parts.false_clusters, total_parts.short_object_clusters, 100 * total_parts.point_precision,
                  100 * total_parts.point_recall);
      std::printf("(objects >= 3 cm tall above the table, mOSD labels merged by label / 10; 'parts': the same\n"
                  " segmentation scored against mOSD's part labels as stored; 'false' = clusters mostly of no\n"
                  " object's points; 'short' = clusters of objects under 3 cm, not scored; 'once' = found and\n"
                  " not over-segmented)\n");
      // Where each failure is (objects level): the landmarks an object's points went to.
      for (const auto& s : scenes) {
        for (const auto& o : s.objects) {
          if (!o.eligible || (o.found && !o.over_segmented)) continue;
          std::printf("%s: label %u (%zu points, %.3f m tall) %s:", s.name.c_str(), o.label, o.points, o.height,
                      o.over_segmented ? "over-segmented" : "not found");
          for (std::size_t k = 0; k < o.clusters.size() && k < 4; ++k)
            std::printf(" object%d %zu", o.clusters[k].cluster + 1, o.clusters[k].points);
          std::printf("%s\n", o.clusters.empty() ? " in no cluster" : "");
        }
        for (const auto& c : s.cluster_scores)
          if (c.objects_covered >= 2)
            std::printf("%s: object%d (%zu points) holds >= 10%% of %d objects (most: label %u, %zu points)\n",
                        s.name.c_str(), c.cluster + 1, c.points, c.objects_covered, c.label, c.label_points);
      }
    }
    if (failures) throw CLI::RuntimeError(kExitFailure);
  });
}

}  // namespace pbd::cli
