// pbd/core/landmark_extent.h -- where an object landmark's box reaches vertically.
//
// Kept apart from landmark.h (which nearly every file includes) so that the few users,
// contact intent (core/contact_intent.cpp: what stands on the table) and the executor's
// collision scene (execution/src/plan_execution.cpp: what a grasped object stands on
// now), share one definition.
#pragma once

#include "pbd/core/landmark.h"

namespace pbd {

// The lowest and highest points of a landmark's box (pose, dimensions) along the base
// frame's z, metres. A box turned by R reaches 0.5 * sum_i |R(2, i)| * d_i above and below
// its centre (the support of a box along a direction). Zero extent for a landmark without
// dimensions (base, marker).
struct VerticalExtent {
  double bottom = 0.0;
  double top = 0.0;
};
VerticalExtent verticalExtent(const Landmark& landmark);

}  // namespace pbd
