// bench/baseline_check.h -- regression guards for benchmark figures (`ctest -L bench`).
//
// A baseline file (bench/baselines/NAME.json) names the figures of one benchmark's JSON
// output that are guarded, each with its committed value and the tolerance it may move
// by in the bad direction:
//
//   {"bench": "localization", "command": "what produced the JSON (for people)",
//    "figures": [{"name": "ICP median position (m)", "path": "/icp/median_position_error_m",
//                 "better": "lower", "tolerance": 2e-05, "baseline": 0.00025},
//                {"name": "pbd / KDL mean CPU time", "path": "/pbd/cpu_mean_ms",
//                 "divided_by": "/kdl/cpu_mean_ms", "kind": "time_ratio", "better": "lower",
//                 "tolerance": 0.5, "baseline": 0.4}]}
//
// `path` is a JSON pointer (RFC 6901) into the benchmark's output. Quality figures
// (kind "quality", the default) are deterministic and compare within a small tolerance;
// times are only compared as a ratio of two times of the same run (kind "time_ratio",
// `divided_by` the denominator), never as absolute numbers, which depend on the machine
// and its load. `better`: "lower", "higher", or "equal" (either direction fails: counts
// that must not move, such as violations that must stay 0).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pbd/core/status.h"

namespace pbd::bench {

enum class Better { kLower, kHigher, kEqual };
enum class FigureKind { kQuality, kTimeRatio };

struct FigureSpec {
  std::string name;
  std::string path;        // JSON pointer to the figure (the numerator of a ratio)
  std::string divided_by;  // JSON pointer to the denominator; empty: not a ratio
  FigureKind kind = FigureKind::kQuality;
  Better better = Better::kLower;
  double tolerance = 0.0;  // >= 0, in the figure's unit
  double baseline = 0.0;
};

struct BaselineFile {
  std::string bench;
  std::string command;
  std::vector<FigureSpec> figures;

  bool IsValid(std::string* error) const;
};

// Reads and validates a baseline file; errors name the file and the figure.
Status readBaseline(const std::string& path, BaselineFile* baseline);
// Writes it back (2-space JSON, figures in their order): the form update-baselines commits.
Status writeBaseline(const std::string& path, const BaselineFile& baseline);

enum class FigureOutcome {
  kOk,         // within the tolerance
  kImproved,   // better than the baseline by more than the tolerance (update the baseline)
  kRegressed,  // worse than allowed
  kMissing,    // the benchmark's JSON has no such number (or the denominator is 0)
};
const char* toString(FigureOutcome outcome);  // "ok", "improved", "REGRESSED", "MISSING"

struct FigureCheck {
  std::string name;
  FigureKind kind = FigureKind::kQuality;
  Better better = Better::kLower;
  double baseline = 0.0, now = 0.0, tolerance = 0.0;
  // The worst value still accepted: baseline + tolerance (lower is better), baseline -
  // tolerance (higher), baseline +- tolerance (equal).
  double allowed = 0.0;
  FigureOutcome outcome = FigureOutcome::kOk;
};

struct BaselineCheckSummary {
  std::string bench;
  std::vector<FigureCheck> figures;
  int regressed = 0, missing = 0, improved = 0;
  bool ok() const { return regressed == 0 && missing == 0; }
};

// Compares the benchmark output `result` with every figure of `baseline`.
BaselineCheckSummary checkAgainstBaseline(const BaselineFile& baseline, const nlohmann::json& result);

// The baseline with the values of `result`: every quality figure takes its new value
// (they are deterministic: an unchanged figure writes the same number); a time ratio
// only when it left its tolerance, so the timing noise of a run does not churn the file.
// Not OK when a figure is missing from `result` (nothing is written then).
Status updatedBaseline(const BaselineFile& baseline, const nlohmann::json& result, BaselineFile* updated);

// The failure table: figure, baseline, now, allowed, outcome; one row per figure, the
// failing ones first, then a line of totals.
std::string formatCheckTable(const BaselineCheckSummary& summary);
nlohmann::json checkJson(const BaselineCheckSummary& summary);
// Reads back what checkJson wrote (the CI report combines the benches' files).
Status checkFromJson(const nlohmann::json& j, BaselineCheckSummary* summary);

}  // namespace pbd::bench
