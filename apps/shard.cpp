#include "shard.h"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <sstream>

namespace pbd::cli {

Status parseShard(const std::string& text, Shard* shard) {
  const auto bad = [&](const std::string& why) {
    return Status::Error("--shard '" + text + "': " + why + " (expected I/N with 1 <= I <= N, e.g. 3/8)");
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) return bad("no '/'");
  Shard s;
  try {
    std::size_t used = 0;
    s.index = std::stoi(text.substr(0, slash), &used);
    if (used != slash) return bad("I is not a whole number");
    const std::string n = text.substr(slash + 1);
    s.count = std::stoi(n, &used);
    if (used != n.size()) return bad("N is not a whole number");
  } catch (const std::exception&) {
    return bad("I and N must be whole numbers");
  }
  if (s.count < 1) return bad("N must be at least 1");
  if (s.index < 1 || s.index > s.count) return bad("I must be between 1 and N");
  *shard = s;
  return Status::Ok();
}

void addShardFlag(CLI::App* cmd, Shard* shard, const std::string& units) {
  cmd->add_option_function<std::string>(
         "--shard",
         [shard](const std::string& text) {
           if (Status s = parseShard(text, shard); !s) throw CLI::ValidationError(s.message());
         },
         "Run only part I of N of the " + units +
             ", in contiguous blocks (a deterministic split), and print a partial JSON for `pbd merge-results` "
             "(docs/cluster.md)")
      ->type_name("I/N");
}

nlohmann::json shardConfig(const CLI::App& cmd) {
  nlohmann::json config = nlohmann::json::object();
  std::istringstream lines(cmd.config_to_str(false, false));
  for (std::string line; std::getline(lines, line);) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq);
    if (key != "shard") config[key] = line.substr(eq + 1);
  }
  return config;
}

UnitRange shardRange(int units, const Shard& shard) {
  // Unit u goes to shard floor(u N / U) + 1: shard k (0-based) holds [ceil(k U / N), ceil((k + 1) U / N)).
  const std::int64_t u = units, n = shard.count, k = shard.index - 1;
  UnitRange r;
  r.begin = static_cast<int>((k * u + n - 1) / n);
  r.end = static_cast<int>(((k + 1) * u + n - 1) / n);
  return r;
}

nlohmann::json partialJson(const std::string& command, const Shard& shard, int units, const nlohmann::json& config,
                           const nlohmann::json& data) {
  const UnitRange r = shardRange(units, shard);
  return {{"partial",
           {{"command", command},
            {"shard", shard.text()},
            {"units", units},
            {"unit_range", {r.begin, r.end}},
            {"config", config}}},
          {"data", data}};
}

namespace {

// The settings in which `config` differs from `first`, e.g. "seed 2 (the first: 1)".
std::string configDifference(const nlohmann::json& config, const nlohmann::json& first) {
  std::string out;
  auto add = [&](const std::string& key, const nlohmann::json* here, const nlohmann::json* there) {
    out += (out.empty() ? "" : ", ") + key + " " + (here ? here->dump() : "not given") + " (the first: " +
           (there ? there->dump() : "not given") + ")";
  };
  for (const auto& item : config.items())
    if (!first.contains(item.key())) add(item.key(), &item.value(), nullptr);
    else if (first.at(item.key()) != item.value()) add(item.key(), &item.value(), &first.at(item.key()));
  for (const auto& item : first.items())
    if (!config.contains(item.key())) add(item.key(), nullptr, &item.value());
  return out;
}

}  // namespace

Status checkPartials(const std::vector<nlohmann::json>& partials, const std::vector<std::string>& names,
                     PartialSet* set) {
  if (partials.empty()) return Status::Error("no partial results given");
  PartialSet out;
  std::vector<int> seen;
  int count = 0, units = 0;
  for (std::size_t k = 0; k < partials.size(); ++k) {
    const std::string& name = k < names.size() ? names[k] : "partial " + std::to_string(k + 1);
    const nlohmann::json& p = partials[k];
    if (!p.is_object() || !p.contains("partial") || !p.contains("data"))
      return Status::Error("'" + name + "': not a partial result (no \"partial\" and \"data\"; run the command with --shard I/N)");
    const nlohmann::json& head = p["partial"];
    Shard shard;
    std::string command;
    try {
      command = head.at("command").get<std::string>();
      if (Status s = parseShard(head.at("shard").get<std::string>(), &shard); !s) return Status::Error("'" + name + "': " + s.message());
      if (k == 0) {
        out.command = command, out.config = head.at("config"), count = shard.count, units = head.at("units").get<int>();
        seen.assign(count, -1);
      }
      if (command != out.command)
        return Status::Error("'" + name + "': a partial of '" + command + "', the first is of '" + out.command + "'");
      if (shard.count != count)
        return Status::Error("'" + name + "': shard " + shard.text() + ", the first is one of " + std::to_string(count));
      const std::string first = names.empty() ? "partial 1" : names.front();
      if (head.at("units").get<int>() != units)
        return Status::Error("'" + name + "': another run's partial (" + std::to_string(head.at("units").get<int>()) +
                             " units, '" + first + "' has " + std::to_string(units) + ")");
      if (head.at("config") != out.config)
        return Status::Error("'" + name + "': another run's partial (settings differ from '" + first +
                             "': " + configDifference(head.at("config"), out.config) + ")");
    } catch (const nlohmann::json::exception& e) {
      return Status::Error("'" + name + "': bad partial header (" + e.what() + ")");
    }
    if (seen[shard.index - 1] >= 0)
      return Status::Error("'" + name + "': shard " + shard.text() + " is given twice (also '" +
                           names[seen[shard.index - 1]] + "')");
    seen[shard.index - 1] = static_cast<int>(k);
  }
  for (int i = 0; i < count; ++i)
    if (seen[i] < 0)
      return Status::Error("shard " + std::to_string(i + 1) + "/" + std::to_string(count) + " is missing: give all " +
                           std::to_string(count) + " partials of the run");
  for (int i = 0; i < count; ++i) {
    out.data.push_back(partials[seen[i]]["data"]);
    out.files.push_back(seen[i] < static_cast<int>(names.size()) ? names[seen[i]] : "partial " + std::to_string(seen[i] + 1));
  }
  *set = std::move(out);
  return Status::Ok();
}

}  // namespace pbd::cli
