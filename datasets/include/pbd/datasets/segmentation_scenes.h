// pbd/datasets/segmentation_scenes.h -- generated labelled scenes for scoring a tabletop
// segmentation (`pbd dataset segmentation`, scored by `pbd eval-segmentation`).
//
// The scenes are sim/segmentation_scenes.h's (stacked, touching, occluded, grazing),
// rendered by the simulated Kinect (depth_camera.h, default noise). Each point carries
// the label of the surface its reported depth is of, in the mOSD convention that
// `pbd eval-segmentation` reads (segmentation_eval.h): 0 none (the floor), 1 the table,
// 20, 30, 40, ... the scene's objects in order. A set directory holds `<name>.pcd` per
// scene (organized 640x480, camera optical frame, binary_compressed, fields x y z label)
// and `scenes.json`: {"format": "pbd-segmentation-scenes", "version": 1, "seed",
// "per_class", "scenes": [{"name", "class", "objects": [{"label", "kind", "size": [x, y,
// z], "visible_pixels"}]}]}.
#pragma once

#include <cstdint>
#include <string>

#include "pbd/core/status.h"
#include "pbd/datasets/object_views.h"
#include "pbd/perception/cloud.h"
#include "pbd/sim/segmentation_scenes.h"

namespace pbd::datasets {

// The label of scene object k (mOSD: label / 10 is the object).
inline std::uint32_t segmentationLabel(int k) { return static_cast<std::uint32_t>(20 + 10 * k); }

// The scene rendered (with its render seed) as a labelled organized cloud in the camera
// optical frame; `visible_pixels` (optional) gets each object's pixel count.
perception::PointCloud renderLabelledScene(const sim::SegmentationScene& scene, std::vector<int>* visible_pixels = nullptr);

// Writes planSegmentationScenes(seed, per_class) into `dir` (created).
Status writeSegmentationScenes(std::uint64_t seed, int per_class, const std::string& dir, const Progress& progress = {});

}  // namespace pbd::datasets
