#include "pbd/core/confirmation.h"

#include <cctype>

namespace pbd {

const char* toString(Answer answer) { return answer == Answer::kYes ? "yes" : "no"; }

std::optional<Answer> parseAnswer(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  std::string word(text);
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (word == "yes") return Answer::kYes;
  if (word == "no") return Answer::kNo;
  return std::nullopt;
}

bool asksBack(Command command) {
  return command == Command::kExecuteAction || command == Command::kRepeatActionUntilDone ||
         command == Command::kExecuteWithOtherArm ||
         command == Command::kDeleteLastPose || command == Command::kDeleteAllPoses;
}

std::string questionFor(Command command) {
  std::string phrase(commandInfo(command).phrase);
  for (char& c : phrase) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return "Did you say " + phrase + "?";
}

Confirmation::Decision Confirmation::spoken(Command command, bool uncertain) {
  pending_.reset();
  if (command != Command::kStopExecution && (uncertain || asksBack(command))) {
    pending_ = command;
    return {Decision::Kind::kAsk, command};
  }
  return {Decision::Kind::kCarryOut, command};
}

Confirmation::Decision Confirmation::answer(Answer answer) {
  if (!pending_) return {};
  const Command command = *pending_;
  pending_.reset();
  return {answer == Answer::kYes ? Decision::Kind::kCarryOut : Decision::Kind::kCancel, command};
}

Confirmation::Decision Confirmation::expire() {
  if (!pending_) return {};
  const Command command = *pending_;
  pending_.reset();
  return {Decision::Kind::kCancel, command};
}

}  // namespace pbd
