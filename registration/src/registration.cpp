// The executor-facing entry point, input checks, the factory, result assembly (the
// unmatched reasons), and the two descriptor-only matchers (greedy, Hungarian).
#include "pbd/registration/registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <queue>
#include <set>
#include <sstream>
#include <tuple>
#include <unordered_set>

#include "internal.h"
#include "pbd/registration/assignment.h"

namespace pbd::registration {

namespace {

std::string fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// "object 0.080 x 0.080 x 0.100 m", "marker id 7", "base".
std::string describe(const Landmark& l) {
  switch (l.type) {
    case LandmarkType::kObject:
      return "object " + fmt("%.3f", l.dimensions.x()) + " x " + fmt("%.3f", l.dimensions.y()) + " x " +
             fmt("%.3f", l.dimensions.z()) + " m";
    case LandmarkType::kMarker: return "marker id " + std::to_string(l.marker_id);
    case LandmarkType::kBase: return "base";
  }
  return "unknown";
}

// "'a'", "'a' and 'b'", "'a', 'b', 'c', 'd' and 7 more": a message stays readable
// (and cheap) when a landmark had hundreds of candidates. `names` holds the first few
// (at least min(total, kListed)) of `total`.
constexpr std::size_t kListed = 5;
std::string quotedList(const std::vector<std::string>& names, std::size_t total) {
  const std::size_t shown = total > kListed ? kListed - 1 : total;
  std::string out;
  for (std::size_t k = 0; k < shown; ++k) {
    if (k > 0) out += (k + 1 == total) ? " and " : ", ";
    out += "'" + names[k] + "'";
  }
  if (shown < total) out += " and " + std::to_string(total - shown) + " more";
  return out;
}

}  // namespace

const char* toString(UnmatchedReason reason) {
  switch (reason) {
    case UnmatchedReason::kNoCandidateOfType: return "no_candidate_of_type";
    case UnmatchedReason::kAllCandidatesRejected: return "all_candidates_rejected";
    case UnmatchedReason::kTakenByBetterPair: return "taken_by_better_pair";
  }
  return "unknown";
}

bool GeometricOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = "geometric." + what;
    return false;
  };
  if (!std::isfinite(inlier_tolerance) || inlier_tolerance <= 0.0)
    return fail("inlier_tolerance must be positive and finite");
  if (!std::isfinite(descriptor_tolerance) || descriptor_tolerance <= 0.0)
    return fail("descriptor_tolerance must be positive and finite");
  if (!std::isfinite(descriptor_weight) || descriptor_weight < 0.0)
    return fail("descriptor_weight must be >= 0 and finite");
  if (std::isnan(displacement_scale) || displacement_scale <= 0.0)
    return fail("displacement_scale must be positive (infinity: no displacement term)");
  if (max_anchors < 2) return fail("max_anchors must be >= 2");
  if (max_candidates_per_anchor < 1) return fail("max_candidates_per_anchor must be >= 1");
  if (prescore_landmarks < 1) return fail("prescore_landmarks must be >= 1");
  if (rescored_hypotheses < 1) return fail("rescored_hypotheses must be >= 1");
  if (assigned_hypotheses < 1) return fail("assigned_hypotheses must be >= 1");
  if (!std::isfinite(min_anchor_baseline) || min_anchor_baseline < 0.0)
    return fail("min_anchor_baseline must be >= 0 and finite");
  return true;
}

bool MatcherOptions::IsValid(std::string* error) const {
  if (!makeMatcher(matcher)) {
    if (error) {
      std::string names;
      for (const auto& n : matcherNames()) names += (names.empty() ? "" : ", ") + n;
      *error = "unknown matcher '" + matcher + "' (known: " + names + ")";
    }
    return false;
  }
  return similarity.IsValid(error) && geometric.IsValid(error);
}

const LandmarkPair* RegistrationResult::pairFor(std::string_view action_name) const {
  for (const auto& p : pairs)
    if (p.action_name == action_name) return &p;
  return nullptr;
}

Status RegistrationResult::toStatus() const {
  if (!status.ok()) return status;
  if (unmatched.empty()) return Status::Ok();
  std::string message = "cannot register ";
  for (std::size_t k = 0; k < unmatched.size(); ++k) {
    if (k > 0) message += "; ";
    message += unmatched[k].text;
  }
  return Status::Error(message);
}

std::string RegistrationResult::briefReport() const {
  std::ostringstream out;
  out << "registration (" << matcher << "): ";
  if (!status.ok()) {
    out << "invalid input: " << status.message();
    return out.str();
  }
  out << pairs.size() << " paired, " << unmatched.size() << " unmatched, total score " << fmt("%.3f", total_score);
  if (matcher == "geometric")
    out << ", " << geometric_inliers << " placement-consistent, " << hypotheses_scored << " hypotheses";
  for (const auto& p : pairs) out << "\n  '" << p.action_name << "' -> '" << p.seen_name << "'";
  for (const auto& u : unmatched) out << "\n  unmatched [" << toString(u.reason) << "]: " << u.text;
  return out.str();
}

