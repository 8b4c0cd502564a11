// The `pbd` subcommands. Each group lives in its own cmd_<group>.cpp and registers
// itself on the root app (or on the shared `bench` subcommand); main.cpp only wires.
#pragma once

namespace CLI {
class App;
class Option;
}

namespace pbd::cli {

// `--collision-check` on every command that moves an arm (execute, trial, serve, benchmark
// tasks): collision-aware IK and the checked moves between keyframes
// (execution/keyframe_executor.h); on by default, `--no-collision-check` turns it off.
inline constexpr const char* kCollisionCheckHelp =
    "Check the motion: collision-aware IK per step and every move between keyframes against the table, the objects "
    "seen and the other arm; a colliding move is re-planned or refused naming step, arm, link and obstacle";
// Adds `--collision-check,!--no-collision-check` to `cmd`, bound to *on (its value now is
// the default the help shows). apps/collision_check_flag.cpp.
CLI::Option* addCollisionCheckFlag(CLI::App* cmd, bool* on);
// With checking off, a warning on stderr that the motion is not checked.
void warnIfUnchecked(bool on);

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the command ran and failed (bad input file, unknown action, ...)

// `pbd version`.
void registerVersionCommand(CLI::App& app);
// `pbd listen`, `pbd say` (apps/cmd_speech.cpp).
void registerSpeechCommands(CLI::App& app);
// `pbd bench speech` (apps/cmd_speech.cpp), registered on the `bench` subcommand.
void registerSpeechBench(CLI::App& bench);

// `pbd bench ik` (on the shared `bench` subcommand).
void registerBenchIkCommand(CLI::App& bench);
// `pbd bench pipeline`, on the shared `bench` subcommand (cmd_bench_pipeline.cpp).
void registerBenchPipelineCommand(CLI::App& bench);
// `pbd bench registration`, on the shared `bench` subcommand (cmd_bench_registration.cpp).
void registerBenchRegistrationCommand(CLI::App& bench);
// `pbd action list|show|export|import|rename|delete|duplicate` (cmd_action.cpp).
// Failures throw; main() prints them as "pbd: error: ..." and exits kExitFailure.
void registerActionCommands(CLI::App& app);
// `pbd program list|show|create|delete|export|import` (cmd_program.cpp).
void registerProgramCommands(CLI::App& app);
// `pbd dataset markers`, `pbd eval-markers`, `pbd bench markers`
// (cmd_markers.cpp). Call after the `bench` group exists; creates `dataset` if absent.
void registerMarkerCommands(CLI::App& app);

// Perception (issues 3, 4): `pbd perceive` (clouds; or one RGB-D frame with --image:
// object and marker landmarks), `pbd dataset objects`, `pbd eval-localization`,
// `pbd eval-segmentation`.
void registerPerceiveCommand(CLI::App& app);
void registerDatasetObjectsCommand(CLI::App& app);
void registerEvalLocalizationCommand(CLI::App& app);
void registerEvalSegmentationCommand(CLI::App& app);

// `pbd serve` (cmd_serve.cpp): the browser GUI and its JSON API over one session.
void registerServeCommand(CLI::App& app);

// Simulated world: `pbd demo-script`, `pbd execute`, `pbd trial` (cmd_world.cpp).
void registerWorldCommands(CLI::App& app);
// `pbd benchmark tasks`: the 12-task benchmark of Table III (cmd_benchmark.cpp).
void registerBenchmarkCommands(CLI::App& app);

// `pbd merge-results` (cmd_merge_results.cpp): the partials of a run split with --shard I/N
// (shard.h) combined into the one-run report.
void registerMergeResultsCommand(CLI::App& app);

}  // namespace pbd::cli
