// A BOP dataset pbd writes itself, where the answer is known exactly: one box-shaped
// object on a table, seen by a noise-free simulated depth camera (sim/depth_camera.h)
// from known camera poses; the model is the box's mesh in millimetres (BOP's unit).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pbd/core/se3.h"

namespace pbd::test {

struct SyntheticBopScene {
  Eigen::Vector3d box_size{0.12, 0.06, 0.05};  // m
  double box_yaw = 0.5;                        // rad, about the table normal
  Eigen::Vector2d box_xy{0.0, 0.0};            // on the table, m
  double table_height = 0.75;                  // world z of the table top
  int views = 3;                               // cameras on an arc around the box
  int width = 640, height = 480;
  // Filled by writeSyntheticBop: the world-frame poses (world = the simulated base_link).
  Pose T_world_object = Pose::Identity();
  Pose T_world_table = Pose::Identity();
  std::vector<Pose> T_world_camera;
};

// Writes DIR/camera.json, DIR/models/obj_000001.ply, DIR/test/000001/{scene_camera,scene_gt}.json
// and DIR/test/000001/depth/NNNNNN.png (image ids 1..views).
void writeSyntheticBop(const std::string& dir, SyntheticBopScene* scene);

// Writes a box mesh (ASCII PLY centred at the origin) in millimetres (BOP's unit), or in
// metres with units_per_metre = 1.
void writeBoxPly(const std::string& path, const Eigen::Vector3d& size_m, double units_per_metre = 1000);

}  // namespace pbd::test
