// Marker evaluation sets: the index files, and the evaluation against ground truth.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "pbd/core/statistics.h"
#include "pbd/perception/image.h"
#include "pbd/perception/marker_dataset.h"

namespace pbd::perception {
namespace {

using nlohmann::json;

json poseJson(const Pose& p) {
  const PositionQuaternion pq = toPositionQuaternion(p);
  return {{"position", {pq.position.x(), pq.position.y(), pq.position.z()}},
          {"orientation_xyzw", {pq.orientation.x(), pq.orientation.y(), pq.orientation.z(), pq.orientation.w()}}};
}

bool poseFromJson(const json& j, Pose* p) {
  if (!j.is_object() || !j.contains("position") || !j.contains("orientation_xyzw")) return false;
  const auto& t = j["position"];
  const auto& q = j["orientation_xyzw"];
  if (!t.is_array() || t.size() != 3 || !q.is_array() || q.size() != 4) return false;
  for (const auto& v : t)
    if (!v.is_number()) return false;
  for (const auto& v : q)
    if (!v.is_number()) return false;
  const Eigen::Quaterniond quat(q[3].get<double>(), q[0].get<double>(), q[1].get<double>(), q[2].get<double>());
  if (!isValidQuaternion(quat)) return false;
  *p = poseFromPositionQuaternion({t[0].get<double>(), t[1].get<double>(), t[2].get<double>()}, quat);
  return true;
}

MarkerEvalBin makeBin(double lo, double hi, const std::vector<const MarkerEvalSample*>& s) {
  MarkerEvalBin b;
  b.lo = lo;
  b.hi = hi;
  std::vector<double> pe, re, cpe, cre;
  for (const auto* x : s) {
    ++b.tags;
    if (!x->detected) continue;
    ++b.detected;
    pe.push_back(x->position_error_m);
    re.push_back(x->rotation_error_deg);
    cpe.push_back(x->corners_position_error_m);
    cre.push_back(x->corners_rotation_error_deg);
  }
  b.detection_rate = b.tags ? static_cast<double>(b.detected) / b.tags : 0.0;
  b.median_position_error_m = median(pe);
  b.median_rotation_error_deg = median(re);
  b.corners_median_position_error_m = median(cpe);
  b.corners_median_rotation_error_deg = median(cre);
  return b;
}

std::vector<MarkerEvalBin> binBy(const std::vector<MarkerEvalSample>& samples, const std::vector<double>& edges,
                                 double MarkerEvalSample::*key) {
  std::vector<MarkerEvalBin> out;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    const bool last = i + 2 == edges.size();
    std::vector<const MarkerEvalSample*> in;
    for (const auto& s : samples) {
      const double v = s.*key;
      if (v >= edges[i] && (v < edges[i + 1] || (last && v <= edges[i + 1] + 1e-9))) in.push_back(&s);
    }
    out.push_back(makeBin(edges[i], edges[i + 1], in));
  }
  return out;
}

json binJson(const MarkerEvalBin& b) {
  return {{"range", {b.lo, b.hi}},
          {"tags", b.tags},
          {"detected", b.detected},
          {"detection_rate", b.detection_rate},
          {"median_position_error_m", b.median_position_error_m},
          {"median_rotation_error_deg", b.median_rotation_error_deg},
          {"corners_only_median_position_error_m", b.corners_median_position_error_m},
          {"corners_only_median_rotation_error_deg", b.corners_median_rotation_error_deg}};
}

}  // namespace

