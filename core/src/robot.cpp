#include "pbd/core/robot.h"

namespace pbd {

const char* toString(GazeGesture gesture) {
  switch (gesture) {
    case GazeGesture::kNone: return "none";
    case GazeGesture::kNod: return "nod";
    case GazeGesture::kShake: return "shake";
    case GazeGesture::kGlanceRightHand: return "glance_right_hand";
    case GazeGesture::kGlanceLeftHand: return "glance_left_hand";
    case GazeGesture::kLookAtTable: return "look_at_table";
    case GazeGesture::kLookForward: return "look_forward";
  }
  return "none";
}

const char* toString(ExecutionReport::Outcome outcome) {
  switch (outcome) {
    case ExecutionReport::Outcome::kCompleted: return "completed";
    case ExecutionReport::Outcome::kStopped: return "stopped";
    case ExecutionReport::Outcome::kFailed: return "failed";
  }
  return "failed";
}

}  // namespace pbd
