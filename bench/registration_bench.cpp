#include "registration_bench.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>

#include "pbd/core/statistics.h"

namespace pbd::bench {

using registration::generateScene;
using registration::MatcherOptions;
using registration::RegistrationResult;
using registration::Scene;
using registration::SceneOptions;

namespace {

// splitmix64: independent, reproducible seeds per scene from one user seed.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// The mixed correctness scenes: the distribution is fixed here, not tuned per matcher.
SceneOptions sceneOptionsFor(std::uint64_t scene_seed) {
  std::mt19937_64 rng(scene_seed);
  auto randint = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  SceneOptions o;
  o.action_landmarks = randint(1, 12);
  o.distractors = randint(0, 20);
  o.lookalikes = randint(0, 1) == 1;
  o.markers = (o.action_landmarks >= 3 && randint(0, 3) == 0) ? randint(1, 2) : 0;
  return o;
}

double rate(int good, int all) { return all > 0 ? static_cast<double>(good) / all : 0.0; }

}  // namespace

void checkInvariants(const Scene& scene, const RegistrationResult& result, int* one_to_one_violations,
                     int* type_mixing_violations) {
  std::set<std::size_t> used;
  for (const auto& p : result.pairs) {
    if (p.seen_index == RegistrationResult::kImpliedBase) continue;
    if (!used.insert(p.seen_index).second) ++*one_to_one_violations;
    const auto& a = scene.action[p.action_index];
    const auto& s = scene.seen[p.seen_index];
    if (a.type != s.type || !p.similarity.compatible) ++*type_mixing_violations;
  }
}

RegistrationBenchReport runRegistrationBench(const RegistrationBenchOptions& options) {
  RegistrationBenchReport report;
  report.seed = options.seed;
  report.unique_answer = options.unique_answer;
  report.timing_sizes = options.timing_sizes;
  const std::vector<std::string> names = registration::matcherNames();
  for (const auto& name : names) {
    MatcherBenchResult m;
    m.matcher = name;
    report.matchers.push_back(m);
  }
  auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };

  const int units = options.scenes + options.robot_moved_scenes;
  auto kept = [&](int unit) { return !options.keep_scene || options.keep_scene(unit, units); };
  for (int k = 0; k < options.scenes; ++k) {
    if (k % 500 == 0) say("correctness: scene " + std::to_string(k) + " / " + std::to_string(options.scenes));
    if (!kept(k)) continue;
    const std::uint64_t scene_seed = mix(options.seed * 1000003ULL + static_cast<std::uint64_t>(k));
    SceneOptions so = sceneOptionsFor(scene_seed);
    so.unique_answer = options.unique_answer;
    const Scene scene = generateScene(so, mix(scene_seed));
    ++report.scenes;
    report.rejected_draws += scene.rejected_draws;
    report.lookalike_scenes += scene.has_lookalikes;
    report.moved_far_scenes += scene.has_moved_far;
    report.ambiguous_scenes += scene.ambiguous;
    report.unambiguous_moved_far_scenes += scene.has_moved_far && !scene.ambiguous;
    report.landmarks_total += static_cast<int>(scene.action.size());
    for (std::size_t q = 0; q < names.size(); ++q) {
      MatcherOptions mo = options.matcher_options;
      mo.matcher = names[q];
      const RegistrationResult r = registration::registerLandmarks(scene.action, scene.seen, mo);
      MatcherBenchResult& m = report.matchers[q];
      checkInvariants(scene, r, &m.one_to_one_violations, &m.type_mixing_violations);
      const auto score = registration::scoreAssignment(scene, r);
      m.landmarks_correct += score.correct;
      const bool ok = score.all_correct();
      ++m.scenes;
      m.correct_scenes += ok;
      m.incomplete_scenes += !r.complete();
      if (!ok && m.failures.size() < kMaxFailuresKept) {
        std::ostringstream d;
        d << "scene " << k << ": " << scene.action.size() << " action landmarks (" << so.markers << " markers), "
          << scene.seen.size() << " seen" << (scene.has_lookalikes ? ", look-alikes" : "")
          << (scene.has_moved_far ? ", one moved far" : "") << "; " << score.correct << "/" << score.total
          << " right";
        for (const auto& p : r.pairs)
          if (p.action_index < scene.truth.size() && p.seen_index != RegistrationResult::kImpliedBase &&
              static_cast<int>(p.seen_index) != scene.truth[p.action_index])
            d << "; '" << scene.action[p.action_index].name << "' -> '" << scene.seen[p.seen_index].name << "' (truth '"
              << scene.seen[static_cast<std::size_t>(scene.truth[p.action_index])].name << "')";
        if (!r.complete()) d << "; incomplete";
        m.failures.push_back(d.str());
      }
      if (scene.has_lookalikes) ++m.lookalike_scenes, m.lookalike_correct += ok;
      if (scene.has_moved_far) ++m.moved_far_scenes, m.moved_far_correct += ok;
      if (!scene.ambiguous) {
        ++m.unambiguous_scenes, m.unambiguous_correct += ok;
        if (scene.has_lookalikes) ++m.lookalike_unambiguous_scenes, m.lookalike_unambiguous_correct += ok;
      } else {
        m.ambiguous_correct += ok;
      }
    }
  }

