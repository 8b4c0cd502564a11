// The stages of segmentTabletop (segmentation.h), in the order it runs them, each with
// its contract: crop, plane, object points, clusters (faces and merge rules when
// splitting concave joins), landmarks. Internal to pbd::perception.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"
#include "common.h"

namespace pbd::perception::segmentation {

// --- crop_plane.cpp ---------------------------------------------------------------

// Crop: the finite points of `cloud` within opt.max_range of the sensor, mapped by T to
// the output frame and, with extrinsics, inside the workspace box. Writes s->idx (their
// cloud indices), s->pts (the points, output frame), r->finite_points and
// r->workspace_points. Error: no finite point, or fewer than 3 points kept.
Status cropWorkspace(const PointCloud& cloud, const Pose& T, bool has_extrinsics, const SegmentationOptions& opt,
                     Scratch* s, SegmentationResult* r);

// Plane: the dominant plane of `pts` (output frame), by RANSAC on a deterministic stride
// subsample and two least-squares refits on its inliers; the normal points up (base +z
// with extrinsics, toward `sensor` otherwise). Error: no hypothesis with inliers, or
// (extrinsics) none within max_plane_tilt_deg of horizontal.
struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
};
Status fitTablePlane(const std::vector<Eigen::Vector3f>& pts, bool has_extrinsics, const Eigen::Vector3d& sensor,
                     const SegmentationOptions& opt, PlaneFit* plane);

// The working frame W in the output frame: z = the plane's normal, origin = the sensor
// projected on the plane (base origin's vertical with extrinsics), x = the sensor's
// viewing direction (base x with extrinsics) projected on the plane.
Pose workingFrame(const PlaneFit& plane, const Pose& T, bool has_extrinsics);

// The table split of the workspace points. Classifies every point of s->pts (mapped to W
// in place): table inlier (r->point_class kTablePoint), above the table (s->above), or in
// the near-table band (`low`); fills r->point_class and r->table (plane, frame, inliers,
// polygon). Error: fewer than min_table_points inliers.
struct TableSplit {
  std::vector<Eigen::Vector2d> hull;       // the inliers' convex hull in W
  std::vector<std::uint32_t> table_cloud;  // cloud indices of the inliers the hull was taken from
  std::vector<std::uint32_t> low;          // near-table band: indices into s->pts
};
Status classifyPoints(const PointCloud& cloud, const PlaneFit& plane, const Pose& W, const SegmentationOptions& opt,
                      Scratch* s, TableSplit* split, SegmentationResult* r);

// --- object_points.cpp ------------------------------------------------------------

// The region of the table objects must stand over, in W's xy: the inliers' hull, with
// table_under_corners the near image corners' rays met with the plane added.
ConvexRegion tableRegion(const PointCloud& cloud, const Pose& T, const Pose& W, const TableSplit& split,
                         const std::vector<std::uint32_t>& idx, const SegmentationOptions& opt);

// Object points: the points above the table (s->above) that stand over `region` (straight
// down or along the sensor's ray), averaged on the opt.voxel_size grid. Writes
// s->point_voxel (a kept point's voxel, in creation order), s->kept (its cloud index),
// s->kept_pts (its index in s->pts) and r->object_points.
struct ObjectVoxels {
  std::vector<Eigen::Vector3d> centroid;  // in W, ordered by voxel key (deterministic)
  std::vector<Eigen::Vector3d> color;     // mean RGB, when colours are used
  std::vector<int> rank;                  // voxel in creation order -> its index in key order
};
ObjectVoxels voxelizeObjectPoints(const PointCloud& cloud, const Eigen::Vector3d& sensor_w, const ConvexRegion& region,
                                  bool use_color, const SegmentationOptions& opt, Scratch* s, SegmentationResult* r);

// --- clusters.cpp -----------------------------------------------------------------

// Neighbour lists (CSR) of the voxels within `tol` of each other: the neighbours of k are
// s->nbr[start[k] .. start[k + 1]), in the order of the 27 cells around k's cell (dx, dy,
// dz ascending), then by voxel index.
void neighbourLists(const std::vector<Eigen::Vector3d>& centroid, double tol, Scratch* s, std::vector<int>* start);

// Voxel normals (PCA of each voxel and its neighbours, toward `sensor_w`) and surface
// variation lambda0 / (l0 + l1 + l2) (Pauly et al. 2002; 1 = unknown: fewer than 3
// neighbours).
void voxelNormals(const std::vector<Eigen::Vector3d>& centroid, const std::vector<int>& nbr,
                  const std::vector<int>& start, const Eigen::Vector3d& sensor_w, std::vector<Eigen::Vector3d>* normal,
                  std::vector<double>* curvature);

// The voxel graph the splitting works on (positions in the working frame W, z up).
struct VoxelGraph {
  const std::vector<Eigen::Vector3d>& centroid;
  const std::vector<Eigen::Vector3d>& normal;  // toward the sensor (the cloud's origin)
  const std::vector<double>& curvature;        // surface variation, 1 where unknown
  const std::vector<int>& nbr;                 // CSR neighbour lists (within the cluster tolerance)
  const std::vector<int>& start;
  const std::vector<Eigen::Vector3d>* color;  // mean RGB per voxel, or null
  Eigen::Vector3d sensor;
};

// Clusters: the convex-face segments (kConvexFaces) or the Euclidean flood fill that
// refuses concave joins (kVoxelEdges; all joins without split_concave), then fragments
// under min_cluster_voxels rejoined to the segment they touch most. cluster_of[voxel] and
// the members of each cluster (some emptied by the rejoining), numbered in voxel order.
struct Clusters {
  std::vector<int> cluster_of;
  std::vector<std::vector<int>> members;
};
Clusters clusterVoxels(const VoxelGraph& g, const SegmentationOptions& opt);

