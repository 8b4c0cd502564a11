#include "pbd/datasets/recorded_views.h"

#include <filesystem>
#include <map>

#include "json_fields.h"

namespace pbd::datasets {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A 4x4 row-major rigid transform in metres.
Status matrixField(const json& j, const char* key, const std::string& where, Pose* pose) {
  std::vector<double> m;
  if (Status s = numbers(j, key, 16, where, &m); !s.ok()) return s;
  Pose p = Pose::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) p.matrix()(r, c) = m[4 * r + c];
  std::string why;
  if (!isRigidTransform(p, 1e-4, &why)) return Status::Error(where + ": field '" + key + "' is not a rigid transform: " + why);
  *pose = p;
  return Status::Ok();
}

Status readIntrinsics(const json& j, const std::string& where, CameraIntrinsics* k) {
  if (!j.contains("intrinsics") || !j.at("intrinsics").is_object())
    return Status::Error(where + ": missing field 'intrinsics' (an object)");
  const json& in = j.at("intrinsics");
  std::vector<double> v;
  const std::string at = where + " intrinsics";
  for (const char* key : {"width", "height", "fx", "fy", "cx", "cy"}) {
    if (Status s = numbers(in, key, 1, at, &v); !s.ok()) return s;
    const std::string name = key;
    if (name == "width") k->width = static_cast<int>(v[0]);
    if (name == "height") k->height = static_cast<int>(v[0]);
    if (name == "fx") k->fx = v[0];
    if (name == "fy") k->fy = v[0];
    if (name == "cx") k->cx = v[0];
    if (name == "cy") k->cy = v[0];
  }
  if (std::string why; !k->IsValid(&why)) return Status::Error(at + ": " + why);
  return Status::Ok();
}

Status readModels(const json& j, const fs::path& base, const std::string& where, BopDataset* d) {
  if (!j.contains("models") || !j.at("models").is_object())
    return Status::Error(where + ": missing field 'models' (object id -> PLY file)");
  for (auto it = j.at("models").begin(); it != j.at("models").end(); ++it) {
    int id = -1;
    try {
      std::size_t used = 0;
      id = std::stoi(it.key(), &used);
      if (used != it.key().size() || id < 0) id = -1;
    } catch (const std::exception&) {
    }
    if (id < 0) return Status::Error(where + ": models: '" + it.key() + "' is not an object id (a whole number >= 0)");
    if (!it.value().is_string()) return Status::Error(where + ": models: " + it.key() + " must name a PLY file");
    const std::string path = (base / it.value().get<std::string>()).string();
    if (Status s = readBopModel(path, id, &d->models[id], 1.0); !s.ok()) return s;
  }
  return Status::Ok();
}

Status readView(const json& jv, std::size_t index, const fs::path& base, const std::string& where,
                const CameraIntrinsics& k, const BopDataset& d, BopView* v) {
  const std::string at = where + " view " + std::to_string(index);
  if (!jv.is_object()) return Status::Error(at + ": expected an object");
  if (!jv.contains("cloud") || !jv.at("cloud").is_string()) return Status::Error(at + ": missing field 'cloud' (a file)");
  v->scene_id = 0, v->im_id = static_cast<int>(index);
  v->intrinsics = k;
  v->depth_path = (base / jv.at("cloud").get<std::string>()).string();
  if (!fs::exists(v->depth_path)) return Status::Error(at + ": cloud " + v->depth_path + " not found");
  if (jv.contains("T_world_camera")) {
    Pose w;
    if (Status s = matrixField(jv, "T_world_camera", at, &w); !s.ok()) return s;
    v->T_camera_world = w.inverse();
  }
  if (!jv.contains("objects") || !jv.at("objects").is_array()) return Status::Error(at + ": missing field 'objects' (a list)");
  std::map<int, int> copies;
  for (std::size_t i = 0; i < jv.at("objects").size(); ++i) {
    const json& o = jv.at("objects")[i];
    const std::string oat = at + " object " + std::to_string(i);
    if (!o.is_object()) return Status::Error(oat + ": expected an object");
    std::vector<double> id;
    if (Status s = numbers(o, "id", 1, oat, &id); !s.ok()) return s;
    BopInstance inst;
    inst.obj_id = static_cast<int>(id[0]);
    if (!d.models.count(inst.obj_id) || inst.obj_id != id[0])
      return Status::Error(oat + ": unknown object id " + std::to_string(id[0]) + " (not in 'models')");
    if (Status s = matrixField(o, "T_camera_object", oat, &inst.T_camera_model); !s.ok()) return s;
    inst.copy = copies[inst.obj_id]++;
    v->instances.push_back(inst);
  }
  return Status::Ok();
}

}  // namespace

Status readRecordedViews(const std::string& path, BopDataset* dataset) {
  *dataset = BopDataset();
  json j;
  if (Status s = readJson(path, &j); !s.ok()) return s;
  if (j.value("format", std::string()) != "pbd-recorded-views")
    return Status::Error(path + ": field 'format' must be \"pbd-recorded-views\"");
  if (!j.contains("version") || j.at("version") != 1) return Status::Error(path + ": field 'version' must be 1");
  const fs::path base = fs::path(path).parent_path();
  BopDataset d;
  d.root = base.string();
  CameraIntrinsics k;
  if (Status s = readIntrinsics(j, path, &k); !s.ok()) return s;
  if (Status s = readModels(j, base, path, &d); !s.ok()) return s;
  if (!j.contains("views") || !j.at("views").is_array() || j.at("views").empty())
    return Status::Error(path + ": missing field 'views' (a non-empty list)");
  for (std::size_t i = 0; i < j.at("views").size(); ++i) {
    BopView v;
    if (Status s = readView(j.at("views")[i], i, base, path, k, d, &v); !s.ok()) return s;
    d.views.push_back(std::move(v));
  }
  *dataset = std::move(d);
  return Status::Ok();
}

Status loadRecordedCloud(const BopView& view, perception::PointCloud* cloud) {
  if (Status s = perception::loadCloud(view.depth_path, cloud, view.intrinsics); !s.ok()) return s;
  if (cloud->organized() && (cloud->width != view.intrinsics.width || cloud->height != view.intrinsics.height))
    return Status::Error(view.depth_path + ": the cloud is " + std::to_string(cloud->width) + "x" +
                         std::to_string(cloud->height) + " but the intrinsics are for " +
                         std::to_string(view.intrinsics.width) + "x" + std::to_string(view.intrinsics.height));
  return Status::Ok();
}

}  // namespace pbd::datasets
