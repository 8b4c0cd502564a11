// apps/generalization.h -- does an action still work when the objects start elsewhere?
//
// The generalization check runs an action in N situations made from one scene: every
// object that does not ride on another is moved and turned by offsets drawn uniformly
// within ranges (the same for all objects, replacing the scene's own "vary" ranges),
// and the action runs in the simulated world with perception in the loop (runTrials,
// sim_pipeline.h), judged by the scene's success criterion. Alongside, the action's
// frame warnings (core/frame_warnings.h), computed from the action alone; a failing
// situation points at the warnings about the step it failed at (shown on it, or whose
// fix changes it), or, when the failure names no step (the object ended off target, a grasp missed), at every warning: the
// likeliest causes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/frame_warnings.h"
#include "pbd/core/status.h"
#include "pbd/sim/world.h"
#include "sim_pipeline.h"
#include "situation_thumbnail.h"

namespace pbd::apps {

struct GeneralizationOptions {
  // Situations made and run. Default 10.
  int situations = 10;
  // Situation i uses scene variation seed + i (and its own Kinect noise). Default 1.
  std::uint64_t seed = 1;
  // Each object moves by up to this along base x and along base y, m. Default 0.05:
  // wider than every benchmark task's own range (2-4 cm), yet the objects of the
  // shipped scenes stay on the table and apart.
  double max_shift = 0.05;
  // Each object turns about the vertical by up to this, degrees. Default 30.
  double max_turn_deg = 30.0;
  // The simulated rig (physics, noise, executor). Default SimRigOptions' (kinematic) with
  // collision checking off: checked, the fixed Tasks 1 and 7 are refused at their grasps
  // (the fingertips within the margin of the table, the two grippers within the margin of
  // each other: docs/safety.md), which would hide the frame mistakes this check is for.
  SimRigOptions rig = [] {
    SimRigOptions r;
    r.executor.collision_aware = false;
    return r;
  }();
  FrameWarningOptions warnings;
  // Each situation's final state is drawn as a top view (situation_thumbnail.h) with these.
  ThumbnailOptions thumbnail;

  // False (with the option and the reason in *error) when situations < 1, a range is
  // negative or not finite, max_turn_deg > 180, or rig, warnings or thumbnail are invalid.
  bool IsValid(std::string* error) const;
};

struct SituationResult {
  int index = 0;           // 0-based
  std::uint64_t seed = 0;  // of the varied scene
  bool success = false;
  SimExecution execution;
  // The step (index into Action::steps) the failure names, when it names one.
  std::optional<std::size_t> failing_step;
  // Indices into GeneralizationReport::warnings this failure points at (empty on success).
  std::vector<std::size_t> related_warnings;
  // The final state from above (topViewSvg, with the scene's success target), SVG.
  std::string thumbnail_svg;
};

struct GeneralizationReport {
  std::vector<FrameWarning> warnings;
  std::vector<SituationResult> situations;
  int successes = 0;
  double wall_seconds = 0.0;  // the whole check
};

// The scene with every free object's variation ranges replaced by the options' ranges
// (objects riding on another, "vary": {"with": ...}, keep riding).
sim::World situationRanges(const sim::World& scene, const GeneralizationOptions& options);

// The step a failure message names ("step 3, left arm: ...", steps counted from 1),
// as an index; nullopt when it names none.
std::optional<std::size_t> stepNamedIn(const std::string& message);

// Runs the check. `on_situation` (may be null) hears each situation as it finishes.
// Errors: invalid options, a scene without a success criterion, no arrangement of the
// objects within the ranges.
Status checkGeneralization(const Action& action, const sim::World& scene, const GeneralizationOptions& options,
                           const std::function<void(const SituationResult&)>& on_situation,
                           GeneralizationReport* report);

// JSON documents of the check (one line each), what `pbd check-generalization --json`
// prints and `pbd serve` answers. A warning: {"step" (from 1), "step_index" (from 0),
// "arm", "kind", "sentence", "fix": {"label", "frame", "steps" (from 1)}}. A situation: {"situation" (from
// 1), "seed", "success", and on failure "reason", "message", "failing_step" (from 1, or
// null), "related_warnings" (indices into the warnings); "objects": the final world,
// [{"name", "position", "yaw_deg"}]; "thumbnail_svg": its top view}. The report: {"successes", "trials",
// "wall_seconds", "warnings", "situations", "max_shift", "max_turn_deg", "seed"}.
std::string warningJson(const FrameWarning& warning);
std::string situationJson(const SituationResult& situation);
std::string reportJson(const GeneralizationReport& report, const GeneralizationOptions& options);

}  // namespace pbd::apps
