#include "bench_report.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace pbd::bench {
namespace {

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

const char* colour(FigureOutcome o) {
  switch (o) {
    case FigureOutcome::kOk: return "#2e7d32";
    case FigureOutcome::kImproved: return "#1565c0";
    case FigureOutcome::kRegressed: return "#c62828";
    case FigureOutcome::kMissing: return "#757575";
  }
  return "#000";
}

// Where `now` sits on the gauge, in tolerances from the baseline, worse positive,
// clamped to [-3, 3]. A zero tolerance puts any change at the end.
double gaugePosition(const FigureCheck& f) {
  const double worse = f.better == Better::kHigher ? f.baseline - f.now : f.now - f.baseline;
  double p = 0;
  if (f.tolerance > 0) p = worse / f.tolerance;
  else if (worse != 0) p = worse > 0 ? 3 : -3;
  return std::clamp(p, -3.0, 3.0);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

nlohmann::json benchReportJson(const std::vector<BaselineCheckSummary>& checks) {
  nlohmann::json j = {{"benches", checks.size()}, {"checks", nlohmann::json::array()}};
  int figures = 0, regressed = 0, missing = 0, improved = 0;
  for (const auto& c : checks) {
    figures += static_cast<int>(c.figures.size());
    regressed += c.regressed, missing += c.missing, improved += c.improved;
    j["checks"].push_back(checkJson(c));
  }
  j["ok"] = regressed == 0 && missing == 0;
  j["figures"] = figures;
  j["regressed"] = regressed;
  j["missing"] = missing;
  j["improved"] = improved;
  return j;
}

std::string benchReportSvg(const std::vector<BaselineCheckSummary>& checks) {
  const int row_h = 18, name_w = 330, gauge_w = 240, text_w = 320, left = 10, top = 46;
  int rows = 0;
  for (const auto& c : checks) rows += 1 + static_cast<int>(c.figures.size());
  const int width = left + name_w + gauge_w + text_w, height = top + rows * row_h + 30;
  const double unit = gauge_w / 6.0;  // one tolerance
  const int gx = left + name_w;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  int total = 0, bad = 0;
  for (const auto& c : checks) total += static_cast<int>(c.figures.size()), bad += c.regressed + c.missing;
  s << "<text x=\"" << left << "\" y=\"20\" font-size=\"14\">Benchmark guards: " << total - bad << "/" << total
    << " figures within their tolerance</text>\n<text x=\"" << left << "\" y=\"34\" fill=\"#555\">gauge: the baseline at "
    << "the centre, green = within the tolerance, red = worse beyond it (to the right)</text>\n";
  int y = top;
  for (const auto& c : checks) {
    s << "<text x=\"" << left << "\" y=\"" << y + 12 << "\" font-weight=\"bold\">" << xmlEscape(c.bench)
      << (c.ok() ? "" : " (FAILED)") << "</text>\n";
    y += row_h;
    for (const auto& f : c.figures) {
      s << "<text x=\"" << left + 12 << "\" y=\"" << y + 12 << "\">" << xmlEscape(f.name) << "</text>\n";
      // Good side, tolerance band, bad side.
      s << "<rect x=\"" << gx << "\" y=\"" << y + 4 << "\" width=\"" << gauge_w << "\" height=\"10\" fill=\"#eeeeee\"/>\n";
      s << "<rect x=\"" << gx + 3 * unit + unit << "\" y=\"" << y + 4 << "\" width=\"" << 2 * unit
        << "\" height=\"10\" fill=\"#ffcdd2\"/>\n";
      if (f.better == Better::kEqual)
        s << "<rect x=\"" << gx << "\" y=\"" << y + 4 << "\" width=\"" << 2 * unit << "\" height=\"10\" fill=\"#ffcdd2\"/>\n";
      s << "<rect x=\"" << gx + 2 * unit << "\" y=\"" << y + 4 << "\" width=\"" << 2 * unit
        << "\" height=\"10\" fill=\"#c8e6c9\"/>\n";
      s << "<line x1=\"" << gx + 3 * unit << "\" y1=\"" << y + 2 << "\" x2=\"" << gx + 3 * unit << "\" y2=\"" << y + 16
        << "\" stroke=\"#555\"/>\n";
      if (f.outcome != FigureOutcome::kMissing)
        s << "<circle cx=\"" << gx + (3 + gaugePosition(f)) * unit << "\" cy=\"" << y + 9 << "\" r=\"5\" fill=\""
          << colour(f.outcome) << "\"/>\n";
      const std::string now = f.outcome == FigureOutcome::kMissing ? "missing" : num(f.now);
      s << "<text x=\"" << gx + gauge_w + 10 << "\" y=\"" << y + 12 << "\" fill=\"" << colour(f.outcome) << "\">"
        << toString(f.outcome) << ": " << now << " (baseline " << num(f.baseline) << ", tolerance " << num(f.tolerance)
        << ")</text>\n";
      y += row_h;
    }
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace pbd::bench
