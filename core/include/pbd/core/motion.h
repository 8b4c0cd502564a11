// pbd/core/motion.h -- recorded motions: a step reached along a dense path of gripper
// poses rather than by the straight joint-space move between keyframes.
//
// The paper's representation (Sec. VI-A) cannot hold "smooth curved movements, such as
// scrubbing a surface": an action is keyframes only. Its own code (pr2_pbd) recorded such
// segments between RECORD MOTION and STOP RECORDING MOTION. Here a recorded motion is
// part of an arm state (ArmState::motion): the poses the arm passes through on its way
// into the step, each relative to the step's own pose, so that the path keeps its shape
// and goes with the step wherever the step goes (a new reference frame, an edited pose,
// the registered landmark at execution, the mirror image of arm switching).
//
// While a motion is recorded the front end samples the arms at its own rate (pbd serve:
// with every joint update it publishes, 20 Hz; demo scripts: along every scripted move);
// MotionRecorder keeps a sample only once the arm moved at least the minimum spacing from
// the last kept one, so an arm at rest adds nothing and the path stays as dense as needed.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/se3.h"

namespace pbd {

struct MotionRecordingOptions {
  // A sample is kept when the end effector moved at least this far (m) from the last one
  // kept... Default 0.005: a wiping stroke of 20 cm gives 40 samples; the PR2's own
  // controllers track a 5 mm spacing without visible corners at the speeds used here.
  double min_spacing = 0.005;
  // ... or turned at least this much (rad). Default 0.05 (about 3 degrees).
  double min_turn = 0.05;
  // Most samples one arm keeps in one motion (a forgotten STOP RECORDING MOTION must not
  // grow without bound). Default 2000: 10 m of path at the default spacing.
  std::size_t max_samples = 2000;

  bool IsValid(std::string* error) const;
};

// The samples of one recording, per arm, in the base frame.
class MotionRecorder {
 public:
  explicit MotionRecorder(MotionRecordingOptions options = {});

  // Starts a recording with the arms where they are now (both kept as first samples).
  void start(const std::array<Pose, 2>& now);
  // Adds the arms' poses now: each arm's is kept when it moved or turned far enough from
  // its last kept sample and fewer than max_samples are kept. Returns how many were kept
  // (0, 1 or 2). Ignored when not recording.
  int sample(const std::array<Pose, 2>& now);
  // Ends the recording; `now` is the end (kept for both arms, whatever its spacing, unless
  // the last sample kept is already there).
  // Returns the samples (first the start, last the end) per arm (0 = right).
  std::array<std::vector<Pose>, 2> stop(const std::array<Pose, 2>& now);
  void cancel();

  bool recording() const { return recording_; }
  // Samples kept so far per arm.
  std::array<std::size_t, 2> sizes() const { return {paths_[0].size(), paths_[1].size()}; }
  // Whether the arm's samples went farther than min_spacing from its first one: an arm
  // that stayed put during the recording has no motion.
  static bool moved(const std::vector<Pose>& path, const MotionRecordingOptions& options);
  const MotionRecordingOptions& options() const { return options_; }

 private:
  MotionRecordingOptions options_;
  bool recording_ = false;
  std::array<std::vector<Pose>, 2> paths_;
};

// The path of an arm state (its motion samples, then its own pose), each in the arm
// state's frame. A keyframe's path is its pose alone.
std::vector<Pose> motionPathInFrame(const ArmState& state);

// Makes `state` the end of a motion along `path_in_frame` (poses in state.frame, the last
// the end): its pose becomes the last one and its motion the others relative to it.
// An empty path changes nothing.
void setMotionPath(ArmState& state, const std::vector<Pose>& path_in_frame);

// The length (m) of the end effector's path through `path` (positions only).
double pathLength(const std::vector<Pose>& path);

}  // namespace pbd
