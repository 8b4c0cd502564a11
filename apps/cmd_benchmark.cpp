// `pbd benchmark tasks`: the paper's 12-task benchmark (Table III) in the simulated world
// (apps/benchmark_tasks.h). Progress on stderr; the table (or JSON) on stdout.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "benchmark_tasks.h"
#include "commands.h"
#include "shard.h"

namespace pbd::cli {
namespace {

struct BenchmarkFlags {
  std::uint64_t seed = 1;
  std::string landmarks = "both";
  std::string tasks;
  std::string tasks_dir;
  std::string physics = apps::toString(apps::contactPhysicsIfBuilt());
  std::string svg;
  std::string table;  // also write the text table here (with --json: both from one run)
  int situations = 5;
  bool json = false;
  bool quiet = false;
  bool no_noise = false;
  std::string protocol = "wide";
  int clutter = 4;  // at most this many clutter objects (0: none)
  std::string artifacts = "all";
  double thread_capture = apps::TaskBenchmarkOptions{}.thread_capture;
  bool collision_check = apps::TaskBenchmarkOptions{}.rig.executor.collision_aware;
  bool no_arm_contact = false;
  Shard shard;                  // run only part I of N of the situations (shard.h)
  nlohmann::json shard_config;  // the options a partial records (shardConfig)
};

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (item.empty()) throw std::runtime_error("--tasks '" + text + "': an empty entry (give e.g. 1,3,06_stack_cups)");
    out.push_back(item);
  }
  if (out.empty()) throw std::runtime_error("--tasks: needs at least one task (e.g. 1,3,06_stack_cups)");
  return out;
}

void runBenchmarkTasks(const BenchmarkFlags& f) {
  apps::TaskBenchmarkOptions o;
  o.seed = f.seed;
  o.situations = f.situations;
  o.tasks_dir = f.tasks_dir;
  if (f.landmarks == "box") o.modes = {apps::LandmarkMode::kBox};
  else if (f.landmarks == "icp") o.modes = {apps::LandmarkMode::kIcp};
  else if (f.landmarks == "both") o.modes = {apps::LandmarkMode::kBox, apps::LandmarkMode::kIcp};
  else throw std::runtime_error("--landmarks '" + f.landmarks + "': expected box, icp or both");
  if (Status s = apps::parsePhysics(f.physics, &o.rig.physics); !s) throw std::runtime_error("--physics: " + s.message());
  if (!f.tasks.empty()) o.tasks = splitList(f.tasks);
  o.rig.camera_noise = !f.no_noise;
  if (Status s = apps::parseProtocol(f.protocol, &o.setup.protocol); !s)
    throw std::runtime_error("--protocol: " + s.message());
  o.setup.clutter.max_objects = f.clutter;
  o.setup.clutter.min_objects = std::min(o.setup.clutter.min_objects, f.clutter);
  if (Status s = apps::parseArtifacts(f.artifacts, &o.artifacts); !s)
    throw std::runtime_error("--artifacts: " + s.message());
  o.thread_capture = f.thread_capture;
  o.arm_contact = !f.no_arm_contact;
  o.rig.executor.collision_aware = f.collision_check;
  int units = 0;  // tasks x situations of the whole run, for a shard's partial
  if (f.shard.sharded()) {
    if (!f.svg.empty())
      throw std::runtime_error("--svg draws the whole run: give it to one unsharded run, not with --shard " +
                               f.shard.text());
    if (!f.table.empty())
      throw std::runtime_error("--table prints the whole run: give it to one unsharded run, not with --shard " +
                               f.shard.text());
    const Shard shard = f.shard;
    o.keep_situation = [shard, &units](int unit, int n) { return units = n, shardRange(n, shard).contains(unit); };
  }
  std::ofstream svg;
  if (!f.svg.empty()) {
    // Opened before the run: a bad path is reported before minutes of simulation.
    svg.open(f.svg);
    if (!svg) throw std::runtime_error("--svg '" + f.svg + "': cannot be written");
  }
  std::ofstream table;
  if (!f.table.empty()) {
    table.open(f.table);
    if (!table) throw std::runtime_error("--table '" + f.table + "': cannot be written");
  }
  apps::TaskBenchmarkResult result;
  const Status s = apps::runTaskBenchmark(o, [&](const std::string& line) {
    if (!f.quiet) std::cerr << line << std::endl;
  }, &result);
  if (!s) throw std::runtime_error(s.message());
  if (f.shard.sharded()) {
    const nlohmann::json report = nlohmann::json::parse(apps::taskBenchmarkJson(result));
    std::cout << partialJson("benchmark tasks", f.shard, units, f.shard_config, {{"report", report}}).dump(2) << "\n";
    return;
  }
  if (f.json) std::cout << apps::taskBenchmarkJson(result) << "\n";
  else std::cout << apps::formatTaskTable(result);
  if (svg.is_open()) {
    svg << apps::taskBenchmarkSvg(result);
    if (!svg) throw std::runtime_error("--svg '" + f.svg + "': write failed");
  }
  if (table.is_open()) {
    table << apps::formatTaskTable(result);
    if (!table) throw std::runtime_error("--table '" + f.table + "': write failed");
  }
}

}  // namespace

