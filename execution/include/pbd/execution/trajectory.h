// pbd/execution/trajectory.h -- timing of keyframe motions for both arms together.
//
// DESIGN.md Execution step 5: move through the keyframe configurations with velocity
// profiles timed so that both arms reach step k together, within each joint's
// velocity and acceleration limits. Each segment (keyframe k-1 -> k) is rest to rest:
// the executor may change a gripper at every keyframe, so the arms stop there.
//
// Timing of a segment: both arms move on the straight line in joint space
// q(t) = q_{k-1} + s(t) (q_k - q_{k-1}), one scalar path parameter s: [0, T_k] -> [0, 1]
// for all 14 joints. Its limits are the tightest of all joints (|s'| <= v_j / |dq_j|,
// |s''| <= a_j / |dq_j|), so T_k is the shortest duration for which no joint of either
// arm exceeds its limits, the slowest joint of the slower arm sets the pace, and both
// arms start and reach every keyframe at exactly the same instant. Continuous joints
// (forearm and wrist roll) take the short way round.
//
// Recorded motions (core/motion.h): a segment may pass through via configurations (the
// IK solutions along a recorded path). It is then rest to rest from keyframe k-1 to the
// first via (the path's start), and the path itself is one profile along the polyline
// through the vias to keyframe k: s runs over the pieces in proportion to each piece's
// duration at full speed, so the tightest joint of every piece moves at the same fraction
// of its velocity limit and no joint exceeds it anywhere. The path stops at a via where it
// turns sharply (TimingOptions::via_stop_angle): there the direction of the joint velocity
// jumps, which no bounded acceleration can do at speed (a zig-zag's corners). Between
// stops the acceleration bound holds along each piece; at the small bends between pieces
// the velocity turns without slowing (the path is followed as sampled, not smoothed).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace pbd {

struct ArmJointLimits {
  // Per joint, rad/s and rad/s^2 (> 0). From the URDF's <limit velocity> and the
  // robot's controller settings.
  Eigen::VectorXd max_velocity;
  Eigen::VectorXd max_acceleration;
  // Per joint: true for a continuous joint (angle wraps; the short way is taken).
  std::vector<bool> continuous;

  int size() const { return static_cast<int>(max_velocity.size()); }
  bool IsValid(std::string* error) const;
};

struct TimingOptions {
  enum class Profile {
    // s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (minimum-jerk rest-to-rest): continuous
    // acceleration, zero velocity and acceleration at each keyframe, so no jerk
    // spikes at the stops. Peak velocity 1.875 d/T, peak acceleration 5.7735 d/T^2
    // (10/sqrt(3)), from differentiating s. The default: smooth motion on a real arm.
    kQuintic,
    // Trapezoidal velocity (bang-coast-bang acceleration): the time-optimal
    // rest-to-rest profile under velocity and acceleration limits; acceleration jumps.
    kTrapezoidal,
  };
  Profile profile = Profile::kQuintic;
  // Fractions of the limits actually used, in (0, 1]. Default 0.5 for velocity (a
  // person stands next to the robot during a demonstration) and 0.5 for acceleration.
  double velocity_scale = 0.5;
  double acceleration_scale = 0.5;
  // No segment is shorter than this (s), so tiny corrections still look deliberate.
  // Default 0.2 s.
  double min_segment_duration = 0.2;
  // A recorded path stops at a via where its direction in joint space (each joint scaled
  // by its velocity limit) turns by more than this (rad). Default pi/3 (60 degrees): a
  // recorded zig-zag stops at its corners, a smooth curve sampled every few mm never does.
  double via_stop_angle = 1.0471975511965976;

  bool IsValid(std::string* error) const;
};

// A timed, synchronized two-arm trajectory through keyframes. Index 0 of the
// configurations is the start (the arms' current configuration).
class SynchronizedTrajectory {
 public:
  struct Sample {
    std::array<Eigen::VectorXd, 2> position;      // per arm (0 = right, 1 = left)
    std::array<Eigen::VectorXd, 2> velocity;
    std::array<Eigen::VectorXd, 2> acceleration;
    int segment = 0;                               // 0-based segment being traversed
  };

