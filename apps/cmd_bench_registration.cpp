// `pbd bench registration [--seed S] [--json] [--scenes N] [--shard I/N]`: the three
// landmark matchers side by side (DESIGN.md, Execution step 2).
#include <CLI/CLI.hpp>

#include <cstdint>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "commands.h"
#include "registration_bench.h"
#include "shard.h"

namespace pbd::cli {

void registerBenchRegistrationCommand(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("registration",
                                   "Landmark registration: greedy vs Hungarian vs geometry-aware on seeded scenes");
  struct Args {
    std::uint64_t seed = 1;
    int scenes = 2000;
    int robot_moved_scenes = 300;
    bool json = false;
    bool quiet = false;
    bool redraw_ill_posed = false;
    Shard shard;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--seed", args->seed, "Seed of the generated scenes")->capture_default_str();
  cmd->add_option("--scenes", args->scenes, "Number of correctness scenes")->capture_default_str();
  cmd->add_option("--robot-moved-scenes", args->robot_moved_scenes,
                  "Number of stress scenes where the robot stands elsewhere (0: skip)")
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print JSON instead of a table");
  cmd->add_flag("--quiet", args->quiet, "No progress on stderr");
  cmd->add_flag("--redraw-ill-posed", args->redraw_ill_posed,
                "Draw again the generated scenes no method could decide (a distractor the size of the object that "
                "moved far) instead of keeping them and reporting them apart (the default)");
  addShardFlag(cmd, &args->shard, "scenes (correctness, then robot-moved; shard 1 also runs the timing)");
  cmd->callback([args, cmd] {
    if (args->scenes < 1 || args->robot_moved_scenes < 0) {
      // main() prints "pbd: error: ..." and exits 1.
      throw std::runtime_error("--scenes must be >= 1 and --robot-moved-scenes >= 0");
    }
    bench::RegistrationBenchOptions options;
    options.seed = args->seed;
    options.scenes = args->scenes;
    options.robot_moved_scenes = args->robot_moved_scenes;
    options.unique_answer = args->redraw_ill_posed;
    if (!args->quiet) options.progress = [](const std::string& line) { std::cerr << "pbd bench registration: " << line << "\n"; };
    std::string error;
    if (!options.matcher_options.IsValid(&error)) {
      throw std::runtime_error(error);
    }
    // A shard runs its block of the scenes (correctness, then robot-moved); the timing
    // scenes are one measurement, not a split of units: shard 1 takes them.
    const int units = args->scenes + args->robot_moved_scenes;
    if (args->shard.sharded()) {
      const Shard shard = args->shard;
      options.keep_scene = [shard](int unit, int n) { return shardRange(n, shard).contains(unit); };
      if (shard.index != 1) options.timing_sizes.clear();
    }
    const bench::RegistrationBenchReport report = bench::runRegistrationBench(options);
    if (args->shard.sharded()) {
      std::cout << partialJson("bench registration", args->shard, units, shardConfig(*cmd),
                               {{"counts", bench::registrationBenchCountsJson(report)}})
                       .dump(2)
                << "\n";
      return;
    }
    std::cout << (args->json ? bench::formatRegistrationBenchJson(report) + "\n"
                             : bench::formatRegistrationBenchTable(report));
  });
}

}  // namespace pbd::cli
