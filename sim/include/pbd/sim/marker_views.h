// pbd/sim/marker_views.h -- random views of one tag, for evaluation sets with ground truth.
#pragma once

#include <random>
#include <string>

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
};

struct MarkerView {
  SimTag tag;
  double distance_m = 0.0;
  double tilt_deg = 0.0;
};

// Distance and tilt uniform in their ranges, tilt axis and in-plane rotation uniform,
// id uniform over the family, the tag centre anywhere the whole tag stays in view.
// Precondition: ranges valid (checkRanges) and the tag fits in the image at min distance.
MarkerView sampleMarkerView(const PinholeCamera& camera, const MarkerViewRanges& ranges, std::mt19937_64& rng);
Status checkRanges(const MarkerViewRanges& ranges);

}  // namespace pbd::sim