  // Stress: the robot stands elsewhere (whole scene turned and shifted).
  for (int k = 0; k < options.robot_moved_scenes; ++k) {
    if (!kept(options.scenes + k)) continue;
    const std::uint64_t scene_seed = mix(options.seed * 7000003ULL + 0x5eedULL + static_cast<std::uint64_t>(k));
    SceneOptions so = sceneOptionsFor(scene_seed);
    so.robot_moved = true;
    so.unique_answer = options.unique_answer;
    const Scene scene = generateScene(so, mix(scene_seed));
    ++report.robot_moved_scenes;
    for (std::size_t q = 0; q < names.size(); ++q) {
      MatcherOptions mo = options.matcher_options;
      mo.matcher = names[q];
      const RegistrationResult r = registration::registerLandmarks(scene.action, scene.seen, mo);
      checkInvariants(scene, r, &report.matchers[q].one_to_one_violations, &report.matchers[q].type_mixing_violations);
      report.matchers[q].robot_moved_correct += registration::scoreAssignment(scene, r).all_correct();
    }
  }

  // Timing: one scene per size, the same for every matcher; mean over repeats.
  for (std::size_t t = 0; t < options.timing_sizes.size(); ++t) {
    const int n = options.timing_sizes[t];
    say("timing: n = " + std::to_string(n));
    SceneOptions so;
    so.action_landmarks = n;
    so.distractors = n / 5;
    so.lookalikes = true;
    const Scene scene = generateScene(so, mix(options.seed + 0x7177ULL + static_cast<std::uint64_t>(n)));
    report.timing_seen.push_back(static_cast<int>(scene.seen.size()));
    const int repeats = std::max(5, 2000 / std::max(1, n));
    for (std::size_t q = 0; q < names.size(); ++q) {
      MatcherOptions mo = options.matcher_options;
      mo.matcher = names[q];
      std::vector<double> cpu, wall;
      for (int rep = 0; rep < repeats; ++rep) {
        const std::clock_t cpu_start = std::clock();
        const auto start = std::chrono::steady_clock::now();
        const RegistrationResult r = registration::registerLandmarks(scene.action, scene.seen, mo);
        wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
        cpu.push_back(1000.0 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
        checkInvariants(scene, r, &report.matchers[q].one_to_one_violations,
                        &report.matchers[q].type_mixing_violations);
        if (rep == 0) {
          const auto score = registration::scoreAssignment(scene, r);
          report.matchers[q].timing_landmark_correct_rate.push_back(rate(score.correct, score.total));
        }
      }
      // The median: robust to the odd preemption on a shared machine.
      report.matchers[q].ms_per_call.push_back(median(cpu));
      report.matchers[q].wall_ms_per_call.push_back(median(wall));
    }
  }

  finishRegistrationBench(&report);
  return report;
}

void finishRegistrationBench(RegistrationBenchReport* out) {
  RegistrationBenchReport& report = *out;
  for (MatcherBenchResult& m : report.matchers) {
    m.correct_rate = rate(m.correct_scenes, m.scenes);
    m.correct_rate_lookalike = rate(m.lookalike_correct, m.lookalike_scenes);
    m.correct_rate_moved_far = rate(m.moved_far_correct, m.moved_far_scenes);
    m.landmark_correct_rate = rate(m.landmarks_correct, report.landmarks_total);
    m.correct_rate_unambiguous = rate(m.unambiguous_correct, m.unambiguous_scenes);
    m.correct_rate_lookalike_unambiguous = rate(m.lookalike_unambiguous_correct, m.lookalike_unambiguous_scenes);
    m.correct_rate_ambiguous = rate(m.ambiguous_correct, report.ambiguous_scenes);
    m.correct_rate_robot_moved = rate(m.robot_moved_correct, report.robot_moved_scenes);
  }
  // Targets.
  const MatcherBenchResult* greedy = nullptr;
  const MatcherBenchResult* hungarian = nullptr;
  const MatcherBenchResult* geometric = nullptr;
  for (const auto& m : report.matchers) {
    if (m.matcher == "greedy") greedy = &m;
    if (m.matcher == "hungarian") hungarian = &m;
    if (m.matcher == "geometric") geometric = &m;
  }
  // On every scene set where greedy is below 90%, geometric must reach 99%; and there
  // must be at least one such set (else the benchmark did not test the claim).
  auto geometricTarget = [](const std::vector<std::pair<double, double>>& sets) {
    bool any = false, all_met = true;
    for (const auto& [g, geo] : sets)
      if (g < 0.90) {
        any = true;
        all_met = all_met && geo >= 0.99;
      }
    return any && all_met;
  };
  if (greedy && geometric) {
    report.target_geometric = geometricTarget({{greedy->correct_rate, geometric->correct_rate},
                                               {greedy->correct_rate_lookalike, geometric->correct_rate_lookalike}});
    report.target_geometric_unambiguous =
        geometricTarget({{greedy->correct_rate_unambiguous, geometric->correct_rate_unambiguous},
                         {greedy->correct_rate_lookalike_unambiguous, geometric->correct_rate_lookalike_unambiguous}});
  }
  const auto at1000 = std::find(report.timing_sizes.begin(), report.timing_sizes.end(), 1000);
  if (hungarian && at1000 != report.timing_sizes.end()) {
    const auto idx = static_cast<std::size_t>(at1000 - report.timing_sizes.begin());
    report.target_hungarian_time = hungarian->ms_per_call[idx] < 100.0;
  }
  const MatcherBenchResult* best = nullptr;
  for (const auto& m : report.matchers)
    if (!best || m.correct_rate > best->correct_rate ||
        (m.correct_rate == best->correct_rate && !m.ms_per_call.empty() && m.ms_per_call.back() < best->ms_per_call.back()))
      best = &m;
  if (best) report.best_matcher = best->matcher;
}

namespace {

// The counts a report adds up over its scenes, by name: what a shard carries and a merge
// sums (the rates are recomputed from them by finishRegistrationBench).
struct ReportCount {
  const char* name;
  int RegistrationBenchReport::*field;
};
constexpr ReportCount kReportCounts[] = {
    {"scenes", &RegistrationBenchReport::scenes},
    {"lookalike_scenes", &RegistrationBenchReport::lookalike_scenes},
    {"moved_far_scenes", &RegistrationBenchReport::moved_far_scenes},
    {"ambiguous_scenes", &RegistrationBenchReport::ambiguous_scenes},
    {"unambiguous_moved_far_scenes", &RegistrationBenchReport::unambiguous_moved_far_scenes},
    {"rejected_draws", &RegistrationBenchReport::rejected_draws},
    {"robot_moved_scenes", &RegistrationBenchReport::robot_moved_scenes},
    {"landmarks_total", &RegistrationBenchReport::landmarks_total},
};
struct MatcherCount {
  const char* name;
  int MatcherBenchResult::*field;
};
constexpr MatcherCount kMatcherCounts[] = {
    {"scenes", &MatcherBenchResult::scenes},
    {"correct_scenes", &MatcherBenchResult::correct_scenes},
    {"lookalike_scenes", &MatcherBenchResult::lookalike_scenes},
    {"lookalike_correct", &MatcherBenchResult::lookalike_correct},
    {"moved_far_scenes", &MatcherBenchResult::moved_far_scenes},
    {"moved_far_correct", &MatcherBenchResult::moved_far_correct},
    {"unambiguous_scenes", &MatcherBenchResult::unambiguous_scenes},
    {"unambiguous_correct", &MatcherBenchResult::unambiguous_correct},
    {"lookalike_unambiguous_scenes", &MatcherBenchResult::lookalike_unambiguous_scenes},
    {"lookalike_unambiguous_correct", &MatcherBenchResult::lookalike_unambiguous_correct},
    {"ambiguous_correct", &MatcherBenchResult::ambiguous_correct},
    {"landmarks_correct", &MatcherBenchResult::landmarks_correct},
    {"robot_moved_correct", &MatcherBenchResult::robot_moved_correct},
    {"incomplete_scenes", &MatcherBenchResult::incomplete_scenes},
    {"one_to_one_violations", &MatcherBenchResult::one_to_one_violations},
    {"type_mixing_violations", &MatcherBenchResult::type_mixing_violations},
};

}  // namespace

nlohmann::json registrationBenchCountsJson(const RegistrationBenchReport& r) {
  nlohmann::json j = {{"seed", r.seed}, {"unique_answer", r.unique_answer}, {"timing_n", r.timing_sizes},
                      {"timing_seen", r.timing_seen}};
  for (const ReportCount& c : kReportCounts) j[c.name] = r.*c.field;
  j["matchers"] = nlohmann::json::array();
  for (const MatcherBenchResult& m : r.matchers) {
    nlohmann::json e = {{"matcher", m.matcher},
                        {"failures", m.failures},
                        {"ms_per_call", m.ms_per_call},
                        {"wall_ms_per_call", m.wall_ms_per_call},
                        {"timing_landmark_correct_rate", m.timing_landmark_correct_rate}};
    for (const MatcherCount& c : kMatcherCounts) e[c.name] = m.*c.field;
    j["matchers"].push_back(e);
  }
  return j;
}

Status registrationBenchFromCountsJson(const nlohmann::json& j, RegistrationBenchReport* out) {
  RegistrationBenchReport r;
  try {
    r.seed = j.at("seed").get<std::uint64_t>();
    r.unique_answer = j.at("unique_answer").get<bool>();
    r.timing_sizes = j.at("timing_n").get<std::vector<int>>();
    r.timing_seen = j.at("timing_seen").get<std::vector<int>>();
    for (const ReportCount& c : kReportCounts) r.*c.field = j.at(c.name).get<int>();
    for (const nlohmann::json& e : j.at("matchers")) {
      MatcherBenchResult m;
      m.matcher = e.at("matcher").get<std::string>();
      m.failures = e.at("failures").get<std::vector<std::string>>();
      m.ms_per_call = e.at("ms_per_call").get<std::vector<double>>();
      m.wall_ms_per_call = e.at("wall_ms_per_call").get<std::vector<double>>();
      m.timing_landmark_correct_rate = e.at("timing_landmark_correct_rate").get<std::vector<double>>();
      for (const MatcherCount& c : kMatcherCounts) m.*c.field = e.at(c.name).get<int>();
      r.matchers.push_back(std::move(m));
    }
  } catch (const nlohmann::json::exception& e) {
    return Status::Error(std::string("registration bench counts: ") + e.what());
  }
  *out = std::move(r);
  return Status::Ok();
}

Status mergeRegistrationBench(const std::vector<RegistrationBenchReport>& parts, RegistrationBenchReport* out) {
  if (parts.empty()) return Status::Error("no registration bench parts to merge");
  RegistrationBenchReport r = parts.front();
  for (std::size_t p = 1; p < parts.size(); ++p) {
    const RegistrationBenchReport& part = parts[p];
    if (part.seed != r.seed || part.unique_answer != r.unique_answer || part.matchers.size() != r.matchers.size())
      return Status::Error("registration bench part " + std::to_string(p + 1) +
                           ": another seed, scene rule or matcher set than part 1");
    for (const ReportCount& c : kReportCounts) r.*c.field += part.*c.field;
    for (std::size_t q = 0; q < r.matchers.size(); ++q) {
      MatcherBenchResult& m = r.matchers[q];
      const MatcherBenchResult& add = part.matchers[q];
      if (add.matcher != m.matcher)
        return Status::Error("registration bench part " + std::to_string(p + 1) + ": matcher '" + add.matcher +
                             "' where part 1 has '" + m.matcher + "'");
      for (const MatcherCount& c : kMatcherCounts) m.*c.field += add.*c.field;
      for (const std::string& f : add.failures)
        if (m.failures.size() < kMaxFailuresKept) m.failures.push_back(f);
    }
    // The timings are measured by one part (the first shard); a part that has them too
    // would be a second measurement of the same scenes, not more data.
    if (r.timing_sizes.empty() && !part.timing_sizes.empty()) {
      r.timing_sizes = part.timing_sizes, r.timing_seen = part.timing_seen;
      for (std::size_t q = 0; q < r.matchers.size(); ++q) {
        r.matchers[q].ms_per_call = part.matchers[q].ms_per_call;
        r.matchers[q].wall_ms_per_call = part.matchers[q].wall_ms_per_call;
        r.matchers[q].timing_landmark_correct_rate = part.matchers[q].timing_landmark_correct_rate;
      }
    }
  }
  finishRegistrationBench(&r);
  *out = std::move(r);
  return Status::Ok();
}

std::string formatRegistrationBenchTable(const RegistrationBenchReport& r) {
  std::ostringstream out;
  char line[256];
  const int well_posed = r.scenes - r.ambiguous_scenes;
  auto share = [](int part, int all) { return all > 0 ? 100.0 * part / all : 0.0; };
  out << "registration benchmark, seed " << r.seed << ": " << r.scenes << " scenes (" << r.lookalike_scenes
      << " with look-alikes), " << r.robot_moved_scenes << " robot-moved stress scenes\n";
  if (r.unique_answer)
    out << "ill-posed draws rejected and drawn again (--redraw-ill-posed): " << r.rejected_draws
        << " of them; every scene below is well-posed\n";
  else
    out << "every draw kept; ill-posed: no method can decide it (a distractor the size of the object that moved "
           "far)\n";
  out << "\n";
  std::snprintf(line, sizeof line, "%-10s %18s %18s %18s %10s %10s %10s %12s %10s %6s\n", "matcher", "all draws",
                "well-posed", "ill-posed", "lookalike", "moved-far", "landmarks", "robot-moved", "incomplete",
                "viol.");
  out << line;
  std::snprintf(line, sizeof line, "%-10s %18s %18s %18s\n", "scenes", std::to_string(r.scenes).c_str(),
                std::to_string(well_posed).c_str(), std::to_string(r.ambiguous_scenes).c_str());
  out << line;
  char all_share[32], well_share[32];
  std::snprintf(all_share, sizeof all_share, "%.1f%%", share(r.moved_far_scenes, r.scenes));
  std::snprintf(well_share, sizeof well_share, "%.1f%%", share(r.unambiguous_moved_far_scenes, well_posed));
  std::snprintf(line, sizeof line, "%-10s %18s %18s %18s\n", "moved far", all_share, well_share,
                r.ambiguous_scenes > 0 ? "100.0%" : "-");
  out << line;
  for (const auto& m : r.matchers) {
    char ill[32] = "-";
    if (r.ambiguous_scenes > 0) std::snprintf(ill, sizeof ill, "%.2f%%", 100 * m.correct_rate_ambiguous);
    std::snprintf(line, sizeof line, "%-10s %17.2f%% %17.2f%% %18s %9.2f%% %9.2f%% %9.2f%% %11.2f%% %10d %6d\n",
                  m.matcher.c_str(), 100 * m.correct_rate, 100 * m.correct_rate_unambiguous, ill,
                  100 * m.correct_rate_lookalike, 100 * m.correct_rate_moved_far, 100 * m.landmark_correct_rate,
                  100 * m.correct_rate_robot_moved, m.incomplete_scenes,
                  m.one_to_one_violations + m.type_mixing_violations);
    out << line;
  }
  out << "(lookalike, moved-far, landmarks: over all draws; robot-moved: the stress scenes)\n";
  out << "\ntime per call (ms, median; CPU time of the calling thread, wall time in brackets)\n";
  std::snprintf(line, sizeof line, "%-10s", "matcher");
  out << line;
  for (std::size_t t = 0; t < r.timing_sizes.size(); ++t) {
    std::snprintf(line, sizeof line, " %21s", ("n=" + std::to_string(r.timing_sizes[t])).c_str());
    out << line;
  }
  out << "\n";
  for (const auto& m : r.matchers) {
    std::snprintf(line, sizeof line, "%-10s", m.matcher.c_str());
    out << line;
    for (std::size_t t = 0; t < m.ms_per_call.size(); ++t) {
      std::snprintf(line, sizeof line, " %9.3f [%9.3f]", m.ms_per_call[t],
                    t < m.wall_ms_per_call.size() ? m.wall_ms_per_call[t] : 0.0);
      out << line;
    }
    out << "\n";
  }
  out << "\nlandmarks paired right in the timing scenes\n";
  for (const auto& m : r.matchers) {
    std::snprintf(line, sizeof line, "%-10s", m.matcher.c_str());
    out << line;
    for (double c : m.timing_landmark_correct_rate) {
      std::snprintf(line, sizeof line, " %20.2f%%", 100 * c);
      out << line;
    }
    out << "\n";
  }
  out << "\ntargets: geometric >= 99% where greedy < 90%: " << (r.target_geometric ? "PASS" : "FAIL")
      << " (on well-posed scenes: " << (r.target_geometric_unambiguous ? "pass" : "fail") << ")"
      << "; hungarian n=1000 < 100 ms: " << (r.target_hungarian_time ? "PASS" : "FAIL") << "\n";
  out << "best matcher: " << r.best_matcher << "\n";
  return out.str();
}

std::string formatRegistrationBenchJson(const RegistrationBenchReport& r) {
  nlohmann::json j;
  j["seed"] = r.seed;
  j["scenes"] = r.scenes;
  j["lookalike_scenes"] = r.lookalike_scenes;
  j["moved_far_scenes"] = r.moved_far_scenes;
  j["ambiguous_scenes"] = r.ambiguous_scenes;
  j["unambiguous_moved_far_scenes"] = r.unambiguous_moved_far_scenes;
  j["unique_answer"] = r.unique_answer;
  j["rejected_draws"] = r.rejected_draws;
  j["robot_moved_scenes"] = r.robot_moved_scenes;
  j["timing_n"] = r.timing_sizes;
  j["timing_seen"] = r.timing_seen;
  for (const auto& m : r.matchers) {
    nlohmann::json e;
    e["correct_rate"] = m.correct_rate;
    e["correct_rate_lookalike"] = m.correct_rate_lookalike;
    e["correct_rate_moved_far"] = m.correct_rate_moved_far;
    e["landmark_correct_rate"] = m.landmark_correct_rate;
    e["correct_rate_unambiguous"] = m.correct_rate_unambiguous;
    e["correct_rate_lookalike_unambiguous"] = m.correct_rate_lookalike_unambiguous;
    e["correct_rate_ambiguous"] = m.correct_rate_ambiguous;
    e["correct_rate_robot_moved"] = m.correct_rate_robot_moved;
    e["incomplete_scenes"] = m.incomplete_scenes;
    e["one_to_one_violations"] = m.one_to_one_violations;
    e["type_mixing_violations"] = m.type_mixing_violations;
    e["failures"] = m.failures;
    for (std::size_t t = 0; t < r.timing_sizes.size() && t < m.ms_per_call.size(); ++t)
      e["ms_n" + std::to_string(r.timing_sizes[t])] = m.ms_per_call[t];
    for (std::size_t t = 0; t < r.timing_sizes.size() && t < m.wall_ms_per_call.size(); ++t)
      e["wall_ms_n" + std::to_string(r.timing_sizes[t])] = m.wall_ms_per_call[t];
    for (std::size_t t = 0; t < r.timing_sizes.size() && t < m.timing_landmark_correct_rate.size(); ++t)
      e["landmark_correct_rate_n" + std::to_string(r.timing_sizes[t])] = m.timing_landmark_correct_rate[t];
    j[m.matcher] = e;
  }
  j["targets"] = {{"geometric_ge_99_where_greedy_below_90", r.target_geometric},
                  {"geometric_ge_99_where_greedy_below_90_unambiguous", r.target_geometric_unambiguous},
                  {"hungarian_n1000_under_100ms", r.target_hungarian_time}};
  j["best_matcher"] = r.best_matcher;
  j["default_matcher"] = std::string(registration::kDefaultMatcher);
  return j.dump(2);
}

}  // namespace pbd::bench
