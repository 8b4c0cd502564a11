#include "pbd/execution/look_alikes.h"

#include <algorithm>

#include "arm_steps.h"
#include "pbd/execution/keyframe_executor.h"

namespace pbd {

std::vector<std::size_t> lookAlikes(const Landmark& demonstrated, const std::vector<Landmark>& seen, std::size_t chosen,
                                    const registration::SimilarityOptions& similarity, double tolerance) {
  std::vector<std::size_t> out;
  if (demonstrated.type != LandmarkType::kObject || chosen >= seen.size()) return out;
  const registration::Similarity first = registration::similarity(demonstrated, seen[chosen], similarity);
  if (!first.compatible) return out;
  for (std::size_t j = 0; j < seen.size(); ++j) {
    if (j == chosen || seen[j].type != LandmarkType::kObject) continue;
    const registration::Similarity s = registration::similarity(demonstrated, seen[j], similarity);
    if (s.compatible && s.distance <= first.distance + tolerance) out.push_back(j);
  }
  return out;
}

namespace execution_detail {

Status planWithLookAlikes(const Action& action, const std::vector<Landmark>& seen, const ExecutorOptions& options,
                          const PlanningContext& context, const PlanFunction& plan_once, ExecutionPlan* plan,
                          ExecutionFailure* failure) {
  ExecutionFailure first = ExecutionFailure::kNone;
  const Status s = plan_once(context, plan, &first);
  if (failure) *failure = first;
  if (s.ok() || context.partial || !options.try_look_alikes || !isIkFailure(first)) return s;
  std::vector<Landmark> used;
  for (const auto& name : usedLandmarks(action)) used.push_back(*findLandmark(action, name));
  const registration::RegistrationResult reg = registerForPlan(used, seen, options, context);
  if (!reg.complete()) return s;
  for (const registration::LandmarkPair& pair : reg.pairs) {
    if (pair.seen_index >= seen.size()) continue;  // the implied base
    const std::vector<std::size_t> alike =
        lookAlikes(used[pair.action_index], seen, pair.seen_index, options.matching.similarity,
                   options.matching.geometric.descriptor_tolerance);
    if (alike.empty()) continue;
    const auto isAlike = [&](const std::string& name) {
      return std::any_of(alike.begin(), alike.end(), [&](std::size_t j) { return seen[j].name == name; });
    };
    // Each look-alike in turn, in the registration's order of preference: the seen objects
    // tried stay in view (and in a collision scene); only their pairing is refused.
    PlanningContext without = context;
    without.unpairable.push_back(pair.seen_name);
    std::string tried = "'" + pair.seen_name + "'";
    for (std::size_t attempt = 0; attempt < alike.size(); ++attempt) {
      ExecutionPlan retry;
      ExecutionFailure why = ExecutionFailure::kNone;
      const Status r = plan_once(without, &retry, &why);
      if (r.ok()) {
        const registration::LandmarkPair* now = retry.registration.pairFor(pair.action_name);
        if (!now || !isAlike(now->seen_name)) break;
        retry.look_alike_note = "landmark '" + pair.action_name + "': " + tried + " paired first, out of reach (" +
                                s.message() + "); its look-alike '" + now->seen_name + "' is used";
        *plan = std::move(retry);
        if (failure) *failure = ExecutionFailure::kNone;
        return Status::Ok();
      }
      if (!isIkFailure(why)) break;
      // Out of reach again: if this landmark's new pairing is another look-alike, it is
      // left out too and the next one tried.
      const registration::RegistrationResult again = registerForPlan(used, seen, options, without);
      const registration::LandmarkPair* now = again.pairFor(pair.action_name);
      if (!now || !isAlike(now->seen_name)) break;
      without.unpairable.push_back(now->seen_name);
      tried += ", '" + now->seen_name + "'";
    }
  }
  return s;
}

}  // namespace execution_detail
}  // namespace pbd
