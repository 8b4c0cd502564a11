// apps/serve_preview.h -- what GET /api/reachability (the page's preview) reuses and
// what makes an older request give up.
//
// The page asks for the reachability after every state change (gui/app.js), so a person
// dragging a pose asks again and again on an unchanged table. PreviewLandmarks keeps the
// landmarks of the previews and looks again only when something changed:
// - other recorded landmarks in the session (RECORD OBJECT POSES, EXECUTE ACTION: both
//   perceive and keep what they saw) while the world snapshot is the one of the last
//   preview: the world did not change since before that perception, so the recorded
//   landmarks are a perception of it as it is, and the previews use them;
// - another world snapshot (an object moved from the page, by a shuffle or by the robot),
//   or no previews yet: perceived now.
// An edit changes neither, so its preview plans against the same landmarks, whose
// refinements the executor's refiner keeps (execution/refinement_reuse.h) and whose
// unchanged steps the IK cache answers: only the edited step is solved again.
//
// SupersededRequests numbers the requests of one kind as they arrive, per client (the page
// that asks); a request that is no longer its client's newest when it gets its turn (or
// after its perception) is answered at once as superseded instead of being computed for a
// page that has already asked again. Requests of other pages, or without a client, are not
// superseded by it: each of them still wants its answer.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "pbd/core/landmark.h"
#include "pbd/core/status.h"
#include "serve_world.h"

namespace pbd::serve {

class PreviewLandmarks {
 public:
  // The landmarks to preview against (see the file comment): the kept ones when
  // `world_snapshot` and `recorded` (the session's recorded landmarks) are what they were at
  // the last call; `recorded` when only they changed (and are not empty); else perceived
  // now from `source`. Kept for the next call. Not thread-safe (the API serializes it).
  Status landmarks(const std::string& world_snapshot, const std::vector<Landmark>& recorded, LandmarkSource& source,
                   std::vector<Landmark>* seen);
  // How many times landmarks() perceived, answered from the kept ones, and took the
  // recorded ones.
  int perceptions() const { return perceptions_; }
  int reused() const { return reused_; }
  int fromRecord() const { return from_record_; }

 private:
  bool valid_ = false;
  std::string world_;
  std::vector<Landmark> recorded_;
  std::vector<Landmark> seen_;
  void keep(const std::string& world_snapshot, const std::vector<Landmark>& recorded, std::vector<Landmark> seen);

  int perceptions_ = 0;
  int reused_ = 0;
  int from_record_ = 0;
};

class SupersededRequests {
 public:
  // A number for a request of `client` arriving now (1, 2, ...). Thread-safe.
  std::uint64_t arrive(const std::string& client);
  // Whether a newer request of `client` has arrived since `ticket`; never for client "".
  // Thread-safe.
  bool superseded(const std::string& client, std::uint64_t ticket) const;

 private:
  // Clients remembered at most (page loads): beyond, the oldest are forgotten (their
  // requests are then not superseded, which costs a computation, never an answer).
  static constexpr std::size_t kMaxClients = 256;
  mutable std::mutex mutex_;
  std::uint64_t count_ = 0;
  std::map<std::string, std::uint64_t> latest_;  // client -> its newest ticket
};

}  // namespace pbd::serve