namespace internal {

std::vector<std::vector<Candidate>> compatibleCandidates(const std::vector<Landmark>& action,
                                                         const std::vector<Landmark>& seen,
                                                         const SimilarityOptions& options, bool sorted) {
  // Similarity functions look only at the descriptor (type, dimensions, id), so they are
  // called on descriptor-only copies with the dimensions sorted once per landmark instead
  // of once per pair: n*m calls dominate at n = 1000. Same result as similarity() on the
  // originals.
  auto descriptorOnly = [&](const Landmark& l) {
    Landmark d;
    d.type = l.type;
    d.marker_id = l.marker_id;
    d.dimensions = l.dimensions;
    if (options.sort_dimensions) std::sort(d.dimensions.data(), d.dimensions.data() + 3);
    return d;
  };
  SimilarityOptions presorted = options;
  presorted.sort_dimensions = false;
  std::vector<Landmark> a(action.size()), e(seen.size());
  std::transform(action.begin(), action.end(), a.begin(), descriptorOnly);
  std::transform(seen.begin(), seen.end(), e.begin(), descriptorOnly);
  // Objects: |difference of one coordinate| <= L-inf <= L2 <= L1 distance, so a seen
  // object whose largest extent (z when unsorted) differs by more than the threshold
  // can never match: only a window of seen objects sorted by that extent is tried.
  // Exact, not a heuristic; at n = 1000 it skips about half of the pairs.
  std::vector<std::pair<double, int>> objects_by_key;
  std::vector<int> others;  // seen landmarks of the other types (few: markers, base)
  for (std::size_t j = 0; j < e.size(); ++j) {
    if (e[j].type == LandmarkType::kObject)
      objects_by_key.emplace_back(e[j].dimensions.z(), static_cast<int>(j));
    else
      others.push_back(static_cast<int>(j));
  }
  std::sort(objects_by_key.begin(), objects_by_key.end());
  std::vector<std::vector<Candidate>> out(action.size());
  std::vector<Candidate> row;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const SimilarityFunction f = similarityFunctionFor(a[i].type);
    row.clear();  // scratch row: one allocation for all rows, then an exact-size copy
    auto consider = [&](int j) {
      const Similarity s = f(a[i], e[static_cast<std::size_t>(j)], presorted);
      if (s.compatible) row.push_back({j, static_cast<float>(s.distance), static_cast<float>(s.score)});
    };
    if (a[i].type == LandmarkType::kObject) {
      // Widened by a hair so rounding never drops a pair at exactly the threshold; the
      // similarity function still decides.
      const double key = a[i].dimensions.z(), half = options.object_threshold * (1.0 + 1e-9) + 1e-12;
      auto it = std::lower_bound(objects_by_key.begin(), objects_by_key.end(), std::make_pair(key - half, -1));
      const Eigen::Vector3d& da = a[i].dimensions;
      for (; it != objects_by_key.end() && it->first <= key + half; ++it) {
        // The same bound on the other two coordinates, before the function call.
        const Eigen::Vector3d& de = e[static_cast<std::size_t>(it->second)].dimensions;
        if (std::abs(da.x() - de.x()) > half || std::abs(da.y() - de.y()) > half) continue;
        consider(it->second);
      }
    } else {
      for (int j : others)
        if (e[static_cast<std::size_t>(j)].type == a[i].type) consider(j);  // types never mix
    }
    if (sorted) std::sort(row.begin(), row.end(), moreSimilar);
    out[i].assign(row.begin(), row.end());
  }
  return out;
}

