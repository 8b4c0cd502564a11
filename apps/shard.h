// apps/shard.h -- evaluation that outgrows one machine (docs/cluster.md): a batch
// command given `--shard I/N` runs only the I-th of N deterministic parts of its units
// (views' groups, scenes, trials, ...) and prints a partial JSON instead of its report;
// `pbd merge-results A.json B.json ...` (cmd_merge_results.cpp) combines the N partials into exactly the report
// one run would print (the timing fields aside, which are measured, not computed).
//
// A partial is {"partial": {"command", "shard": "I/N", "units", "config"}, "data": {...}}:
// `config` is everything the report depends on besides the units (the same in every
// partial, or the merge refuses), `data` what the command's merge step needs. The split
// is a contiguous block of units per shard (unit u of U goes to shard floor(u N / U) + 1),
// so a shard's units are those of one smaller run and the parts differ in size by one.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pbd/core/status.h"

namespace CLI {
class App;
}

namespace pbd::cli {

struct Shard {
  int index = 1;  // 1-based
  int count = 1;  // 1: not sharded, the whole run
  bool sharded() const { return count > 1 || index != 1; }
  std::string text() const { return std::to_string(index) + "/" + std::to_string(count); }
};

// Parses "I/N" (1 <= I <= N); errors name the text and say the form.
Status parseShard(const std::string& text, Shard* shard);
// Adds `--shard I/N` to `cmd`, checked by parseShard; `*shard` stays 1/1 when not given.
// `units` names what is split, for the help text (e.g. "scenes (the .pcd files in path order)").
void addShardFlag(CLI::App* cmd, Shard* shard, const std::string& units = "units");

// The settings a partial's report depends on: every option given to `cmd` (as CLI11
// parsed them) but --shard. Partials of one run have the same.
nlohmann::json shardConfig(const CLI::App& cmd);

// The units [begin, end) of `shard` out of `units`.
struct UnitRange {
  int begin = 0, end = 0;
  bool contains(int unit) const { return unit >= begin && unit < end; }
};
UnitRange shardRange(int units, const Shard& shard);

// The partial JSON of a shard.
nlohmann::json partialJson(const std::string& command, const Shard& shard, int units, const nlohmann::json& config,
                           const nlohmann::json& data);

// Checks that `partials` are the N shards of one run (one command, one config, one unit
// count, every shard 1..N once) and returns their command, config and `data` in shard
// order. Errors name the file (`names`, in the order of `partials`) and the reason.
struct PartialSet {
  std::string command;
  nlohmann::json config;
  std::vector<nlohmann::json> data;  // shard 1..N
  std::vector<std::string> files;    // their names, shard 1..N
};
Status checkPartials(const std::vector<nlohmann::json>& partials, const std::vector<std::string>& names,
                     PartialSet* set);

}  // namespace pbd::cli
