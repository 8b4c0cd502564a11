// Camera intrinsics: validation, the Kinect v1 defaults, and the two file formats.
#include <cmath>
#include <cctype>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pbd/perception/camera_model.h"

namespace pbd::perception {
namespace {

std::string lowerExtension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// An image side as a whole number of pixels in 1..kMaxImageSide, checked before it is
// converted to int: a YAML image_height of 4e84 made the cast undefined (fuzz_intrinsics
// under UBSan), and a JSON integer beyond int's range would wrap. The bound keeps
// width x height within an int.
constexpr int kMaxImageSide = 32768;

Status imageSide(const std::string& path, const std::string& key, double value, int* side) {
  if (!(value >= 1.0 && value <= kMaxImageSide) || value != std::floor(value)) {
    std::ostringstream v;
    v << value;
    return Status::Error("intrinsics file '" + path + "': " + key + " " + v.str() +
                         " is not a whole number of pixels in 1.." + std::to_string(kMaxImageSide));
  }
  *side = static_cast<int>(value);
  return Status::Ok();
}

Status parseJson(const std::string& path, const std::string& text, CameraIntrinsics* k) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return Status::Error("intrinsics file '" + path + "': not valid JSON: " + e.what());
  }
  if (!j.is_object()) return Status::Error("intrinsics file '" + path + "': expected a JSON object");
  CameraIntrinsics out;
  try {
    for (const char* key : {"width", "height", "fx", "fy", "cx", "cy"})
      if (!j.contains(key) || !j[key].is_number())
        return Status::Error("intrinsics file '" + path + "': missing or non-numeric \"" + key + "\"");
    if (!j["width"].is_number_integer() || !j["height"].is_number_integer())
      return Status::Error("intrinsics file '" + path + "': \"width\" and \"height\" must be integers");
    if (Status s = imageSide(path, "width", j["width"].get<double>(), &out.width); !s) return s;
    if (Status s = imageSide(path, "height", j["height"].get<double>(), &out.height); !s) return s;
    out.fx = j["fx"].get<double>();
    out.fy = j["fy"].get<double>();
    out.cx = j["cx"].get<double>();
    out.cy = j["cy"].get<double>();
    if (j.contains("distortion")) {
      if (!j["distortion"].is_array())
        return Status::Error("intrinsics file '" + path + "': \"distortion\" must be an array of numbers");
      for (const auto& v : j["distortion"]) {
        if (!v.is_number())
          return Status::Error("intrinsics file '" + path + "': \"distortion\" must be an array of numbers");
        out.distortion.push_back(v.get<double>());
      }
    }
  } catch (const nlohmann::json::exception& e) {
    return Status::Error("intrinsics file '" + path + "': " + e.what());
  }
  *k = out;
  return Status::Ok();
}

// The subset of a ROS camera_info YAML (camera_calibration's format) we need; a full
// YAML parser would be a new dependency for five keys.
Status parseRosYaml(const std::string& path, const std::string& text, CameraIntrinsics* k) {
  std::istringstream in(text);
  std::string line, section;
  std::map<std::string, std::vector<double>> data;  // section -> values of its `data: [...]`
  std::map<std::string, double> scalars;
  std::string collecting;  // section whose data list is still open
  std::string buffer;
  auto parseList = [&](const std::string& sec, std::string list) -> bool {
    for (char& c : list)
      if (c == '[' || c == ']' || c == ',') c = ' ';
    std::istringstream ls(list);
    std::vector<double> values;
    std::string tok;
    while (ls >> tok) {
      try {
        std::size_t used = 0;
        values.push_back(std::stod(tok, &used));
        if (used != tok.size()) return false;
      } catch (const std::exception&) {
        return false;
      }
    }
    data[sec] = values;
    return true;
  };
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    if (!collecting.empty()) {
      buffer += " " + line;
      if (line.find(']') != std::string::npos) {
        if (!parseList(collecting, buffer))
          return Status::Error("intrinsics file '" + path + "': bad number in " + collecting + ".data");
        collecting.clear();
      }
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const bool top = line[0] != ' ' && line[0] != '\t';
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string key = line.substr(0, colon);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t\r") + 1);
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t\r") == std::string::npos ? 0 : value.find_last_not_of(" \t\r") + 1);
    if (top) {
      section = key;
      if (!value.empty()) {
        try {
          scalars[key] = std::stod(value);
        } catch (const std::exception&) {
          // a string value (camera_name, distortion_model): not needed
        }
      }
    } else if (key == "data") {
      if (value.find('[') == std::string::npos)
        return Status::Error("intrinsics file '" + path + "', line " + std::to_string(line_no) + ": " + section +
                             ".data must be a [ ... ] list");
      if (value.find(']') == std::string::npos) {
        collecting = section;
        buffer = value;
      } else if (!parseList(section, value)) {
        return Status::Error("intrinsics file '" + path + "': bad number in " + section + ".data");
      }
    }
  }
  if (!collecting.empty()) return Status::Error("intrinsics file '" + path + "': unterminated " + collecting + ".data");
  for (const char* key : {"image_width", "image_height"})
    if (!scalars.count(key)) return Status::Error("intrinsics file '" + path + "': missing \"" + key + "\"");
  if (!data.count("camera_matrix") || data["camera_matrix"].size() != 9)
    return Status::Error("intrinsics file '" + path + "': camera_matrix.data must hold 9 numbers");
  CameraIntrinsics out;
  if (Status s = imageSide(path, "image_width", scalars["image_width"], &out.width); !s) return s;
  if (Status s = imageSide(path, "image_height", scalars["image_height"], &out.height); !s) return s;
  const auto& K = data["camera_matrix"];
  out.fx = K[0];
  out.cx = K[2];
  out.fy = K[4];
  out.cy = K[5];
  if (data.count("distortion_coefficients")) out.distortion = data["distortion_coefficients"];
  *k = out;
  return Status::Ok();
}

}  // namespace

CameraIntrinsics kinectV1Intrinsics() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 525.0;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

Status loadIntrinsics(const std::string& path, CameraIntrinsics* intrinsics) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error("intrinsics file '" + path + "': cannot be opened");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string ext = lowerExtension(path);
  CameraIntrinsics k;
  Status s = Status::Ok();
  if (ext == "json") {
    s = parseJson(path, ss.str(), &k);
  } else if (ext == "yaml" || ext == "yml") {
    s = parseRosYaml(path, ss.str(), &k);
  } else {
    return Status::Error("intrinsics file '" + path + "': unknown format (expected .json or a ROS camera_info .yaml)");
  }
  if (!s) return s;
  std::string why;
  if (!k.IsValid(&why)) return Status::Error("intrinsics file '" + path + "': " + why);
  *intrinsics = k;
  return Status::Ok();
}

Status saveIntrinsicsJson(const std::string& path, const CameraIntrinsics& k) {
  nlohmann::json j;
  j["width"] = k.width;
  j["height"] = k.height;
  j["fx"] = k.fx;
  j["fy"] = k.fy;
  j["cx"] = k.cx;
  j["cy"] = k.cy;
  j["distortion"] = k.distortion;
  std::ofstream out(path);
  if (!out) return Status::Error("intrinsics file '" + path + "': cannot be written");
  out << j.dump(2) << "\n";
  return out ? Status::Ok() : Status::Error("intrinsics file '" + path + "': write failed");
}

Eigen::Vector2d projectPinhole(const CameraIntrinsics& k, const Eigen::Vector3d& p) {
  return {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy};
}

Eigen::Vector3d backprojectPinhole(const CameraIntrinsics& k, double u, double v, double z) {
  return {(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z};
}

}  // namespace pbd::perception
