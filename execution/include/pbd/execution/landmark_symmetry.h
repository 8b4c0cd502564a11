// pbd/execution/landmark_symmetry.h -- the rotational symmetry of an object landmark
// about the table normal, and the seen landmark's yaw resolved to the symmetry-
// equivalent nearest its demonstration yaw (issues 7, 8, 11).
//
// Why. Tabletop segmentation (perception/segmentation.h) puts an object landmark's x
// axis along the longer side of the minimum-area rectangle of its footprint, with the
// yaw in (-90, 90] deg. That frame is fixed to the object only as far as the footprint
// tells: a box's rectangle is the same under a half turn (the default scene's snack
// box, long side near 90 deg, came back at -89 deg in 3 views and +89 deg in 5); a
// square footprint under quarter turns; the rectangle of a round object's footprint
// turns with the sensor noise (the default scene's cup and plate anywhere from -88 to
// +54 deg). A step demonstrated relative to such a landmark turned with its arbitrary
// frame (task 2's failing side approach to a round bottle was put down to it; it still
// fails with the resolution: docs/results.md, the 12-task benchmark).
//
// Symmetry of a landmark (yawSymmetry):
//   - kNone: the base, markers (a fiducial's id fixes its frame), anything not an object.
//   - kContinuous (round: cylinder, cup, bowl, plate): a square footprint (below) whose
//     points fill less of their rectangle than a box would (footprintFill: the convex
//     hull of the landmark's points seen from above over the rectangle's area: a disc
//     fills pi/4 = 0.785 of its square, a box all of its rectangle).
//   - kQuarterTurn (4-fold): a square footprint that is not round.
//   - kHalfTurn (2-fold): any other object (width and length differ).
// Square: width and length differ by at most SymmetryOptions::square_tolerance.
// An object without enough points to judge roundness is a box (half or quarter turn):
// its frame then keeps a quarter-turn ambiguity at most.
//
// Resolution (resolveSymmetricYaw): the seen landmark is turned about its own z axis
// (the table normal) by the multiple of its symmetry period (180 or 90 deg) that
// brings its x axis nearest the demonstration landmark's; a round one by exactly the
// angle to the demonstration's x axis (it keeps the demonstration's yaw and the
// position seen now). The turned landmark is the same object: its points are expressed
// in the turned frame and, for an odd number of quarter turns, width and length swap.
// An object that really turned keeps its turn modulo the symmetry: a 2-fold box turned
// 60 or 90 deg stays turned by 60 or 90 deg; only the 180 deg its footprint cannot
// tell apart is resolved. The executor (keyframe_executor.h) resolves every matched
// object landmark this way before its ICP refinement, whose own yaw hypotheses then
// start from the resolved frame, and a round landmark's refined yaw is resolved again
// (its ICP yaw is as arbitrary as the footprint's).
#pragma once

#include <string>

#include "pbd/core/landmark.h"
#include "pbd/core/se3.h"

namespace pbd {

enum class YawSymmetry {
  kNone,         // no symmetry: the frame is kept as seen
  kHalfTurn,     // 2-fold: a box whose width and length differ
  kQuarterTurn,  // 4-fold: a box with a square footprint
  kContinuous,   // round: any yaw is the same object
};

// "none", "half turn", "quarter turn", "continuous".
const char* toString(YawSymmetry symmetry);

struct SymmetryOptions {
  // Width and length closer than this (m) make a square footprint. Default 0.02 m:
  // segmentation measures each extent between voxel centroids (voxel 4 mm,
  // SegmentationOptions::voxel_size), so each extent is short by 0 to 1 voxel, and the
  // edges of a partial view add Kinect noise. Measured on 96 generated views of the
  // catalogue (sim/object_scenes.h; tests/execution/landmark_symmetry_test.cpp with 96
  // views, 433 objects): round and square objects up to 1.4 cm (a cup), rectangular
  // boxes 4.2 cm and more (the sponge, 14 x 9 cm).
  double square_tolerance = 0.02;
  // A square footprint whose points fill less than this of its rectangle is round.
  // Default 0.85: a disc fills pi/4 = 0.785 of its square; measured on the same views
  // 0.779-0.836 for the cups, bowls, plates, bottles and jars, 0.871-0.973 for the 5 cm
  // block (the square box whose corner voxels cost the most).
  double round_max_fill = 0.85;
  // Fewer points than this cannot tell round from square: such a landmark counts as a
  // box. Default 30 (segmentation's min_cluster_voxels).
  int min_shape_points = 30;

  bool IsValid(std::string* error) const;
};

// The fraction of the landmark's footprint rectangle (dimensions x * y) covered by the
// convex hull of its points projected on the landmark's xy plane, in [0, 1]; -1 when it
// has fewer than options.min_shape_points points or no footprint.
double footprintFill(const Landmark& landmark, const SymmetryOptions& options = {});

// The landmark's symmetry about its z axis (see the file comment).
YawSymmetry yawSymmetry(const Landmark& landmark, const SymmetryOptions& options = {});

// The symmetry the executor resolves a matched pair with: that of the demonstration's
// landmark (the object as the action knows it), judged from the landmark seen now
// when the demonstration's has too few points to tell round from square (a landmark
// made by hand). kNone unless both are objects.
YawSymmetry pairSymmetry(const Landmark& demonstrated, const Landmark& seen, const SymmetryOptions& options = {});

// The angle (rad, in (-pi, pi]) to turn `from` about its own z axis so its x axis
// points nearest to `to`'s x axis (that axis projected on from's xy plane).
double yawBetween(const Pose& from, const Pose& to);

// The same object landmark in its frame turned about its z axis by `turn` rad: pose *
// Rz(turn), points expressed in the turned frame, width and length swapped when the
// turn is nearer an odd quarter turn than an even one.
Landmark turnLandmark(const Landmark& landmark, double turn);

struct YawResolution {
  YawSymmetry symmetry = YawSymmetry::kNone;
  // The turn applied to the seen landmark about its z axis, rad (0 when none).
  double turn = 0.0;
};

// `seen` turned to the symmetry-equivalent yaw nearest `demonstrated`'s (see the file
// comment); `seen` itself for kNone. `resolution` (may be null) says what was done.
Landmark resolveSymmetricYaw(const Landmark& demonstrated, const Landmark& seen, YawSymmetry symmetry,
                             YawResolution* resolution = nullptr);

}  // namespace pbd
