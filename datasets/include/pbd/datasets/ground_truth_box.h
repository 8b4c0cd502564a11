// pbd/datasets/ground_truth_box.h -- the box a perfect view would give: pbd's landmark box
// (segmentation.h) applied to ground-truth-posed object models.
//
// The segmentation's box of a cluster is the minimum-area rectangle of its footprint on
// the table, spanned between its lowest and highest point, over the points it keeps as
// object points: those higher than min_object_height above the table and at most
// max_object_height. The ground-truth box applies that definition to the whole surface
// of the posed models, in the same table frame as the measured landmark (the table plane
// the segmentation found): a mesh's triangles are clipped exactly to that height band
// (so the band's edges are where the surface crosses them), a model of points only
// keeps its points in the band. Comparing a landmark with this box measures what the
// paper's box centre loses to a partial, noisy view, and nothing of the box's own
// definition.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/datasets/bop.h"
#include "pbd/perception/segmentation.h"

namespace pbd::datasets {

struct GroundTruthBox {
  // False when no part of the models lies in the height band (e.g. a flat object under
  // min_object_height).
  bool valid = false;
  Pose pose = Pose::Identity();  // the landmark convention: z = table normal, x along the longer side
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  // Footprint corners on the table plane, in the table frame's x, y, counter-clockwise.
  std::vector<Eigen::Vector2d> footprint;
};

struct PosedModel {
  const BopModel* model = nullptr;
  Pose T_frame_model = Pose::Identity();  // model -> the frame the table is given in
};

// `table_frame`: the table's working frame (perception::TablePlane::frame: z up, origin
// on the plane) in the frame the models are posed in. Uses the options' height band and
// voxel_size (a box is at least one voxel thick, as the segmentation's).
GroundTruthBox groundTruthBox(const std::vector<PosedModel>& models, const Pose& table_frame,
                              const perception::SegmentationOptions& options);

// The four corners of a landmark box's footprint in the table frame's x, y.
std::vector<Eigen::Vector2d> boxFootprint(const Pose& box, const Eigen::Vector3d& dimensions, const Pose& table_frame);

// Area of the intersection of two convex polygons (counter-clockwise), m^2.
double convexOverlapArea(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b);
double polygonArea(const std::vector<Eigen::Vector2d>& polygon);

}  // namespace pbd::datasets
