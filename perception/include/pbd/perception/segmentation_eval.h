// pbd/perception/segmentation_eval.h -- scoring a segmentation against per-point labels
// (pbd eval-segmentation on the mOSD scenes).
//
// Ground truth (mOSD README): label 0 invalid, 1-9 table, >= 20 objects; label / 10 is
// the object, label % 10 its part. mOSD gives disjoint parts of one object different
// labels because a model-free method cannot join them (an occluded object seen in two
// pieces), but its annotators also split some connected objects (a cup's inside from
// its outside, learn33). Two levels of ground truth, both from the README:
//   - parts: every label >= 20 is one ground-truth segment (the model-free unit);
//   - objects: labels merged by label / 10 (its merge_object_parts scheme), the unit a
//     landmark stands for (one landmark per cup, not two).
// Scoring, after the Object Segmentation Database's (Richtsfeld et al., IROS 2012):
// every cluster is matched to the object holding most of its points; an object is
// found when exactly one cluster covers at least half of it; over-segmented when two or
// more clusters each hold at least `part_fraction` of it; a cluster is under-segmented
// when it holds at least `part_fraction` of two or more objects. Point precision and
// recall of an object are those of its best cluster (largest overlap); overall values
// pool the points of the eligible objects (at least `min_height` tall above the table).
// A cluster is false when most of its labelled points are no object's (table or
// background); one whose majority object is too short to be scored is counted apart.
#pragma once

#include <string>
#include <vector>

#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"

namespace pbd::perception {

struct SegmentationScoreOptions {
  double min_height = 0.03;     // objects shorter than this are reported but not scored
  double part_fraction = 0.10;  // of an object's points, for over/under-segmentation
  // Score against whole objects (labels merged by label / 10) instead of mOSD's parts.
  // Default false (parts, mOSD's own labels as stored).
  bool merge_object_parts = false;
};

// Points of one ground-truth object that fell in one cluster.
struct ClusterShare {
  int cluster = -1;  // index into SegmentationResult::objects (landmark "object<cluster + 1>")
  std::size_t points = 0;
};

struct ObjectScore {
  std::uint32_t label = 0;
  std::size_t points = 0;
  double height = 0;  // 98th percentile of point heights above the table plane
  bool eligible = false, found = false, over_segmented = false;
  int clusters_covering = 0;  // clusters holding at least part_fraction of it
  double precision = 0, recall = 0;
  // Every cluster holding some of its points, most points first (ties by cluster index):
  // where an over-segmented object's pieces went.
  std::vector<ClusterShare> clusters;
};

// One cluster of the segmentation, against the ground truth.
struct ClusterScore {
  int cluster = -1;           // index into SegmentationResult::objects
  std::size_t points = 0;     // its labelled points (label != 0)
  std::uint32_t label = 0;    // the object holding most of its points (0: none, only table/background)
  std::size_t label_points = 0;
  std::size_t table_points = 0;  // points labelled table (1-9)
  int objects_covered = 0;    // objects of which it holds at least part_fraction (>= 2: under-segmented)
  bool false_cluster = false;  // mostly no object's points (table, background, none)
  bool short_object = false;   // its majority object is shorter than min_height (not scored)
};

struct SceneScore {
  std::string name;
  int objects_present = 0, objects_found = 0, over_segmented = 0, under_segmented = 0;
  int objects_found_once = 0;  // found and not over-segmented ("found once")
  // false: clusters whose points are mostly no object's (table, background);
  // short_object_clusters: clusters whose majority object is shorter than min_height (a
  // real object, found, but not scored: neither a false cluster nor a found object).
  int clusters = 0, false_clusters = 0, short_object_clusters = 0;
  std::size_t true_positive_points = 0, cluster_points = 0, object_points = 0;
  double point_precision = 0, point_recall = 0;
  std::vector<ObjectScore> objects;
  std::vector<ClusterScore> cluster_scores;  // one per cluster, in cluster order
  double segmentation_ms = 0;
};

// `cloud` must carry labels. The message names the scene when it does not.
Status scoreSegmentation(const PointCloud& cloud, const SegmentationResult& result, const std::string& name,
                         const SegmentationScoreOptions& options, SceneScore* score);

}  // namespace pbd::perception
