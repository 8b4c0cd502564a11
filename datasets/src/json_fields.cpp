#include "json_fields.h"

#include <cmath>
#include <fstream>

namespace pbd::datasets {

using nlohmann::json;

Status readJson(const std::string& path, json* j) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open (missing?)");
  try {
    *j = json::parse(in);
  } catch (const json::exception& e) {
    return Status::Error(path + ": not valid JSON: " + e.what());
  }
  if (!j->is_object()) return Status::Error(path + ": expected a JSON object");
  return Status::Ok();
}

Status numbers(const json& j, const char* key, std::size_t n, const std::string& where, std::vector<double>* out) {
  if (!j.contains(key)) return Status::Error(where + ": missing field '" + key + "'");
  const json& a = j.at(key);
  if (n == 1 ? !a.is_number() : (!a.is_array() || a.size() != n))
    return Status::Error(where + ": field '" + key + "' must be " +
                         (n == 1 ? std::string("a number") : std::to_string(n) + " numbers"));
  out->clear();
  for (std::size_t i = 0; i < n; ++i) {
    const json& v = n == 1 ? a : a[i];
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      return Status::Error(where + ": field '" + key + "' must hold finite numbers");
    out->push_back(v.get<double>());
  }
  return Status::Ok();
}

}  // namespace pbd::datasets
