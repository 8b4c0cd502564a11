// The recorded-data half of `pbd eval-localization` (cmd_eval_localization_bop.cpp):
// --bop DIR (BOP layout) or --views FILE (clouds + poses), scored by datasets/bop_eval.h.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "pbd/datasets/bop_eval.h"

namespace pbd::cli {

struct BopEvalFlags {
  std::string bop, views, split = "test", svg, images = "all";
  std::vector<int> scenes;
  int demo_every = datasets::BopEvalOptions{}.demonstration_every;
  double min_visible = datasets::BopEvalOptions{}.min_visible_fraction;
  double min_height = -1;  // < 0: the segmentation's default
  bool records = false;
};

void addBopEvalFlags(CLI::App* cmd, BopEvalFlags* flags);
bool bopEvalRequested(const BopEvalFlags& flags);
// Runs the evaluation and prints a table (or JSON); failures print
// "pbd eval-localization: error: ..." and throw CLI::RuntimeError(kExitFailure).
void runBopEval(const BopEvalFlags& flags, bool json, bool no_icp, const perception::RefinementOptions& icp,
                const perception::SegmentationOptions& segmentation);

}  // namespace pbd::cli
