#include "pbd/datasets/pose_spread.h"

#include <cmath>

#include "pbd/datasets/localization_eval.h"

namespace pbd::datasets {
namespace {

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

// a wrapped into (-period/2, period/2].
double wrap(double a, double period) {
  a = std::fmod(a, period);
  if (a > 0.5 * period) a -= period;
  if (a <= -0.5 * period) a += period;
  return a;
}

}  // namespace

void appendSpread(const std::vector<Pose>& poses, const Eigen::Vector3d& up_in, double yaw_period,
                  std::vector<double>* position, std::vector<double>* yaw_deg) {
  if (poses.empty()) return;
  std::vector<double> c[3];
  for (const Pose& p : poses)
    for (int i = 0; i < 3; ++i) c[i].push_back(p.translation()(i));
  const Eigen::Vector3d m(median(c[0]), median(c[1]), median(c[2]));
  for (const Pose& p : poses) position->push_back((p.translation() - m).norm());
  if (yaw_period <= 0) return;
  // Yaw: the x axis projected on the plane normal to `up`, as an angle from a fixed axis of
  // that plane. The median yaw: circular mean (angles scaled to the period), then the median
  // of the wrapped deviations from it (robust to a few flipped estimates).
  const Eigen::Vector3d up = up_in.normalized();
  Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  std::vector<double> yaw;
  double s = 0, co = 0;
  const double k = 2 * M_PI / yaw_period;
  for (const Pose& p : poses) {
    const Eigen::Vector3d x = p.linear().col(0);
    const double a = std::atan2(x.dot(e2), x.dot(e1));
    yaw.push_back(a);
    s += std::sin(k * a), co += std::cos(k * a);
  }
  const double mean = std::atan2(s, co) / k;
  std::vector<double> dev;
  for (double a : yaw) dev.push_back(wrap(a - mean, yaw_period));
  const double mid = median(dev);
  for (double d : dev) yaw_deg->push_back(std::abs(wrap(d - mid, yaw_period)) * 180 / M_PI);
}

SpreadStats spreadStats(const std::vector<double>& position, const std::vector<double>& yaw_deg) {
  SpreadStats s;
  s.count = static_cast<int>(position.size());
  s.yaw_count = static_cast<int>(yaw_deg.size());
  s.median_position = percentile(position, 0.5), s.p90_position = percentile(position, 0.9);
  s.median_yaw_deg = percentile(yaw_deg, 0.5), s.p90_yaw_deg = percentile(yaw_deg, 0.9);
  return s;
}

}  // namespace pbd::datasets
