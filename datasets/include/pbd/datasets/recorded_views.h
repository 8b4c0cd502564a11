// pbd/datasets/recorded_views.h -- a user's own recordings with ground-truth poses, without
// BOP tooling: a directory of PCD/PLY clouds and one JSON file that says where the objects
// are (docs/own-recordings.md). Read into the same form as a BOP dataset (bop.h), so that
// `pbd eval-localization --views FILE` scores them as `--bop` does.
//
//   { "format": "pbd-recorded-views", "version": 1,
//     "intrinsics": {"width", "height", "fx", "fy", "cx", "cy"},     the camera of the clouds
//     "models": {"1": "models/box.ply", ...},                        PLY, metres, by object id
//     "views": [ {"cloud": "view_000.pcd",                            camera frame, metres
//                 "T_world_camera": [16 numbers, row-major 4x4],      optional: the camera's pose
//                 "objects": [ {"id": 1, "T_camera_object": [16 numbers]} ] } ] }
// Paths are relative to the file. Each object id must have a model; an id listed twice in
// one view is two copies of that object (in the same order in every view).
#pragma once

#include <string>

#include "pbd/datasets/bop.h"

namespace pbd::datasets {

Status readRecordedViews(const std::string& path, BopDataset* dataset);

// Loads a recorded view's cloud (perception::loadCloud: .pcd, .ply; a .png depth image
// with the file's intrinsics) and checks that it is organized at the intrinsics' size
// or unorganized.
Status loadRecordedCloud(const BopView& view, perception::PointCloud* cloud);

}  // namespace pbd::datasets
