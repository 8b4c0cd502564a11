#include "pbd/core/history.h"

#include <utility>

namespace pbd {

EditHistory::EditHistory(std::size_t max_depth) : max_depth_(max_depth == 0 ? 1 : max_depth) {}

Status EditHistory::apply(Action& action, const std::string& description,
                          const std::function<Status(Action&)>& change) {
  Action copy = action;
  Status status = change(copy);
  if (!status.ok()) return status;
  undo_.push_back({description, std::move(action)});
  if (undo_.size() > max_depth_) undo_.pop_front();
  redo_.clear();
  action = std::move(copy);
  return status;
}

std::optional<std::string> EditHistory::undo(Action& action) {
  if (undo_.empty()) return std::nullopt;
  Entry entry = std::move(undo_.back());
  undo_.pop_back();
  redo_.push_back({entry.description, std::move(action)});
  action = std::move(entry.state);
  return entry.description;
}

std::optional<std::string> EditHistory::redo(Action& action) {
  if (redo_.empty()) return std::nullopt;
  Entry entry = std::move(redo_.back());
  redo_.pop_back();
  undo_.push_back({entry.description, std::move(action)});
  action = std::move(entry.state);
  return entry.description;
}

void EditHistory::clear() {
  undo_.clear();
  redo_.clear();
}

}  // namespace pbd
