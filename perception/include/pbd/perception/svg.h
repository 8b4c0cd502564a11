// pbd/perception/svg.h -- a top view of a segmentation, for people (pbd perceive --svg).
#pragma once

#include <string>

#include "pbd/perception/segmentation.h"

namespace pbd::perception {

// SVG document: the table polygon, each cluster's points, its box footprint and x axis,
// and its name, seen from above the table (the working frame's x up the page).
std::string topViewSvg(const SegmentationResult& result, const std::string& title = "");

}  // namespace pbd::perception

namespace pbd::perception {
// For organized clouds: a PNG of the cloud's colours (grey where it has none) with table
// points tinted and each object's points painted in its SVG colour. False (with a
// reason) for unorganized clouds or a failed write.
Status writeSegmentationImage(const std::string& path, const PointCloud& cloud, const SegmentationResult& result);
}  // namespace pbd::perception
