// Contact intent from the demonstration (contact_intent.h).
#include "pbd/core/contact_intent.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pbd/core/landmark_extent.h"
#include "pbd/core/option_check.h"

namespace pbd {
namespace {

// Distance from p to the landmark's recorded box (0 inside).
double boxDistance(const Landmark& l, const Eigen::Vector3d& p) {
  const Eigen::Vector3d local = l.pose.inverse(Eigen::Isometry) * p;
  return (local.cwiseAbs() - 0.5 * l.dimensions).cwiseMax(0.0).norm();
}

// Distance from the segment a-b to the box, by the closest of samples every 5 mm along it
// (the box distance is convex along a line, so the sampled minimum is within 2.5 mm).
double segmentBoxDistance(const Landmark& l, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.005)));
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) best = std::min(best, boxDistance(l, a + (b - a) * (static_cast<double>(i) / n)));
  return best;
}

// A point of the hand, tool_offset along the wrist frame's x axis (0: the wrist itself),
// of an arm state at demonstration, in the base frame.
Eigen::Vector3d toolPoint(const Action& action, const ArmState& state, double tool_offset) {
  const Landmark* frame = findLandmark(action, state.frame);
  const Pose absolute = (frame ? frame->pose : Pose::Identity()) * state.pose;
  return absolute * Eigen::Vector3d(tool_offset, 0, 0);
}

// Whether the move of the tool point from `from` to `tool` (wrist at `wrist` at its end)
// pushes `object`: it ends at the object's face (within `within` of its recorded box,
// or inside it, where the pushed object no longer is), coming from farther away, with
// the fingertips leading: the hand's axis (wrist to tool point) not turned back against
// the motion (cosine >= -0.25, about 104 degrees: a hand pointing down and moving
// sideways, the shipped pushes, is at 90). A hand sweeping on past an object, or the
// wrist and forearm dragged into it behind the fingertips, is not a push.
bool pushes(const Landmark& object, const Eigen::Vector3d& from, const Eigen::Vector3d& tool, const Eigen::Vector3d& wrist,
            double within) {
  const double end = boxDistance(object, tool);
  const Eigen::Vector3d motion = tool - from, hand = tool - wrist;
  if (motion.norm() < 1e-9 || hand.norm() < 1e-9) return false;
  const bool leading = motion.normalized().dot(hand.normalized()) >= -0.25;
  return end <= within && boxDistance(object, from) > end && leading;
}

// The object landmark nearest the segment a-b within `within`, or nullptr.
const Landmark* nearestObject(const Action& action, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double within) {
  const Landmark* best = nullptr;
  double best_d = within;
  for (const auto& l : action.landmarks) {
    if (l.type != LandmarkType::kObject) continue;
    if (const double d = segmentBoxDistance(l, a, b); d <= best_d) best_d = d, best = &l;
  }
  return best;
}

// Whether the object stands on the table: its box's bottom within `within` of the lowest
// bottom of the action's objects (the table top as the demonstration saw it; an object
// standing on another one is higher by the other's height).
double tableHeight(const Action& action) {
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& l : action.landmarks)
    if (l.type == LandmarkType::kObject) lowest = std::min(lowest, verticalExtent(l).bottom);
  return lowest;
}

bool standsOnTable(const Action& action, const Landmark& object, double within) {
  return verticalExtent(object).bottom <= tableHeight(action) + within;
}

// Whether a release of `held` at tool point `tool` puts it down on the table: the tool
// point no higher above the table than the object is tall (the object's recorded box is
// where it stood before, not where it is put down).
bool putsDownOnTable(const Action& action, const Landmark& held, const Eigen::Vector3d& tool, double within) {
  return tool.z() <= tableHeight(action) + held.dimensions.z() + within;
}

void add(std::vector<std::string>* names, const std::string& name) {
  if (std::find(names->begin(), names->end(), name) == names->end()) names->push_back(name);
}

