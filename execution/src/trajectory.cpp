#include "pbd/execution/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pbd {
namespace {

// Minimum-jerk polynomial peaks (d/T and d/T^2 multiples): max of s'(tau) = 30 tau^2 -
// 60 tau^3 + 30 tau^4 is 1.875 at tau = 1/2; max of s''(tau) = 60 tau - 180 tau^2 +
// 120 tau^3 is 10/sqrt(3) at tau = 1/2 - sqrt(3)/6.
constexpr double kQuinticPeakVelocity = 1.875;
const double kQuinticPeakAcceleration = 10.0 / std::sqrt(3.0);

bool fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace

bool ArmJointLimits::IsValid(std::string* error) const {
  if (max_acceleration.size() != max_velocity.size() || continuous.size() != static_cast<std::size_t>(max_velocity.size()))
    return fail(error, "joint limits: velocity, acceleration and continuous lists differ in length");
  for (int j = 0; j < size(); ++j) {
    if (!(max_velocity[j] > 0.0) || !std::isfinite(max_velocity[j]))
      return fail(error, "joint " + std::to_string(j) + ": velocity limit must be positive and finite");
    if (!(max_acceleration[j] > 0.0) || !std::isfinite(max_acceleration[j]))
      return fail(error, "joint " + std::to_string(j) + ": acceleration limit must be positive and finite");
  }
  return true;
}

bool TimingOptions::IsValid(std::string* error) const {
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0)) return fail(error, "velocity_scale must be in (0, 1]");
  if (!(acceleration_scale > 0.0 && acceleration_scale <= 1.0)) return fail(error, "acceleration_scale must be in (0, 1]");
  if (!(min_segment_duration >= 0.0) || !std::isfinite(min_segment_duration))
    return fail(error, "min_segment_duration must be >= 0 s");
  if (!(via_stop_angle >= 0.0 && via_stop_angle <= M_PI)) return fail(error, "via_stop_angle must be in [0, pi] rad");
  return true;
}

double shortestAngularDistance(double from, double to) {
  double d = std::remainder(to - from, 2.0 * M_PI);  // in [-pi, pi]
  if (d <= -M_PI) d += 2.0 * M_PI;
  return d;
}

double minimalDuration(double distance, double max_velocity, double max_acceleration, TimingOptions::Profile profile) {
  distance = std::abs(distance);
  if (distance == 0.0) return 0.0;
  if (profile == TimingOptions::Profile::kQuintic)
    return std::max(kQuinticPeakVelocity * distance / max_velocity,
                    std::sqrt(kQuinticPeakAcceleration * distance / max_acceleration));
  // Trapezoid: triangular when the peak velocity sqrt(a d) stays below v_max.
  if (distance <= max_velocity * max_velocity / max_acceleration) return 2.0 * std::sqrt(distance / max_acceleration);
  return distance / max_velocity + max_velocity / max_acceleration;
}