RegistrationResult assembleResult(const char* matcher, const std::vector<Landmark>& action,
                                  const std::vector<Landmark>& seen, const std::vector<int>& seen_of_action,
                                  const MatcherOptions& options) {
  RegistrationResult r;
  r.matcher = matcher;
  std::vector<int> action_of_seen(seen.size(), -1);
  for (std::size_t i = 0; i < action.size(); ++i)
    if (seen_of_action[i] >= 0) action_of_seen[static_cast<std::size_t>(seen_of_action[i])] = static_cast<int>(i);

  for (std::size_t i = 0; i < action.size(); ++i) {
    const Landmark& a = action[i];
    const int j = seen_of_action[i];
    if (j >= 0 || a.type == LandmarkType::kBase) {
      LandmarkPair p;
      p.action_index = i;
      p.action_name = a.name;
      if (j >= 0) {
        p.seen_index = static_cast<std::size_t>(j);
        p.seen_name = seen[p.seen_index].name;
        p.similarity = similarity(a, seen[p.seen_index], options.similarity);
      } else {
        // The base is always present, seen or not.
        p.seen_index = RegistrationResult::kImpliedBase;
        p.seen_name = std::string(kBaseLandmarkName);
        p.similarity = baseSimilarity(a, a, options.similarity);
      }
      r.total_score += boundedScore(p.similarity.score);
      r.pairs.push_back(std::move(p));
      continue;
    }
    UnmatchedLandmark u;
    u.action_index = i;
    u.name = a.name;
    const std::string who = "landmark '" + a.name + "' (" + describe(a) + "): ";
    std::vector<std::size_t> same_type;
    for (std::size_t k = 0; k < seen.size(); ++k)
      if (seen[k].type == a.type) same_type.push_back(k);
    std::vector<std::size_t> compatible;
    for (std::size_t k : same_type)
      if (similarity(a, seen[k], options.similarity).compatible) compatible.push_back(k);

    if (same_type.empty()) {
      u.reason = UnmatchedReason::kNoCandidateOfType;
      u.text = who + "no " + toString(a.type) + " is seen";
    } else if (compatible.empty()) {
      u.reason = UnmatchedReason::kAllCandidatesRejected;
      if (a.type == LandmarkType::kObject) {
        std::size_t nearest = same_type.front();
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k : same_type) {
          const double d = dimensionDistance(a.dimensions, seen[k].dimensions, options.similarity);
          if (d < best) best = d, nearest = k;
        }
        u.text = who + "no seen object is within " + fmt("%.3f", options.similarity.object_threshold) + " m (" +
                 toString(options.similarity.norm) + ") of its size (nearest: '" + seen[nearest].name + "', " +
                 fmt("%.3f", best) + " m)";
      } else {
        std::set<int> ids;
        for (std::size_t k : same_type) ids.insert(seen[k].marker_id);
        std::string list;
        for (int id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
        u.text = who + "no seen marker has id " + std::to_string(a.marker_id) + " (seen ids: " + list + ")";
      }
    } else {
      u.reason = UnmatchedReason::kTakenByBetterPair;
      std::vector<std::string> candidates, takers;
      std::size_t taker_count = 0;
      for (std::size_t k : compatible) {
        if (candidates.size() < kListed) candidates.push_back(seen[k].name);
        const int taker = action_of_seen[k];
        if (taker < 0) continue;
        if (takers.size() < kListed) takers.push_back(action[static_cast<std::size_t>(taker)].name);
        ++taker_count;
      }
      const std::size_t n_candidates = compatible.size();
      u.text = who + "its candidate" + (n_candidates > 1 ? "s " : " ") + quotedList(candidates, n_candidates) +
               (n_candidates > 1 ? " were" : " was") + " paired with " + quotedList(takers, taker_count) + " instead";
    }
    r.unmatched.push_back(std::move(u));
  }
  return r;
}

}  // namespace internal

