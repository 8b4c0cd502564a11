// pbd/perception/segmentation.h -- tabletop segmentation into object landmarks.
//
// The paper's pipeline (Alexandrova et al. 2014, Sec. II-A, after the PR2 tabletop
// segmentation it used): crop to the workspace, RANSAC the dominant plane (the
// table), keep the points above it, cluster them (Euclidean), one object landmark
// per cluster. pbd's landmark for a cluster:
//   - frame: z along the table normal (up), x along the longer side of the minimum-
//     area rectangle of the cluster's footprint on the table, origin at the centre of
//     the box that rectangle spans between the cluster's lowest and highest point;
//   - descriptor (dimensions): extents along the landmark's x, y, z (so x >= y);
//   - model: the cluster's voxel-filtered points, in the landmark frame (for objects up
//     to 15 cm long its points on a 1 mm grid: SegmentationOptions::fine_model_grid).
// Output order is deterministic: by the footprint centre, left to right as seen from
// the sensor (descending y of the working frame), ties by x.
//
// Frames. With `T_base_cloud` (camera-to-base extrinsics, or identity for a cloud
// already in base_link) everything is in base_link and "up" is base +z (the plane
// must be within `max_plane_tilt_deg` of horizontal). Without it (a recorded cloud,
// no robot) results stay in the cloud's frame and "up" is the dominant plane's normal
// oriented toward the sensor; the working frame then sits on the plane below the
// sensor, x pointing away from it.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/landmark.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/perception/cloud.h"