namespace {

using Points = std::array<std::vector<Eigen::VectorXd>, 2>;

// q unwrapped to continue from `previous` the short way on continuous joints.
Eigen::VectorXd unwrapFrom(const Eigen::VectorXd& previous, Eigen::VectorXd q, const ArmJointLimits& limits) {
  for (int j = 0; j < q.size(); ++j)
    if (limits.continuous[static_cast<std::size_t>(j)]) q[j] = previous[j] + shortestAngularDistance(previous[j], q[j]);
  return q;
}

// A piece's move of both arms in units of full (scaled) speed: joint j's change over its
// velocity limit, the arms one after the other. Its largest entry is the piece's duration
// at full speed.
Eigen::VectorXd scaledMove(const Points& points, std::size_t i, const std::array<ArmJointLimits, 2>& limits,
                           const TimingOptions& options) {
  const int n0 = limits[0].size(), n1 = limits[1].size();
  Eigen::VectorXd d(n0 + n1);
  for (int arm = 0; arm < 2; ++arm) {
    const Eigen::VectorXd delta = points[arm][i + 1] - points[arm][i];
    for (int j = 0; j < delta.size(); ++j)
      d[(arm == 0 ? 0 : n0) + j] = delta[j] / (options.velocity_scale * limits[arm].max_velocity[j]);
  }
  return d;
}

bool checkKeyframes(const std::array<std::vector<Eigen::VectorXd>, 2>& configurations,
                    const std::vector<Points>& vias, const std::array<ArmJointLimits, 2>& limits, std::string* error) {
  const std::size_t keyframes = configurations[0].size();
  if (keyframes == 0) return fail(error, "no start configuration given");
  if (configurations[1].size() != keyframes)
    return fail(error, "the right arm has " + std::to_string(keyframes) + " keyframes and the left arm " +
                           std::to_string(configurations[1].size()) + ": both arms need the same number");
  if (!vias.empty() && vias.size() != keyframes - 1)
    return fail(error, "vias for " + std::to_string(vias.size()) + " segments of " + std::to_string(keyframes - 1));
  for (int arm = 0; arm < 2; ++arm) {
    const char* name = arm == 0 ? "right" : "left";
    std::string why;
    if (!limits[arm].IsValid(&why)) return fail(error, std::string(name) + " arm " + why);
    auto check = [&](const Eigen::VectorXd& q, const std::string& what) {
      if (q.size() != limits[arm].size())
        return fail(error, std::string(name) + " arm, " + what + ": " + std::to_string(q.size()) +
                               " joint values for " + std::to_string(limits[arm].size()) + " joints");
      if (!q.allFinite()) return fail(error, std::string(name) + " arm, " + what + ": a joint value is not finite");
      return true;
    };
    for (std::size_t k = 0; k < keyframes; ++k)
      if (!check(configurations[arm][k], "keyframe " + std::to_string(k))) return false;
    for (std::size_t k = 0; k < vias.size(); ++k) {
      if (vias[k][arm].size() != vias[k][1 - arm].size())
        return fail(error, "segment " + std::to_string(k + 1) + ": both arms need the same number of vias");
      for (std::size_t v = 0; v < vias[k][arm].size(); ++v)
        if (!check(vias[k][arm][v], "segment " + std::to_string(k + 1) + " via " + std::to_string(v + 1))) return false;
    }
  }
  return true;
}

}  // namespace

bool timeTrajectory(const std::array<std::vector<Eigen::VectorXd>, 2>& configurations,
                    const std::array<ArmJointLimits, 2>& limits, const TimingOptions& options,
                    SynchronizedTrajectory* trajectory, std::string* error) {
  return timeTrajectory(configurations, {}, limits, options, trajectory, error);
}

