#include "pbd/perception/segmentation_eval.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace pbd::perception {

Status scoreSegmentation(const PointCloud& cloud, const SegmentationResult& r, const std::string& name,
                         const SegmentationScoreOptions& opt, SceneScore* out) {
  *out = SceneScore();
  out->name = name;
  if (cloud.labels.size() != cloud.size()) return Status::Error("'" + name + "' has no per-point label field");
  if (!r.status.ok()) return r.status;
  if (r.point_class.size() != cloud.size()) return Status::Error("'" + name + "': segmentation does not match the cloud");
  out->segmentation_ms = r.timings.total_ms;
  // The ground-truth unit of a point's label (0 invalid, 1-9 table kept as they are).
  auto unit = [&](std::uint32_t l) { return opt.merge_object_parts && l >= 20 ? l / 10 * 10 : l; };
  // Objects by label, their heights above the plane found.
  std::map<std::uint32_t, std::vector<double>> heights;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::uint32_t l = unit(cloud.labels[i]);
    if (l < 20 || !std::isfinite(cloud.points[i].z())) continue;
    heights[l].push_back(r.table.normal.dot(cloud.points[i].cast<double>()) + r.table.offset);
  }
  std::vector<std::uint32_t> labels;
  for (auto& [l, h] : heights) labels.push_back(l);
  const int nc = static_cast<int>(r.objects.size());
  const int no = static_cast<int>(labels.size());
  std::map<std::uint32_t, int> index_of;
  for (int k = 0; k < no; ++k) index_of[labels[k]] = k;
  // overlap[c][o]; cluster sizes (valid points only).
  std::vector<std::vector<std::size_t>> overlap(nc, std::vector<std::size_t>(no, 0));
  std::vector<std::size_t> csize(nc, 0), osize(no, 0), ctable(nc, 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!std::isfinite(cloud.points[i].z()) || cloud.labels[i] == 0) continue;
    const int c = r.point_class[i];
    const std::uint32_t l = unit(cloud.labels[i]);
    const int o = l >= 20 ? index_of[l] : -1;
    if (o >= 0) ++osize[o];
    if (c >= 0) {
      ++csize[c];
      if (o >= 0) ++overlap[c][o];
      if (cloud.labels[i] < 20) ++ctable[c];
    }
  }
  out->objects.resize(no);
  for (int o = 0; o < no; ++o) {
    ObjectScore& s = out->objects[o];
    s.label = labels[o];
    s.points = osize[o];
    auto h = heights[labels[o]];
    std::sort(h.begin(), h.end());
    s.height = h.empty() ? 0 : h[std::min(h.size() - 1, static_cast<std::size_t>(0.98 * h.size()))];
    s.eligible = s.height >= opt.min_height;
  }
  // Majority object of each cluster.
  std::vector<int> major(nc, -1);
  for (int c = 0; c < nc; ++c) {
    std::size_t best = 0;
    for (int o = 0; o < no; ++o)
      if (overlap[c][o] > best) best = overlap[c][o], major[c] = o;
  }
  out->clusters = nc;
  for (int c = 0; c < nc; ++c) {
    int parts = 0;
    for (int o = 0; o < no; ++o)
      if (osize[o] && overlap[c][o] >= opt.part_fraction * osize[o]) ++parts;
    if (parts >= 2) ++out->under_segmented;
    // False: most of its labelled points are no object's (table, background).
    std::size_t object_points = 0;
    for (int o = 0; o < no; ++o) object_points += overlap[c][o];
    const bool false_cluster = major[c] < 0 || 2 * object_points < csize[c];
    const bool short_object = !false_cluster && !out->objects[major[c]].eligible;
    if (false_cluster) ++out->false_clusters;
    if (short_object) ++out->short_object_clusters;
    ClusterScore cs;
    cs.cluster = c;
    cs.points = csize[c];
    cs.table_points = ctable[c];
    if (major[c] >= 0) cs.label = labels[major[c]], cs.label_points = overlap[c][major[c]];
    cs.objects_covered = parts;
    cs.false_cluster = false_cluster;
    cs.short_object = short_object;
    out->cluster_scores.push_back(cs);
  }
  for (int o = 0; o < no; ++o) {
    ObjectScore& s = out->objects[o];
    int covering_half = 0, parts = 0, best_c = -1;
    std::size_t best = 0;
    for (int c = 0; c < nc; ++c) {
      if (overlap[c][o] * 2 >= osize[o] && major[c] == o) ++covering_half;
      if (overlap[c][o] >= opt.part_fraction * osize[o] && overlap[c][o] > 0) ++parts;
      if (overlap[c][o] > best) best = overlap[c][o], best_c = c;
      if (overlap[c][o] > 0) s.clusters.push_back({c, overlap[c][o]});
    }
    std::stable_sort(s.clusters.begin(), s.clusters.end(),
                     [](const ClusterShare& a, const ClusterShare& b) { return a.points > b.points; });
    s.clusters_covering = parts;
    s.found = covering_half == 1;
    s.over_segmented = parts >= 2;
    if (best_c >= 0) {
      s.precision = static_cast<double>(best) / static_cast<double>(csize[best_c]);
      s.recall = static_cast<double>(best) / static_cast<double>(osize[o]);
    }
    if (!s.eligible) continue;
    ++out->objects_present;
    if (s.found) ++out->objects_found;
    if (s.over_segmented) ++out->over_segmented;
    if (s.found && !s.over_segmented) ++out->objects_found_once;
    out->object_points += osize[o];
    if (best_c >= 0) {
      out->true_positive_points += best;
      out->cluster_points += csize[best_c];
    }
  }
  out->point_precision = out->cluster_points ? double(out->true_positive_points) / double(out->cluster_points) : 0.0;
  out->point_recall = out->object_points ? double(out->true_positive_points) / double(out->object_points) : 0.0;
  return Status::Ok();
}

}  // namespace pbd::perception
