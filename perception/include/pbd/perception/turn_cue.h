// pbd/perception/turn_cue.h -- which of two refined fits a half turn apart is right (beyond the paper).
//
// Why: an object close to symmetric under a half turn (a tray with two wells, a plain box) fits
// both turns nearly equally, and the fitness then favours the turn that puts the sides seen at
// the demonstration where sides are seen now (refinement.h). Seen from the other side of the
// table that is the wrong turn. What tells the turns apart is what the camera sees from above
// in both views: the heights of the top surfaces. The refinement's own top-view agreement
// compares them at a tolerance of 3 sigma of Kinect depth noise and decides only when two
// agreements differ by more than 0.1, a margin set by plain boxes whose turns look the same.
// An object whose two ends differ by a few millimetres of height (a rim, a tab) agrees better
// in the right turn by 0.01-0.1 at that tolerance: below the margin, so the biased fitness
// decides. The cue compares the turns' top views again at a finer height tolerance and lets a
// smaller difference decide, only between fits about a half turn apart; it runs after every
// hypothesis was refined (refinement.cpp solveHypotheses, the hook), so the ICP itself is
// unchanged.
//
// Measured on the tuning half of bop_tabletop_d435 (docs/localization-real.md): with both
// turns of the tray refined, the fine top view (3 mm) agreed better in the right turn in 28
// of 34 alignments by more than 0.03, in the wrong one in 2; in the evaluation it took the
// tray's half-turned alignments from 16 to 6 of 36 (ICP spread median 12.3 -> 8.0 mm). It did
// not carry over: on the held-out half 12 -> 11 of 27 (10.1 -> 10.0 mm), on all 104 views
// 24 -> 24 of 63 (9.6 -> 11.4 mm). So it stays off by default (--icp-turn-cue turns it on).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pbd/core/se3.h"

namespace pbd::perception {

struct TurnCueOptions {
  // Off by default (see above; the simulated head Kinect's sets were tuned without it).
  bool enabled = false;
  // Height difference up to which two top views agree in a cell, m. Default 0.003 m: the
  // tray's rim is 4 mm above its top; chosen on the tuning half of bop_tabletop_d435 from
  // 0.003, 0.004, 0.006.
  double height_tolerance = 0.003;
  // A fit a half turn from the best one replaces it when its fine agreement is higher by more
  // than this. Default 0.03 (tuning half: 0.03 left 2 of 34 wrong where 0 left 5).
  double margin = 0.03;
  // Two fits count as a half turn apart when their yaws about the table normal differ by at
  // least this, deg. Default 135.
  double min_turn_deg = 135.0;
  // The cue also considers refined hypotheses that moved up to this times the refinement's
  // max_offset guard (RefinementOptions::max_offset plus half the change of extent) from the
  // box found now. Default 3, chosen on the tuning half of bop_tabletop_d435 from 1, 1.5, 2,
  // 3 and no limit (tray ICP spread median 10.9, 9.6, 8.7, 8.0, 8.0 mm): the right turn of a
  // partial demonstration's model ends as far from the box found now as the box centre is
  // off, up to 37 mm there, where the guard allows 8 mm plus half the change of extent.
  double max_offset_factor = 3.0;
  bool IsValid(std::string* why = nullptr) const;
};

// One refined hypothesis as the cue sees it: its pose and its top view's agreement with the
// cluster at TurnCueOptions::height_tolerance.
struct TurnCandidate {
  Pose pose = Pose::Identity();
  double fine_agreement = 0;
};

// The candidate to keep (an index into `candidates`): `best` unless a candidate about a half
// turn from it (about `up`) agrees better by more than the margin; then the one of those that
// agrees best. `best` when the cue is off or `best` is out of range.
int preferByTurnCue(const std::vector<TurnCandidate>& candidates, int best, const Eigen::Vector3d& up,
                    const TurnCueOptions& options);

// The yaw about `up` that takes `a`'s orientation to `b`'s, deg in [0, 180].
double yawBetweenDeg(const Pose& a, const Pose& b, const Eigen::Vector3d& up);

}  // namespace pbd::perception