  // Keyframe times: keyframeTime(0) = 0, keyframeTime(k) = end of segment k-1.
  double duration() const { return times_.empty() ? 0.0 : times_.back(); }
  int numKeyframes() const { return static_cast<int>(times_.size()); }
  double keyframeTime(int k) const { return times_.at(static_cast<std::size_t>(k)); }
  // Configurations as reached (continuous joints unwrapped: they may leave (-pi, pi]).
  const Eigen::VectorXd& keyframe(int arm, int k) const {
    return waypoints_[static_cast<std::size_t>(arm)].at(static_cast<std::size_t>(k));
  }
  // The state at time t (clamped to [0, duration()]).
  Sample sample(double t) const;
  // The configurations segment `segment` (keyframe segment -> segment + 1) passes through,
  // per arm, from keyframe to keyframe (vias in between; two for a plain segment), as
  // reached (unwrapped).
  std::array<std::vector<Eigen::VectorXd>, 2> segmentWaypoints(int segment) const;
  // How many rest-to-rest profiles (legs) the trajectory has: one per plain segment, more
  // where a segment follows a recorded path.
  int numLegs() const { return static_cast<int>(legs_.size()); }

 private:
  friend bool timeTrajectory(const std::array<std::vector<Eigen::VectorXd>, 2>&,
                             const std::vector<std::array<std::vector<Eigen::VectorXd>, 2>>&,
                             const std::array<ArmJointLimits, 2>&, const TimingOptions&, SynchronizedTrajectory*,
                             std::string*);
  // Path parameter profile of one segment (s from 0 to 1 over `duration`).
  struct PathProfile {
    double duration = 0.0;
    double cruise_velocity = 0.0;  // trapezoid: ds/dt while coasting
    double acceleration = 0.0;     // trapezoid: |d2s/dt2| while accelerating and braking
  };
  // s, ds/dt, d2s/dt2 at time t within one segment.
  void evaluatePath(const PathProfile& p, double t, double* s, double* ds, double* dds) const;

  // One rest-to-rest profile along a polyline of configurations (both arms).
  struct Leg {
    int segment = 0;
    double start = 0.0;  // time it starts
    PathProfile profile;
    // s at each point (0 first, 1 last), in proportion to the pieces' durations at full speed.
    std::vector<double> breaks;
    std::array<std::vector<Eigen::VectorXd>, 2> points;
  };

  TimingOptions::Profile profile_ = TimingOptions::Profile::kQuintic;
  std::vector<double> times_;
  std::array<std::vector<Eigen::VectorXd>, 2> waypoints_;
  std::vector<Leg> legs_;
};

// Times the motion through `configurations[arm][k]` (k = 0 the start; both arms the
// same number of keyframes). False with the reason in *error when the inputs are
// inconsistent (sizes, non-finite values, invalid limits or options).
bool timeTrajectory(const std::array<std::vector<Eigen::VectorXd>, 2>& configurations,
                    const std::array<ArmJointLimits, 2>& limits, const TimingOptions& options,
                    SynchronizedTrajectory* trajectory, std::string* error);
// The same with via configurations: vias[k - 1][arm] are passed through on the way from
// keyframe k-1 to keyframe k (see above), both arms the same number per segment. `vias`
// is empty (no vias anywhere) or has one entry per segment (configurations' size - 1).
bool timeTrajectory(const std::array<std::vector<Eigen::VectorXd>, 2>& configurations,
                    const std::vector<std::array<std::vector<Eigen::VectorXd>, 2>>& vias,
                    const std::array<ArmJointLimits, 2>& limits, const TimingOptions& options,
                    SynchronizedTrajectory* trajectory, std::string* error);

// The minimal rest-to-rest duration of one joint moving `distance` (>= 0) under the
// given limits with `profile`.
double minimalDuration(double distance, double max_velocity, double max_acceleration, TimingOptions::Profile profile);

// a - b wrapped to (-pi, pi].
double shortestAngularDistance(double from, double to);

}  // namespace pbd
