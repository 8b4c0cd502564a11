#include "pbd/core/motion.h"

#include <cmath>
#include <utility>

#include "pbd/core/option_check.h"

namespace pbd {
namespace {

// The angle (rad) of the rotation from a to b.
double turnBetween(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

}  // namespace

bool MotionRecordingOptions::IsValid(std::string* error) const {
  if (!(min_spacing > 0.0) || !std::isfinite(min_spacing))
    return optionInvalid(error, "min_spacing must be a positive number of metres");
  if (!(min_turn > 0.0) || !std::isfinite(min_turn))
    return optionInvalid(error, "min_turn must be a positive number of radians");
  if (max_samples < 2) return optionInvalid(error, "max_samples must be at least 2 (the start and the end)");
  return true;
}

MotionRecorder::MotionRecorder(MotionRecordingOptions options) : options_(std::move(options)) {}

void MotionRecorder::start(const std::array<Pose, 2>& now) {
  recording_ = true;
  for (std::size_t a = 0; a < 2; ++a) paths_[a] = {now[a]};
}

int MotionRecorder::sample(const std::array<Pose, 2>& now) {
  if (!recording_) return 0;
  int kept = 0;
  for (std::size_t a = 0; a < 2; ++a) {
    std::vector<Pose>& path = paths_[a];
    // One place is left for the end stop() adds.
    if (path.size() + 1 >= options_.max_samples) continue;
    const Pose& last = path.back();
    const double moved = (now[a].translation() - last.translation()).norm();
    if (moved < options_.min_spacing && turnBetween(last, now[a]) < options_.min_turn) continue;
    path.push_back(now[a]);
    ++kept;
  }
  return kept;
}

std::array<std::vector<Pose>, 2> MotionRecorder::stop(const std::array<Pose, 2>& now) {
  std::array<std::vector<Pose>, 2> out;
  if (!recording_) return out;
  for (std::size_t a = 0; a < 2; ++a) {
    // The end, unless the last sample kept is already there (the arm rested since).
    const Pose& last = paths_[a].back();
    if (paths_[a].size() < 2 || (now[a].translation() - last.translation()).norm() > 1e-6 ||
        turnBetween(last, now[a]) > 1e-6)
      paths_[a].push_back(now[a]);
    out[a] = std::move(paths_[a]);
    paths_[a].clear();
  }
  recording_ = false;
  return out;
}

void MotionRecorder::cancel() {
  recording_ = false;
  for (auto& p : paths_) p.clear();
}

bool MotionRecorder::moved(const std::vector<Pose>& path, const MotionRecordingOptions& options) {
  for (const Pose& p : path)
    if ((p.translation() - path.front().translation()).norm() >= options.min_spacing) return true;
  return false;
}

std::vector<Pose> motionPathInFrame(const ArmState& state) {
  std::vector<Pose> out;
  out.reserve(state.motion.size() + 1);
  for (const Pose& m : state.motion) out.push_back(state.pose * m);
  out.push_back(state.pose);
  return out;
}

void setMotionPath(ArmState& state, const std::vector<Pose>& path_in_frame) {
  if (path_in_frame.empty()) return;
  state.pose = path_in_frame.back();
  const Pose to_end = state.pose.inverse(Eigen::Isometry);
  state.motion.clear();
  for (std::size_t i = 0; i + 1 < path_in_frame.size(); ++i) state.motion.push_back(to_end * path_in_frame[i]);
}

double pathLength(const std::vector<Pose>& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += (path[i].translation() - path[i - 1].translation()).norm();
  return length;
}

}  // namespace pbd
