#include "pbd/perception/svg.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pbd::perception {

std::string topViewSvg(const SegmentationResult& r, const std::string& title) {
  const Pose Winv = r.table.frame.inverse();
  auto to2 = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d w = Winv * p;
    return Eigen::Vector2d(w.x(), w.y());
  };
  // Bounds over the table polygon and the objects.
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  auto grow = [&](const Eigen::Vector2d& q) { lo = lo.cwiseMin(q), hi = hi.cwiseMax(q); };
  for (const auto& p : r.table.polygon) grow(to2(p));
  for (const auto& o : r.objects)
    for (const auto& c : o.footprint) grow(to2(c));
  if (lo.x() > hi.x()) lo.setZero(), hi.setOnes();
  const double margin = 0.05;
  lo.array() -= margin, hi.array() += margin;
  const double scale = 800.0 / std::max(hi.x() - lo.x(), hi.y() - lo.y());
  // Page coordinates: working-frame x goes up the page, y goes left (a robot's top view).
  auto px = [&](const Eigen::Vector2d& q) {
    return Eigen::Vector2d((hi.y() - q.y()) * scale + 10, (hi.x() - q.x()) * scale + 40);
  };
  const double W = (hi.y() - lo.y()) * scale + 20, H = (hi.x() - lo.x()) * scale + 50;
  std::ostringstream s;
  s.precision(5);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W
    << " " << H << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"10\" y=\"20\" font-family=\"sans-serif\" font-size=\"14\">" << (title.empty() ? "pbd perceive" : title)
    << " - top view (" << r.frame << "), " << r.objects.size() << " object(s); 10 cm grid</text>\n";
  // 10 cm grid.
  for (double x = std::ceil(lo.x() * 10) / 10; x <= hi.x(); x += 0.1) {
    const auto a = px({x, lo.y()}), b = px({x, hi.y()});
    s << "<line x1=\"" << a.x() << "\" y1=\"" << a.y() << "\" x2=\"" << b.x() << "\" y2=\"" << b.y()
      << "\" stroke=\"#eee\"/>\n";
  }
  for (double y = std::ceil(lo.y() * 10) / 10; y <= hi.y(); y += 0.1) {
    const auto a = px({lo.x(), y}), b = px({hi.x(), y});
    s << "<line x1=\"" << a.x() << "\" y1=\"" << a.y() << "\" x2=\"" << b.x() << "\" y2=\"" << b.y()
      << "\" stroke=\"#eee\"/>\n";
  }
  s << "<polygon fill=\"#d9c9a8\" fill-opacity=\"0.5\" stroke=\"#8a6d3b\" points=\"";
  for (const auto& p : r.table.polygon) {
    const auto q = px(to2(p));
    s << q.x() << "," << q.y() << " ";
  }
  s << "\"/>\n";
  static const char* kColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  for (std::size_t k = 0; k < r.objects.size(); ++k) {
    const auto& o = r.objects[k];
    const char* color = kColors[k % 10];
    const std::size_t step = std::max<std::size_t>(1, o.points.size() / 1500);
    for (std::size_t i = 0; i < o.points.size(); i += step) {
      const auto q = px(to2(o.points[i].cast<double>()));
      s << "<circle cx=\"" << q.x() << "\" cy=\"" << q.y() << "\" r=\"1\" fill=\"" << color << "\"/>\n";
    }
    s << "<polygon fill=\"none\" stroke=\"" << color << "\" stroke-width=\"2\" points=\"";
    for (const auto& c : o.footprint) {
      const auto q = px(to2(c));
      s << q.x() << "," << q.y() << " ";
    }
    s << "\"/>\n";
    const Pose& P = o.landmark.pose;
    const auto c0 = px(to2(P.translation()));
    const auto c1 = px(to2(P * Eigen::Vector3d(0.5 * o.landmark.dimensions.x(), 0, 0)));
    s << "<line x1=\"" << c0.x() << "\" y1=\"" << c0.y() << "\" x2=\"" << c1.x() << "\" y2=\"" << c1.y()
      << "\" stroke=\"" << color << "\" stroke-width=\"2\"/>\n";
    s << "<text x=\"" << c0.x() + 4 << "\" y=\"" << c0.y() - 4 << "\" font-family=\"sans-serif\" font-size=\"12\">"
      << o.landmark.name << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace pbd::perception