Status writeMarkerDatasetIndex(const MarkerDataset& d) {
  if (Status s = saveIntrinsicsJson((std::filesystem::path(d.directory) / "intrinsics.json").string(), d.intrinsics); !s)
    return s;
  json frames = json::array();
  for (const auto& f : d.frames) {
    json tags = json::array();
    for (const auto& t : f.tags)
      tags.push_back({{"family", t.family},
                      {"id", t.id},
                      {"size_m", t.size_m},
                      {"distance_m", t.distance_m},
                      {"tilt_deg", t.tilt_deg},
                      {"placement", t.placement},
                      {"camera_T_tag", poseJson(t.camera_T_tag)}});
    frames.push_back({{"image", f.image}, {"depth", f.depth}, {"tags", tags}});
  }
  json gen;
  try {
    gen = json::parse(d.generator_json);
  } catch (const json::exception&) {
    gen = d.generator_json;
  }
  const json j = {{"format", "pbd-markers-1"}, {"generator", gen}, {"frames", frames}};
  const std::string path = (std::filesystem::path(d.directory) / "truth.json").string();
  std::ofstream out(path);
  if (!out) return Status::Error("marker set: cannot write '" + path + "'");
  out << j.dump(1) << "\n";
  return out ? Status::Ok() : Status::Error("marker set: write to '" + path + "' failed");
}

Status loadMarkerDataset(const std::string& directory, MarkerDataset* dataset) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(directory)) return Status::Error("marker set '" + directory + "': not a directory");
  MarkerDataset d;
  d.directory = directory;
  if (Status s = loadIntrinsics((fs::path(directory) / "intrinsics.json").string(), &d.intrinsics); !s) return s;
  const std::string path = (fs::path(directory) / "truth.json").string();
  std::ifstream in(path);
  if (!in) return Status::Error("marker set: cannot open '" + path + "'");
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {
    return Status::Error("marker set '" + path + "': not valid JSON: " + e.what());
  }
  auto bad = [&](const std::string& what) { return Status::Error("marker set '" + path + "': " + what); };
  if (!j.is_object() || j.value("format", "") != "pbd-markers-1") return bad("\"format\" is not \"pbd-markers-1\"");
  if (!j.contains("frames") || !j["frames"].is_array()) return bad("missing \"frames\" array");
  if (j.contains("generator")) d.generator_json = j["generator"].dump();
  int index = 0;
  for (const auto& f : j["frames"]) {
    const std::string where = "frame " + std::to_string(index++);
    if (!f.is_object() || !f.contains("image") || !f["image"].is_string()) return bad(where + ": missing \"image\"");
    MarkerTruthFrame fr;
    fr.image = f["image"].get<std::string>();
    if (f.contains("depth") && f["depth"].is_string()) fr.depth = f["depth"].get<std::string>();
    if (!f.contains("tags") || !f["tags"].is_array()) return bad(where + ": missing \"tags\" array");
    for (const auto& t : f["tags"]) {
      MarkerTruthTag tag;
      try {
        tag.family = t.at("family").get<std::string>();
        tag.id = t.at("id").get<int>();
        tag.size_m = t.at("size_m").get<double>();
        tag.distance_m = t.at("distance_m").get<double>();
        tag.tilt_deg = t.at("tilt_deg").get<double>();
        if (t.contains("placement")) tag.placement = t.at("placement").get<std::string>();
      } catch (const json::exception& e) {
        return bad(where + ": tag: " + e.what());
      }
      if (!t.contains("camera_T_tag") || !poseFromJson(t["camera_T_tag"], &tag.camera_T_tag))
        return bad(where + ": tag " + std::to_string(tag.id) + ": bad \"camera_T_tag\"");
      fr.tags.push_back(tag);
    }
    d.frames.push_back(std::move(fr));
  }
  *dataset = std::move(d);
  return Status::Ok();
}

MarkerEvaluator::MarkerEvaluator(std::vector<double> distance_edges_m, std::vector<double> tilt_edges_deg)
    : distance_edges_(std::move(distance_edges_m)), tilt_edges_(std::move(tilt_edges_deg)) {}

