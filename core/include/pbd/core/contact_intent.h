// pbd/core/contact_intent.h -- per step and arm, what the step may touch.
//
// Every motion keeps the collision margin from everything, except the contact a step
// intends, derived from the demonstration:
// - a grasp (the gripper closes at the step, or is closed at the first step with the tool
//   point at an object: the robot starts open) or a release (it opens): the object of the
//   step's frame, or when the frame is not an object, the object whose recorded box is
//   within contact_distance of the tool point; and the table, when that object stands on
//   it (its recorded box's bottom within contact_distance of the lowest bottom of the
//   action's objects): the fingertips of a grasp low on it reach the table top; the step
//   before a grasp may touch the object too when its tool point is already within
//   contact_distance of the object's box (the hand placed around it, then closed);
// - a push: the gripper does not change, holds nothing, and its tool point moves from the
//   previous step's to this one toward an object's recorded box, ending at its face
//   (within contact_distance, or inside it) with the fingertips leading (the tool point
//   nearer the box than the wrist there): that object and the table. A line that passes
//   the box and ends beyond it is a sweep, not a push, and keeps the margin. A push goes on through the next
//   steps that keep the gripper and stay at the push's height (the tool point within
//   contact_distance of the previous step's height): the object moves with the hand, so
//   its recorded box says nothing about them. The step where a push starts (the previous
//   one) may touch its object and the table too: the hand stands against the object
//   there, at the push's height just above the table (so the approach to it, which
//   ends there, may touch them as well);
// - a step at which the hand stays where the step before left it (tool point within 5 mm,
//   turned less than 3 degrees; the other hand closing, a pose saved twice): whatever the
//   step before may touch.
// Names are the action's landmark names and kTableContact. The executor lets only the
// hand (the links after the wrist's last joint) touch the table, never the rest of the arm. An arm state whose contacts
// were edited (ArmState::contacts set) keeps its list.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "pbd/core/action.h"

namespace pbd {

// The table the objects stand on, in a step's contact list.
inline constexpr const char* kTableContact = "table";

struct ContactIntentOptions {
  // The tool point (between the fingertips) along the wrist frame's x axis, m. Default
  // 0.18, the PR2's (sim/world_simulation.h kPr2ToolOffset).
  double tool_offset = 0.18;
  // How near an object's box the tool point (or its line to the step) comes to touch
  // it, m. Default 0.03: a PR2 fingertip is 1.2 cm in radius, and a demonstrated grasp
  // or push stops within a centimetre or two of the face it meets.
  double contact_distance = 0.03;

  bool IsValid(std::string* error = nullptr) const;
};

// Per step, per arm (0 = right, 1 = left): the names it may touch, sorted, no repeats.
using StepContacts = std::vector<std::array<std::vector<std::string>, 2>>;
StepContacts deriveIntendedContacts(const Action& action, const ContactIntentOptions& options = {});

// "sponge, table" (empty: "nothing").
std::string describeContacts(const std::vector<std::string>& names);

}  // namespace pbd