void registerBenchmarkCommands(CLI::App& app) {
  auto flags = std::make_shared<BenchmarkFlags>();
  auto* group = app.add_subcommand("benchmark", "Run a task benchmark in the simulated world");
  group->require_subcommand(1);
  auto* tasks = group->add_subcommand(
      "tasks",
      "The paper's 12-task benchmark (Table III): each task of datasets/tasks demonstrated once by its script, then "
      "executed with perception in the loop in changed situations and judged; failures attributed");
  tasks->add_option("--seed", flags->seed, "Situation i of every task uses variation seed S + i (default 1)");
  tasks->add_option("--landmarks", flags->landmarks,
                    "box: the boxes seen now (the paper's landmarks); icp: refined by ICP; both (default): both in "
                    "the same run");
  tasks->add_option("--tasks", flags->tasks, "Comma-separated task numbers or names (default: all)");
  tasks->add_option("--situations", flags->situations, "Changed situations per task (default 5, as the paper)")
      ->check(CLI::Range(1, 1000));
  tasks->add_option("--physics", flags->physics, "World backend: mujoco (the default when built with MuJoCo) or kinematic (rules, no contacts)");
  tasks->add_option("--tasks-dir", flags->tasks_dir, "Task directories (default: <datasets>/tasks, where <datasets> is $PBD_DATASETS_DIR, an installed share/pbd/datasets or the source tree's)");
  tasks->add_option("--svg", flags->svg, "Also write a bar plot (successes per task and landmark mode) to FILE");
  tasks->add_option("--table", flags->table,
                    "Also write the table (box / ICP / paper per task, failure causes) to FILE: with --json, one run "
                    "gives the JSON, the table and (--svg) the plot");
  tasks->add_flag("--json", flags->json, "Print total_successes, total_trials and tasks (per landmark mode) as JSON");
  tasks->add_flag("--quiet", flags->quiet, "No progress on stderr");
  tasks->add_flag("--no-noise", flags->no_noise, "Render the Kinect without its noise model");
  tasks->add_option("--protocol", flags->protocol,
                    "wide (default): objects moved within each scene's vary_wide ranges (across the table, any yaw the "
                    "task allows), unreachable draws excluded and counted; narrow: the scene's vary ranges");
  tasks->add_option("--clutter", flags->clutter,
                    "At most N other objects on the table per situation, 2..N drawn, the first a look-alike of a task "
                    "object (default 4; 0: none)")
      ->check(CLI::Range(0, 20));
  tasks->add_option("--artifacts", flags->artifacts,
                    "Kinect artifacts: all (default), none, or a comma list of shadow (IR projector shadow), mixed "
                    "(mixed pixels at depth edges), head (the head looks at the objects in each execution), extrinsic "
                    "(a constant camera-to-base error)");
  tasks->add_option("--thread-capture", flags->thread_capture,
                    "How far (m) off a thread's axis a lid still catches it, MuJoCo (default 0.0012: a 28 mm SPI "
                    "400 finish's thread depth; 0.004 as measured before)")
      ->check(CLI::Range(0.0001, 0.049));
  tasks->add_flag("--no-arm-contact", flags->no_arm_contact,
                  "MuJoCo: only the grippers touch the world (the arm links pass through objects, as before "
                  "whole-arm contact); default: every arm link touches objects");
  addCollisionCheckFlag(tasks, &flags->collision_check);
  addShardFlag(tasks, &flags->shard, "situations (task by task: all of task 1's, then task 2's, ...)");
  tasks->callback([flags, tasks] {
    flags->shard_config = shardConfig(*tasks);
    runBenchmarkTasks(*flags);
  });
}

}  // namespace pbd::cli
