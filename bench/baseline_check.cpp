#include "baseline_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace pbd::bench {
namespace {

using nlohmann::json;

const char* toString(Better b) { return b == Better::kLower ? "lower" : b == Better::kHigher ? "higher" : "equal"; }
const char* toString(FigureKind k) { return k == FigureKind::kQuality ? "quality" : "time_ratio"; }

bool parseBetter(const std::string& s, Better* b) {
  if (s == "lower") *b = Better::kLower;
  else if (s == "higher") *b = Better::kHigher;
  else if (s == "equal") *b = Better::kEqual;
  else return false;
  return true;
}

bool parseKind(const std::string& s, FigureKind* k) {
  if (s == "quality") *k = FigureKind::kQuality;
  else if (s == "time_ratio") *k = FigureKind::kTimeRatio;
  else return false;
  return true;
}

bool validPointer(const std::string& p) {
  try {
    json::json_pointer ptr(p);
    return !p.empty();
  } catch (const json::exception&) {
    return false;
  }
}

// The number at `path` in `j`; false when absent or not a number.
bool numberAt(const json& j, const std::string& path, double* value) {
  const json::json_pointer ptr(path);
  if (!j.contains(ptr)) return false;
  const json& v = j.at(ptr);
  if (v.is_boolean()) {
    *value = v.get<bool>() ? 1.0 : 0.0;
    return true;
  }
  if (!v.is_number()) return false;
  *value = v.get<double>();
  return true;
}

// The figure's value in `result`: the number, or numerator / denominator.
bool figureValue(const FigureSpec& f, const json& result, double* value) {
  double num = 0;
  if (!numberAt(result, f.path, &num)) return false;
  if (f.divided_by.empty()) {
    *value = num;
    return std::isfinite(num);
  }
  double den = 0;
  if (!numberAt(result, f.divided_by, &den) || den == 0) return false;
  *value = num / den;
  return std::isfinite(*value);
}

FigureCheck checkFigure(const FigureSpec& f, const json& result) {
  FigureCheck c;
  c.name = f.name, c.kind = f.kind, c.better = f.better, c.baseline = f.baseline, c.tolerance = f.tolerance;
  c.allowed = f.better == Better::kHigher ? f.baseline - f.tolerance : f.baseline + f.tolerance;
  if (!figureValue(f, result, &c.now)) {
    c.outcome = FigureOutcome::kMissing;
    return c;
  }
  const double worse = f.better == Better::kHigher ? f.baseline - c.now : c.now - f.baseline;
  // "equal" fails either way; the others report a large move in the good direction.
  if (worse > f.tolerance || (f.better == Better::kEqual && -worse > f.tolerance)) c.outcome = FigureOutcome::kRegressed;
  else if (-worse > f.tolerance) c.outcome = FigureOutcome::kImproved;
  return c;
}

json figureJson(const FigureSpec& f) {
  json j = {{"name", f.name}, {"path", f.path}};
  if (!f.divided_by.empty()) j["divided_by"] = f.divided_by;
  j["kind"] = toString(f.kind);
  j["better"] = toString(f.better);
  j["tolerance"] = f.tolerance;
  j["baseline"] = f.baseline;
  return j;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

const char* toString(FigureOutcome o) {
  switch (o) {
    case FigureOutcome::kOk: return "ok";
    case FigureOutcome::kImproved: return "improved";
    case FigureOutcome::kRegressed: return "REGRESSED";
    case FigureOutcome::kMissing: return "MISSING";
  }
  return "?";
}

bool BaselineFile::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (bench.empty()) return fail("\"bench\": must name the benchmark");
  if (figures.empty()) return fail("\"figures\": at least one figure is needed");
  for (std::size_t k = 0; k < figures.size(); ++k) {
    const FigureSpec& f = figures[k];
    const std::string where = "figure " + std::to_string(k + 1) + " '" + f.name + "': ";
    if (f.name.empty()) return fail("figure " + std::to_string(k + 1) + ": \"name\" is empty");
    if (!validPointer(f.path)) return fail(where + "\"path\" '" + f.path + "' is not a JSON pointer (e.g. /icp/count)");
    if (!f.divided_by.empty() && !validPointer(f.divided_by))
      return fail(where + "\"divided_by\" '" + f.divided_by + "' is not a JSON pointer");
    if (f.kind == FigureKind::kTimeRatio && f.divided_by.empty())
      return fail(where + "a time_ratio needs \"divided_by\": times compare only as ratios within one run");
    if (!(f.tolerance >= 0) || !std::isfinite(f.tolerance)) return fail(where + "\"tolerance\" must be >= 0");
    if (!std::isfinite(f.baseline)) return fail(where + "\"baseline\" must be a finite number");
    for (std::size_t m = 0; m < k; ++m)
      if (figures[m].name == f.name) return fail(where + "the name is used twice");
  }
  return true;
}

Status readBaseline(const std::string& path, BaselineFile* out) {
  std::ifstream in(path);
  if (!in) return Status::Error("baseline '" + path + "': cannot be opened");
  BaselineFile b;
  try {
    const json j = json::parse(in);
    b.bench = j.at("bench").get<std::string>();
    b.command = j.value("command", "");
    for (const json& jf : j.at("figures")) {
      FigureSpec f;
      f.name = jf.at("name").get<std::string>();
      f.path = jf.at("path").get<std::string>();
      f.divided_by = jf.value("divided_by", "");
      if (!parseKind(jf.value("kind", "quality"), &f.kind))
        return Status::Error("baseline '" + path + "': figure '" + f.name + "': \"kind\" must be quality or time_ratio");
      if (!parseBetter(jf.at("better").get<std::string>(), &f.better))
        return Status::Error("baseline '" + path + "': figure '" + f.name + "': \"better\" must be lower, higher or equal");
      f.tolerance = jf.at("tolerance").get<double>();
      f.baseline = jf.at("baseline").get<double>();
      b.figures.push_back(f);
    }
  } catch (const json::exception& e) {
    return Status::Error("baseline '" + path + "': " + e.what());
  }
  if (std::string why; !b.IsValid(&why)) return Status::Error("baseline '" + path + "': " + why);
  *out = b;
  return Status::Ok();
}

Status writeBaseline(const std::string& path, const BaselineFile& b) {
  if (std::string why; !b.IsValid(&why)) return Status::Error("baseline '" + path + "': " + why);
  json j = {{"bench", b.bench}, {"command", b.command}, {"figures", json::array()}};
  for (const FigureSpec& f : b.figures) j["figures"].push_back(figureJson(f));
  // Written next to the file and renamed over it: a failed write leaves the old baseline.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) return Status::Error("baseline '" + path + "': cannot be written");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return Status::Error("baseline '" + path + "': cannot be replaced");
  return Status::Ok();
}

BaselineCheckSummary checkAgainstBaseline(const BaselineFile& baseline, const json& result) {
  BaselineCheckSummary s;
  s.bench = baseline.bench;
  for (const FigureSpec& f : baseline.figures) {
    s.figures.push_back(checkFigure(f, result));
    const FigureOutcome o = s.figures.back().outcome;
    s.regressed += o == FigureOutcome::kRegressed;
    s.missing += o == FigureOutcome::kMissing;
    s.improved += o == FigureOutcome::kImproved;
  }
  return s;
}

Status updatedBaseline(const BaselineFile& baseline, const json& result, BaselineFile* updated) {
  BaselineFile b = baseline;
  for (FigureSpec& f : b.figures) {
    double now = 0;
    if (!figureValue(f, result, &now))
      return Status::Error(baseline.bench + ": figure '" + f.name + "' (" + f.path + ") is not in the benchmark's output");
    // A ratio never recorded (baseline 0) takes its first value.
    const bool keep = f.kind == FigureKind::kTimeRatio && f.baseline != 0 &&
                      checkFigure(f, result).outcome == FigureOutcome::kOk;
    if (!keep) f.baseline = now;
  }
  *updated = b;
  return Status::Ok();
}

std::string formatCheckTable(const BaselineCheckSummary& s) {
  std::vector<const FigureCheck*> rows;
  for (const auto& f : s.figures) rows.push_back(&f);
  // Failures first, so a long table still shows them at the top.
  std::stable_sort(rows.begin(), rows.end(), [](const FigureCheck* a, const FigureCheck* b) {
    auto rank = [](FigureOutcome o) { return o == FigureOutcome::kRegressed || o == FigureOutcome::kMissing ? 0 : 1; };
    return rank(a->outcome) < rank(b->outcome);
  });
  std::size_t width = 6;
  for (const auto* r : rows) width = std::max(width, r->name.size());
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s %13s %13s %15s  %s\n", static_cast<int>(width), "figure", "baseline", "now",
                "allowed", "outcome");
  out << "bench " << s.bench << ":\n" << line;
  for (const auto* r : rows) {
    const std::string allowed = (r->better == Better::kLower ? "<= " : r->better == Better::kHigher ? ">= " : "+- ") +
                                num(r->better == Better::kEqual ? r->tolerance : r->allowed);
    const std::string now = r->outcome == FigureOutcome::kMissing ? "-" : num(r->now);
    std::snprintf(line, sizeof line, "%-*s %13s %13s %15s  %s\n", static_cast<int>(width), r->name.c_str(),
                  num(r->baseline).c_str(), now.c_str(), allowed.c_str(), toString(r->outcome));
    out << line;
  }
  out << s.figures.size() << " figures: " << s.regressed << " regressed, " << s.missing << " missing, " << s.improved
      << " improved beyond the tolerance" << (s.improved ? " (scripts/update-baselines.sh records them)" : "") << "\n";
  return out.str();
}

