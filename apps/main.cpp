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
#ifdef PBD_HAVE_BENCH_IK
  pbd::cli::registerBenchIkCommand(*bench);
#endif
#ifdef PBD_HAVE_BENCH_REGISTRATION
  pbd::cli::registerBenchRegistrationCommand(*bench);
#endif

  pbd::cli::registerVersionCommand(app);
  pbd::cli::registerActionCommands(app);
  pbd::cli::registerMarkerCommands(app);
  pbd::cli::registerSpeechCommands(app);
  pbd::cli::registerSpeechBench(*bench);

  pbd::cli::registerServeCommand(app);
  pbd::cli::registerPerceiveCommand(app);
  pbd::cli::registerDatasetObjectsCommand(app);
  pbd::cli::registerEvalLocalizationCommand(app);
  pbd::cli::registerEvalSegmentationCommand(app);
  pbd::cli::registerWorldCommands(app);
  pbd::cli::registerBenchmarkCommands(app);
  pbd::cli::registerMergeResultsCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    // A subcommand that has already said what went wrong ends with this: only its exit code is left to give.
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    // --help and friends are "errors" with exit code 0: let CLI11 print them.
    if (e.get_exit_code() == 0) return app.exit(e);
    // Usage errors look like every other error: one prefix, one exit code.
    std::cerr << "pbd: error: " << e.what() << "\nRun with --help for more information.\n";
    return pbd::cli::kExitFailure;
  } catch (const std::exception& e) {
    // Subcommands throw for the failures a user can cause (a bad file, an unknown
    // action, a damaged library): they are all reported here, the same way.
    std::cerr << "pbd: error: " << e.what() << "\n";
    return pbd::cli::kExitFailure;
  }
  return pbd::cli::kExitOk;
}
