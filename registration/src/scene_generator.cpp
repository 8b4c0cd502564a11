#include "pbd/registration/scene_generator.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>

#include "pbd/registration/registration.h"

namespace pbd::registration {
namespace {

constexpr double kTableHeight = 0.75;
constexpr double kPi = 3.14159265358979323846;
// Boxes closer than this on every edge are twins even without measurement noise.
constexpr double kMinDistinctSize = 0.001;

struct Table {
  double x0, x1, y0, y1;
};

}  // namespace

namespace {

// Edge lengths in increasing order: a box turned by 90 degrees is the same box.
Eigen::Vector3d sortedSize(Eigen::Vector3d v) {
  std::sort(v.data(), v.data() + 3);
  return v;
}

// One draw of a scene from `rng` (generateScene rejects ill-posed draws).
Scene drawScene(const SceneOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto uniform = [&](double a, double b) { return a + (b - a) * unit(rng); };
  auto randint = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };

  const int n = std::max(1, o.action_landmarks);
  const int n_markers = std::clamp(o.markers, 0, n - 1);
  const int n_objects = n - n_markers;
  const int n_distractors = std::max(0, o.distractors);
  const int total = n + n_distractors;
  // A table in front of the robot, square-ish, sized for the object count.
  const double side = std::sqrt(std::max(1.0, static_cast<double>(total)) * o.area_per_object);
  const Table table{0.45, 0.45 + side, -side / 2.0, side / 2.0};

  // Free positions by rejection sampling (with a bounded number of tries: a dense table
  // falls back to accepting the last sample).
  std::vector<Eigen::Vector2d> occupied;
  auto freeSpot = [&](const std::vector<Eigen::Vector2d>& taken, const Eigen::Vector2d* far_from, double far) {
    Eigen::Vector2d p;
    for (int attempt = 0; attempt < 200; ++attempt) {
      p = {uniform(table.x0, table.x1), uniform(table.y0, table.y1)};
      bool ok = !far_from || (p - *far_from).norm() >= far;
      for (const auto& q : taken)
        if ((p - q).norm() < o.min_spacing) ok = false;
      if (ok) break;
    }
    return p;
  };
  auto randomSize = [&]() {
    return Eigen::Vector3d(uniform(0.04, 0.30), uniform(0.04, 0.30), uniform(0.03, 0.30));
  };
  auto measured = [&](const Eigen::Vector3d& size) {
    Eigen::Vector3d d = size;
    for (int k = 0; k < 3; ++k) d[k] = std::max(0.005, d[k] + o.size_noise * gauss(rng));
    return d;
  };

  // True sizes of the action objects, with look-alike groups.
  std::vector<Eigen::Vector3d> size(static_cast<std::size_t>(n_objects));
  for (auto& s : size) s = randomSize();
  std::vector<int> twin_count(static_cast<std::size_t>(n_objects), 1);
  if (o.lookalikes && n_objects >= 2) {
    const int groups = n_objects >= 5 ? randint(1, 2) : 1;
    std::vector<int> order(static_cast<std::size_t>(n_objects));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    std::size_t next = 0;
    for (int g = 0; g < groups && next + 2 <= order.size(); ++g) {
      const int members = std::min<int>(randint(2, 3), static_cast<int>(order.size() - next));
      const auto leader = static_cast<std::size_t>(order[next]);
      for (int k = 0; k < members; ++k) {
        const auto idx = static_cast<std::size_t>(order[next + static_cast<std::size_t>(k)]);
        size[idx] = size[leader];
        twin_count[idx] = members;
      }
      next += static_cast<std::size_t>(members);
    }
  }

