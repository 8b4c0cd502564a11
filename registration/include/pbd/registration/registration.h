// pbd/registration/registration.h -- pairing an action's landmarks with the landmarks seen now.
//
// Execution step 2 (DESIGN.md; the paper's Sec. II-D): before an action runs, each of
// its landmarks L_a must be paired with one landmark of the current scene L_e, of the
// same type and similar descriptor. Any landmark of L_a left unmatched makes the action
// not executable, and the answer names it and says why.
//
// Three matchers share one small interface (Matcher):
//   "greedy"    -- exactly the paper's: repeatedly take the most similar remaining pair;
//   "hungarian" -- the optimal assignment (Kuhn-Munkres) on the same similarities;
//   "geometric" -- among descriptor-compatible assignments, the one that best preserves
//                  the landmarks' relative placement at demonstration time.
// The executor calls one function: registerLandmarks() (or registerAction()), with the
// matcher chosen by MatcherOptions::matcher.
//
// Every pairing is one-to-one: two action landmarks never share one seen landmark (the
// later pr2_pbd code got this wrong). Types never mix.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/landmark.h"
#include "pbd/core/status.h"
#include "pbd/registration/similarity.h"

namespace pbd::registration {

// Settings of the geometry-aware matcher (see geometric_matcher.cpp for the algorithm).
struct GeometricOptions {
  // A landmark's placement counts as preserved when, under the scene hypothesis, it
  // lies within this distance (metres) of where the demonstration put it. Covers the
  // few centimetres objects move when a person puts them back. Default 0.06.
  double inlier_tolerance = 0.06;
  // The final assignment's cost of a pair is min(1, (r / inlier_tolerance)^2) +
  // descriptor_weight * (d / descriptor_tolerance)^2, r the geometric residual, d the
  // descriptor distance: each residual normalized by the disagreement expected for the
  // same landmark, as squared errors of a Gaussian model. The geometric term is
  // truncated so that a landmark that moved costs the same however far it went; the
  // descriptor term is bounded only by the similarity threshold (a size far off is less
  // plausible the further off it is). Geometry decides between look-alikes (their
  // descriptor terms are equal); for a landmark that moved the descriptor decides.
  // descriptor_tolerance: the size disagreement expected for one object measured twice
  // by perception (metres, in the similarity norm; a few times its per-side noise) --
  // much tighter than the rejection threshold, which only says what can never match.
  // It also bounds what counts as evidence of the scene's motion: only a pair whose
  // descriptors agree within it is placement-consistent (a 9 cm cup seen where the
  // demonstration's 6 cm cup stood is another object, not that cup kept in place).
  // Defaults 0.03 and 1.
  double descriptor_tolerance = 0.03;
  double descriptor_weight = 1.0;
  // How far objects are expected to move between the demonstration and an execution
  // (metres): the assignment's cost of a pair also has r / displacement_scale, r the
  // untruncated residual under the scene hypothesis. The truncated term above says a
  // landmark beyond inlier_tolerance has moved, and leaves the choice among the places it
  // could have moved to to the descriptor; but between candidates whose sizes agree within
  // perception's noise (identical blocks, a look-alike on the table) the descriptor is a
  // coin toss. A person rearranging a table moves each thing some way from where it
  // stood, not to a uniformly random place, so the nearer of two such candidates is the
  // likelier one. The term is linear in r (an exponential fall-off of the displacement's
  // likelihood), so the assignment minimises the total displacement: a squared term
  // would rather move two landmarks half way than one all the way, and paired a cup that
  // stayed with the spot of one carried off (GeometricMatcher.RobustToOneLandmarkMovedFar).
  // The scale keeps the term below what perception's sizes can tell apart: 3 m, so that
  // moving an object across the whole 1.2 m table costs 0.4, as much as a size off by
  // 1.9 cm, less than three standard deviations of the difference of two measurements of
  // one box (21 mm at 5 mm noise per edge, the registration bench's distinct-size margin).
  // Between two blocks measured a few mm apart it still decides by 10 cm of displacement.
  // With 1 m, the registration bench (seed 1, 1000 scenes) lost pairings on its
  // unambiguous scenes too (correct rate 0.9989 -> 0.9966); with 3 m those are unchanged,
  // and only its ill-posed scenes (a distractor the size of the object that was carried
  // far, where the generator's truth is the far one) go more often to the nearer one.
  // A box 4 cm too long at the old spot still loses to the right-size box 38 cm away
  // (GeometricMatcher.AMovedLandmarkIsTheRightSizeBoxNotTheWrongSizeBoxAtItsOldSpot).
  // Infinity: no displacement term (the assignment before it). Default 3.0.
  double displacement_scale = 3.0;
  // The robot base l0 is a landmark too: its relation to the scene is preserved when the
  // scene did not move relative to the robot. When true, the identity is a hypothesis
  // and the base counts as one more placement-consistent landmark for every hypothesis
  // close to the identity (so with too few landmarks to pin the scene down, e.g. two
  // identical cups, the base relation decides). A robot that stands elsewhere is then
  // just the one landmark that moved. Default true.
  bool use_base_relation = true;
  // Search bound: pair hypotheses are built from at most this many anchor landmarks
  // (those with the fewest candidates), i.e. at most max_anchors*(max_anchors-1)/2
  // anchor pairs. Default 8.
  int max_anchors = 8;
  // Search bound: per anchor, only its this many most similar candidates are tried.
  // Default 24.
  int max_candidates_per_anchor = 24;
  // Search bound: hypotheses are first scored on at most this many landmarks;
  // the best `rescored_hypotheses` are then scored on all. Default 64 and 16.
  int prescore_landmarks = 64;
  int rescored_hypotheses = 16;
  // Search bound: the best this many (rescored, refined) hypotheses each get a full
  // one-to-one assignment; the assignment with the most placement-consistent pairs
  // wins. Default 3.
  int assigned_hypotheses = 3;
  // Two anchors closer than this (metres) do not define a reliable rotation. Default 0.05.
  double min_anchor_baseline = 0.05;

