// `pbd bench ik`: pbd's IK beside KDL (see bench/ik_bench.h for the protocol).
#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.h"
#include "ik_bench.h"
#include "pbd/planning/robot_model.h"

namespace pbd::cli {

void registerBenchIkCommand(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("ik", "IK: pbd vs KDL on TRAC-IK's protocol, then collision-aware IK");
  struct Args {
    bool json = false;
    pbd::bench::IkBenchOptions options;
    bool no_kdl = false;
    bool no_collision = false;
  };
  auto args = std::make_shared<Args>();
  args->options.urdf_path = planning::defaultPr2UrdfPath();
  cmd->add_flag("--json", args->json, "Print JSON instead of a table");
  cmd->add_option("--queries", args->options.queries, "Random targets for the pbd/KDL part (default 10000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--collision-queries", args->options.collision_queries,
                  "Targets for the collision-aware part (default 1000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--urdf", args->options.urdf_path, "Robot description (default: the project's PR2)");
  cmd->add_option("--seed", args->options.seed, "Random seed of the targets");
  cmd->add_flag("--cpu-budget", args->options.cpu_budget,
                "Measure the 5 ms timeout on thread CPU time (for loaded machines; both solvers)");
  cmd->add_option("--pbd-orientation-tolerance", args->options.pbd_orientation_tolerance,
                  "pbd's rotation-angle tolerance, rad (default 1e-5, the protocol's; 1e-4 is IkOptions' default)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--hard-limits", args->options.hard_limits,
                "Use the hard joint limits instead of the safety controllers' soft limits (TRAC-IK's protocol)");
  cmd->add_flag("--no-kdl", args->no_kdl, "Skip KDL");
  cmd->add_flag("--no-collision", args->no_collision, "Skip the collision-aware part");
  cmd->callback([args] {
    args->options.run_kdl = !args->no_kdl;
    args->options.run_collision = !args->no_collision;
    pbd::bench::IkBenchReport report;
    Status st = pbd::bench::runIkBench(args->options, &report, &std::cerr);
    if (!st.ok()) {
      std::cerr << "pbd bench ik: " << st.message() << "\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    std::cout << (args->json ? pbd::bench::formatJson(args->options, report) + "\n"
                             : pbd::bench::formatTable(args->options, report));
  });
}

}  // namespace pbd::cli
