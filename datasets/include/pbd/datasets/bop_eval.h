// pbd/datasets/bop_eval.h -- object landmarks scored on recorded views with ground-truth
// poses (BOP layout, bop.h; or pbd's own poses file, recorded_views.h): pbd
// eval-localization --bop.
//
// Per view: the depth image as a cloud in the camera frame, segmented with no robot (the
// table is the dominant plane, segmentation.h), and per ground-truth instance:
//  - visibility: the fraction of the instance's silhouette (its model's surface points
//    splatted into the image) that is inside the image and not hidden by another
//    instance; it is present when that is at least min_visible_fraction;
//  - detection: each instance goes to the landmark whose box holds the most of it (the
//    intersection of the landmark's box and the instance's ground-truth box, both on the
//    table, over the smaller of the two volumes, at least min_box_overlap). A landmark
//    with one instance finds it alone, one with several found them merged (a tray with
//    what stands in it), a landmark with none is false;
//  - box-centre offset: the landmark's box against the ground-truth box of its instances
//    (ground_truth_box.h: pbd's box of the posed models in the same table frame): the
//    position error, split into along the camera's horizontal ray to the object, across
//    it and vertical (a depth bias of the sensor or of the ground truth along the ray
//    shows in the first), and the yaw error modulo a half turn where the ground-truth
//    footprint's sides differ by more than square_tolerance (else yaw is not scored).
// Multi-view consistency, per scene with camera poses and at least two views: the same
// landmark (same instances) expressed in its first instance's true frame in every view
// (pose_spread.h), once as the box found in each view and once as ICP
// (refinement.h) aligning the landmark recorded in a demonstration view (as at a
// demonstration) to the landmark found in every other view (as at execution). The
// demonstration views are every demonstration_every-th view in image-id order of
// the views where that landmark was found (the 1st, the (k+1)-th, ...); every other view
// is aligned to one of them, in turn (the j-th other view to demonstration j mod M): one
// alignment per view. The spread is taken per demonstration view and pooled.
// A real ground truth is imperfect (a constant offset of the object's pose, a sensor bias
// along the ray); the spread does not depend on a constant offset, the absolute offsets
// are reported beside it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "pbd/datasets/bop.h"
#include "pbd/datasets/localization_eval.h"
#include "pbd/datasets/pose_spread.h"
#include "pbd/perception/refinement.h"
#include "pbd/perception/segmentation.h"

