// pbd/core/history.h -- undo and redo of edits to one action.
//
// Snapshots, not inverse operations: every change is applied to a copy, and the
// previous state is kept. An action is a few kilobytes (object model points are
// the bulk) so a bounded stack of snapshots is cheap, and undo can never drift from
// what the edit did.
#pragma once

#include <cstddef>
#include <deque>
#include <functional>
#include <optional>
#include <string>

#include "pbd/core/action.h"
#include "pbd/core/status.h"

namespace pbd {

class EditHistory {
 public:
  // Keeps at most `max_depth` undoable changes (the oldest are forgotten).
  explicit EditHistory(std::size_t max_depth = 200);

  // Applies `change` to a copy of `action`; when it succeeds, replaces `action` by the
  // copy, remembers the old state under `description` and clears the redo stack.
  // When it fails, `action` is untouched and the history too.
  Status apply(Action& action, const std::string& description,
               const std::function<Status(Action&)>& change);

  // Restores the state before the last change; returns its description, or nullopt
  // (and leaves `action` alone) when there is nothing to undo.
  std::optional<std::string> undo(Action& action);
  // Re-applies the last undone change; nullopt when there is nothing to redo.
  std::optional<std::string> redo(Action& action);

  bool canUndo() const { return !undo_.empty(); }
  bool canRedo() const { return !redo_.empty(); }
  std::size_t undoDepth() const { return undo_.size(); }
  void clear();

 private:
  struct Entry {
    std::string description;
    Action state;  // the action before (undo stack) or after (redo stack) the change
  };
  std::size_t max_depth_;
  std::deque<Entry> undo_;
  std::deque<Entry> redo_;
};

}  // namespace pbd
