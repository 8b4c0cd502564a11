// The registration benchmark behind `pbd bench registration`: the three matchers side
// by side on the same seeded scenes (correct-assignment rates) and timed per call at
// several scene sizes.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pbd/core/status.h"
#include "pbd/registration/registration.h"
#include "pbd/registration/scene_generator.h"

namespace pbd::bench {

struct RegistrationBenchOptions {
  std::uint64_t seed = 1;
  // Correctness scenes: n uniform in [1, 12] action landmarks, distractors uniform in
  // [0, 20], look-alikes in half of them, 1-2 markers in a quarter, one object moved
  // far in 30% (SceneOptions defaults for the noise).
  int scenes = 2000;
  // Extra stress scenes where the robot base stands elsewhere (SceneOptions::robot_moved);
  // reported apart, not part of correct_rate. 0 to skip.
  int robot_moved_scenes = 300;
  // SceneOptions::unique_answer for the correctness and stress scenes. false (default):
  // every draw is kept and the ill-posed ones (no method could decide them: a distractor
  // the size of the object that moved far) are marked and reported apart, beside the
  // rates on all draws and on the well-posed ones. true: ill-posed draws are rejected
  // and drawn again (counted in rejected_draws), so every scene is well-posed; that
  // removes nearly all of the geometric matcher's failures along with them.
  bool unique_answer = false;
  // Timing: action landmark counts; each scene has n/5 distractors and look-alikes, on
  // a table scaled to keep the density (SceneOptions::area_per_object).
  std::vector<int> timing_sizes = {10, 100, 1000};
  // Registration settings shared by all matchers (the matcher name is overridden).
  registration::MatcherOptions matcher_options;
  // Called with a short progress line (for stderr); may be empty.
  std::function<void(const std::string&)> progress;
  // Which scenes are run: scene u of `units`, numbered correctness scenes first (0 ..
  // scenes - 1), then the robot-moved ones. Default empty: all. A shard of `pbd bench
  // registration --shard I/N` keeps its block (apps/shard.h) and leaves the timing to
  // shard 1 (timing_sizes empty in the others).
  std::function<bool(int unit, int units)> keep_scene;
};

struct MatcherBenchResult {
  std::string matcher;
  int scenes = 0;
  int correct_scenes = 0;  // every action landmark paired with its true partner
  double correct_rate = 0.0;
  int lookalike_scenes = 0;
  int lookalike_correct = 0;
  double correct_rate_lookalike = 0.0;
  int moved_far_scenes = 0;
  int moved_far_correct = 0;
  double correct_rate_moved_far = 0.0;
  double landmark_correct_rate = 0.0;  // over all action landmarks of all scenes
  // The same rates without the scenes no matcher can decide (Scene::ambiguous).
  int unambiguous_scenes = 0;
  int unambiguous_correct = 0;
  double correct_rate_unambiguous = 0.0;
  int lookalike_unambiguous_scenes = 0;
  int lookalike_unambiguous_correct = 0;
  double correct_rate_lookalike_unambiguous = 0.0;
  // The ill-posed scenes alone (Scene::ambiguous; none when unique_answer is set).
  int ambiguous_correct = 0;
  double correct_rate_ambiguous = 0.0;
  double correct_rate_robot_moved = 0.0;
  // The counts behind landmark_correct_rate and correct_rate_robot_moved.
  int landmarks_correct = 0;
  int robot_moved_correct = 0;
  // The first few failed correctness scenes, described (index, size, what went wrong):
  // for studying failures, not part of the rates.
  std::vector<std::string> failures;
  int incomplete_scenes = 0;  // some landmark left unmatched (the truth is always seen)
  // Checks that must be 0: a seen landmark shared by two action landmarks, a pair of
  // different types, a pair of incompatible landmarks.
  int one_to_one_violations = 0;
  int type_mixing_violations = 0;
  // Time of one registerLandmarks() call per timing size, milliseconds, the median over
  // repeats: CPU time of the calling thread (the calls are single-threaded, so this is
  // the wall time on an idle machine, without the time other processes took the core),
  // and the wall time as measured.
  std::vector<double> ms_per_call;
  std::vector<double> wall_ms_per_call;
  // Fraction of action landmarks paired with their true partner in each timing scene
  // (does the bounded search still find the right answer at that size?).
  std::vector<double> timing_landmark_correct_rate;
};

struct RegistrationBenchReport {
  std::uint64_t seed = 0;
  int scenes = 0;
  int lookalike_scenes = 0;
  int moved_far_scenes = 0;
  int ambiguous_scenes = 0;             // ill-posed (every one has an object moved far)
  int unambiguous_moved_far_scenes = 0;  // well-posed scenes with an object moved far
  bool unique_answer = true;
  int rejected_draws = 0;  // ill-posed draws rejected by the generator for the correctness scenes
  int robot_moved_scenes = 0;
  int landmarks_total = 0;  // action landmarks over the correctness scenes
  std::vector<int> timing_sizes;
  std::vector<int> timing_seen;  // seen landmarks per timing scene
  std::vector<MatcherBenchResult> matchers;  // greedy, hungarian, geometric
  // Targets.
  bool target_geometric = false;  // geometric >= 99% where greedy < 90% (all, look-alike)
  // The same, on the scenes that are not ambiguous (informative; not the target).
  bool target_geometric_unambiguous = false;
  bool target_hungarian_time = false;  // hungarian at n = 1000 under 100 ms
  std::string best_matcher;  // highest correct_rate (ties: fastest at the largest n)
};

// Checks the one-to-one and same-type invariants of a result; counts violations.
void checkInvariants(const registration::Scene& scene, const registration::RegistrationResult& result,
                     int* one_to_one_violations, int* type_mixing_violations);

RegistrationBenchReport runRegistrationBench(const RegistrationBenchOptions& options);

// The rates, targets and best matcher of a report from its counts and timings (the last
// step of runRegistrationBench, and of a merge of shards).
void finishRegistrationBench(RegistrationBenchReport* report);

// A shard's report as counts (every field runRegistrationBench counts, the failures and
// the timings; no rates), and back. Errors name the missing or mistyped field.
nlohmann::json registrationBenchCountsJson(const RegistrationBenchReport& report);
Status registrationBenchFromCountsJson(const nlohmann::json& counts, RegistrationBenchReport* report);

// The report of one run from the reports of its shards, in shard order: counts added,
// failures joined (the first kMaxFailuresKept), the timings of the part that measured
// them, then finishRegistrationBench. Errors: parts of different seeds or matchers.
inline constexpr std::size_t kMaxFailuresKept = 12;
Status mergeRegistrationBench(const std::vector<RegistrationBenchReport>& parts, RegistrationBenchReport* report);

std::string formatRegistrationBenchTable(const RegistrationBenchReport& report);
std::string formatRegistrationBenchJson(const RegistrationBenchReport& report);

}  // namespace pbd::bench
