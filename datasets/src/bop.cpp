#include "pbd/datasets/bop.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "json_fields.h"
#include "pbd/core/option_check.h"
#include "pbd/perception/ply_mesh.h"

namespace pbd::datasets {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Rotation (row-major 3x3) + translation in mm -> pose in metres; refuses a matrix that is
// not a rotation (BOP files hold them to float precision: 1e-4).
Status poseField(const json& j, const char* rkey, const char* tkey, const std::string& where, Pose* pose) {
  std::vector<double> r, t;
  if (Status s = numbers(j, rkey, 9, where, &r); !s.ok()) return s;
  if (Status s = numbers(j, tkey, 3, where, &t); !s.ok()) return s;
  Pose p = Pose::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) p.linear()(i, k) = r[3 * i + k];
    p.translation()(i) = t[i] / 1000.0;
  }
  std::string why;
  if (!isRigidTransform(p, 1e-4, &why))
    return Status::Error(where + ": field '" + std::string(rkey) + "' is not a rotation: " + why);
  *pose = p;
  return Status::Ok();
}

Status readCamera(const std::string& root, CameraIntrinsics* k) {
  const std::string path = root + "/camera.json";
  json j;
  if (Status s = readJson(path, &j); !s.ok()) return s;
  std::vector<double> v;
  for (const char* key : {"width", "height"}) {
    if (Status s = numbers(j, key, 1, path, &v); !s.ok()) return s;
    if (v[0] < 1 || v[0] > 100000 || v[0] != std::floor(v[0]))
      return Status::Error(path + ": field '" + key + "' must be a positive whole number of pixels");
    (key[0] == 'w' ? k->width : k->height) = static_cast<int>(v[0]);
  }
  return Status::Ok();
}

std::string viewName(const std::string& file, const std::string& im_id) { return file + ": image " + im_id; }

// One view's camera (scene_camera.json entry) on top of the dataset's image size.
Status readViewCamera(const json& c, const std::string& where, BopView* view) {
  std::vector<double> K, scale;
  if (Status s = numbers(c, "cam_K", 9, where, &K); !s.ok()) return s;
  if (Status s = numbers(c, "depth_scale", 1, where, &scale); !s.ok()) return s;
  if (scale[0] <= 0) return Status::Error(where + ": field 'depth_scale' must be positive (mm per depth unit)");
  CameraIntrinsics& k = view->intrinsics;
  k.fx = K[0], k.fy = K[4], k.cx = K[2], k.cy = K[5];
  k.depth_scale = 1000.0 / scale[0];  // depth units per metre
  if (std::string why; !k.IsValid(&why)) return Status::Error(where + ": field 'cam_K': " + why);
  const bool has_r = c.contains("cam_R_w2c"), has_t = c.contains("cam_t_w2c");
  if (has_r != has_t)
    return Status::Error(where + ": field '" + std::string(has_r ? "cam_t_w2c" : "cam_R_w2c") +
                         "' is missing (the camera pose needs both cam_R_w2c and cam_t_w2c)");
  if (has_r) {
    Pose w2c;
    if (Status s = poseField(c, "cam_R_w2c", "cam_t_w2c", where, &w2c); !s.ok()) return s;
    view->T_camera_world = w2c;
  }
  return Status::Ok();
}

Status readInstances(const json& list, const std::string& where, const std::string& root, BopDataset* d,
                     BopView* view) {
  if (!list.is_array()) return Status::Error(where + ": expected a list of instances");
  std::map<int, int> copies;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = where + " instance " + std::to_string(i);
    if (!list[i].is_object()) return Status::Error(at + ": expected an object");
    std::vector<double> id;
    if (Status s = numbers(list[i], "obj_id", 1, at, &id); !s.ok()) return s;
    BopInstance inst;
    // Checked before the conversion, which is undefined for a double outside int's range
    // (obj_id 1e19: fuzz_bop under UBSan). BOP names models obj_NNNNNN.ply: six digits.
    if (!(id[0] >= 0 && id[0] <= 999999) || id[0] != std::floor(id[0]))
      return Status::Error(at + ": field 'obj_id' must be a whole number in 0..999999");
    inst.obj_id = static_cast<int>(id[0]);
    if (Status s = poseField(list[i], "cam_R_m2c", "cam_t_m2c", at, &inst.T_camera_model); !s.ok()) return s;
    if (!d->models.count(inst.obj_id)) {
      char name[32];
      std::snprintf(name, sizeof name, "obj_%06d.ply", inst.obj_id);
      const std::string model = root + "/models/" + name;
      if (!fs::exists(model))
        return Status::Error(at + ": unknown object id " + std::to_string(inst.obj_id) + " (no model " + model + ")");
      if (Status s = readBopModel(model, inst.obj_id, &d->models[inst.obj_id]); !s.ok()) return s;
    }
    inst.copy = copies[inst.obj_id]++;
    view->instances.push_back(inst);
  }
  return Status::Ok();
}

bool wantedImage(int im_id, BopReadOptions::Images images) {
  switch (images) {
    case BopReadOptions::Images::kAll: return true;
    case BopReadOptions::Images::kEven: return im_id % 2 == 0;
    case BopReadOptions::Images::kOdd: return im_id % 2 == 1;
  }
  return true;
}