void MarkerEvaluator::addFrame(const std::vector<MarkerTruthTag>& truth, const MarkerDetectionResult& result) {
  ++frames_;
  detect_ms_ += result.detect_ms;
  detect_cpu_ms_ += result.detect_cpu_ms;
  pose_ms_ += result.pose_ms;
  std::set<std::pair<std::string, int>> truth_ids;
  for (const auto& t : truth) {
    truth_ids.insert({t.family, t.id});
    MarkerEvalSample s;
    s.distance_m = t.distance_m;
    s.tilt_deg = t.tilt_deg;
    s.placement = t.placement;
    for (const auto* d : result.kept()) {
      if (d->id != t.id || d->family != t.family) continue;
      s.detected = true;
      s.depth_refined = d->depth_refined;
      const PoseDistance e = poseDistance(t.camera_T_tag, d->camera_T_tag);
      const PoseDistance c = poseDistance(t.camera_T_tag, d->camera_T_tag_corners);
      s.position_error_m = e.translation;
      s.rotation_error_deg = e.rotation * 180.0 / M_PI;
      s.corners_position_error_m = c.translation;
      s.corners_rotation_error_deg = c.rotation * 180.0 / M_PI;
      break;
    }
    samples_.push_back(s);
  }
  for (const auto* d : result.kept())
    if (!truth_ids.count({d->family, d->id})) ++false_positives_;
}

MarkerEvalReport MarkerEvaluator::report() const {
  MarkerEvalReport r;
  r.frames = frames_;
  r.tags = static_cast<int>(samples_.size());
  r.false_positives = false_positives_;
  std::vector<double> pe, re, cpe, cre;
  for (const auto& s : samples_) {
    if (!s.detected) continue;
    ++r.detected;
    r.depth_refined += s.depth_refined;
    pe.push_back(s.position_error_m);
    re.push_back(s.rotation_error_deg);
    cpe.push_back(s.corners_position_error_m);
    cre.push_back(s.corners_rotation_error_deg);
  }
  r.detection_rate = r.tags ? static_cast<double>(r.detected) / r.tags : 0.0;
  r.median_position_error_m = median(pe);
  r.p90_position_error_m = percentile(pe, 0.9);
  r.median_rotation_error_deg = median(re);
  r.p90_rotation_error_deg = percentile(re, 0.9);
  r.corners_median_position_error_m = median(cpe);
  r.corners_median_rotation_error_deg = median(cre);
  r.mean_detect_ms = frames_ ? detect_ms_ / frames_ : 0.0;
  r.mean_detect_cpu_ms = frames_ ? detect_cpu_ms_ / frames_ : 0.0;
  r.mean_pose_ms = frames_ ? pose_ms_ / frames_ : 0.0;
  r.by_distance = binBy(samples_, distance_edges_, &MarkerEvalSample::distance_m);
  r.by_tilt = binBy(samples_, tilt_edges_, &MarkerEvalSample::tilt_deg);
  std::map<std::string, std::vector<const MarkerEvalSample*>> groups;
  for (const auto& s : samples_) groups[s.placement].push_back(&s);
  for (const auto& [placement, in] : groups) r.by_placement[placement] = makeBin(0.0, 0.0, in);
  r.samples = samples_;
  return r;
}

Status evaluateMarkerDataset(const MarkerDataset& dataset, MarkerDetector* detector, bool use_depth,
                             MarkerEvalReport* report, const std::function<void(int, int)>& progress) {
  namespace fs = std::filesystem;
  MarkerEvaluator eval;
  const int total = static_cast<int>(dataset.frames.size());
  for (int i = 0; i < total; ++i) {
    const auto& f = dataset.frames[i];
    Image image;
    if (Status s = readImage((fs::path(dataset.directory) / f.image).string(), true, &image); !s) return s;
    DepthImage depth;
    const bool have_depth = use_depth && !f.depth.empty();
    if (have_depth)
      if (Status s = readDepthPng((fs::path(dataset.directory) / f.depth).string(), &depth); !s) return s;
    MarkerDetectionResult result;
    if (Status s = detector->detect(image, dataset.intrinsics, have_depth ? &depth : nullptr, &result); !s)
      return Status::Error("marker set frame '" + f.image + "': " + s.message());
    eval.addFrame(f.tags, result);
    if (progress) progress(i + 1, total);
  }
  *report = eval.report();
  return Status::Ok();
}

