// apps/serve_preview.h -- what GET /api/reachability (the page's preview) reuses and
// what makes an older request give up.
//
// The page asks for the reachability after every state change (gui/app.js), so a person
// dragging a pose asks again and again on an unchanged table. PreviewLandmarks keeps the
// landmarks perceived for the previews and perceives again only when the world changed:
// another world snapshot (an object moved from the page, by a shuffle or by the robot) or
// other recorded landmarks in the session (RECORD OBJECT POSES, EXECUTE ACTION). An edit
// changes neither, so its preview plans against the same landmarks, whose refinements
// the executor's refiner keeps (execution/refinement_reuse.h) and whose unchanged steps
// the IK cache answers: only the edited step is solved again.
//
// SupersededRequests numbers the requests of one kind as they arrive; a request that is no
// longer the newest when it gets its turn (or after its perception) is answered at once as
// superseded instead of being computed for a page that has already asked again.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "pbd/core/landmark.h"
#include "pbd/core/status.h"
#include "serve_world.h"

namespace pbd::serve {

class PreviewLandmarks {
 public:
  // The landmarks to preview against: the kept ones when `world_snapshot` and `recorded`
  // (the session's recorded landmarks) are what they were at the last perception, else
  // perceived now from `source` and kept. Not thread-safe (the API serializes it).
  Status landmarks(const std::string& world_snapshot, const std::vector<Landmark>& recorded, LandmarkSource& source,
                   std::vector<Landmark>* seen);
  // How many times landmarks() perceived and how many times it answered from the kept ones.
  int perceptions() const { return perceptions_; }
  int reused() const { return reused_; }

 private:
  bool valid_ = false;
  std::string world_;
  std::vector<Landmark> recorded_;
  std::vector<Landmark> seen_;
  int perceptions_ = 0;
  int reused_ = 0;
};

class SupersededRequests {
 public:
  // A number for a request arriving now (1, 2, ...). Thread-safe.
  std::uint64_t arrive() { return ++latest_; }
  // Whether a request newer than `ticket` has arrived since. Thread-safe.
  bool superseded(std::uint64_t ticket) const { return ticket != latest_.load(); }

 private:
  std::atomic<std::uint64_t> latest_{0};
};

}  // namespace pbd::serve
