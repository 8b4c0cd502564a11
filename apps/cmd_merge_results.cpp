// `pbd merge-results A.json B.json ... [--json]`: the partials of one sharded run
// (`--shard I/N`, apps/shard.h) combined into the report the unsharded run prints.
// Each command's merge step rebuilds its report from what the partials carry: sums of
// counts, the concatenated per-unit records (in unit order: shards are contiguous
// blocks), and statistics recomputed from those records with the functions the command
// uses. Timing fields are measured, so a merged report's times are those of the shards
// (docs/cluster.md says which is which).
#include <algorithm>
#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>

#include "commands.h"
#include "pbd/core/statistics.h"
#include "pbd/datasets/localization_eval.h"
#include "perception_cli.h"
#include "shard.h"
#ifdef PBD_HAVE_BENCH_REGISTRATION
#include "registration_bench.h"
#endif

namespace pbd::cli {
namespace {

using nlohmann::json;

// A merge step's complaint about one shard's data (0-based, in shard order): reported
// with that shard's file.
struct ShardDataError : std::runtime_error {
  ShardDataError(std::size_t shard, const std::string& what) : std::runtime_error(what), shard(shard) {}
  std::size_t shard;
};

// Sums the integer field `key` over the partials' data (at `path` inside each).
long long sumOf(const std::vector<json>& data, const json::json_pointer& ptr) {
  long long total = 0;
  for (const json& d : data) total += d.at(ptr).get<long long>();
  return total;
}

double sumOfDouble(const std::vector<json>& data, const json::json_pointer& ptr) {
  double total = 0;
  for (const json& d : data) total += d.at(ptr).get<double>();
  return total;
}

json concatenated(const std::vector<json>& data, const std::string& key) {
  json all = json::array();
  for (const json& d : data)
    for (const json& e : d.at(key)) all.push_back(e);
  return all;
}

// `pbd trial`: trial i depends on its seed alone; counts add up, lists join in trial order.
json mergeTrial(const std::vector<json>& data, const json&) {
  json r = data.front();
  r["successes"] = sumOf(data, json::json_pointer("/successes"));
  r["trials"] = sumOf(data, json::json_pointer("/trials"));
  r["failures"] = concatenated(data, "failures");
  r["outcomes"] = concatenated(data, "outcomes");
  r["wall_seconds"] = sumOfDouble(data, json::json_pointer("/wall_seconds"));
  return r;
}

// The report's statistics block from the records.
json localizationStats(const json& records, const std::string& prefix, double detection_rate) {
  std::vector<double> pos, yaw;
  for (const json& r : records) {
    pos.push_back(r.at(prefix + "_position_error_m").get<double>());
    const double y = r.at(prefix + "_yaw_error_deg").get<double>();
    if (y >= 0) yaw.push_back(y);
  }
  return errorStatsJson(datasets::errorStats(pos, yaw), detection_rate);
}

// `pbd eval-localization`: a shard is a block of groups (a demonstration and its later
// views); counts add up, and the error statistics are recomputed from every record.
json mergeLocalization(const std::vector<json>& data, const json& config) {
  json r = data.front();
  for (const char* key : {"/views", "/groups", "/object_views_scored", "/objects_present", "/objects_found",
                          "/false_landmarks", "/tall_objects_present", "/tall_objects_found", "/icp/refinements",
                          "/icp/rejected", "/icp/rejected_far"})
    r[json::json_pointer(key)] = sumOf(data, json::json_pointer(key));
  const json records = concatenated(data, "records");
  const double present = r["objects_present"].get<double>(), tall = r["tall_objects_present"].get<double>();
  const double detection = present > 0 ? r["objects_found"].get<double>() / present : 0.0;
  r["tall_detection_rate"] = tall > 0 ? r["tall_objects_found"].get<double>() / tall : 0.0;
  const json icp_counts = {{"refinements", r["icp"]["refinements"]}, {"rejected", r["icp"]["rejected"]},
                           {"rejected_far", r["icp"]["rejected_far"]}, {"mode", r["icp"]["mode"]}};
  r["box_center"] = localizationStats(records, "box", detection);
  r["icp"] = localizationStats(records, "icp", detection);
  r["icp"].update(icp_counts);
  std::vector<double> icp_ms, seg_ms;
  for (const json& rec : records) icp_ms.push_back(rec.at("icp_ms").get<double>());
  r["median_icp_ms"] = median(icp_ms);
  r["p90_icp_ms"] = percentile(icp_ms, 0.9);
  r["max_icp_ms"] = maxValue(icp_ms);
  // Per-frame segmentation times are not in a partial: the median of the shards' medians.
  for (const json& d : data) seg_ms.push_back(d.at("median_segmentation_ms").get<double>());
  r["median_segmentation_ms"] = median(seg_ms);
  // The records were only carried for the merge unless the run asked for them.
  if (config.contains("records")) r["records"] = records;
  else r.erase("records");
  return r;
}

// `pbd eval-segmentation`: a shard is a block of the sorted .pcd files; the totals are
// the shards' counts added, the scenes joined, the report built as one run builds it.
json mergeSegmentation(const std::vector<json>& data, const json&) {
  perception::SceneScore total, total_parts;
  json scenes = json::array();
  for (const json& d : data) {
    addSegmentationCounts(segmentationCountsFromJson(d.at("counts").at("overall")), &total);
    addSegmentationCounts(segmentationCountsFromJson(d.at("counts").at("overall_parts")), &total_parts);
    for (const json& scene : d.at("report").at("scenes")) scenes.push_back(scene);
  }
  return segmentationReportJson(total, total_parts, scenes);
}

// A report field every shard must agree on though no option on the command line set it
// (a default that differs between machines, e.g. the physics backend built).
void requireSame(const std::vector<json>& data, const json::json_pointer& ptr, const std::string& what) {
  for (std::size_t k = 1; k < data.size(); ++k)
    if (data[k].at(ptr) != data.front().at(ptr))
      throw ShardDataError(k, "ran with " + what + " " + data[k].at(ptr).dump() + ", shard 1 with " +
                                  data.front().at(ptr).dump() + " (rerun it with the same settings)");
}

// `pbd benchmark tasks`: a shard is a block of (task, situation) pairs. Per mode and task
// the counts add up and the failures and offsets join in situation order; whether a task
// was runnable is said by the shards that ran some of its situations.
json mergeTaskBenchmark(const std::vector<json>& data, const json&) {
  std::vector<json> reports;
  for (const json& d : data) reports.push_back(d.at("report"));
  requireSame(reports, json::json_pointer("/physics"), "the world backend");
  requireSame(reports, json::json_pointer("/protocol"), "the protocol");
  requireSame(reports, json::json_pointer("/artifacts"), "the sensor artifacts");
  requireSame(reports, json::json_pointer("/clutter_max"), "the clutter");
  json r = reports.front();
  r["wall_seconds"] = sumOfDouble(reports, json::json_pointer("/wall_seconds"));
  for (std::size_t m = 0; m < r.at("modes").size(); ++m) {
    const std::string mode = "/modes/" + std::to_string(m);
    json& merged = r["modes"][m];
    merged["total_successes"] = sumOf(reports, json::json_pointer(mode + "/total_successes"));
    merged["total_trials"] = sumOf(reports, json::json_pointer(mode + "/total_trials"));
    json by_reason = json::object();
    for (const json& rep : reports)
      for (const auto& item : rep.at(json::json_pointer(mode + "/failures_by_reason")).items())
        by_reason[item.key()] = by_reason.value(item.key(), 0) + item.value().get<int>();
    merged["failures_by_reason"] = by_reason;
    for (std::size_t t = 0; t < merged.at("tasks").size(); ++t) {
      const json::json_pointer task(mode + "/tasks/" + std::to_string(t));
      json& out = merged["tasks"][t];
      out["successes"] = sumOf(reports, task / "successes");
      out["trials"] = sumOf(reports, task / "trials");
      out["wall_seconds"] = sumOfDouble(reports, task / "wall_seconds");
      out["unreachable_draws"] = sumOf(reports, task / "unreachable_draws");
      out["clutter_objects"] = sumOf(reports, task / "clutter_objects");
      out["arm_contact_trials"] = sumOf(reports, task / "arm_contact_trials");
      out["failures"] = json::array();
      out["landmark_offsets_m"] = json::array();
      out["arms_switched"] = json::array();
      out["arm_contacts"] = json::array();
      bool told = false;
      for (std::size_t k = 0; k < reports.size(); ++k) {
        const json& part = reports[k].at(task);
        if (part.at("name") != out.at("name"))
          throw ShardDataError(k, "task " + std::to_string(t + 1) + " is " + part.at("name").dump() + ", in shard 1 " +
                                      out.at("name").dump() + " (another task set)");
        for (const json& f : part.at("failures")) out["failures"].push_back(f);
        for (const json& v : part.at("landmark_offsets_m")) out["landmark_offsets_m"].push_back(v);
        for (const json& v : part.at("arms_switched")) out["arms_switched"].push_back(v);
        // Each contact named once, in the order the shards first met it (as one run lists them).
        for (const json& c : part.at("arm_contacts"))
          if (std::find(out["arm_contacts"].begin(), out["arm_contacts"].end(), c) == out["arm_contacts"].end())
            out["arm_contacts"].push_back(c);
        if (!told && part.at("trials").get<int>() > 0) {
          out["runnable"] = part.at("runnable"), out["not_runnable"] = part.at("not_runnable");
          told = true;
        }
      }
    }
  }
  // The top level repeats one mode's fields (taskBenchmarkJson): the merged one of them.
  if (r.contains("landmarks"))
    for (const json& mode : r.at("modes"))
      if (mode.at("landmarks") == r.at("landmarks"))
        for (const auto& item : mode.items()) r[item.key()] = item.value();
  return r;
}

#ifdef PBD_HAVE_BENCH_REGISTRATION
// `pbd bench registration`: a shard is a block of the scenes (correctness, then
// robot-moved) and shard 1 measured the timing; the report is rebuilt from the counts.
json mergeRegistration(const std::vector<json>& data, const json&) {
  std::vector<bench::RegistrationBenchReport> parts(data.size());
  for (std::size_t k = 0; k < data.size(); ++k)
    if (Status s = bench::registrationBenchFromCountsJson(data[k].at("counts"), &parts[k]); !s)
      throw ShardDataError(k, s.message());
  bench::RegistrationBenchReport report;
  if (Status s = bench::mergeRegistrationBench(parts, &report); !s) throw std::runtime_error(s.message());
  return json::parse(bench::formatRegistrationBenchJson(report));
}
#endif

const std::map<std::string, json (*)(const std::vector<json>&, const json&)>& mergeSteps() {
  static const std::map<std::string, json (*)(const std::vector<json>&, const json&)> steps = {
      {"trial", mergeTrial},
      {"eval-localization", mergeLocalization},
      {"eval-segmentation", mergeSegmentation},
      {"benchmark tasks", mergeTaskBenchmark},
#ifdef PBD_HAVE_BENCH_REGISTRATION
      {"bench registration", mergeRegistration},
#endif
  };
  return steps;
}

}  // namespace

Status mergeResults(const std::vector<json>& partials, const std::vector<std::string>& names, json* report) {
  PartialSet set;
  if (Status s = checkPartials(partials, names, &set); !s) return s;
  const auto step = mergeSteps().find(set.command);
  if (step == mergeSteps().end()) return Status::Error("'" + names.front() + "': no merge step for command '" + set.command + "'");
  try {
    *report = step->second(set.data, set.config);
  } catch (const json::exception& e) {
    return Status::Error("partials of '" + set.command + "': a field the merge needs is missing or of another type (" +
                         e.what() + ")");
  } catch (const ShardDataError& e) {
    return Status::Error("'" + set.files[e.shard] + "': " + e.what());
  } catch (const std::runtime_error& e) {
    return Status::Error("partials of '" + set.command + "': " + e.what());
  }
  return Status::Ok();
}

void registerMergeResultsCommand(CLI::App& app) {
  struct Flags {
    std::vector<std::string> files;
    bool json = false;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = app.add_subcommand("merge-results",
                                 "Combine the partial JSONs of a run split with --shard I/N into the report one run "
                                 "prints (eval-localization, eval-segmentation, trial, benchmark tasks, bench "
                                 "registration; docs/cluster.md)");
  cmd->add_option("PARTIAL", f->files, "The N partial JSON files of one run, in any order")->required();
  cmd->add_flag("--json", f->json, "Print the report as JSON (the default and only form: the commands' JSON reports)");
  cmd->callback([f] {
    std::vector<json> partials;
    for (const auto& path : f->files) {
      std::ifstream in(path);
      if (!in) throw std::runtime_error("partial '" + path + "': cannot be opened");
      try {
        partials.push_back(json::parse(in));
      } catch (const json::exception& e) {
        throw std::runtime_error("partial '" + path + "': not JSON (" + e.what() + ")");
      }
    }
    json report;
    if (Status s = mergeResults(partials, f->files, &report); !s) throw std::runtime_error(s.message());
    std::cout << report.dump(2) << "\n";
  });
}

}  // namespace pbd::cli
