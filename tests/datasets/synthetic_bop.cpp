#include "datasets/synthetic_bop.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pbd/perception/cloud.h"
#include "pbd/sim/depth_camera.h"

namespace pbd::test {
namespace {

// Optical frame (z forward, x right, y down) at `eye` looking at `target`, world z up.
Pose lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d y = -(up - up.dot(z) * z).normalized();
  Pose p = Pose::Identity();
  p.linear().col(0) = y.cross(z);
  p.linear().col(1) = y;
  p.linear().col(2) = z;
  p.translation() = eye;
  return p;
}

nlohmann::json rotation(const Pose& p) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r.push_back(p.linear()(i, k));
  return r;
}

nlohmann::json translationMm(const Pose& p) {
  return {1000 * p.translation().x(), 1000 * p.translation().y(), 1000 * p.translation().z()};
}

}  // namespace

void writeBoxPly(const std::string& path, const Eigen::Vector3d& s, double units_per_metre) {
  std::ofstream o(path);
  o << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i)
    o << 0.5 * units_per_metre * s.x() * ((i & 1) ? 1 : -1) << " " << 0.5 * units_per_metre * s.y() * ((i & 2) ? 1 : -1)
      << " " << 0.5 * units_per_metre * s.z() * ((i & 4) ? 1 : -1) << "\n";
  // Vertex i has bits (x, y, z); two triangles per face.
  const int f[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                        {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  for (const auto& t : f) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

void writeSyntheticBop(const std::string& dir, SyntheticBopScene* sc) {
  namespace fs = std::filesystem;
  const fs::path scene_dir = fs::path(dir) / "test" / "000001";
  fs::create_directories(scene_dir / "depth");
  fs::create_directories(fs::path(dir) / "models");
  writeBoxPly((fs::path(dir) / "models" / "obj_000001.ply").string(), sc->box_size);
  sim::Scene world;
  world.floor = false;
  world.table.pose = makePose(0, 0, sc->table_height);
  world.table.size = Eigen::Vector2d(1.2, 1.2);
  sc->T_world_table = world.table.pose;
  sim::SceneObject box;
  box.id = "box", box.kind = "box", box.shape = sim::Shape::kBox, box.size = sc->box_size;
  box.pose = makePose(sc->box_xy.x(), sc->box_xy.y(), sc->table_height + 0.5 * sc->box_size.z(), 0, 0, sc->box_yaw);
  world.objects.push_back(box);
  sc->T_world_object = box.pose;
  sim::SimCamera cam;
  cam.width = sc->width, cam.height = sc->height;
  sim::KinectNoise noise;
  noise.enabled = false;
  CameraIntrinsics k;
  k.width = cam.width, k.height = cam.height, k.fx = cam.fx, k.fy = cam.fy, k.cx = cam.cx, k.cy = cam.cy;
  nlohmann::json camera = {{"width", cam.width}, {"height", cam.height}, {"fx", cam.fx}, {"fy", cam.fy},
                           {"cx", cam.cx},       {"cy", cam.cy},         {"depth_scale", 1.0}};
  std::ofstream((fs::path(dir) / "camera.json").string()) << camera.dump(1);
  nlohmann::json scene_camera, scene_gt;
  sc->T_world_camera.clear();
  for (int v = 0; v < sc->views; ++v) {
    // An arc in front of the box, 0.8 m away, 0.5 m above the table.
    const double a = -0.6 + 1.2 * v / std::max(1, sc->views - 1);
    const Eigen::Vector3d target = box.pose.translation();
    const Pose T_wc = lookAt(target + Eigen::Vector3d(-0.8 * std::cos(a), 0.8 * std::sin(a), 0.5), target);
    sc->T_world_camera.push_back(T_wc);
    const sim::DepthFrame f = sim::renderDepth(world, T_wc, cam, noise, 1);
    perception::PointCloud cloud;
    cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", v + 1);
    if (!perception::writeDepthImage((scene_dir / "depth" / name).string(), cloud, k).ok()) std::abort();
    const Pose w2c = T_wc.inverse();
    const std::string id = std::to_string(v + 1);
    scene_camera[id] = {{"cam_K", {cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0}},
                        {"depth_scale", 1.0},
                        {"cam_R_w2c", rotation(w2c)},
                        {"cam_t_w2c", translationMm(w2c)}};
    const Pose m2c = w2c * box.pose;
    scene_gt[id] = nlohmann::json::array({{{"obj_id", 1}, {"cam_R_m2c", rotation(m2c)}, {"cam_t_m2c", translationMm(m2c)}}});
  }
  std::ofstream((scene_dir / "scene_camera.json").string()) << scene_camera.dump(1);
  std::ofstream((scene_dir / "scene_gt.json").string()) << scene_gt.dump(1);
}

}  // namespace pbd::test
