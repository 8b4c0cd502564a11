#include "core/library_test_support.h"

#include <cmath>
#include <sstream>

namespace pbd::test {
namespace {

double uniform(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
int uniformInt(std::mt19937& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }

Pose randomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return poseFromPositionQuaternion(
      Eigen::Vector3d(uniform(rng, -1.0, 1.0), uniform(rng, -1.0, 1.0), uniform(rng, 0.0, 1.5)), q);
}

ArmState randomArmState(std::mt19937& rng, const Action& action) {
  ArmState s;
  const int choice = uniformInt(rng, -1, static_cast<int>(action.landmarks.size()) - 1);
  s.frame = choice < 0 ? std::string(kBaseLandmarkName) : action.landmarks[static_cast<std::size_t>(choice)].name;
  s.pose = randomPose(rng);
  s.gripper = uniformInt(rng, 0, 1) ? GripperState::kClosed : GripperState::kOpen;
  if (uniformInt(rng, 0, 1))
    for (int j = 0; j < 7; ++j) s.joints.push_back(uniform(rng, -3.0, 3.0));
  // Relaxed relativity: a quarter of the arm states leave some coordinates free.
  if (uniformInt(rng, 0, 3) == 0) s.free.bits = static_cast<std::uint8_t>(uniformInt(rng, 1, kAllFreeDimensionBits));
  // Recorded motions: a quarter of the others carry 1-8 samples (a path fixes every dimension).
  else if (uniformInt(rng, 0, 3) == 0)
    for (int m = uniformInt(rng, 1, 8); m > 0; --m) s.motion.push_back(randomPose(rng));
  return s;
}

Landmark randomLandmark(std::mt19937& rng, const std::string& name, int max_points) {
  if (uniformInt(rng, 0, 2) == 0) return makeMarkerLandmark(name, randomPose(rng), uniformInt(rng, 0, 586));
  std::vector<Eigen::Vector3f> points(static_cast<std::size_t>(uniformInt(rng, 0, max_points)));
  for (auto& p : points)
    p = Eigen::Vector3f(static_cast<float>(uniform(rng, -0.1, 0.1)), static_cast<float>(uniform(rng, -0.1, 0.1)),
                        static_cast<float>(uniform(rng, 0.0, 0.2)));
  return makeObjectLandmark(name, randomPose(rng),
                            Eigen::Vector3d(uniform(rng, 0.02, 0.4), uniform(rng, 0.02, 0.4), uniform(rng, 0.02, 0.3)),
                            std::move(points));
}

std::string freshLandmarkName(const Action& action, std::mt19937& rng) {
  for (;;) {
    const std::string name = "object " + std::to_string(uniformInt(rng, 1, 99));
    if (!findLandmark(action, name)) return name;
  }
}

}  // namespace

const char* const kSchemaV1 = R"sql(
CREATE TABLE schema_version (version INTEGER NOT NULL);
INSERT INTO schema_version VALUES (1);
CREATE TABLE actions (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE, created_utc TEXT NOT NULL);
CREATE TABLE landmarks (
  action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE, idx INTEGER NOT NULL,
  name TEXT NOT NULL, type TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  width REAL NOT NULL, length REAL NOT NULL, height REAL NOT NULL,
  marker_id INTEGER NOT NULL, points BLOB NOT NULL,
  PRIMARY KEY (action_id, idx), UNIQUE (action_id, name));
CREATE TABLE arm_states (
  action_id INTEGER NOT NULL, step INTEGER NOT NULL, arm TEXT NOT NULL, frame TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  gripper TEXT NOT NULL, joints TEXT NOT NULL,
  PRIMARY KEY (action_id, step, arm));
-- Action 1: a sponge landmark with two model points (float32 LE: 0.5 = 0000003F, 0.25 = 0000803E,
-- 1.0 = 0000803F, -0.5 = 000000BF), two steps.
INSERT INTO actions VALUES (1, 'pick sponge', '2026-01-02T03:04:05Z');
INSERT INTO landmarks VALUES (1, 0, 'sponge', 'object', 0.6, -0.1, 0.7, 0, 0, 0.6, 0.8, 0.09, 0.14, 0.04, -1,
  X'0000003F0000803E0000803F000000BF0000803E0000003F');
INSERT INTO arm_states VALUES (1, 0, 'right', 'sponge', 0, 0, 0.15, 0, 0.6, 0, 0.8, 'open', '0.1 -0.2 1.5 0 0 0 0.25');
INSERT INTO arm_states VALUES (1, 0, 'left', 'base', 0.1, 0.6, 0.9, 0, 0, 0, 1, 'open', '');
INSERT INTO arm_states VALUES (1, 1, 'right', 'sponge', 0, 0, 0.05, 0, 0.6, 0, 0.8, 'closed', '0.1 -0.2 1.4 0 0 0 0.25');
INSERT INTO arm_states VALUES (1, 1, 'left', 'base', 0.1, 0.6, 0.9, 0, 0, 0, 1, 'open', '');
-- Action 3 (id 2 was deleted in that library): marker landmark, one step.
INSERT INTO actions VALUES (3, 'tap tag', '2026-01-03T00:00:00Z');
INSERT INTO landmarks VALUES (3, 0, 'tag 4', 'marker', 1, 0, 0.8, 0, 0, 0, 1, 0, 0, 0, 4, X'');
INSERT INTO arm_states VALUES (3, 0, 'right', 'tag 4', -0.1, 0, 0, 0, 0, 0, 1, 'closed', '1e-3');
INSERT INTO arm_states VALUES (3, 0, 'left', 'base', 0.2, 0.5, 1.0, 0, 0, 0, 1, 'closed', '');
)sql";

