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
      if (x.joints != y.joints) return w + "joints";
    }
  return "";
}

}  // namespace pbd::test