bool timeTrajectory(const std::array<std::vector<Eigen::VectorXd>, 2>& configurations, const std::vector<Points>& vias,
                    const std::array<ArmJointLimits, 2>& limits, const TimingOptions& options,
                    SynchronizedTrajectory* trajectory, std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!checkKeyframes(configurations, vias, limits, error)) return false;
  const std::size_t keyframes = configurations[0].size();

  SynchronizedTrajectory out;
  out.profile_ = options.profile;
  out.times_.push_back(0.0);
  for (int arm = 0; arm < 2; ++arm) out.waypoints_[arm].push_back(configurations[arm][0]);
  // Times one leg through `points` (unwrapped), starting now.
  auto addLeg = [&](int segment, Points points) {
    SynchronizedTrajectory::Leg leg;
    leg.segment = segment;
    // Legs follow each other in time as they are added.
    leg.start = out.legs_.empty() ? 0.0 : out.legs_.back().start + out.legs_.back().profile.duration;
    const std::size_t pieces = points[0].size() - 1;
    std::vector<double> tau(pieces, 0.0);
    double length = 0.0;
    for (std::size_t i = 0; i < pieces; ++i) length += tau[i] = scaledMove(points, i, limits, options).cwiseAbs().maxCoeff();
    // Path-parameter limits (s in [0, 1] over the whole leg): ds/dt <= 1 / length keeps
    // every piece's tightest joint at its limit; the acceleration bound of each joint on
    // each piece is a_j tau_i / (|dq_ij| length).
    double s_velocity = std::numeric_limits<double>::infinity();
    double s_acceleration = std::numeric_limits<double>::infinity();
    leg.breaks.push_back(0.0);
    double along = 0.0;
    for (std::size_t i = 0; i < pieces; ++i) {
      along += tau[i];
      leg.breaks.push_back(length > 0.0 ? along / length : static_cast<double>(i + 1) / pieces);
      if (tau[i] == 0.0) continue;
      for (int arm = 0; arm < 2; ++arm) {
        const Eigen::VectorXd delta = points[arm][i + 1] - points[arm][i];
        for (int j = 0; j < delta.size(); ++j) {
          const double d = std::abs(delta[j]);
          if (d == 0.0) continue;
          s_velocity = std::min(s_velocity, options.velocity_scale * limits[arm].max_velocity[j] * tau[i] / (d * length));
          s_acceleration =
              std::min(s_acceleration, options.acceleration_scale * limits[arm].max_acceleration[j] * tau[i] / (d * length));
        }
      }
    }
    SynchronizedTrajectory::PathProfile& p = leg.profile;
    const bool still = !std::isfinite(s_velocity);
    p.duration = std::max(options.min_segment_duration,
                          still ? 0.0 : minimalDuration(1.0, s_velocity, s_acceleration, options.profile));
    if (options.profile == TimingOptions::Profile::kTrapezoidal && p.duration > 0.0) {
      // Cover s = 1 in exactly p.duration with acceleration a: v T - v^2 / a = 1.
      // p.duration >= the minimal duration guarantees a real root with v <= s_velocity.
      const double a = still ? 4.0 / (p.duration * p.duration) : s_acceleration;
      const double disc = std::max(0.0, a * a * p.duration * p.duration - 4.0 * a);
      p.acceleration = a;
      p.cruise_velocity = (a * p.duration - std::sqrt(disc)) / 2.0;
    }
    leg.points = std::move(points);
    out.legs_.push_back(std::move(leg));
  };
  for (std::size_t k = 1; k < keyframes; ++k) {
    const int segment = static_cast<int>(k - 1);
    // The segment's polyline, unwrapped point after point.
    Points line;
    for (int arm = 0; arm < 2; ++arm) line[arm].push_back(out.waypoints_[arm].back());
    auto append = [&](const std::array<const Eigen::VectorXd*, 2>& q) {
      for (int arm = 0; arm < 2; ++arm) line[arm].push_back(unwrapFrom(line[arm].back(), *q[arm], limits[arm]));
    };
    const std::size_t num_vias = vias.empty() ? 0 : vias[k - 1][0].size();
    for (std::size_t v = 0; v < num_vias; ++v) append({&vias[k - 1][0][v], &vias[k - 1][1][v]});
    append({&configurations[0][k], &configurations[1][k]});
    // Legs: to the path's start, then the path, cut where it turns sharply.
    std::size_t from = 0;
    auto cut = [&](std::size_t to) {
      Points leg;
      for (int arm = 0; arm < 2; ++arm)
        leg[arm].assign(line[arm].begin() + static_cast<std::ptrdiff_t>(from),
                        line[arm].begin() + static_cast<std::ptrdiff_t>(to) + 1);
      addLeg(segment, std::move(leg));
      from = to;
    };
    const std::size_t last = line[0].size() - 1;
    if (num_vias > 0) cut(1);
    for (std::size_t i = from + 1; i < last; ++i) {
      const Eigen::VectorXd in = scaledMove(line, i - 1, limits, options), onward = scaledMove(line, i, limits, options);
      const double norms = in.norm() * onward.norm();
      if (norms > 0.0 && std::acos(std::clamp(in.dot(onward) / norms, -1.0, 1.0)) > options.via_stop_angle) cut(i);
    }
    cut(last);
    for (int arm = 0; arm < 2; ++arm) out.waypoints_[arm].push_back(line[arm].back());
    const auto& final_leg = out.legs_.back();
    out.times_.push_back(final_leg.start + final_leg.profile.duration);
  }
  *trajectory = std::move(out);
  return true;
}