Action randomAction(std::mt19937& rng, const std::string& name, int max_points) {
  Action a;
  a.name = name;
  const int num_landmarks = uniformInt(rng, 0, 3);
  for (int i = 0; i < num_landmarks; ++i) a.landmarks.push_back(randomLandmark(rng, freshLandmarkName(a, rng), max_points));
  const int num_steps = uniformInt(rng, 1, 6);
  for (int i = 0; i < num_steps; ++i) {
    Step s;
    for (Arm arm : kArms) s.arm(arm) = randomArmState(rng, a);
    a.steps.push_back(std::move(s));
  }
  return a;
}

Action randomlyEdited(Action a, std::mt19937& rng) {
  const int edits = uniformInt(rng, 1, 3);
  for (int e = 0; e < edits; ++e) {
    const Arm arm = uniformInt(rng, 0, 1) ? Arm::kLeft : Arm::kRight;
    const std::size_t k = a.steps.empty() ? 0 : static_cast<std::size_t>(uniformInt(rng, 0, static_cast<int>(a.steps.size()) - 1));
    switch (uniformInt(rng, 0, 5)) {
      case 0:
        if (!a.steps.empty()) a.steps[k].arm(arm).pose = randomPose(rng);
        break;
      case 1:
        if (!a.steps.empty()) {
          auto& g = a.steps[k].arm(arm).gripper;
          g = g == GripperState::kOpen ? GripperState::kClosed : GripperState::kOpen;
        }
        break;
      case 2:
        if (!a.steps.empty()) a.steps[k].arm(arm) = randomArmState(rng, a);
        break;
      case 3:
        if (a.steps.size() > 1) a.steps.erase(a.steps.begin() + static_cast<std::ptrdiff_t>(k));
        break;
      case 4: {
        Step s;
        for (Arm x : kArms) s.arm(x) = randomArmState(rng, a);
        a.steps.push_back(std::move(s));
        break;
      }
      default:
        if (a.landmarks.size() < 5) a.landmarks.push_back(randomLandmark(rng, freshLandmarkName(a, rng), 64));
        break;
    }
  }
  return a;
}

std::string differenceBetween(const Action& a, const Action& b, double tol, bool compare_ids) {
  std::ostringstream d;
  auto poseDiffers = [tol](const Pose& x, const Pose& y) {
    return tol == 0.0 ? x.matrix() != y.matrix() : (x.matrix() - y.matrix()).cwiseAbs().maxCoeff() > tol;
  };
  if (compare_ids && a.id != b.id) return "id " + std::to_string(a.id) + " vs " + std::to_string(b.id);
  if (a.name != b.name) return "name '" + a.name + "' vs '" + b.name + "'";
  if (a.arm_switching != b.arm_switching)
    return std::string("arm switching ") + toString(a.arm_switching) + " vs " + toString(b.arm_switching);
  if (a.landmarks.size() != b.landmarks.size())
    return "number of landmarks " + std::to_string(a.landmarks.size()) + " vs " + std::to_string(b.landmarks.size());
  for (std::size_t i = 0; i < a.landmarks.size(); ++i) {
    const Landmark& x = a.landmarks[i];
    const Landmark& y = b.landmarks[i];
    const std::string w = "landmark " + std::to_string(i) + " ('" + x.name + "'): ";
    if (x.name != y.name) return w + "name vs '" + y.name + "'";
    if (x.type != y.type) return w + "type";
    if (poseDiffers(x.pose, y.pose)) return w + "pose " + formatPose(x.pose) + " vs " + formatPose(y.pose);
    if (x.dimensions != y.dimensions) return w + "dimensions";
    if (x.marker_id != y.marker_id) return w + "marker id";
    if (x.points.size() != y.points.size()) return w + "number of points";
    for (std::size_t p = 0; p < x.points.size(); ++p)
      if (x.points[p] != y.points[p]) return w + "point " + std::to_string(p);
  }
  if (a.steps.size() != b.steps.size())
    return "number of steps " + std::to_string(a.steps.size()) + " vs " + std::to_string(b.steps.size());
  for (std::size_t k = 0; k < a.steps.size(); ++k)
    for (Arm arm : kArms) {
      const ArmState& x = a.steps[k].arm(arm);
      const ArmState& y = b.steps[k].arm(arm);
      const std::string w = "step " + std::to_string(k + 1) + ", " + toString(arm) + " arm: ";
      if (x.frame != y.frame) return w + "frame '" + x.frame + "' vs '" + y.frame + "'";
      if (poseDiffers(x.pose, y.pose)) return w + "pose " + formatPose(x.pose) + " vs " + formatPose(y.pose);
      if (x.gripper != y.gripper) return w + "gripper";
      if (x.free != y.free) return w + "free dimensions";
      if (x.joints != y.joints) return w + "joints";
      if (x.contacts != y.contacts) return w + "contacts";
      if (x.motion.size() != y.motion.size())
        return w + "motion samples " + std::to_string(x.motion.size()) + " vs " + std::to_string(y.motion.size());
      for (std::size_t m = 0; m < x.motion.size(); ++m)
        if (poseDiffers(x.motion[m], y.motion[m])) return w + "motion sample " + std::to_string(m + 1);
    }
  return "";
}

}  // namespace pbd::test