// --- faces.cpp --------------------------------------------------------------------

// SplitMethod::kConvexFaces (segmentation.h): a segment label per voxel (faces, then the
// merge rules below).
std::vector<int> convexFaceSegments(const VoxelGraph& g, const SegmentationOptions& opt);

// Fewer flat voxels than this (a 2 x 2 cm patch at 4 mm) make no face.
constexpr int kMinFaceVoxels = 25;
// A rim (mergeRims): both faces' tops, and the join's highest point, within kRimTops of
// the higher top (m): a cup's lip plus Kinect noise.
constexpr double kRimTops = 0.015;
// Boundary votes two faces need before their convexity can merge them (mergeConvexJoins):
// objects standing a few mm apart touch in the voxel graph (cluster_tolerance 12 mm) along
// a short stretch only, where a few votes decide; an edge of one object gives dozens.
// Generated development scenes (pbd dataset segmentation --seed 5): of the joins the
// convexity merged, 3 of 242 within one object and 7 of 31 between two objects had fewer
// than 10 votes; found once 166 (no minimum) -> 169 / 173 / 174 / 174 of 194 at 8 / 16 /
// 24 / 32, the 9 mOSD scenes unchanged at each. 16 lost the real tray of bop_tabletop_d435
// in one more view (81 of 83, under BopRealDataTest's 98%); 8 keeps it.
constexpr int kMinConvexJoinVotes = 8;
// A frame's flat limit: at least its median curvature times this (convexFaceSegments).
constexpr double kNoisyFlatFactor = 1.25;
// Rim voxels that must occlude a concave inside for it to join (joinOccludedInsides):
// as many as a face needs, more than a noisy corner gives.
constexpr int kRimOcclusionVoxels = kMinFaceVoxels;
// Pieces of one top (joinOccludedPieces): how much of the narrower piece's width across
// the gap the other's must overlap, and the narrower over the wider at least.
constexpr double kPieceOverlap = 0.8;

// Where two faces (a < b) touch: the boundary votes of their voxels and the highest voxel
// along the join. Every touching pair is listed.
struct Join {
  int convex = 0, concave = 0;
  double high = -std::numeric_limits<double>::infinity();
};
using Joins = std::map<std::pair<int, int>, Join>;

// --- merge_rules.cpp --------------------------------------------------------------
// Each rule unites faces (labels 0 .. faces-1 in `face`) in `uf`; later rules see the
// segments the earlier ones made. `normal` is the outward voxel normal.

// Faces whose boundary votes, at least kMinConvexJoinVotes of them, are at least
// convex_fraction convex.
void mergeConvexJoins(const Joins& joins, const SegmentationOptions& opt, UnionFind* uf);
// Faces of one height that meet at their common top (a rim: a cup's outside and inside).
void mergeRims(const VoxelGraph& g, const std::vector<int>& face, int faces, const Joins& joins, UnionFind* uf);
// A segment seen inside a touching one from above and not rising above it.
void mergeEnclosed(const VoxelGraph& g, const std::vector<int>& face, int faces, const Joins& joins,
                   const SegmentationOptions& opt, UnionFind* uf);
// A concave segment (a container's inside) hidden behind the rim of one of the same top.
void joinOccludedInsides(const VoxelGraph& g, const std::vector<Eigen::Vector3d>& normal, const std::vector<int>& face,
                         int faces, const SegmentationOptions& opt, UnionFind* uf);
// Two pieces of one top face on both sides of an occluder.
void joinOccludedPieces(const VoxelGraph& g, const std::vector<int>& face, int faces, const SegmentationOptions& opt,
                        UnionFind* uf);

// --- landmarks.cpp ----------------------------------------------------------------

// One landmark per cluster of min_cluster_voxels .. max_cluster_voxels voxels (box of
// its footprint's minimum-area rectangle), sorted by footprint centre (descending y of
// W, ties by x), not yet named (nameObjects does, once their points are final);
// object_of_cluster[c] = its index or -1.
struct Candidate {
  ObjectCluster object;
  int cluster = -1;
  Eigen::Vector2d center;
};
std::vector<Candidate> boxLandmarks(const Clusters& clusters, const std::vector<Eigen::Vector3d>& centroid,
                                    const Pose& W, const SegmentationOptions& opt, std::vector<int>* object_of_cluster);

// Labels the kept points with their object (r->point_class, source_points) and replaces
// the voxel centroids of the objects with a fine model by their fine-grid cell means.
void labelPointsAndFineModels(const Clusters& clusters, const ObjectVoxels& voxels,
                              const std::vector<int>& object_of_cluster, const Pose& W, const SegmentationOptions& opt,
                              Scratch* s, std::vector<Candidate>* candidates, SegmentationResult* r);

// Near-table recovery (SegmentationOptions::recover_near_table): a point of the band
// `low` goes to the object whose lowest voxel's foot is nearest its own.
void recoverNearTable(const std::vector<std::uint32_t>& low, const Clusters& clusters,
                      const std::vector<Eigen::Vector3d>& centroid, const std::vector<int>& object_of_cluster,
                      const SegmentationOptions& opt, const Scratch& s, std::vector<Candidate>* candidates,
                      SegmentationResult* r);

// Names the final objects by their kind (object_kind.h), in their order: "box", "cup",
// "plate", "box 2", ...
void nameObjects(std::vector<ObjectCluster>* objects);

}  // namespace pbd::perception::segmentation
