// pbd/core/action_library.h -- the action library: actions stored in an SQLite file.
//
// Contract:
// - One SQLite database file per library, opened in WAL mode with synchronous=FULL
//   so that a committed write survives a crash of the process (and of the machine).
// - Every mutating call is one transaction: a process killed in the middle of a call
//   loses at most that call; every call that returned is durable.
// - The file carries a schema version (table `schema_version`). Opening a file with an
//   older version migrates it in one transaction; a newer version, a file that is not
//   an SQLite database, or one that fails `PRAGMA integrity_check` or lacks pbd's
//   tables is refused with LibraryError and left byte-for-byte untouched. (One
//   exception: a rollback journal left by a process killed inside a transaction is
//   rolled back first, as SQLite itself requires, restoring the last commit.)
// - A missing file is created atomically (built beside it under a temporary name,
//   then linked into place), so a crash while creating never leaves a half-made
//   library. An existing empty (0-byte) file is not a library and is refused.
// - Action names are unique within a library (case-sensitive) and not empty.
// - Every action written passes validateAction; every action read is validated too
//   (a file edited by other tools cannot hand out an invalid action).
// - Errors a user can cause are LibraryError with a message naming the file and the
//   reason; SQLite types never appear in this header.
//
// Schema history (the layouts are spelled out in src/action_library.cpp):
//   1: actions(id, name, created_utc), landmarks, arm_states with joints as text.
//   2: adds actions.modified_utc and a `steps` table (arm states reference their
//      step), stores joints as a float64 BLOB. Migration 1 -> 2 runs at open.
//   3: adds programs and program_items (core/program.h). Migration 2 -> 3 runs at open.
// - A program's items name stored actions; an action a program uses cannot be deleted
//   (LibraryError naming the program) until the program is changed or deleted.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/program.h"

namespace pbd {

class LibraryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LibraryEntry {
  std::int64_t id = 0;
  std::string name;
  std::size_t num_steps = 0;
  std::size_t num_landmarks = 0;
  std::string created_utc;   // ISO 8601, e.g. "2026-12-14T01:44:29Z"
  std::string modified_utc;
};

class ActionLibrary {
 public:
  // The schema version this build writes.
  static constexpr int kSchemaVersion = 5;

  struct OpenOptions {
    // Create the file (and its parent directories) when it does not exist. When
    // false, a missing file is a LibraryError.
    bool create_if_missing = true;
    // Refuse all writes (also skips migration: an older file is then refused).
    // The file is opened with SQLite's read-only flag and is never modified.
    bool read_only = false;
  };

  // Opens (or creates) the library at `path`. Throws LibraryError.
  static ActionLibrary open(const std::string& path, const OpenOptions& options);
  static ActionLibrary open(const std::string& path) { return open(path, OpenOptions{}); }

  ActionLibrary(ActionLibrary&&) noexcept;
  ActionLibrary& operator=(ActionLibrary&&) noexcept;
  ~ActionLibrary();

  const std::string& path() const;
  // The version the file had when opened (before any migration).
  int openedSchemaVersion() const;

  // All actions, ordered by id (creation order).
  std::vector<LibraryEntry> list() const;
  std::optional<Action> load(std::int64_t id) const;
  std::optional<Action> findByName(const std::string& name) const;
  // All actions, ordered by id.
  std::vector<Action> loadAll() const;

  // Stores a new action (its id is ignored) and returns its id. The action must pass
  // validateAction and its name must be new; else LibraryError, nothing stored.
  std::int64_t insert(const Action& action);
  // Stores several new actions in one transaction: all or nothing. Returns the ids.
  std::vector<std::int64_t> insertAll(const std::vector<Action>& actions);
  // Replaces the stored action with the same id (name, landmarks, steps), in one
  // transaction; updates its modified time. LibraryError when there is no such id,
  // the action is invalid or its name belongs to another action.
  void save(const Action& action);
  // False when there is no action with that id.
  bool remove(std::int64_t id);
  // LibraryError when there is no such id or the name is empty or taken.
  void rename(std::int64_t id, const std::string& new_name);
  // Copies an action under a new name; returns the new id. LibraryError as rename.
  std::int64_t duplicate(std::int64_t id, const std::string& new_name);

  // Programs (core/program.h). All programs, ordered by id.
  std::vector<Program> programs() const;
  std::optional<Program> loadProgram(std::int64_t id) const;
  std::optional<Program> findProgramByName(const std::string& name) const;
  // Stores a new program (its id is ignored) and returns its id. It must pass
  // validateProgram, its name must be new among programs and each item's action must be
  // stored; else LibraryError, nothing stored.
  std::int64_t insertProgram(const Program& program);
  // Replaces the stored program with the same id (name and items); LibraryError as insertProgram
  // or when there is no such id.
  void saveProgram(const Program& program);
  // False when there is no program with that id.
  bool removeProgram(std::int64_t id);

 private:
  struct Impl;
  explicit ActionLibrary(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The default library path: $PBD_LIBRARY if set, else $XDG_DATA_HOME/pbd/actions.db,
// else ~/.local/share/pbd/actions.db.
std::string defaultLibraryPath();

// SQLite's `PRAGMA integrity_check` of the library file at `path`, opened read-only (no
// write, no file created): "ok" when the file is sound, SQLite's first finding otherwise,
// "cannot open" when it cannot be opened. For fault tests and a user's own checks.
std::string libraryIntegrity(const std::string& path);

}  // namespace pbd