Status readScene(const std::string& root, const fs::path& dir, int scene_id, BopReadOptions::Images images,
                 BopDataset* d) {
  const std::string cam_path = (dir / "scene_camera.json").string(), gt_path = (dir / "scene_gt.json").string();
  json cams, gts;
  if (Status s = readJson(cam_path, &cams); !s.ok()) return s;
  if (Status s = readJson(gt_path, &gts); !s.ok()) return s;
  CameraIntrinsics size;
  if (Status s = readCamera(root, &size); !s.ok()) return s;
  std::vector<BopView> views;
  for (auto it = gts.begin(); it != gts.end(); ++it) {
    const std::string& key = it.key();
    BopView v;
    try {
      std::size_t used = 0;
      v.im_id = std::stoi(key, &used);
      if (used != key.size() || v.im_id < 0) throw std::invalid_argument(key);
    } catch (const std::exception&) {
      return Status::Error(gt_path + ": '" + key + "' is not an image id (a whole number)");
    }
    if (!wantedImage(v.im_id, images)) continue;
    if (!cams.contains(key)) return Status::Error(cam_path + ": missing image " + key + " (scene_gt.json has it)");
    v.scene_id = scene_id;
    v.intrinsics = size;
    if (Status s = readViewCamera(cams.at(key), viewName(cam_path, key), &v); !s.ok()) return s;
    if (Status s = readInstances(it.value(), viewName(gt_path, key), root, d, &v); !s.ok()) return s;
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", v.im_id);
    v.depth_path = (dir / "depth" / name).string();
    if (!fs::exists(v.depth_path))
      return Status::Error(viewName(gt_path, key) + ": its depth image " + v.depth_path + " is missing");
    views.push_back(std::move(v));
  }
  std::sort(views.begin(), views.end(), [](const BopView& a, const BopView& b) { return a.im_id < b.im_id; });
  for (auto& v : views) d->views.push_back(std::move(v));
  return Status::Ok();
}

}  // namespace

bool BopReadOptions::IsValid(std::string* error) const {
  if (split.empty() || split.find('/') != std::string::npos || split == "..")
    return optionInvalid(error, "split must name a folder of the dataset (e.g. \"test\")");
  for (int s : scenes)
    if (s < 0) return optionInvalid(error, "scenes must be scene ids >= 0");
  return true;
}

bool parseImages(const std::string& word, BopReadOptions::Images* images) {
  if (word == "all") *images = BopReadOptions::Images::kAll;
  else if (word == "even") *images = BopReadOptions::Images::kEven;
  else if (word == "odd") *images = BopReadOptions::Images::kOdd;
  else return false;
  return true;
}

Status readBopModel(const std::string& path, int obj_id, BopModel* model, double metres_per_unit) {
  *model = BopModel();
  perception::PointCloud vertices;
  if (Status s = perception::loadPlyMesh(path, &vertices, &model->triangles); !s.ok()) return s;
  if (vertices.empty()) return Status::Error(path + ": the model has no vertices");
  model->obj_id = obj_id;
  model->path = path;
  model->vertices.reserve(vertices.size());
  for (const auto& p : vertices.points) {
    if (!p.allFinite()) return Status::Error(path + ": a vertex is not finite");
    model->vertices.push_back(p.cast<double>() * metres_per_unit);
  }
  return Status::Ok();
}

Status readBopDataset(const std::string& dir, const BopReadOptions& options, BopDataset* dataset) {
  *dataset = BopDataset();
  if (std::string why; !options.IsValid(&why)) return Status::Error("BOP reader: " + why);
  const fs::path split = fs::path(dir) / options.split;
  if (!fs::is_directory(dir)) return Status::Error(dir + ": not a directory");
  if (!fs::is_directory(split)) return Status::Error(dir + ": no split folder '" + options.split + "'");
  BopDataset d;
  d.root = dir;
  std::set<int> wanted(options.scenes.begin(), options.scenes.end()), seen;
  std::vector<std::pair<int, fs::path>> scenes;
  for (const auto& e : fs::directory_iterator(split)) {
    const std::string name = e.path().filename().string();
    if (!e.is_directory() || name.empty() || name.size() > 9 ||
        !std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isdigit(c); }))
      continue;
    const int id = std::stoi(name);  // at most 9 digits: fits
    if (!wanted.empty() && !wanted.count(id)) continue;
    scenes.emplace_back(id, e.path());
    seen.insert(id);
  }
  for (int id : wanted)
    if (!seen.count(id)) return Status::Error(split.string() + ": no scene " + std::to_string(id));
  if (scenes.empty()) return Status::Error(split.string() + ": no scene folders");
  std::sort(scenes.begin(), scenes.end());
  for (const auto& [id, path] : scenes)
    if (Status s = readScene(dir, path, id, options.images, &d); !s.ok()) return s;
  *dataset = std::move(d);
  return Status::Ok();
}

Status loadBopDepth(const BopView& view, perception::PointCloud* cloud) {
  return perception::loadDepthImage(view.depth_path, view.intrinsics, cloud);
}

}  // namespace pbd::datasets