std::string markerEvalReportJson(const MarkerEvalReport& r, int indent) {
  json bd = json::array(), bt = json::array();
  for (const auto& b : r.by_distance) bd.push_back(binJson(b));
  for (const auto& b : r.by_tilt) bt.push_back(binJson(b));
  json bp = json::object();
  for (const auto& [placement, b] : r.by_placement) {
    bp[placement] = binJson(b);
    bp[placement].erase("range");
  }
  const json j = {{"frames", r.frames},
                  {"tags", r.tags},
                  {"detected", r.detected},
                  {"detection_rate", r.detection_rate},
                  {"false_positives", r.false_positives},
                  {"depth_refined", r.depth_refined},
                  {"median_position_error_m", r.median_position_error_m},
                  {"p90_position_error_m", r.p90_position_error_m},
                  {"median_rotation_error_deg", r.median_rotation_error_deg},
                  {"p90_rotation_error_deg", r.p90_rotation_error_deg},
                  {"corners_only_median_position_error_m", r.corners_median_position_error_m},
                  {"corners_only_median_rotation_error_deg", r.corners_median_rotation_error_deg},
                  {"mean_detect_ms", r.mean_detect_ms},
                  {"mean_detect_cpu_ms", r.mean_detect_cpu_ms},
                  {"mean_pose_ms", r.mean_pose_ms},
                  {"by_distance_m", bd},
                  {"by_tilt_deg", bt},
                  {"by_placement", bp}};
  return j.dump(indent);
}

std::string markerEvalReportTable(const MarkerEvalReport& r) {
  std::ostringstream o;
  o << std::fixed;
  o << "frames " << r.frames << ", tags " << r.tags << ", detected " << r.detected << " ("
    << std::setprecision(1) << 100.0 * r.detection_rate << " %), false positives " << r.false_positives
    << ", depth-refined " << r.depth_refined << "\n";
  o << std::setprecision(2) << "median position error " << 1000.0 * r.median_position_error_m << " mm (p90 "
    << 1000.0 * r.p90_position_error_m << "), median rotation error " << r.median_rotation_error_deg << " deg (p90 "
    << r.p90_rotation_error_deg << ")\n";
  o << "corners only (same detections): median position " << 1000.0 * r.corners_median_position_error_m
    << " mm, rotation " << r.corners_median_rotation_error_deg << " deg\n";
  o << "apriltag " << r.mean_detect_ms << " ms/frame wall (" << r.mean_detect_cpu_ms << " ms CPU), pose+depth " << r.mean_pose_ms << " ms/frame\n";
  auto table = [&](const char* title, const std::vector<MarkerEvalBin>& bins, const char* unit, int prec) {
    o << "\n" << title << "        tags  det%   pos mm  rot deg  | corners only: pos mm  rot deg\n";
    for (const auto& b : bins)
      o << std::setprecision(prec) << std::setw(5) << b.lo << "-" << std::setw(5) << std::left << b.hi << std::right
        << unit << std::setw(5) << b.tags << std::setprecision(1) << std::setw(6) << 100.0 * b.detection_rate
        << std::setprecision(2) << std::setw(9) << 1000.0 * b.median_position_error_m << std::setw(9)
        << b.median_rotation_error_deg << "  |" << std::setw(20) << 1000.0 * b.corners_median_position_error_m
        << std::setw(9) << b.corners_median_rotation_error_deg << "\n";
  };
  table("distance (m)", r.by_distance, " m  ", 2);
  table("tilt (deg)  ", r.by_tilt, " deg", 0);
  o << "\nplacement          tags  det%   pos mm  rot deg  | corners only: pos mm  rot deg\n";
  for (const auto& [placement, b] : r.by_placement)
    o << std::left << std::setw(17) << placement << std::right << std::setw(5) << b.tags << std::setprecision(1)
      << std::setw(6) << 100.0 * b.detection_rate << std::setprecision(2) << std::setw(9)
      << 1000.0 * b.median_position_error_m << std::setw(9) << b.median_rotation_error_deg << "  |" << std::setw(20)
      << 1000.0 * b.corners_median_position_error_m << std::setw(9) << b.corners_median_rotation_error_deg << "\n";
  return o.str();
}

}  // namespace pbd::perception