  Scene scene;
  struct Placed {
    Landmark demo, now;
    bool is_action;
    int action_index;
  };
  std::vector<Placed> placed;
  // Action objects and markers at demonstration.
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d xy = freeSpot(occupied, nullptr, 0.0);
    occupied.push_back(xy);
    const double yaw = uniform(-kPi, kPi);
    Placed p;
    p.is_action = true;
    p.action_index = i;
    if (i < n_objects) {
      const Eigen::Vector3d s = size[static_cast<std::size_t>(i)];
      p.demo = makeObjectLandmark("object " + std::to_string(i), makePose(xy.x(), xy.y(), kTableHeight + s.z() / 2, 0, 0, yaw), measured(s));
      p.now = p.demo;
      p.now.dimensions = size[static_cast<std::size_t>(i)];  // replaced by a measurement below
    } else {
      const int id = 10 + (i - n_objects);
      p.demo = makeMarkerLandmark("marker " + std::to_string(id), makePose(xy.x(), xy.y(), kTableHeight + 0.001, 0, 0, yaw), id);
      p.now = p.demo;
    }
    placed.push_back(std::move(p));
  }
  // Between demonstration and execution: put back a few cm off, maybe turned; maybe
  // one object moved far.
  int moved = -1;
  if (n_objects >= 1 && unit(rng) < o.moved_far_probability) {
    moved = randint(0, n_objects - 1);
    scene.has_moved_far = true;
  }
  std::vector<Eigen::Vector2d> occupied_now;
  for (auto& p : placed) {
    const Eigen::Vector3d demo_xyz = p.demo.pose.translation();
    Eigen::Vector2d xy = demo_xyz.head<2>();
    double yaw = std::atan2(p.demo.pose.linear()(1, 0), p.demo.pose.linear()(0, 0));
    const bool is_object = p.now.type == LandmarkType::kObject;
    if (p.action_index == moved) {
      const Eigen::Vector2d from = xy;
      xy = freeSpot(occupied_now, &from, 0.2);
      yaw = uniform(-kPi, kPi);
    } else if (is_object) {
      xy += o.placement_noise * Eigen::Vector2d(gauss(rng), gauss(rng));
      yaw += 0.3 * gauss(rng);
    }
    occupied_now.push_back(xy);
    if (is_object) {
      Eigen::Vector3d d = measured(p.now.dimensions);
      if (unit(rng) < o.turned_probability) std::swap(d.x(), d.y());
      p.now.dimensions = d;
    }
    p.now.pose = makePose(xy.x(), xy.y(), demo_xyz.z(), 0, 0, yaw);
  }
  // Distractors: on the table now only; some copy an action object's size.
  bool distractor_twin = false;
  for (int k = 0; k < n_distractors; ++k) {
    Eigen::Vector3d s = randomSize();
    if (o.lookalikes && n_objects >= 1 && unit(rng) < o.lookalike_distractor_probability) {
      const int copied = randint(0, n_objects - 1);
      s = size[static_cast<std::size_t>(copied)];
      distractor_twin = true;
    }
    // The object that moved far is explained by no geometry: only its size can tell its
    // true partner from a distractor. A distractor whose every (sorted) edge is within
    // the size margin of the moved object's true edges is one nothing seen can tell apart
    // from it (an exact twin, or a box that differs by less than the measurement noise).
    if (moved >= 0 &&
        (sortedSize(s) - sortedSize(size[static_cast<std::size_t>(moved)])).cwiseAbs().maxCoeff() <
            std::max(kMinDistinctSize, o.distinct_size_margin_sigmas * std::sqrt(2.0) * o.size_noise))
      scene.ambiguous = true;
    const Eigen::Vector2d xy = freeSpot(occupied_now, nullptr, 0.0);
    occupied_now.push_back(xy);
    Placed p;
    p.is_action = false;
    p.action_index = -1;
    Eigen::Vector3d d = measured(s);
    if (unit(rng) < o.turned_probability) std::swap(d.x(), d.y());
    p.now = makeObjectLandmark("", makePose(xy.x(), xy.y(), kTableHeight + s.z() / 2, 0, 0, uniform(-kPi, kPi)), d);
    placed.push_back(std::move(p));
  }
  scene.has_lookalikes = distractor_twin || std::any_of(twin_count.begin(), twin_count.end(), [](int c) { return c > 1; });

  if (o.robot_moved) {
    const double yaw = uniform(-0.5, 0.5);
    const double r = uniform(0.0, 0.3), a = uniform(-kPi, kPi);
    const Pose motion = makePose(r * std::cos(a), r * std::sin(a), 0, 0, 0, yaw);
    for (auto& p : placed) p.now.pose = motion * p.now.pose;
  }

  // Perception reports the scene in no particular order.
  std::vector<int> order(placed.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  scene.truth.assign(static_cast<std::size_t>(n), -1);
  for (std::size_t k = 0; k < order.size(); ++k) {
    Placed& p = placed[static_cast<std::size_t>(order[k])];
    Landmark l = p.now;
    l.name = "seen " + std::to_string(k);
    if (p.is_action) scene.truth[static_cast<std::size_t>(p.action_index)] = static_cast<int>(k);
    scene.seen.push_back(std::move(l));
  }
  for (const auto& p : placed)
    if (p.is_action) scene.action.push_back(p.demo);
  return scene;
}

}  // namespace

Scene generateScene(const SceneOptions& o, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scene scene = drawScene(o, rng);
  int rejected = 0;
  // Bounded: with the defaults a draw is ill-posed with probability well under 1/2, so
  // 1000 draws all failing means the options leave no well-posed scene (e.g. every
  // distractor forced to copy the one action object); the last draw is returned marked.
  while (o.unique_answer && scene.ambiguous && rejected < 1000) {
    ++rejected;
    scene = drawScene(o, rng);
  }
  scene.rejected_draws = rejected;
  return scene;
}

SceneScore scoreAssignment(const Scene& scene, const RegistrationResult& result) {
  SceneScore score;
  score.total = static_cast<int>(scene.truth.size());
  for (const LandmarkPair& p : result.pairs)
    if (p.action_index < scene.truth.size() && p.seen_index != RegistrationResult::kImpliedBase &&
        static_cast<int>(p.seen_index) == scene.truth[p.action_index])
      ++score.correct;
  return score;
}

}  // namespace pbd::registration
