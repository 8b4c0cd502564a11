// Reading the ground-truth JSON files of datasets/ (BOP, recorded views): every refusal
// names the file and the field.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pbd/core/status.h"

namespace pbd::datasets {

// Parses `path`, which must hold a JSON object.
Status readJson(const std::string& path, nlohmann::json* j);
// `n` finite numbers from field `key` of `j` (n == 1: a number, else an array of n);
// `where` names the file and the entry.
Status numbers(const nlohmann::json& j, const char* key, std::size_t n, const std::string& where,
               std::vector<double>* out);

}  // namespace pbd::datasets
