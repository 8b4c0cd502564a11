// pbd/execution/look_alikes.h -- another seen object that the registration could have
// paired with an action landmark as well, tried when the first pairing is out of reach.
//
// Why. Registration (registration/registration.h) pairs an object landmark by its
// bounding-box size and, with the geometric matcher, by how well the demonstration's
// relative placement is kept. When the objects were moved independently (a person
// rearranging the table) the placement term is saturated for every candidate, and two
// objects of one size -- a second cup of the same make, a clutter look-alike -- differ
// only by the few millimetres of perception's size noise: the pairing between them is
// a coin toss. If the chosen one is out of the arms' reach the action is refused
// although its look-alike, just as likely the object meant, is reachable. A person
// demonstrating "stack the cups" expects the robot to take the cup it can reach.
//
// What is done (planExecution, ExecutorOptions::try_look_alikes): when planning fails
// for IK, each matched object landmark that has look-alikes in view (lookAlikes) is
// tried without its seen object (left out of the seen landmarks, so the registration
// pairs it again among the rest); the first such plan whose landmark is now paired with
// one of those look-alikes is kept, and ExecutionPlan::look_alike_note says which
// object was left out and why. A plan that fails for any other reason (registration,
// invalid input) is not retried: only reach decides between look-alikes. When no retry
// plans, the first failure is reported unchanged.
#pragma once

#include <cstddef>
#include <vector>

#include "pbd/core/landmark.h"
#include "pbd/registration/similarity.h"

namespace pbd {

// Indices into `seen` of the object landmarks other than seen[chosen] that are as alike
// to `demonstrated` as seen[chosen] is: compatible, with a descriptor distance at most
// `tolerance` (m) above seen[chosen]'s. Empty when `demonstrated` is not an object or
// `chosen` is out of range.
std::vector<std::size_t> lookAlikes(const Landmark& demonstrated, const std::vector<Landmark>& seen, std::size_t chosen,
                                    const registration::SimilarityOptions& similarity, double tolerance);

}  // namespace pbd
