// pbd/planning/path_check.h -- the motion between two keyframes checked, both arms together.
//
// The executor moves both arms on the straight line in joint space between keyframes
// (execution/trajectory.h: one path parameter s for all joints, whatever the timing
// profile), so the path a link sweeps depends on the two keyframes only. It is checked
// by dense sampling at a resolution derived from the arms' link geometry:
//
//   A revolute joint turning by dq moves a point at distance r from its axis by at most
//   r |dq|, so a point of an arm shape moves at most sum_j reach_j |dq_j| along the whole
//   segment, where reach_j bounds the distance from joint j's axis to every shape moved
//   by joint j (jointReach: the lengths of the chain's fixed offsets after j plus the
//   shape's own bounding radius, whatever the configuration). With n samples spaced
//   evenly in s, no point moves more than max_point_step between two samples.
//
// Each sample is checked with the arm shapes grown by the collision margin (the world's
// CollisionOptions::margin), so with max_point_step <= 2 margin every point the real
// shapes sweep lies inside a checked grown shape: a segment found clear does not
// intersect anything, at any instant (it keeps margin - max_point_step / 2 clearance).
// The other arm is placed at the same s, and the two arms are checked against each other.
//
// The start (s = 0) is where the arms already are: a pair already within the margin
// there (an arm resting near the table, two hands together) is not a reason to refuse the
// move. Such a pair is kept (ArmCollisionChecker::setStartContacts) while its signed
// distance does not fall below its start value by more than 1 mm (the move does not go
// deeper); once it is beyond the margin it has been left, and coming back is a new contact.
#pragma once

#include "pbd/planning/collision.h"

#include <Eigen/Core>
#include <array>
#include <string>

namespace pbd::planning {

struct PathCheckOptions {
  // Farthest any point of an arm's collision shapes moves between two checked samples, m.
  // Default 0.01: the executor's default margin, so a clear segment keeps >= 5 mm (see
  // above). Must be > 0.
  double max_point_step = 0.01;
  // Most samples per segment (a segment needing more is refused as too long to check:
  // none of the PR2's moves come near it; 1 m of travel per 1 cm step is 100). Default 2000.
  int max_samples = 2000;

  bool IsValid(std::string* error = nullptr) const;
};

// Per joint of the chain: an upper bound of the distance from the joint's axis to any
// point of the shapes the joint moves (m; a prismatic joint: 1, its travel is the point's).
Eigen::VectorXd jointReach(const ChainModel& chain);

// Samples (>= 1) after the segment's start so that no point moves more than max_step
// between two of them, for a joint-space move by dq.
int pathSamples(const Eigen::VectorXd& reach, const Eigen::VectorXd& dq, double max_step);

// How a segment check ended.
enum class PathOutcome {
  kClear,          // every sample clear
  kWorld,          // an arm touches the world: an object, the cloud's voxels or the body
  kArms,           // the two arms touch each other
  kTooLong,        // more samples needed than max_samples: not checked
};
const char* toString(PathOutcome outcome);

struct PathCheckResult {
  PathOutcome outcome = PathOutcome::kClear;
  int arm = -1;          // index (0, 1) of the arm that touches (kWorld, kArms)
  double s = 0.0;        // path parameter of the first touching sample, in (0, 1]
  CollisionPair pair;    // what touches what
  int samples = 0;       // samples checked
  int start_contacts = 0;  // pairs within the margin at s = 0 (tolerated while not deeper)
  bool clear() const { return outcome == PathOutcome::kClear; }
};

// Checks the two-arm move from `from` to `to` (per arm, joint vectors of each checker's
// chain; continuous joints already unwrapped: the line between them is the motion).
// The samples after s = 0 (the start is where the arms already are), through s = 1; pairs
// within the margin at s = 0 are tolerated while they do not go deeper (above). The
// checkers must belong to one world and have the other arm's links excluded
// (setExcludedLinks), since the arms are placed here; each checker's ignored objects apply.
// `reach` per arm: jointReach of its chain (computed once by the caller).
PathCheckResult checkTwoArmPath(std::array<ArmCollisionChecker*, 2> checkers,
                                const std::array<Eigen::VectorXd, 2>& reach,
                                const std::array<Eigen::VectorXd, 2>& from, const std::array<Eigen::VectorXd, 2>& to,
                                const PathCheckOptions& options);

}  // namespace pbd::planning