  bool IsValid(std::string* error) const;
};

// The matcher the executor uses unless told otherwise: the one the registration
// benchmark (`pbd bench registration`) measured best.
inline constexpr std::string_view kDefaultMatcher = "geometric";

struct MatcherOptions {
  // "greedy", "hungarian" or "geometric". Default kDefaultMatcher.
  std::string matcher = std::string(kDefaultMatcher);
  SimilarityOptions similarity;
  GeometricOptions geometric;

  bool IsValid(std::string* error) const;
};

// Why an action landmark stayed unmatched.
enum class UnmatchedReason {
  // No landmark of its type is seen at all (e.g. no marker in view).
  kNoCandidateOfType,
  // Landmarks of its type are seen, but none is similar enough (objects: every one
  // past the dimension threshold; markers: none with the same id).
  kAllCandidatesRejected,
  // It had compatible candidates, but every one was paired with another action
  // landmark the matcher preferred.
  kTakenByBetterPair,
};
// "no_candidate_of_type", "all_candidates_rejected", "taken_by_better_pair".
const char* toString(UnmatchedReason reason);

struct LandmarkPair {
  std::size_t action_index = 0;  // into the action landmarks given
  std::size_t seen_index = 0;    // into the seen landmarks given, or kImpliedBase
  std::string action_name;
  std::string seen_name;
  Similarity similarity;
};

struct UnmatchedLandmark {
  std::size_t action_index = 0;
  std::string name;
  UnmatchedReason reason = UnmatchedReason::kNoCandidateOfType;
  // One sentence naming the landmark and the reason, e.g. "landmark 'cup' (object
  // 0.080 x 0.080 x 0.100 m): no seen object is within 0.075 m of its size (nearest:
  // 'object 3', 0.092 m)".
  std::string text;
};

// What a matcher found, and why it is incomplete when it is.
struct RegistrationResult {
  // seen_index of a base landmark paired with the robot base when the seen list does
  // not contain it (the base is always present).
  static constexpr std::size_t kImpliedBase = std::numeric_limits<std::size_t>::max();

  // The matcher that ran ("greedy", "hungarian", "geometric").
  std::string matcher;
  // Not OK when the options or the input were invalid (then nothing below is set).
  Status status = Status::Ok();
  // One pair per matched action landmark, ordered by action_index.
  std::vector<LandmarkPair> pairs;
  // Sum over pairs of boundedScore(similarity.score): each pair adds at most 1.
  double total_score = 0.0;
  // Action landmarks left unmatched, ordered by action_index.
  std::vector<UnmatchedLandmark> unmatched;
  // Geometric matcher only: how many landmarks preserve the demonstration's relative
  // placement (within inlier_tolerance) under the chosen scene hypothesis -- the base
  // l0 included when use_base_relation holds and the hypothesis keeps the scene where
  // it was relative to the robot -- and how many hypotheses were scored. 0 for the others.
  int geometric_inliers = 0;
  int hypotheses_scored = 0;

  // Valid input and every action landmark paired.
  bool complete() const { return status.ok() && unmatched.empty(); }
  // The pair of action landmark `action_name`, nullptr when unmatched.
  const LandmarkPair* pairFor(std::string_view action_name) const;
  // OK when complete(); else the input error, or one error naming every unmatched
  // landmark and its reason ("cannot register landmark 'cup': ...; landmark ...").
  Status toStatus() const;
  // A short human-readable report, Ceres-style.
  std::string briefReport() const;
};

// The small matcher interface (OMPL-style): one call, stateless between calls.
class Matcher {
 public:
  virtual ~Matcher() = default;
  virtual const char* name() const = 0;
  // Pairs `action` (L_a) with `seen` (L_e). Input validity is checked by
  // registerLandmarks(); a matcher assumes valid options and landmarks.
  virtual RegistrationResult match(const std::vector<Landmark>& action, const std::vector<Landmark>& seen,
                                   const MatcherOptions& options) const = 0;
};

std::unique_ptr<Matcher> makeGreedyMatcher();
std::unique_ptr<Matcher> makeHungarianMatcher();
std::unique_ptr<Matcher> makeGeometricMatcher();
// By name ("greedy", "hungarian", "geometric"); nullptr for an unknown name.
std::unique_ptr<Matcher> makeMatcher(std::string_view name);
// The names makeMatcher() knows, in that order.
std::vector<std::string> matcherNames();

// THE executor-facing call: checks options and input (valid landmarks, unique names on
// each side), runs the matcher options.matcher names, and returns the pairing or the
// named reasons. (`register` itself is a reserved word in C++.)
RegistrationResult registerLandmarks(const std::vector<Landmark>& action_landmarks,
                                     const std::vector<Landmark>& seen_landmarks,
                                     const MatcherOptions& options = {});

// The same for an action: registers L_a = the landmarks some step uses
// (usedLandmarks(action)); action_index then indexes that list, in its order.
RegistrationResult registerAction(const Action& action, const std::vector<Landmark>& seen_landmarks,
                                  const MatcherOptions& options = {});

}  // namespace pbd::registration
