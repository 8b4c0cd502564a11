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

bool timeTrajectory(const std::array<std::vector<Eigen::VectorXd>, 2>& configurations,
                    const std::array<ArmJointLimits, 2>& limits, const TimingOptions& options,
                    SynchronizedTrajectory* trajectory, std::string* error) {
  if (!options.IsValid(error)) return false;
  const std::size_t keyframes = configurations[0].size();
  if (keyframes == 0) return fail(error, "no start configuration given");
  if (configurations[1].size() != keyframes)
    return fail(error, "the right arm has " + std::to_string(keyframes) + " keyframes and the left arm " +
                           std::to_string(configurations[1].size()) + ": both arms need the same number");
  for (int arm = 0; arm < 2; ++arm) {
    const char* name = arm == 0 ? "right" : "left";
    std::string why;
    if (!limits[arm].IsValid(&why)) return fail(error, std::string(name) + " arm " + why);
    for (std::size_t k = 0; k < keyframes; ++k) {
      const Eigen::VectorXd& q = configurations[arm][k];
      if (q.size() != limits[arm].size())
        return fail(error, std::string(name) + " arm, keyframe " + std::to_string(k) + ": " + std::to_string(q.size()) +
                               " joint values for " + std::to_string(limits[arm].size()) + " joints");
      if (!q.allFinite())
        return fail(error, std::string(name) + " arm, keyframe " + std::to_string(k) + ": a joint value is not finite");
    }
  }

  SynchronizedTrajectory out;
  out.profile_ = options.profile;
  out.times_.push_back(0.0);
  for (int arm = 0; arm < 2; ++arm) out.waypoints_[arm].push_back(configurations[arm][0]);
  for (std::size_t k = 1; k < keyframes; ++k) {
    // Path-parameter limits: the tightest joint of both arms.
    double s_velocity = std::numeric_limits<double>::infinity();
    double s_acceleration = std::numeric_limits<double>::infinity();
    for (int arm = 0; arm < 2; ++arm) {
      const Eigen::VectorXd& previous = out.waypoints_[arm].back();
      Eigen::VectorXd next = configurations[arm][k];
      for (int j = 0; j < next.size(); ++j) {
        // Unwrapped: continue from where the joint is, the short way.
        if (limits[arm].continuous[static_cast<std::size_t>(j)])
          next[j] = previous[j] + shortestAngularDistance(previous[j], configurations[arm][k][j]);
        const double d = std::abs(next[j] - previous[j]);
        if (d == 0.0) continue;
        s_velocity = std::min(s_velocity, options.velocity_scale * limits[arm].max_velocity[j] / d);
        s_acceleration = std::min(s_acceleration, options.acceleration_scale * limits[arm].max_acceleration[j] / d);
      }
      out.waypoints_[arm].push_back(next);
    }
    SynchronizedTrajectory::PathProfile p;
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
    out.segments_.push_back(p);
    out.times_.push_back(out.times_.back() + p.duration);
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
  // The segment containing t (the last one at t = duration()).
  std::size_t seg = 0;
  while (seg + 1 < segments_.size() && t > times_[seg + 1]) ++seg;
  for (int arm = 0; arm < 2; ++arm) {
    const auto& w = waypoints_[static_cast<std::size_t>(arm)];
    if (segments_.empty()) {
      out.position[arm] = w[0];
      out.velocity[arm] = out.acceleration[arm] = Eigen::VectorXd::Zero(w[0].size());
      continue;
    }
    double s, ds, dds;
    evaluatePath(segments_[seg], t - times_[seg], &s, &ds, &dds);
    const Eigen::VectorXd delta = w[seg + 1] - w[seg];
    out.position[arm] = w[seg] + s * delta;
    out.velocity[arm] = ds * delta;
    out.acceleration[arm] = dds * delta;
  }
  out.segment = static_cast<int>(seg);
  return out;
}

}  // namespace pbd
