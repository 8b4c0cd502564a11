#include "pbd/execution/icp_refiner.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "points_fingerprint.h"

namespace pbd {
namespace {

std::string fixed3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

}  // namespace

bool IcpRefinerOptions::IsValid(std::string* error) const {
  if (!refinement.IsValid(error)) return false;
  if (!(min_fitness >= 0.0 && min_fitness <= 1.0)) {
    if (error) *error = "min_fitness must be in [0, 1]";
    return false;
  }
  return true;
}

IcpObjectRefiner::IcpObjectRefiner(IcpRefinerOptions options) : options_(std::move(options)) {}

std::size_t IcpObjectRefiner::preparedModels() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return models_.size();
}

perception::RefinementModel IcpObjectRefiner::modelOf(const Landmark& demonstrated) {
  const std::uint64_t f = execution_detail::pointsFingerprint(demonstrated.points);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = models_.find(demonstrated.name);
    if (it != models_.end() && it->second.fingerprint == f) return it->second.model;
  }
  // Prepared outside the lock (a few ms); two threads may both prepare it, the last one is kept.
  CachedModel cached{f, perception::RefinementModel::prepare(demonstrated, options_.refinement)};
  std::lock_guard<std::mutex> lock(mutex_);
  models_[demonstrated.name] = cached;
  return cached.model;
}

perception::RefinementResult IcpObjectRefiner::lastResult() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_;
}

Status IcpObjectRefiner::refine(const Landmark& demonstrated, const Landmark& seen, Pose* refined) {
  std::string why;
  if (!options_.IsValid(&why)) return Status::Error("ICP refiner options: " + why);
  if (demonstrated.type != LandmarkType::kObject || seen.type != LandmarkType::kObject)
    return Status::Error("landmark '" + demonstrated.name + "': only object landmarks are refined");
  if (demonstrated.points.empty())
    return Status::Error("landmark '" + demonstrated.name + "' has no demonstration points");
  if (seen.points.empty()) return Status::Error("the landmark seen now ('" + seen.name + "') has no points");

  // The points seen now, in the base frame.
  std::vector<Eigen::Vector3f> target;
  target.reserve(seen.points.size());
  for (const auto& p : seen.points) target.push_back((seen.pose * p.cast<double>()).cast<float>());
  // The table from the box (see the header): up = the box's z axis, the table half
  // a box height below the box centre; the demonstrated landmark keeps its own
  // half-height above its table.
  const Eigen::Vector3d up = seen.pose.linear().col(2);
  const double table_offset = -(up.dot(seen.pose.translation()) - 0.5 * seen.dimensions.z());
  const double demo_height = 0.5 * demonstrated.dimensions.z();

  const perception::RefinementResult r = perception::refineLandmark(
      modelOf(demonstrated), demonstrated, seen.pose, seen.dimensions, target, up, table_offset, demo_height, options_.refinement);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_ = r;
  }
  if (!r.refined)
    return Status::Error(r.message.empty() ? "refinement of '" + demonstrated.name + "' was not kept" : r.message);
  if (r.fitness < options_.min_fitness)
    return Status::Error("refinement of '" + demonstrated.name + "' fits too little of what is seen (fitness " +
                         fixed3(r.fitness) + " < " + fixed3(options_.min_fitness) + ")");
  *refined = r.pose;
  return Status::Ok();
}

}  // namespace pbd