namespace pbd::datasets {

// The segmentation of recorded views: the defaults, but every object's model (what ICP
// aligns) its 4 mm voxel centroids (fine_model_grid 0). A close-range sensor (a D435 at
// 0.3-0.6 m) puts 5-10x the voxels' points into the 1 mm fine model of objects up to 15 cm
// long, and an object near that length (the tray of bop_tabletop_d435 with what stands in it,
// 135-156 mm from view to view) gets a fine model in some views and voxels in others. On the
// tuning half of bop_tabletop_d435 (even image ids) voxel models took the evaluation's CPU
// from 23.5 to 7.3 s and the tray's ICP spread median from 12.8 to 12.3 mm
// (docs/localization-real.md).
perception::SegmentationOptions recordedViewSegmentation();

struct BopEvalOptions {
  perception::SegmentationOptions segmentation = recordedViewSegmentation();
  perception::RefinementOptions refinement;
  double min_visible_fraction = 0.5;
  double min_box_overlap = 0.5;
  // Detection is also reported for instances whose ground-truth box is at least this tall.
  double tall_height = 0.04;
  double square_tolerance = 0.1;
  int demonstration_every = 10;
  // False: no ICP (box centres and detection only).
  bool refine = true;
  // Reads a view's cloud; default: loadBopDepth.
  std::function<Status(const BopView&, perception::PointCloud*)> load_cloud;
  bool IsValid(std::string* error) const;
};

enum class InstanceOutcome { kNotPresent, kFoundAlone, kFoundMerged, kMissed };
const char* toString(InstanceOutcome outcome);

struct BopInstanceRecord {
  int scene_id = 0, im_id = 0, obj_id = 0, copy = 0;
  double visible_fraction = 0;
  double gt_height = 0;  // of the instance's own ground-truth box, m (0: none in the band)
  InstanceOutcome outcome = InstanceOutcome::kMissed;
  int landmark = -1;     // index in the view's segmentation, -1 none
  std::string group;     // the landmark's instances, e.g. "2#0+1#0+1#1" (obj_id#copy)
  // Box-centre offset against the landmark's ground-truth box (for every instance of a
  // found landmark), m and deg; yaw_error_deg -1 where yaw is not scored.
  double position_error = 0, along_ray = 0, across_ray = 0, vertical = 0, yaw_error_deg = -1;
};

// One ICP alignment of the consistency score: the demonstration view's landmark aligned to
// the landmark of another view. Its error is exact where the ground truth is consistent: the
// demonstration's landmark carried to the other view by the two ground-truth poses is where
// a perfect alignment puts it. Errors in the object's frame (x, y, z of the first instance's
// model), m; yaw about the table normal, deg (-1 where yaw is not scored).
struct BopIcpPairRecord {
  int scene_id = 0, demo_im_id = 0, im_id = 0;
  std::string group;
  bool refined = false, rejected_far = false;
  double fitness = 0, agreement = 0, rmse = 0;
  Eigen::Vector3d box_error = Eigen::Vector3d::Zero(), icp_error = Eigen::Vector3d::Zero();
  double box_yaw_deg = -1, icp_yaw_deg = -1;
  // The ICP yaw error over a whole turn (a half-turned fit of a box shows as ~180), deg.
  double icp_turn_deg = 0;
  int hypotheses = 0, best_hypothesis = 0;
  // How far apart the two cameras look at the object: the angle about the table normal
  // between the directions from the object's origin to the demonstration's camera and to
  // this view's, deg in [0, 180].
  double view_azimuth_deg = 0;
  Eigen::Vector3d demo_dimensions = Eigen::Vector3d::Zero(), dimensions = Eigen::Vector3d::Zero();  // the boxes, m
  int demo_points = 0, points = 0;  // the clusters' points
};

struct BopGroupSummary {
  int scene_id = 0;
  std::string group;
  int views_found = 0;
  ErrorStats box_offset;  // absolute offsets against the ground-truth box
  double median_along_ray = 0, median_across_ray = 0, median_vertical = 0;  // signed, m
  bool yaw_scored = false;
  // Consistency (0 counts when the scene has no camera poses or one view).
  SpreadStats box_spread, icp_spread;
  int demonstration_views = 0, icp_pairs = 0, icp_rejected = 0;
  // Alignments that end more than a quarter turn from the truth about the table normal (a
  // box's half turn, which the yaw spread, taken modulo a half turn, does not show); 0 where
  // yaw is not scored.
  int icp_half_turned = 0;
};

struct BopEvalReport {
  int views = 0, views_without_table = 0;
  int present = 0, found_alone = 0, found_merged = 0, false_landmarks = 0;
  int tall_present = 0, tall_found = 0;
  std::vector<BopInstanceRecord> records;  // every instance of every view
  std::vector<BopGroupSummary> groups;     // per scene and landmark group seen
  std::vector<BopIcpPairRecord> icp_pairs; // every ICP alignment of the consistency score
  double median_segmentation_ms = 0, median_icp_ms = 0;  // CPU of the working thread
  double cpu_seconds = 0;                                 // the whole evaluation's CPU time
};

Status evaluateBop(const BopDataset& dataset, const BopEvalOptions& options, BopEvalReport* report,
                   const Progress& progress = {});

// Visible fraction of each instance of `view` (see above), in instance order.
std::vector<double> visibleFractions(const BopDataset& dataset, const BopView& view);

}  // namespace pbd::datasets
