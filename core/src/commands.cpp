#include "pbd/core/commands.h"

#include <cctype>
#include <stdexcept>
#include <string>

namespace pbd {

const std::vector<CommandInfo>& allCommands() {
  static const std::vector<CommandInfo> kCommands = {
      {Command::kTestMicrophone, "TEST MICROPHONE", "test_microphone"},
      {Command::kReleaseRightArm, "RELEASE RIGHT ARM", "release_right_arm"},
      {Command::kReleaseLeftArm, "RELEASE LEFT ARM", "release_left_arm"},
      {Command::kHoldRightArm, "HOLD RIGHT ARM", "hold_right_arm"},
      {Command::kHoldLeftArm, "HOLD LEFT ARM", "hold_left_arm"},
      {Command::kOpenRightHand, "OPEN RIGHT HAND", "open_right_hand"},
      {Command::kOpenLeftHand, "OPEN LEFT HAND", "open_left_hand"},
      {Command::kCloseRightHand, "CLOSE RIGHT HAND", "close_right_hand"},
      {Command::kCloseLeftHand, "CLOSE LEFT HAND", "close_left_hand"},
      {Command::kCreateNewAction, "CREATE NEW ACTION", "create_new_action"},
      {Command::kRecordObjectPoses, "RECORD OBJECT POSES", "record_object_poses"},
      {Command::kSavePose, "SAVE POSE", "save_pose"},
      {Command::kExecuteAction, "EXECUTE ACTION", "execute_action"},
      {Command::kStopExecution, "STOP EXECUTION", "stop_execution"},
      {Command::kDeleteLastPose, "DELETE LAST POSE", "delete_last_pose"},
      {Command::kDeleteAllPoses, "DELETE ALL POSES", "delete_all_poses"},
      {Command::kNextAction, "NEXT ACTION", "next_action"},
      {Command::kPreviousAction, "PREVIOUS ACTION", "previous_action"},
      {Command::kUndo, "UNDO", "undo"},
      {Command::kRepeatActionUntilDone, "REPEAT ACTION UNTIL DONE", "repeat_action_until_done"},
      {Command::kRecordMotion, "RECORD MOTION", "record_motion"},
      {Command::kStopRecordingMotion, "STOP RECORDING MOTION", "stop_recording_motion"},
      {Command::kExecuteWithOtherArm, "EXECUTE WITH OTHER ARM", "execute_with_other_arm"},
  };
  return kCommands;
}

const CommandInfo& commandInfo(Command command) {
  for (const auto& info : allCommands())
    if (info.command == command) return info;
  throw std::logic_error("command missing from allCommands()");
}

std::optional<Command> parseCommand(std::string_view text) {
  // Normalize: upper case, runs of spaces/underscores/tabs become one space, trimmed.
  std::string normalized;
  bool pending_space = false;
  for (char c : text) {
    if (c == ' ' || c == '_' || c == '\t' || c == '\n' || c == '\r') {
      pending_space = !normalized.empty();
      continue;
    }
    if (pending_space) normalized.push_back(' ');
    pending_space = false;
    normalized.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  }
  for (const auto& info : allCommands())
    if (info.phrase == normalized) return info.command;
  return std::nullopt;
}

}  // namespace pbd
