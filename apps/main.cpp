// The `pbd` command line: one binary, one subcommand per job.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "commands.h"

namespace pbd::cli {

void registerVersionCommand(CLI::App& app) {
  auto* version = app.add_subcommand("version", "Print the pbd version");
  version->callback([] { std::cout << "pbd " << PBD_VERSION << "\n"; });
}

}  // namespace pbd::cli

int main(int argc, char** argv) {
  CLI::App app{"pbd: robot programming by demonstration with interactive action visualizations"};
  app.require_subcommand(1);
  // `pbd bench <name>`: the benchmarks register their own subcommands on this one.
  CLI::App* bench = app.add_subcommand("bench", "Run a benchmark (prints a table, or JSON with --json)");
  bench->require_subcommand(1);
  (void)bench;

  pbd::cli::registerVersionCommand(app);

  pbd::cli::registerPerceiveCommand(app);
  pbd::cli::registerDatasetObjectsCommand(app);
  pbd::cli::registerEvalLocalizationCommand(app);
  pbd::cli::registerEvalSegmentationCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    // Subcommands report expected failures themselves; this is the last line of defence.
    std::cerr << "pbd: error: " << e.what() << "\n";
    return pbd::cli::kExitFailure;
  }
  return pbd::cli::kExitOk;
}
