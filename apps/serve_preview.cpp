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

void PreviewLandmarks::keep(const std::string& world_snapshot, const std::vector<Landmark>& recorded,
                            std::vector<Landmark> seen) {
  valid_ = true;
  world_ = world_snapshot;
  recorded_ = recorded;
  seen_ = std::move(seen);
}

Status PreviewLandmarks::landmarks(const std::string& world_snapshot, const std::vector<Landmark>& recorded,
                                   LandmarkSource& source, std::vector<Landmark>* seen) {
  if (valid_ && world_snapshot == world_) {
    if (sameLandmarks(recorded, recorded_)) {
      ++reused_;
      *seen = seen_;
      return Status::Ok();
    }
    // Recorded since the last call, of the world as it still is.
    if (!recorded.empty()) {
      ++from_record_;
      keep(world_snapshot, recorded, recorded);
      *seen = recorded;
      return Status::Ok();
    }
  }
  valid_ = false;
  std::vector<Landmark> now;
  if (Status s = source.perceive(&now); !s) return s;
  ++perceptions_;
  keep(world_snapshot, recorded, now);
  *seen = std::move(now);
  return Status::Ok();
}

std::uint64_t SupersededRequests::arrive(const std::string& client) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t ticket = ++count_;
  if (client.empty()) return ticket;
  if (latest_.size() >= kMaxClients && !latest_.count(client)) {
    auto oldest = latest_.begin();
    for (auto it = latest_.begin(); it != latest_.end(); ++it)
      if (it->second < oldest->second) oldest = it;
    latest_.erase(oldest);
  }
  latest_[client] = ticket;
  return ticket;
}

bool SupersededRequests::superseded(const std::string& client, std::uint64_t ticket) const {
  if (client.empty()) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = latest_.find(client);
  return it != latest_.end() && it->second != ticket;
}

}  // namespace pbd::serve
