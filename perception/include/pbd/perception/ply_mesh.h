// pbd/perception/ply_mesh.h -- a PLY mesh (object models: BOP's, meshlab's), read by the
// same PLY reader as clouds (cloud.h, loadPly).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pbd/core/status.h"
#include "pbd/perception/cloud.h"

namespace pbd::perception {

// The vertices as loadPly reads them and, when a face element follows the vertices, its
// polygons as triangles (fans; indices into the vertices). A PLY of vertices only gives
// no triangles. Errors name the file and the face.
Status loadPlyMesh(const std::string& path, PointCloud* vertices, std::vector<Eigen::Vector3i>* triangles);

}  // namespace pbd::perception
