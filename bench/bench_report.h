// bench/bench_report.h -- the CI artifacts of `ctest -L bench`: every benchmark's check
// (baseline_check.h) combined into one JSON report and one SVG summary for people.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baseline_check.h"

namespace pbd::bench {

// {"ok", "benches", "figures", "regressed", "missing", "improved", "checks": [checkJson...]}.
nlohmann::json benchReportJson(const std::vector<BaselineCheckSummary>& checks);

// One row per figure, grouped by benchmark: where the value is now against its baseline
// and tolerance (a gauge centred on the baseline, the tolerance band shaded; worse to
// the right), coloured by outcome, with the numbers written out.
std::string benchReportSvg(const std::vector<BaselineCheckSummary>& checks);

}  // namespace pbd::bench
