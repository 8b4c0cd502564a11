#include "serve_preview.h"

namespace pbd::serve {
namespace {

// The same recorded landmarks: the same names, poses and point counts in the same order
// (a new record perceives a new noisy frame, so its poses differ).
bool sameLandmarks(const std::vector<Landmark>& a, const std::vector<Landmark>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].name != b[i].name || a[i].pose.matrix() != b[i].pose.matrix() || a[i].points.size() != b[i].points.size())
      return false;
  return true;
}

}  // namespace

Status PreviewLandmarks::landmarks(const std::string& world_snapshot, const std::vector<Landmark>& recorded,
                                   LandmarkSource& source, std::vector<Landmark>* seen) {
  if (valid_ && world_snapshot == world_ && sameLandmarks(recorded, recorded_)) {
    ++reused_;
    *seen = seen_;
    return Status::Ok();
  }
  valid_ = false;
  std::vector<Landmark> now;
  if (Status s = source.perceive(&now); !s) return s;
  ++perceptions_;
  valid_ = true;
  world_ = world_snapshot;
  recorded_ = recorded;
  seen_ = now;
  *seen = std::move(now);
  return Status::Ok();
}

}  // namespace pbd::serve
