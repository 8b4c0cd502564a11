// The `pbd` subcommands. Each group lives in its own cmd_<group>.cpp and registers
// itself on the root app (or on the shared `bench` subcommand); main.cpp only wires.
#pragma once

namespace CLI {
class App;
}

namespace pbd::cli {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the command ran and failed (bad input file, unknown action, ...)

// `pbd version`.
void registerVersionCommand(CLI::App& app);

// Perception (issue 3): `pbd perceive`, `pbd dataset objects`, `pbd eval-localization`,
// `pbd eval-segmentation`.
void registerPerceiveCommand(CLI::App& app);
void registerDatasetObjectsCommand(CLI::App& app);
void registerEvalLocalizationCommand(CLI::App& app);
void registerEvalSegmentationCommand(CLI::App& app);

}  // namespace pbd::cli
