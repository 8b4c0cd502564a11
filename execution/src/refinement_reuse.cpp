#include "pbd/execution/refinement_reuse.h"

#include <cmath>

#include "pbd/core/option_check.h"
#include "points_fingerprint.h"

namespace pbd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The turn (rad, in [0, pi]) about the table normal between two box frames whose z axes
// are the table normal (tabletop segmentation's boxes): the angle between their x axes
// projected onto the table.
double yawChange(const Pose& a, const Pose& b) {
  const Eigen::Vector3d up = a.linear().col(2);
  Eigen::Vector3d xa = a.linear().col(0), xb = b.linear().col(0);
  xa -= up * up.dot(xa);
  xb -= up * up.dot(xb);
  return std::abs(std::atan2(up.dot(xa.cross(xb)), xa.dot(xb)));
}

// The refiner's input of `seen` unchanged: the same kind, box pose and size (the points
// are compared by fingerprint by the caller).
bool sameBox(const Landmark& a, const Landmark& b) {
  return a.type == b.type && a.pose.matrix() == b.pose.matrix() && a.dimensions == b.dimensions;
}

}  // namespace

bool RefinementReuseOptions::IsValid(std::string* error) const {
  if (!(position_tolerance >= 0.0 && std::isfinite(position_tolerance)))
    return optionInvalid(error, "position_tolerance must be finite and >= 0 m");
  if (!(yaw_tolerance >= 0.0 && yaw_tolerance <= kPi))
    return optionInvalid(error, "yaw_tolerance must be in [0, pi] rad");
  if (!(size_tolerance >= 0.0 && std::isfinite(size_tolerance)))
    return optionInvalid(error, "size_tolerance must be finite and >= 0 m");
  return true;
}

ReusingRefiner::ReusingRefiner(ObjectRefiner& inner, RefinementReuseOptions options)
    : inner_(inner), options_(options) {}

bool ReusingRefiner::answers(const Kept& kept, const Landmark& seen, std::uint64_t seen_fingerprint) const {
  if (kept.seen_fingerprint == seen_fingerprint && sameBox(kept.seen, seen)) return true;  // the same view
  if (!options_.reuse_new_views || kept.seen.type != seen.type) return false;
  if ((kept.seen.pose.translation() - seen.pose.translation()).norm() > options_.position_tolerance) return false;
  if (yawChange(kept.seen.pose, seen.pose) > options_.yaw_tolerance) return false;
  return ((kept.seen.dimensions - seen.dimensions).cwiseAbs().array() <= options_.size_tolerance).all();
}

Status ReusingRefiner::refine(const Landmark& demonstrated, const Landmark& seen, Pose* refined) {
  std::string why;
  if (!options_.IsValid(&why)) return Status::Error("refinement reuse options: " + why);
  const std::uint64_t demonstrated_fingerprint = execution_detail::pointsFingerprint(demonstrated.points);
  const std::uint64_t seen_fingerprint = execution_detail::pointsFingerprint(seen.points);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = kept_.find(demonstrated.name);
    if (it != kept_.end() && it->second.demonstrated_fingerprint == demonstrated_fingerprint &&
        answers(it->second, seen, seen_fingerprint)) {
      ++stats_.reused;
      if (it->second.answer.ok()) *refined = it->second.refined;
      return it->second.answer;
    }
  }
  Kept kept{demonstrated_fingerprint, seen_fingerprint, seen, Status::Ok(), Pose::Identity()};
  kept.seen.points.clear();
  kept.answer = inner_.refine(demonstrated, seen, &kept.refined);
  if (kept.answer.ok()) *refined = kept.refined;
  const Status answer = kept.answer;
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.refined;
  kept_[demonstrated.name] = std::move(kept);
  return answer;
}

ReusingRefiner::Stats ReusingRefiner::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void ReusingRefiner::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  kept_.clear();
}

}  // namespace pbd