namespace pbd::perception {

struct SegmentationOptions {
  // Workspace crop, in base_link (only with extrinsics): an axis-aligned box in front
  // of the PR2 that holds a table of ordinary height (0.4-1.2 m) within arm's reach.
  Eigen::Vector3d workspace_min{0.2, -1.2, 0.3};
  Eigen::Vector3d workspace_max{1.6, 1.2, 1.6};
  // Points farther than this from the sensor are dropped (Kinect v1 depth noise grows
  // ~quadratically; beyond ~3.5 m it is several cm, Nguyen et al. 2012).
  double max_range = 3.5;
  // Plane search: RANSAC hypotheses, inlier distance (m). 1.5 cm covers Kinect axial
  // noise at ~2 m (sigma ~6 mm) plus slight table warp.
  int ransac_iterations = 300;
  double plane_distance = 0.015;
  // Max points the plane search looks at (a deterministic stride subsample; the plane
  // is then refined and applied to every point).
  int plane_sample_points = 20000;
  // With extrinsics: the table's normal must be within this angle of base +z.
  double max_plane_tilt_deg = 20.0;
  // A table needs at least this many inlier points (fewer: "no table plane").
  int min_table_points = 2000;
  // Object points: height above the plane in (min_object_height, max_object_height].
  // 1 cm separates the object from table noise (3 sigma at ~1.3 m range).
  double min_object_height = 0.01;
  double max_object_height = 0.6;
  // Object points must project within the table's polygon grown by this margin: straight
  // down, or along the sensor's ray (a point seen in front of the table top is over it even
  // where the image's lower border cuts off the table under it; see segmentation.cpp).
  double table_margin = 0.02;
  // Beyond the paper: where the visible table reaches both image borders that meet at a
  // corner of the near border (the two corners whose rays meet the plane nearest the
  // sensor; the table's edges are out of view on both sides), the table goes on under it
  // (the corner ray's meeting with the plane joins the polygon objects must stand over):
  // objects there, hiding the table, cut off by both borders, are kept (mOSD test58).
  // Needs a cloud in a camera frame (z forward) seen from above the plane.
  bool table_under_corners = true;
  // Near-table recovery (beyond the paper): an object's bottom, below min_object_height, is
  // cut away with the table. A point in that band, at least 2 sensor-noise sigmas above the
  // plane (sigma of Nguyen et al. 2012 at the point's range; table noise exceeds it for 2.3%
  // of the table's points), whose top-view foot lies
  // within near_table_radius of the foot of one of an object's lowest voxels (the bottom
  // cluster_tolerance above the cut) is that object's: labelled in point_class and counted
  // in source_points. The landmark's box and model are left as they were.
  // 4 mm = one voxel: the lowest voxels' centroids sit up to half a voxel inside the
  // surface, plus ~1.5 mm lateral Kinect noise at 1 m.
  bool recover_near_table = true;
  double near_table_radius = 0.004;
  // Voxel filter of the object points (m); the voxel centroids are what is clustered and
  // what the landmark's box spans, and the model points of objects without a fine model.
  double voxel_size = 0.004;
  // Fine models (beyond the paper): an object whose box is at most fine_model_max_length
  // long (its footprint's longer side) keeps as its points, the model ICP aligns at
  // execution (refinement.h), the cluster's input points averaged on a grid of
  // fine_model_grid (m) instead of the voxel centroids. The near-table recovery's points
  // are left out, as they are of the voxels. For such objects the 4 mm voxel centroids
  // are too few and too coarse to fix a yaw: ICP's median yaw error on the generated sets
  // went 0.180 -> 0.175 deg (seed 7, the tuning set; 2 mm gave 0.182) and 0.171 -> 0.160 deg
  // (seed 2026), blocks 0.67 -> 0.61 and 0.78 -> 0.72 deg (perception/README.md, 2026-12-18
  // finepts); boxes, lunchboxes and trays (15-40 cm) measure 0.08-0.14 deg on voxels.
  // Defaults 0.001 m (finer than the Kinect's ~1.7 mm pixel spacing at 1 m: about every
  // point) and 0.15 m; fine_model_grid 0: voxel centroids for every object, else in
  // [0.0001, voxel_size].
  double fine_model_grid = 0.001;
  double fine_model_max_length = 0.15;
  // Euclidean clustering: voxels closer than this are one object.
  double cluster_tolerance = 0.012;
  // Split clusters where surfaces meet at a sharp concave edge (objects touching or
  // stacked), after LCCP's locally-convex connectivity (Stein et al., CVPR 2014); beyond
  // the paper, which used Euclidean clusters only. Concave joins whose normals differ by
  // less than concave_angle_deg are kept (curved surfaces, noise).
  bool split_concave = true;
  double concave_angle_deg = 25.0;
  // How clusters are split (with split_concave):
  //  - kConvexFaces (default): smooth faces first, then faces merged where they meet
  //    convexly. Region growing (PCL's RegionGrowing, after Rabbani et al. 2006) joins
  //    neighbouring voxels whose normals differ by less than smooth_angle_deg, growing
  //    only from flat voxels (curvature <= flat_curvature), so a crease's blended normals
  //    stop it instead of leaking through. Voxels at edges take the nearest face. Two
  //    faces then merge when most of their boundary is convex by LCCP's test (Stein et
  //    al., CVPR 2014), each side's normal taken from a patch of radius
  //    convex_patch_radius of that face's own voxels: a normal that does not blend
  //    across the edge, which is what the voxel test lacks. Faces of one height that
  //    meet at their tops (a cup's rim: outside and inside) merge, and so does a face
  //    whose top-view footprint lies inside a touching segment's and that is not higher
  //    (a cup's inner bottom).
  //    With a sensor above the table, a concave segment (the inside of a bowl or cup,
  //    mean n . (x - centroid) below -voxel_size) also joins a segment of the same top
  //    (within 1.5 cm) whose top band occludes it along at least 25 voxels
  //    (join_occluded_insides): seen obliquely over its near rim, a container's inner
  //    bottom is hidden and its outer front wall and far inner wall do not touch. And two
  //    pieces of one top on both sides of an occluder join (join_occluded_pieces).
  //  - kVoxelEdges: the previous method: the flood fill of the Euclidean clustering
  //    refuses joins of single voxels at concave edges (voxel normals blend across a
  //    crease, so touching objects often stay merged).
  enum class SplitMethod { kConvexFaces, kVoxelEdges };
  SplitMethod split_method = SplitMethod::kConvexFaces;
  // kConvexFaces: max normal change between neighbouring voxels of one face (deg); a
  // voxel is flat when its neighbourhood's surface variation lambda0 / (l0 + l1 + l2)
  // (Pauly et al. 2002) is at most flat_curvature (a plane with Kinect noise at ~1.2 m
  // measures ~0.01-0.03, a voxel on a 90 deg edge ~0.1); the fraction of two faces'
  // boundary votes that must be convex for them to merge (0.7 was chosen on the mOSD
  // scenes and the simulated touching/stacked tests: at 0.5 a concave join with a
  // noisy corner, 35 of 60 votes convex, merged two boxes).
  double smooth_angle_deg = 10.0;
  double flat_curvature = 0.04;
  double convex_patch_radius = 0.02;
  double convex_fraction = 0.7;
  // kConvexFaces: join a container's inside to the rim that occludes it (see above).
  bool join_occluded_insides = true;
  // kConvexFaces: join two pieces of one top face seen on both sides of an occluder: at
  // one height, as wide as each other across the line joining them, the gap between them
  // hidden from the sensor all along (mOSD test24: a box seen in front of and behind
  // another lying across it). Two equal boxes in a row whose gap is hidden are joined too.
  bool join_occluded_pieces = true;
  // When > 0 and the cloud has colours: neighbouring voxels whose mean RGB differ by
  // more than this (Euclidean, 0-255 units) are not joined (colour region growing, as in
  // PCL's RegionGrowingRGB). Off by default: printed packaging splits.
  double color_threshold = 0.0;
  // Clusters with fewer voxels are noise (flying pixels at depth edges).
  int min_cluster_voxels = 30;
  int max_cluster_voxels = 200000;
  // Seed of the RANSAC sampler (same input + same seed = same output).
  unsigned seed = 1;

