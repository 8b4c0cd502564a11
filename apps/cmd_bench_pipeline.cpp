// `pbd bench pipeline`: stage-by-stage latency of RECORD OBJECT POSES, the preview after
// an edit and EXECUTE ACTION (see bench/pipeline_bench.h for the protocol).
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

#include "commands.h"
#include "pipeline_bench.h"

namespace pbd::cli {

void registerBenchPipelineCommand(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "pipeline", "Latency per stage: RECORD OBJECT POSES, the preview after an edit, EXECUTE ACTION (simulated PR2)");
  struct Args {
    bool json = false;
    bool no_gicp = false;
    bool no_reuse = false;
    pbd::bench::PipelineBenchOptions options;
  };
  auto args = std::make_shared<Args>();
  cmd->add_flag("--json", args->json, "Print JSON instead of a table");
  cmd->add_option("--scene", args->options.scene_path, "Scene file (default: datasets/scenes/tabletop.json)");
  cmd->add_option("--demo", args->options.demo_path,
                  "Demo script demonstrating the action (default: tabletop_demo.txt beside the default scene)");
  cmd->add_option("--reps", args->options.reps, "Repetitions of the three interactions (default 20)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-gicp", args->no_gicp, "Skip PCL's GICP on ICP's views");
  cmd->add_flag("--no-reuse", args->no_reuse,
                "Run ICP at every refinement (default: a view refined before is answered from the kept refinement, "
                "as pbd serve)");
  cmd->add_flag("--reuse-new-views", args->options.reuse.reuse_new_views,
                "Also answer a new view of an object that moved less than 3 mm, 2 deg, 6 mm per side from the kept "
                "refinement (execution/refinement_reuse.h; not what pbd serve does)");
  cmd->callback([args] {
    args->options.run_gicp = !args->no_gicp;
    args->options.reuse_refinements = !args->no_reuse;
    pbd::bench::PipelineBenchReport report;
    Status st = pbd::bench::runPipelineBench(args->options, &report, &std::cerr);
    if (!st.ok()) {
      std::cerr << "pbd bench pipeline: " << st.message() << "\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    std::cout << (args->json ? pbd::bench::formatJson(report) + "\n" : pbd::bench::formatTable(report));
  });
}

}  // namespace pbd::cli
