// pbd/sim/marker_views.h -- random views of one tag, for evaluation sets with ground truth.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "pbd/sim/tag_renderer.h"

namespace pbd::sim {

struct MarkerViewRanges {
  double min_distance_m = 0.5;  // camera centre to tag centre
  double max_distance_m = 1.5;
  double min_tilt_deg = 0.0;  // angle between the tag's normal and its line of sight to the camera
  double max_tilt_deg = 60.0;
  double tag_size_m = 0.10;
  std::string family = "tag36h11";
  int image_margin_px = 8;  // the tag with its quiet zone stays this far inside the image
  // What the tag is stuck on: "board" (a grey board of its own in front of a wall),
  // "table" (flat on a table top), "object" (on the top or a side face of a box
  // standing on a table), or "mixed" (each frame one of the three, uniformly).
  // Default "mixed".
  std::string placement = "mixed";
};

struct MarkerView {
  SimTag tag;
  double distance_m = 0.0;
  double tilt_deg = 0.0;
  // "board", "table", "object_top" or "object_side": what the tag lies on.
  std::string placement = "board";
  // The table and box faces around the tag (empty for "board"); the tag lies in the
  // plane of one of them, inside it.
  std::vector<SimSurface> surfaces;
  // For the object placements: the box (centre pose in the camera frame, edge lengths).
  Pose camera_T_box = Pose::Identity();
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();
};

// Distance and tilt uniform in their ranges, tilt axis and in-plane rotation uniform,
// id uniform over the family, the tag centre anywhere the whole tag stays in view.
// The pose is drawn first and the supporting surface is built around it (a table
// plane through the tag; a box whose face contains the tag, standing on a table whose
// top faces the camera), so every placement has the same distance and tilt spread.
// Precondition: ranges valid (checkRanges) and the tag fits in the image at min distance.
MarkerView sampleMarkerView(const PinholeCamera& camera, const MarkerViewRanges& ranges, std::mt19937_64& rng);
// The scene to render for a view: its tag (with its own board only for "board") and surfaces.
// Surface placements put the wall beyond the depth range (no depth return behind the table).
SimScene markerViewScene(const MarkerView& view);
Status checkRanges(const MarkerViewRanges& ranges);

}  // namespace pbd::sim
