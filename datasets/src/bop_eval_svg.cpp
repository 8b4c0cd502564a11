#include "pbd/datasets/bop_eval_svg.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace pbd::datasets {
namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return o;
}

// One panel: per landmark, box-centre and ICP bars (median solid, p90 as a thin bar behind).
void panel(std::ostringstream& o, const std::vector<const BopGroupSummary*>& gs, bool yaw, double x0, double y0,
           double w, double h) {
  auto med = [&](const SpreadStats& s) { return yaw ? s.median_yaw_deg : 1000 * s.median_position; };
  auto p90 = [&](const SpreadStats& s) { return yaw ? s.p90_yaw_deg : 1000 * s.p90_position; };
  double top = 1e-9;
  for (const auto* g : gs) top = std::max({top, p90(g->box_spread), p90(g->icp_spread)});
  top *= 1.1;
  o << "<text x='" << x0 << "' y='" << y0 - 8 << "' font-size='13'>" << (yaw ? "yaw spread (deg)" : "position spread (mm)")
    << "</text>\n<line x1='" << x0 << "' y1='" << y0 + h << "' x2='" << x0 + w << "' y2='" << y0 + h
    << "' stroke='black'/>\n<line x1='" << x0 << "' y1='" << y0 << "' x2='" << x0 << "' y2='" << y0 + h
    << "' stroke='black'/>\n";
  for (int t = 0; t <= 4; ++t) {
    const double v = top * t / 4, y = y0 + h - h * t / 4;
    char lab[32];
    std::snprintf(lab, sizeof lab, "%.2g", v);
    o << "<text x='" << x0 - 4 << "' y='" << y + 4 << "' font-size='10' text-anchor='end'>" << lab << "</text>\n";
  }
  const double slot = w / std::max<std::size_t>(1, gs.size());
  for (std::size_t i = 0; i < gs.size(); ++i) {
    const double cx = x0 + slot * (i + 0.5);
    const SpreadStats* s[2] = {&gs[i]->box_spread, &gs[i]->icp_spread};
    const char* color[2] = {"#d62728", "#1f77b4"};
    for (int k = 0; k < 2; ++k) {
      const double bx = cx + (k == 0 ? -0.3 : 0.02) * slot, bw = 0.28 * slot;
      const double hm = h * med(*s[k]) / top, hp = h * p90(*s[k]) / top;
      o << "<rect x='" << bx << "' y='" << y0 + h - hp << "' width='" << bw << "' height='" << hp << "' fill='"
        << color[k] << "' fill-opacity='0.3'/>\n<rect x='" << bx << "' y='" << y0 + h - hm << "' width='" << bw
        << "' height='" << hm << "' fill='" << color[k] << "'/>\n";
    }
    o << "<text x='" << cx << "' y='" << y0 + h + 14 << "' font-size='10' text-anchor='middle'>scene "
      << gs[i]->scene_id << ": " << esc(gs[i]->group) << "</text>\n";
  }
}

}  // namespace

std::string spreadSvg(const BopEvalReport& r, const std::string& title) {
  std::vector<const BopGroupSummary*> pos, yaw;
  for (const auto& g : r.groups) {
    if (g.box_spread.count == 0) continue;
    pos.push_back(&g);
    if (g.yaw_scored) yaw.push_back(&g);
  }
  const double W = 760, H = yaw.empty() ? 300 : 560;
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' font-family='sans-serif'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n<text x='10' y='20' font-size='14'>" << esc(title)
    << ": multi-view spread of the landmark on the object</text>\n"
    << "<rect x='480' y='30' width='12' height='12' fill='#d62728'/><text x='496' y='40' font-size='11'>box centre "
       "(the paper)</text>\n<rect x='620' y='30' width='12' height='12' fill='#1f77b4'/><text x='636' y='40' "
       "font-size='11'>ICP</text>\n<text x='480' y='56' font-size='10'>solid: median, pale: p90</text>\n";
  if (pos.empty()) {
    o << "<text x='10' y='80' font-size='12'>no scene with camera poses and two views: no spread</text>\n";
  } else {
    panel(o, pos, false, 70, 80, W - 100, 170);
    if (!yaw.empty()) panel(o, yaw, true, 70, 340, W - 100, 170);
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace pbd::datasets