namespace {

using internal::Candidate;

// The paper's algorithm (Sec. II-D): repeatedly take the most similar remaining pair of
// the same type. "The most similar remaining pair" is the best of the rows' heads (each
// row's most similar candidate not yet tried): a heap of one head per unpaired row;
// when the popped head's seen landmark is already taken, that row offers its next
// candidate. Exactly that loop, in O(P + (n + skips) log P) for P compatible pairs.
// Ties: lower descriptor distance, then lower action index, then lower seen index.
class GreedyMatcher final : public Matcher {
 public:
  const char* name() const override { return "greedy"; }
  RegistrationResult match(const std::vector<Landmark>& action, const std::vector<Landmark>& seen,
                           const MatcherOptions& options) const override {
    // Each row is a max-heap by similarity (O(k) to build, O(log k) per advance): a row
    // rarely advances far, so sorting every row in full would be wasted work.
    auto candidates = internal::compatibleCandidates(action, seen, options.similarity, false);
    const auto row_order = [](const Candidate& x, const Candidate& y) { return internal::moreSimilar(y, x); };
    std::vector<std::size_t> row_size(action.size());
    for (std::size_t i = 0; i < action.size(); ++i) {
      std::make_heap(candidates[i].begin(), candidates[i].end(), row_order);
      row_size[i] = candidates[i].size();
    }
    struct Head {
      double score, distance;
      int i, j;
    };
    // std::priority_queue pops the largest: "larger" = more similar, then earlier.
    const auto less_similar = [](const Head& a, const Head& b) {
      return std::tie(a.score, b.distance, b.i, b.j) < std::tie(b.score, a.distance, a.i, a.j);
    };
    std::priority_queue<Head, std::vector<Head>, decltype(less_similar)> heads(less_similar);
    // Pushes row i's most similar candidate not yet offered.
    auto pushNext = [&](int i) {
      auto& row = candidates[static_cast<std::size_t>(i)];
      std::size_t& size = row_size[static_cast<std::size_t>(i)];
      if (size == 0) return;
      std::pop_heap(row.begin(), row.begin() + static_cast<std::ptrdiff_t>(size), row_order);
      --size;
      const Candidate& c = row[size];
      heads.push({c.score, c.distance, i, c.seen});
    };
    for (std::size_t i = 0; i < action.size(); ++i) pushNext(static_cast<int>(i));
    std::vector<int> seen_of_action(action.size(), -1);
    std::vector<char> taken(seen.size(), 0);
    while (!heads.empty()) {
      const Head h = heads.top();
      heads.pop();
      if (taken[static_cast<std::size_t>(h.j)]) {
        pushNext(h.i);
        continue;
      }
      seen_of_action[static_cast<std::size_t>(h.i)] = h.j;
      taken[static_cast<std::size_t>(h.j)] = 1;
    }
    return internal::assembleResult(name(), action, seen, seen_of_action, options);
  }
};

// The optimal assignment on the same similarities: the most landmarks paired, and among
// those the smallest total descriptor distance (= the largest total score). Greedy can
// take a pair that leaves a second landmark without any candidate; this cannot.
class HungarianMatcher final : public Matcher {
 public:
  const char* name() const override { return "hungarian"; }
  RegistrationResult match(const std::vector<Landmark>& action, const std::vector<Landmark>& seen,
                           const MatcherOptions& options) const override {
    const auto candidates = internal::compatibleCandidates(action, seen, options.similarity, false);
    const std::size_t n = action.size();
    // Allowed costs are in [0, 1]; leaving a landmark unmatched costs more than any n
    // allowed pairs together, so the solver pairs as many landmarks as possible first and
    // only then minimizes the distance.
    std::vector<std::vector<AssignmentEdge>> rows(n);
    for (std::size_t i = 0; i < n; ++i) {
      rows[i].reserve(candidates[i].size());
      for (const auto& c : candidates[i])
        rows[i].push_back({c.seen, internal::descriptorCost(c, options.similarity)});
    }
    const std::vector<int> seen_of_action =
        solveSparseAssignment(rows, static_cast<int>(seen.size()), static_cast<double>(n) + 1.0);
    return internal::assembleResult(name(), action, seen, seen_of_action, options);
  }
};

Status checkLandmarks(const std::vector<Landmark>& landmarks, const char* side) {
  std::unordered_set<std::string> names;
  for (std::size_t k = 0; k < landmarks.size(); ++k) {
    std::string why;
    if (!isValidLandmark(landmarks[k], &why))
      return Status::Error(std::string(side) + " landmark " + std::to_string(k) + ": " + why);
    if (!names.insert(landmarks[k].name).second)
      return Status::Error(std::string(side) + " landmarks: the name '" + landmarks[k].name + "' is used twice");
  }
  return Status::Ok();
}

}  // namespace

std::unique_ptr<Matcher> makeGreedyMatcher() { return std::make_unique<GreedyMatcher>(); }
std::unique_ptr<Matcher> makeHungarianMatcher() { return std::make_unique<HungarianMatcher>(); }

std::unique_ptr<Matcher> makeMatcher(std::string_view name) {
  if (name == "greedy") return makeGreedyMatcher();
  if (name == "hungarian") return makeHungarianMatcher();
  if (name == "geometric") return makeGeometricMatcher();
  return nullptr;
}

std::vector<std::string> matcherNames() { return {"greedy", "hungarian", "geometric"}; }

RegistrationResult registerLandmarks(const std::vector<Landmark>& action_landmarks,
                                     const std::vector<Landmark>& seen_landmarks, const MatcherOptions& options) {
  RegistrationResult r;
  r.matcher = options.matcher;
  std::string error;
  if (!options.IsValid(&error)) {
    r.status = Status::Error("registration options: " + error);
    return r;
  }
  if (Status s = checkLandmarks(action_landmarks, "action"); !s.ok()) {
    r.status = s;
    return r;
  }
  if (Status s = checkLandmarks(seen_landmarks, "seen"); !s.ok()) {
    r.status = s;
    return r;
  }
  return makeMatcher(options.matcher)->match(action_landmarks, seen_landmarks, options);
}

RegistrationResult registerAction(const Action& action, const std::vector<Landmark>& seen_landmarks,
                                  const MatcherOptions& options) {
  std::vector<Landmark> used;
  for (const std::string& name : usedLandmarks(action))
    if (const Landmark* l = findLandmark(action, name)) used.push_back(*l);
  return registerLandmarks(used, seen_landmarks, options);
}

}  // namespace pbd::registration