json checkJson(const BaselineCheckSummary& s) {
  json j = {{"bench", s.bench}, {"ok", s.ok()}, {"regressed", s.regressed}, {"missing", s.missing},
            {"improved", s.improved}, {"figures", json::array()}};
  for (const auto& f : s.figures) {
    json jf = {{"name", f.name},           {"kind", toString(f.kind)}, {"better", toString(f.better)},
               {"baseline", f.baseline},   {"tolerance", f.tolerance}, {"allowed", f.allowed},
               {"outcome", toString(f.outcome)}};
    jf["now"] = f.outcome == FigureOutcome::kMissing ? json(nullptr) : json(f.now);
    j["figures"].push_back(jf);
  }
  return j;
}

Status checkFromJson(const json& j, BaselineCheckSummary* out) {
  BaselineCheckSummary s;
  try {
    s.bench = j.at("bench").get<std::string>();
    for (const json& jf : j.at("figures")) {
      FigureCheck f;
      f.name = jf.at("name").get<std::string>();
      if (!parseKind(jf.at("kind").get<std::string>(), &f.kind) || !parseBetter(jf.at("better").get<std::string>(), &f.better))
        return Status::Error("check of '" + s.bench + "': figure '" + f.name + "': bad kind or better");
      f.baseline = jf.at("baseline").get<double>();
      f.tolerance = jf.at("tolerance").get<double>();
      f.allowed = jf.at("allowed").get<double>();
      f.now = jf.at("now").is_null() ? 0.0 : jf.at("now").get<double>();
      const std::string o = jf.at("outcome").get<std::string>();
      f.outcome = o == "ok"          ? FigureOutcome::kOk
                  : o == "improved"  ? FigureOutcome::kImproved
                  : o == "REGRESSED" ? FigureOutcome::kRegressed
                                     : FigureOutcome::kMissing;
      s.regressed += f.outcome == FigureOutcome::kRegressed;
      s.missing += f.outcome == FigureOutcome::kMissing;
      s.improved += f.outcome == FigureOutcome::kImproved;
      s.figures.push_back(f);
    }
  } catch (const json::exception& e) {
    return Status::Error(std::string("check report: ") + e.what());
  }
  *out = s;
  return Status::Ok();
}

}  // namespace pbd::bench
