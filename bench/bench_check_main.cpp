// pbd_bench_check: the regression guards of `ctest -L bench` (bench/baseline_check.h).
//   pbd_bench_check check --baseline B.json --result R.json [--report-dir D] [--update]
//     compares a benchmark's JSON output with its baseline, prints the table (figure,
//     baseline, now, allowed) and exits 1 when a figure regressed or is missing; writes
//     D/NAME.check.json. --update writes the new values into B.json instead (what
//     scripts/update-baselines.sh does).
//   pbd_bench_check report --report-dir D [--expect a,b,c]
//     combines D/*.check.json into D/report.json and D/summary.svg; an expected bench
//     without a check (its run crashed) counts as failed, unless it was skipped
//     (D/NAME.skipped: its data is absent).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "baseline_check.h"
#include "bench_report.h"

namespace {

using pbd::Status;
using namespace pbd::bench;
namespace fs = std::filesystem;

Status readJson(const std::string& path, nlohmann::json* j) {
  std::ifstream in(path);
  if (!in) return Status::Error("'" + path + "': cannot be opened");
  try {
    *j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return Status::Error("'" + path + "': not JSON (" + e.what() + ")");
  }
  return Status::Ok();
}

Status writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return out ? Status::Ok() : Status::Error("'" + path + "': cannot be written");
}

int runCheck(const std::string& baseline_path, const std::string& result_path, const std::string& report_dir,
             bool update) {
  BaselineFile baseline;
  if (Status s = readBaseline(baseline_path, &baseline); !s) {
    std::cerr << "pbd_bench_check: error: " << s.message() << "\n";
    return 1;
  }
  nlohmann::json result;
  Status read = readJson(result_path, &result);
  if (!read) std::cerr << "pbd_bench_check: error: benchmark output " << read.message() << "\n";
  if (update) {
    BaselineFile updated;
    Status s = read ? updatedBaseline(baseline, result, &updated) : read;
    if (s) s = writeBaseline(baseline_path, updated);
    if (!s) {
      std::cerr << "pbd_bench_check: error: " << s.message() << " (the baseline is unchanged)\n";
      return 1;
    }
    int changed = 0;
    for (std::size_t k = 0; k < updated.figures.size(); ++k) {
      if (updated.figures[k].baseline == baseline.figures[k].baseline) continue;
      std::cout << baseline.bench << ": " << updated.figures[k].name << ": " << baseline.figures[k].baseline << " -> "
                << updated.figures[k].baseline << "\n";
      ++changed;
    }
    std::cout << "wrote " << baseline_path << " (" << changed << " of " << updated.figures.size()
              << " figures changed)\n";
    return 0;
  }
  // An unreadable output still gets its table: every figure missing.
  const BaselineCheckSummary summary = checkAgainstBaseline(baseline, read ? result : nlohmann::json::object());
  std::cout << formatCheckTable(summary);
  if (!report_dir.empty()) {
    std::error_code ec;
    fs::create_directories(report_dir, ec);
    if (Status s = writeText(report_dir + "/" + baseline.bench + ".check.json", checkJson(summary).dump(2) + "\n"); !s)
      std::cerr << "pbd_bench_check: error: " << s.message() << "\n";
  }
  return summary.ok() ? 0 : 1;
}

int runReport(const std::string& dir, const std::vector<std::string>& expect) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().string().size() > 11 && e.path().string().rfind(".check.json") == e.path().string().size() - 11)
      files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  std::vector<BaselineCheckSummary> checks;
  int bad = 0;
  for (const auto& f : files) {
    nlohmann::json j;
    BaselineCheckSummary c;
    Status s = readJson(f, &j);
    if (s) s = checkFromJson(j, &c);
    if (!s) {
      std::cerr << "pbd_bench_check: error: " << s.message() << "\n";
      ++bad;
      continue;
    }
    checks.push_back(c);
  }
  for (const auto& name : expect) {
    const bool found = std::any_of(checks.begin(), checks.end(), [&](const auto& c) { return c.bench == name; });
    if (!found && fs::exists(dir + "/" + name + ".skipped")) {
      std::cout << name << ": skipped (its data is absent)\n";
      continue;
    }
    if (!found) {
      std::cerr << "pbd_bench_check: bench '" << name << "' has no check in " << dir << " (its run failed)\n";
      ++bad;
    }
  }
  nlohmann::json report = benchReportJson(checks);
  if (bad) report["ok"] = false;
  report["benches_without_check"] = bad;
  Status s = writeText(dir + "/report.json", report.dump(2) + "\n");
  if (s) s = writeText(dir + "/summary.svg", benchReportSvg(checks));
  if (!s) {
    std::cerr << "pbd_bench_check: error: " << s.message() << "\n";
    return 1;
  }
  for (const auto& c : checks)
    std::cout << c.bench << ": " << (c.ok() ? "ok" : "FAILED") << " (" << c.figures.size() << " figures, " << c.regressed
              << " regressed, " << c.missing << " missing, " << c.improved << " improved)\n";
  std::cout << "report: " << dir << "/report.json, " << dir << "/summary.svg\n";
  return report["ok"].get<bool>() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pbd_bench_check: benchmark figures against committed baselines (ctest -L bench)"};
  app.require_subcommand(1);
  std::string baseline, result, report_dir, expect;
  bool update = false;
  auto* check = app.add_subcommand("check", "Compare one benchmark's JSON output with its baseline");
  check->add_option("--baseline", baseline, "bench/baselines/NAME.json")->required();
  check->add_option("--result", result, "The benchmark's JSON output")->required();
  check->add_option("--report-dir", report_dir, "Write NAME.check.json here (the CI report's input)");
  check->add_flag("--update", update, "Write the output's values into the baseline instead of checking");
  auto* report = app.add_subcommand("report", "Combine the checks into report.json and summary.svg");
  report->add_option("--report-dir", report_dir, "Directory of the NAME.check.json files")->required();
  report->add_option("--expect", expect, "Comma-separated benches that must have a check");
  CLI11_PARSE(app, argc, argv);
  if (*check) return runCheck(baseline, result, report_dir, update);
  std::vector<std::string> names;
  std::stringstream in(expect);
  for (std::string n; std::getline(in, n, ',');)
    if (!n.empty()) names.push_back(n);
  return runReport(report_dir, names);
}
