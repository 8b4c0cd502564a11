// pbd/core/commands.h -- the dialog's command set (paper Tables I and II).
//
// This is the one list of commands: the session engine dispatches on it, the GUI
// draws its buttons from it, and the speech recognizer builds its grammar from the
// phrases. Nothing else may keep a second copy.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace pbd {

enum class Command {
  kTestMicrophone,
  kReleaseRightArm,
  kReleaseLeftArm,
  kHoldRightArm,
  kHoldLeftArm,
  kOpenRightHand,
  kOpenLeftHand,
  kCloseRightHand,
  kCloseLeftHand,
  kCreateNewAction,
  kRecordObjectPoses,
  kSavePose,
  kExecuteAction,
  kStopExecution,
  kDeleteLastPose,
  kDeleteAllPoses,
  kNextAction,
  kPreviousAction,
  // Not in the paper's table; its own code (pr2_pbd) had it: undo the last edit or saved pose.
  kUndo,
  // Beyond the paper (its Sec. VI-B2 names the limit): execute the current action, perceive
  // again and execute it again until it cannot run (core/repeat.h).
  kRepeatActionUntilDone,
  // Beyond the paper (its Sec. VI-A names the limit; pr2_pbd had both): record the arms'
  // path while the person moves them, and save it as one step (core/motion.h).
  kRecordMotion,
  kStopRecordingMotion,
  // Beyond the paper (its Sec. VI-B4 names the limit): execute the current action with the
  // arms switched, mirrored through the robot's sagittal plane (core/mirror.h), on request.
  kExecuteWithOtherArm,
};

struct CommandInfo {
  Command command;
  // The spoken phrase, upper case words separated by single spaces: "RELEASE RIGHT ARM".
  std::string_view phrase;
  // snake_case identifier for the HTTP API and JSON: "release_right_arm".
  std::string_view id;
};

// Every command, in the order above.
const std::vector<CommandInfo>& allCommands();
const CommandInfo& commandInfo(Command command);

// Parses a phrase ("release right arm", "  Release   RIGHT arm ") or an id
// ("release_right_arm"): case-insensitive, any run of spaces or underscores between
// words. nullopt when it is not a command.
std::optional<Command> parseCommand(std::string_view text);

}  // namespace pbd