  // False (with a reason) when a value is out of its meaningful range.
  bool IsValid(std::string* why = nullptr) const;
};

struct TablePlane {
  // n . p + offset = 0 in the output frame; n points up (away from the table top).
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  // The working frame in the output frame: z = normal, origin on the plane.
  Pose frame = Pose::Identity();
  // Convex hull of the plane's inliers, counter-clockwise seen from above, on the plane.
  std::vector<Eigen::Vector3d> polygon;
  std::size_t inliers = 0;
};

struct ObjectCluster {
  // Object landmark; pose in the output frame, points in the landmark frame.
  Landmark landmark;
  // The same points as the landmark's model (voxel centroids, or the fine model) in the
  // output frame.
  std::vector<Eigen::Vector3f> points;
  // Footprint: minimum-area rectangle corners (output frame, on the table plane).
  std::vector<Eigen::Vector3d> footprint;
  // Number of input points that fell in this cluster's voxels.
  std::size_t source_points = 0;
};

struct SegmentationTimings {
  // CPU milliseconds of the calling thread (one core).
  double crop_ms = 0, plane_ms = 0, voxel_ms = 0, cluster_ms = 0, boxes_ms = 0, total_ms = 0;
  // Parts of the stages above (already included in them), for profiling:
  //  plane_ms = ransac_ms (sample, hypotheses, refit) + classify_ms (every point's height,
  //             table / above / near-table band, the table's hull);
  //  cluster_ms = neighbours_ms (neighbour lists) + normals_ms (voxel PCA) + split_ms
  //             (faces, votes, merges, fragments);
  //  boxes_ms includes near_table_ms (the recovery).
  double ransac_ms = 0, classify_ms = 0, neighbours_ms = 0, normals_ms = 0, split_ms = 0, near_table_ms = 0;
};

struct SegmentationResult {
  // Not OK: the message names the input and the reason (all-NaN, empty workspace,
  // no table plane, bad options); the rest is then empty.
  Status status = Status::Ok();
  // "base_link" with extrinsics, else the cloud's frame (or "camera").
  std::string frame;
  TablePlane table;
  std::vector<ObjectCluster> objects;
  // Per input point: cluster index >= 0, kTablePoint, or kOtherPoint.
  static constexpr int kTablePoint = -2;
  static constexpr int kOtherPoint = -1;
  std::vector<int> point_class;
  std::size_t input_points = 0, finite_points = 0, workspace_points = 0, object_points = 0;
  // Points given to objects by the near-table recovery (also counted in their source_points).
  std::size_t near_table_points = 0;
  SegmentationTimings timings;
};

// `name` is used in messages (usually the file name).
SegmentationResult segmentTabletop(const PointCloud& cloud, const std::optional<Pose>& T_base_cloud,
                                   const SegmentationOptions& options = {}, const std::string& name = "cloud");

// Minimum-area enclosing rectangle of 2D points (rotating the convex hull's edges):
// centre, yaw of the longer side in (-pi/2, pi/2], extents (longer, shorter).
struct Rectangle2d {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double yaw = 0.0;
  Eigen::Vector2d extents = Eigen::Vector2d::Zero();
};
Rectangle2d minAreaRectangle(const std::vector<Eigen::Vector2d>& points);
// Convex hull (Andrew's monotone chain), counter-clockwise, no collinear points.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> points);

}  // namespace pbd::perception
