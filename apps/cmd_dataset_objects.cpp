// `pbd dataset objects --seed S --views N DIR`: a generated set of object views with ground truth;
// `pbd dataset segmentation --seed S --per-class N DIR`: generated labelled scenes for eval-segmentation.
#include <iostream>

#include "commands.h"
#include "perception_cli.h"
#include "pbd/datasets/object_views.h"
#include "pbd/datasets/segmentation_scenes.h"

namespace pbd::cli {

namespace {

// `pbd dataset`, made by whichever of its commands registers first.
CLI::App* datasetGroup(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App* a) { return a->get_name() == "dataset"; })) return sub;
  CLI::App* dataset = app.add_subcommand("dataset", "Generate evaluation data sets");
  dataset->require_subcommand(1);
  return dataset;
}

// Runs a set writer with progress on stderr; its error ends the command (exit status 1).
template <class Write>
void writeSet(const char* command, Write write) {
  const Status s = write([command](int d, int t, const std::string& w) { printProgress(command, d, t, w); });
  if (!s.ok()) {
    std::cerr << command << ": error: " << s.message() << "\n";
    throw CLI::RuntimeError(kExitFailure);
  }
}

void registerDatasetSegmentation(CLI::App* dataset) {
  struct Flags {
    std::uint64_t seed = 1;
    int per_class = 10;
    std::string dir;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = dataset->add_subcommand(
      "segmentation",
      "Simulated Kinect scenes of stacked, touching, occluded and grazing-angle objects, each point labelled "
      "(organized PCD in mOSD's label convention, scored by `pbd eval-segmentation`)");
  cmd->add_option("--seed", f->seed, "Random seed (same seed: same files)")->capture_default_str();
  cmd->add_option("--per-class", f->per_class, "Scenes of each of the 4 classes")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("DIR", f->dir, "Output directory")->required();
  cmd->callback([f] {
    writeSet("pbd dataset segmentation", [&](const datasets::Progress& progress) {
      return datasets::writeSegmentationScenes(f->seed, f->per_class, f->dir, progress);
    });
    std::cout << "wrote " << sim::kSegmentationClasses * f->per_class << " scenes to " << f->dir << "\n";
  });
}

}  // namespace

void registerDatasetObjectsCommand(CLI::App& app) {
  struct Flags {
    std::uint64_t seed = 1;
    int views = 60;
    std::string dir;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* dataset = datasetGroup(app);
  registerDatasetSegmentation(dataset);
  auto* cmd = dataset->add_subcommand(
      "objects", "Simulated PR2 head Kinect views of the paper's objects on a table (organized PCD + JSON ground truth)");
  cmd->add_option("--seed", f->seed, "Random seed (same seed: same files)");
  cmd->add_option("--views", f->views, "Number of views (12 per group: 3 arrangements x 4 viewpoints)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("DIR", f->dir, "Output directory")->required();
  cmd->callback([f] {
    writeSet("pbd dataset objects", [&](const datasets::Progress& progress) {
      return datasets::writeObjectViews(f->seed, f->views, f->dir, progress);
    });
    std::cout << "wrote " << f->views << " views to " << f->dir << "\n";
  });
}

}  // namespace pbd::cli
