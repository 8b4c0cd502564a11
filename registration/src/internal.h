// Shared by the matchers (not installed): the candidate lists and the result assembly.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pbd/registration/registration.h"

namespace pbd::registration::internal {

struct Candidate {
  int seen = 0;  // index into the seen landmarks
  Similarity similarity;
};

// Per action landmark, its descriptor-compatible seen landmarks, most similar first
// (ties: lower seen index first, so every matcher is deterministic).
std::vector<std::vector<Candidate>> compatibleCandidates(const std::vector<Landmark>& action,
                                                         const std::vector<Landmark>& seen,
                                                         const SimilarityOptions& options);

// Turns a matcher's choice (seen index per action landmark, -1 = none) into the result:
// pairs, total score, and for each unmatched landmark the reason and a sentence. A
// base action landmark the matcher left unpaired is paired with the implied base.
// Precondition: `seen_of_action` is one-to-one and pairs only compatible landmarks.
RegistrationResult assembleResult(const char* matcher, const std::vector<Landmark>& action,
                                  const std::vector<Landmark>& seen, const std::vector<int>& seen_of_action,
                                  const MatcherOptions& options);

// Cost of a compatible pair for the assignment solvers, in [0, 1]: the descriptor
// distance over the threshold (0 for an exact marker or base match).
inline double descriptorCost(const Similarity& s, const SimilarityOptions& options) {
  return s.distance / options.object_threshold;
}

}  // namespace pbd::registration::internal