// One arm's derived contacts, step by step (edits not applied).
void deriveArm(const Action& action, Arm arm, const ContactIntentOptions& options, StepContacts* out) {
  const std::size_t a = static_cast<std::size_t>(arm);
  bool holding = false;
  const Landmark* held = nullptr;  // the object grasped, while holding
  std::string pushing;  // the object pushed by the previous step, "" none
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    const ArmState& state = action.steps[k].arm(arm);
    const ArmState& before = action.steps[k == 0 ? 0 : k - 1].arm(arm);
    const Eigen::Vector3d tool = toolPoint(action, state, options.tool_offset);
    const Eigen::Vector3d from = toolPoint(action, before, options.tool_offset);
    std::vector<std::string>& names = (*out)[k][a];
    const Landmark* frame = findLandmark(action, state.frame);
    const Landmark* at = frame && frame->type == LandmarkType::kObject
                             ? frame
                             : nearestObject(action, tool, tool, options.contact_distance);
    // The first step closed at an object is its grasp: the robot starts with the gripper
    // open (a GUI demonstration whose approach step was deleted closes at step 1). At the
    // object means the tool point within the contact distance of its box, not merely a
    // step stored relative to it: task 12 closes the hand at the start pose, 30 cm from the
    // lunchbox its step is relative to, before pushing the lid.
    const bool first_grasp = k == 0 && state.gripper == GripperState::kClosed && at &&
                             boxDistance(*at, tool) <= options.contact_distance;
    const bool changes = (k > 0 && state.gripper != before.gripper) || first_grasp;
    if (changes) {  // a grasp or a release
      const Landmark* object = at;
      if (object) add(&names, object->name);
      // A grasp or release low on an object standing on the table brings the fingertips
      // to the table top (task 01's sponge from the top: within the 1 cm margin of it).
      if (object && standsOnTable(action, *object, options.contact_distance)) add(&names, kTableContact);
      // A release of the held object onto the table (task 01's sponge put down).
      if (state.gripper == GripperState::kOpen && held) {
        add(&names, held->name);
        if (putsDownOnTable(action, *held, tool, options.contact_distance)) add(&names, kTableContact);
      }
      // The step before a grasp whose hand already stands at the object (a GUI demonstration
      // saves the pose around the object, then closes): that step may touch it too.
      if (k > 0 && state.gripper == GripperState::kClosed && object &&
          boxDistance(*object, from) <= options.contact_distance)
        add(&(*out)[k - 1][a], object->name);
      holding = state.gripper == GripperState::kClosed && object;
      held = holding ? object : nullptr;
      pushing.clear();
    } else if (!holding) {
      const bool goes_on = !pushing.empty() && std::abs(tool.z() - from.z()) <= options.contact_distance;
      if (!goes_on) pushing.clear();
      if (pushing.empty()) {
        const Landmark* object = nearestObject(action, from, tool, options.contact_distance);
        if (object && pushes(*object, from, tool, toolPoint(action, state, 0.0), options.contact_distance)) {
          pushing = object->name;
          // The push starts at the previous keyframe: the hand stands against the object
          // there, at the push's height just above the table (the push example's fingertips
          // within the 1 cm margin of the table top there), so that step may touch both.
          if (k > 0) {
            add(&(*out)[k - 1][a], pushing);
            add(&(*out)[k - 1][a], kTableContact);
          }
        }
      }
      if (!pushing.empty()) {
        add(&names, pushing);
        add(&names, kTableContact);
      }
    }
  }
}

// Whether the arm's hand at step k stands where step k-1 left it: the tool point within
// 5 mm and the hand turned by less than 3 degrees (a person holding an arm still while
// the other hand closes, or a script saving the same pose twice, moves it less).
bool staysPut(const Action& action, Arm arm, std::size_t k, double tool_offset) {
  const ArmState& now = action.steps[k].arm(arm);
  const ArmState& before = action.steps[k - 1].arm(arm);
  const Landmark* frame_now = findLandmark(action, now.frame);
  const Landmark* frame_before = findLandmark(action, before.frame);
  const Pose a = (frame_before ? frame_before->pose : Pose::Identity()) * before.pose;
  const Pose b = (frame_now ? frame_now->pose : Pose::Identity()) * now.pose;
  const double moved = (b * Eigen::Vector3d(tool_offset, 0, 0) - a * Eigen::Vector3d(tool_offset, 0, 0)).norm();
  const double turned = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  return moved <= 0.005 && turned <= 3.0 * M_PI / 180.0;
}

// A step whose hand stays put keeps what the step before may touch (task 04: the right
// hand holds the tray's rim, fingertips 9 mm above the table, while the left closes on
// the other rim; without this that step of the right arm kept the full margin from the
// table it was allowed to touch one step earlier, at the same place).
void keepWhileStill(const Action& action, const ContactIntentOptions& options, StepContacts* out) {
  for (std::size_t k = 1; k < action.steps.size(); ++k)
    for (Arm arm : kArms) {
      if (!staysPut(action, arm, k, options.tool_offset)) continue;
      const std::size_t a = static_cast<std::size_t>(arm);
      for (const std::string& name : (*out)[k - 1][a]) add(&(*out)[k][a], name);
    }
}

// The person's edited lists win; every list sorted, without repeats.
void applyEdits(const Action& action, StepContacts* out) {
  for (std::size_t k = 0; k < action.steps.size(); ++k)
    for (Arm arm : kArms) {
      std::vector<std::string>& names = (*out)[k][static_cast<std::size_t>(arm)];
      if (const auto& edited = action.steps[k].arm(arm).contacts) names = *edited;
      std::sort(names.begin(), names.end());
      names.erase(std::unique(names.begin(), names.end()), names.end());
    }
}

}  // namespace

bool ContactIntentOptions::IsValid(std::string* error) const {
  if (!std::isfinite(tool_offset)) return optionInvalid(error, "tool_offset must be finite");
  if (!(contact_distance >= 0.0) || !std::isfinite(contact_distance))
    return optionInvalid(error, "contact_distance must be >= 0 and finite");
  return true;
}

StepContacts deriveIntendedContacts(const Action& action, const ContactIntentOptions& options) {
  StepContacts out(action.steps.size());
  for (Arm arm : kArms) deriveArm(action, arm, options, &out);
  keepWhileStill(action, options, &out);
  applyEdits(action, &out);
  return out;
}

std::string describeContacts(const std::vector<std::string>& names) {
  if (names.empty()) return "nothing";
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

}  // namespace pbd
