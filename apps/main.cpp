// The `pbd` command line: one binary, one subcommand per job.
#include <CLI/CLI.hpp>

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"pbd: robot programming by demonstration with interactive action visualizations"};
  app.require_subcommand(1);
  auto* version = app.add_subcommand("version", "Print the pbd version");
  version->callback([] { std::cout << "pbd " << PBD_VERSION << "\n"; });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return 0;
}
