// `pbd dataset objects --seed S --views N DIR`: a generated set of object views with ground truth.
#include <iostream>

#include "commands.h"
#include "perception_cli.h"
#include "pbd/datasets/object_views.h"

namespace pbd::cli {

void registerDatasetObjectsCommand(CLI::App& app) {
  struct Flags {
    std::uint64_t seed = 1;
    int views = 60;
    std::string dir;
  };
  auto f = std::make_shared<Flags>();
  // Another group may already have created `pbd dataset`.
  CLI::App* dataset = nullptr;
  for (CLI::App* sub : app.get_subcommands([](CLI::App* a) { return a->get_name() == "dataset"; })) dataset = sub;
  if (!dataset) {
    dataset = app.add_subcommand("dataset", "Generate evaluation data sets");
    dataset->require_subcommand(1);
  }
  auto* cmd = dataset->add_subcommand(
      "objects", "Simulated PR2 head Kinect views of the paper's objects on a table (organized PCD + JSON ground truth)");
  cmd->add_option("--seed", f->seed, "Random seed (same seed: same files)");
  cmd->add_option("--views", f->views, "Number of views (12 per group: 3 arrangements x 4 viewpoints)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("DIR", f->dir, "Output directory")->required();
  cmd->callback([f] {
    const Status s = datasets::writeObjectViews(f->seed, f->views, f->dir, [](int d, int t, const std::string& w) {
      printProgress("pbd dataset objects", d, t, w);
    });
    if (!s.ok()) {
      std::cerr << "pbd dataset objects: error: " << s.message() << "\n";
      throw CLI::RuntimeError(kExitFailure);
    }
    std::cout << "wrote " << f->views << " views to " << f->dir << "\n";
  });
}

}  // namespace pbd::cli
