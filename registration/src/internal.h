// Shared by the matchers (not installed): the candidate lists and the result assembly.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pbd/registration/registration.h"

namespace pbd::registration::internal {

// A compatible pair, compact (12 bytes): at n = 1000 there are ~300k of them, and in a
// VM the page faults of touching fresh memory cost more than the matching. Floats are
// ample for descriptor distances in metres; results recompute the exact Similarity.
struct Candidate {
  int seen = 0;          // index into the seen landmarks
  float distance = 0.f;  // Similarity::distance
  float score = 0.f;     // Similarity::score (+inf for exact matches)
};

// Per action landmark, its descriptor-compatible seen landmarks, in an unspecified but
// deterministic order, or most similar first when `sorted` (ties: lower seen index
// first). Sorting every row is a third of the time at n = 1000, so matchers that need
// an order build only what they need.
std::vector<std::vector<Candidate>> compatibleCandidates(const std::vector<Landmark>& action,
                                                         const std::vector<Landmark>& seen,
                                                         const SimilarityOptions& options, bool sorted);

// The order `sorted` gives.
inline bool moreSimilar(const Candidate& x, const Candidate& y) {
  return x.distance < y.distance || (x.distance == y.distance && x.seen < y.seen);
}

// Turns a matcher's choice (seen index per action landmark, -1 = none) into the result:
// pairs, total score, and for each unmatched landmark the reason and a sentence. A
// base action landmark the matcher left unpaired is paired with the implied base.
// Precondition: `seen_of_action` is one-to-one and pairs only compatible landmarks.
RegistrationResult assembleResult(const char* matcher, const std::vector<Landmark>& action,
                                  const std::vector<Landmark>& seen, const std::vector<int>& seen_of_action,
                                  const MatcherOptions& options);

// Cost of a compatible pair for the assignment solvers, in [0, 1]: the descriptor
// distance over the threshold (0 for an exact marker or base match).
inline double descriptorCost(const Candidate& c, const SimilarityOptions& options) {
  return static_cast<double>(c.distance) / options.object_threshold;
}

}  // namespace pbd::registration::internal