void SynchronizedTrajectory::evaluatePath(const PathProfile& p, double t, double* s, double* ds, double* dds) const {
  if (p.duration <= 0.0) {
    *s = 1.0;
    *ds = *dds = 0.0;
    return;
  }
  t = std::clamp(t, 0.0, p.duration);
  if (profile_ == TimingOptions::Profile::kQuintic) {
    const double T = p.duration, x = t / T;
    *s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    *ds = 30.0 * x * x * (1.0 - 2.0 * x + x * x) / T;
    *dds = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x * x) / (T * T);
    return;
  }
  const double a = p.acceleration, v = p.cruise_velocity, T = p.duration;
  const double ta = v / a;  // accelerating phase; braking is symmetric
  if (t < ta) {
    *s = 0.5 * a * t * t;
    *ds = a * t;
    *dds = a;
  } else if (t <= T - ta) {
    *s = 0.5 * a * ta * ta + v * (t - ta);
    *ds = v;
    *dds = 0.0;
  } else {
    const double r = T - t;
    *s = 1.0 - 0.5 * a * r * r;
    *ds = a * r;
    *dds = -a;
  }
}

SynchronizedTrajectory::Sample SynchronizedTrajectory::sample(double t) const {
  Sample out;
  if (times_.empty()) return out;
  t = std::clamp(t, 0.0, duration());
  if (legs_.empty()) {
    for (int arm = 0; arm < 2; ++arm) {
      const auto& w = waypoints_[static_cast<std::size_t>(arm)];
      out.position[arm] = w[0];
      out.velocity[arm] = out.acceleration[arm] = Eigen::VectorXd::Zero(w[0].size());
    }
    return out;
  }
  // The leg containing t (the last one at t = duration()).
  std::size_t l = 0;
  while (l + 1 < legs_.size() && t > legs_[l].start + legs_[l].profile.duration) ++l;
  const Leg& leg = legs_[l];
  double s, ds, dds;
  evaluatePath(leg.profile, t - leg.start, &s, &ds, &dds);
  // The piece containing s.
  std::size_t i = 0;
  while (i + 2 < leg.breaks.size() && s > leg.breaks[i + 1]) ++i;
  const double width = leg.breaks[i + 1] - leg.breaks[i];
  const double u = width > 0.0 ? std::clamp((s - leg.breaks[i]) / width, 0.0, 1.0) : 1.0;
  for (int arm = 0; arm < 2; ++arm) {
    const auto& pts = leg.points[static_cast<std::size_t>(arm)];
    const Eigen::VectorXd delta = pts[i + 1] - pts[i];
    const Eigen::VectorXd rate = width > 0.0 ? Eigen::VectorXd(delta / width) : Eigen::VectorXd::Zero(delta.size());
    out.position[arm] = pts[i] + u * delta;
    out.velocity[arm] = ds * rate;
    out.acceleration[arm] = dds * rate;
  }
  out.segment = leg.segment;
  return out;
}

std::array<std::vector<Eigen::VectorXd>, 2> SynchronizedTrajectory::segmentWaypoints(int segment) const {
  std::array<std::vector<Eigen::VectorXd>, 2> out;
  for (const Leg& leg : legs_) {
    if (leg.segment != segment) continue;
    for (int arm = 0; arm < 2; ++arm) {
      auto& o = out[static_cast<std::size_t>(arm)];
      const auto& pts = leg.points[static_cast<std::size_t>(arm)];
      o.insert(o.end(), pts.begin() + (o.empty() ? 0 : 1), pts.end());
    }
  }
  return out;
}

}  // namespace pbd
