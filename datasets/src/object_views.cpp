#include "pbd/datasets/object_views.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pbd/perception/cloud.h"
#include "pbd/sim/object_scenes.h"

namespace pbd::datasets {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

json poseJson(const Pose& p) {
  const auto pq = toPositionQuaternion(p);
  return {{"position", {pq.position.x(), pq.position.y(), pq.position.z()}},
          {"orientation", {{"x", pq.orientation.x()}, {"y", pq.orientation.y()}, {"z", pq.orientation.z()}, {"w", pq.orientation.w()}}}};
}

Pose poseFrom(const json& j) {
  const auto& p = j.at("position");
  const auto& q = j.at("orientation");
  return poseFromPositionQuaternion(Eigen::Vector3d(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()),
                                    Eigen::Quaterniond(q.at("w").get<double>(), q.at("x").get<double>(),
                                                       q.at("y").get<double>(), q.at("z").get<double>()));
}

}  // namespace

Status writeObjectViews(std::uint64_t seed, int views, const std::string& dir, const Progress& progress) {
  if (views < 1) return Status::Error("dataset objects: --views must be >= 1");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::Error("dataset objects: cannot create '" + dir + "': " + ec.message());
  const auto plan = sim::planObjectViews(seed, views);
  std::map<int, std::string> demo_of_group;
  for (const auto& v : plan)
    if (!demo_of_group.count(v.group)) demo_of_group[v.group] = v.name;
  const sim::SimCamera cam;
  const sim::KinectNoise noise;
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const auto& v = plan[k];
    if (progress) progress(static_cast<int>(k), static_cast<int>(plan.size()), v.name);
    const sim::DepthFrame f = sim::renderDepth(v.scene, v.T_base_camera, cam, noise, v.render_seed);
    perception::PointCloud cloud;
    cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
    cloud.frame = "head_mount_kinect_rgb_optical_frame";
    const std::string pcd = (fs::path(dir) / (v.name + ".pcd")).string();
    Status s = perception::writePcd(pcd, cloud, perception::PcdEncoding::kBinaryCompressed);
    if (!s.ok()) return s;
    json j;
    j["format"] = "pbd-object-view";
    j["version"] = 1;
    j["cloud"] = v.name + ".pcd";
    j["group"] = v.group, j["arrangement"] = v.arrangement, j["viewpoint"] = v.viewpoint;
    j["demonstration_view"] = demo_of_group[v.group];
    j["seed"] = seed;
    j["frame"] = cloud.frame;
    j["T_base_camera"] = poseJson(v.T_base_camera);
    j["head"] = {{"torso_lift", v.head.torso_lift}, {"pan", v.head.pan}, {"tilt", v.head.tilt}};
    j["T_world_base"] = poseJson(v.T_world_base);
    j["intrinsics"] = {{"width", cam.width}, {"height", cam.height}, {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}};
    j["noise"] = "Kinect v1: axial sigma(z)=0.0012+0.0019(z-0.4)^2 (+grazing term) and lateral 0.8 px (Nguyen et al. 2012), "
                 "1/8 px disparity quantization (f=580 px, b=0.075 m), dropouts from 70 deg incidence";
    j["table"] = {{"pose", poseJson(v.scene.table.pose)},
                  {"size", {v.scene.table.size.x(), v.scene.table.size.y()}},
                  {"thickness", v.scene.table.thickness}};
    json objs = json::array();
    for (std::size_t i = 0; i < v.scene.objects.size(); ++i) {
      const auto& o = v.scene.objects[i];
      objs.push_back({{"id", o.id},
                      {"kind", o.kind},
                      {"shape", sim::toString(o.shape)},
                      {"size", {o.size.x(), o.size.y(), o.size.z()}},
                      {"wall", o.wall},
                      {"pose", poseJson(o.pose)},
                      {"yaw_symmetry", o.yawSymmetry()},
                      {"visible_pixels", f.visible_pixels[i]}});
    }
    j["objects"] = objs;
    std::ofstream out(fs::path(dir) / (v.name + ".json"));
    out << j.dump(2) << "\n";
    if (!out) return Status::Error("dataset objects: cannot write " + v.name + ".json in '" + dir + "'");
  }
  if (progress) progress(static_cast<int>(plan.size()), static_cast<int>(plan.size()), "done");
  return Status::Ok();
}

Status readGtView(const std::string& path, GtView* view) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot read ground truth '" + path + "': file not found");
  try {
    const json j = json::parse(in);
    if (j.value("format", "") != "pbd-object-view")
      return Status::Error("cannot read ground truth '" + path + "': not a pbd-object-view file");
    GtView v;
    v.json_path = path;
    v.name = fs::path(path).stem().string();
    v.cloud_path = (fs::path(path).parent_path() / j.at("cloud").get<std::string>()).string();
    v.demonstration_view = j.at("demonstration_view").get<std::string>();
    v.group = j.at("group"), v.arrangement = j.at("arrangement"), v.viewpoint = j.at("viewpoint");
    v.T_base_camera = poseFrom(j.at("T_base_camera"));
    v.table_pose = poseFrom(j.at("table").at("pose"));
    v.table_size = Eigen::Vector2d(j.at("table").at("size").at(0), j.at("table").at("size").at(1));
    for (const auto& o : j.at("objects")) {
      GtObject g;
      g.id = o.at("id"), g.kind = o.at("kind"), g.shape = o.at("shape");
      g.size = Eigen::Vector3d(o.at("size").at(0), o.at("size").at(1), o.at("size").at(2));
      g.pose = poseFrom(o.at("pose"));
      g.yaw_symmetry = o.at("yaw_symmetry");
      g.visible_pixels = o.at("visible_pixels");
      v.objects.push_back(g);
    }
    *view = std::move(v);
  } catch (const std::exception& e) {
    return Status::Error("cannot read ground truth '" + path + "': " + e.what());
  }
  return Status::Ok();
}

Status readGtViews(const std::string& dir, std::vector<GtView>* views) {
  views->clear();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::Error("'" + dir + "' is not a directory");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    GtView v;
    Status s = readGtView(f, &v);
    if (!s.ok()) return s;
    views->push_back(std::move(v));
  }
  if (views->empty()) return Status::Error("'" + dir + "' has no ground-truth views (*.json of format pbd-object-view)");
  return Status::Ok();
}

}  // namespace pbd::datasets
