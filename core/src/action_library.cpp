// The action library on SQLite (contract in pbd/core/action_library.h).
//
// Schema version 5 (what this build writes): version 4 and the column of kMigrateV4ToV5
// below (a new file is made as version 2 and migrated, so they cannot differ):
//
//   actions.arm_switching TEXT NOT NULL DEFAULT 'auto'     -- 'auto'|'never'|'always'
//                                                          --   (Action::arm_switching)
//
// Schema version 4: version 3 and the columns of kMigrateV3ToV4 below:
//
//   arm_states.motion BLOB DEFAULT NULL                    -- recorded motion (core/motion.h):
//                                                          --   float64 little-endian px py pz qx qy qz qw
//                                                          --   per sample, relative to the arm state's
//                                                          --   pose; NULL or empty: a keyframe
//
// Schema version 3 (migrated at open): version 2 and the columns and tables of
// kMigrateV2ToV3 below:
//
//   programs(id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE,
//            created_utc, modified_utc)                   -- core/program.h
//   program_items(program_id -> programs.id ON DELETE CASCADE, idx,   -- order in Program::items
//                 action_id -> actions.id, repeat (0|1))  -- an action in a program is not deleted
//   arm_states.free_dims INTEGER NOT NULL DEFAULT 0        -- relaxed relativity: FreeDimensions::bits
//   arm_states.contacts TEXT DEFAULT NULL                  -- safe motion: what a step may touch
//                                                          --   (names by line; NULL: derived)
//
// Schema version 2 (migrated at open):
//
//   schema_version(version INTEGER NOT NULL)              -- exactly one row: 2
//   actions(id INTEGER PRIMARY KEY AUTOINCREMENT,          -- ids are never reused
//           name TEXT NOT NULL UNIQUE, created_utc TEXT NOT NULL, modified_utc TEXT NOT NULL)
//   landmarks(action_id -> actions.id ON DELETE CASCADE, idx,  -- order in Action::landmarks
//             name, type ('object'|'marker'),
//             px, py, pz, qx, qy, qz, qw,                  -- phi in base_link, metres
//             width, length, height,                       -- object box, metres (0 for markers)
//             marker_id,                                   -- -1 for objects
//             points BLOB)                                 -- float32 little-endian x y z per point
//   steps(action_id -> actions.id ON DELETE CASCADE, idx)      -- one row per step
//   arm_states(action_id, step -> steps ON DELETE CASCADE, arm ('right'|'left'),
//              frame, px, py, pz, qx, qy, qz, qw, gripper ('open'|'closed'),
//              joints BLOB)                                -- float64 little-endian, radians
//
// Schema version 1 (older builds; migrated at open):
//
//   schema_version(version INTEGER NOT NULL)              -- one row: 1
//   actions(id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE, created_utc TEXT NOT NULL)
//   landmarks(...)                                          -- as in version 2
//   arm_states(action_id, step, arm, frame, px, py, pz, qx, qy, qz, qw, gripper,
//              joints TEXT NOT NULL,                        -- decimal radians separated by spaces
//              PRIMARY KEY (action_id, step, arm))
//   (no steps table, no modified time)
//
// Opening is done in two phases so that a file we refuse is never written: first a
// read-only connection inspects it (header, integrity_check, tables, version);
// only a file that passed is reopened read-write, migrated (in the journal mode it
// has, so that a failed migration leaves an old rollback-journal file as it was)
// and then switched to WAL. A hot rollback journal (a process died inside a
// transaction on such a file) is rolled back before the inspection.
#include "pbd/core/action_library.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <utility>

namespace pbd {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw LibraryError(path + ": " + reason);
}

// One prepared statement; throws LibraryError (naming the file) on any SQLite error.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& path, const char* sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) raise("cannot prepare a query");
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, std::int64_t v) { return check(sqlite3_bind_int64(stmt_, i, v)); }
  Stmt& bind(int i, int v) { return check(sqlite3_bind_int64(stmt_, i, v)); }
  Stmt& bind(int i, double v) { return check(sqlite3_bind_double(stmt_, i, v)); }
  Stmt& bind(int i, const std::string& v) {
    return check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Stmt& bindNull(int i) { return check(sqlite3_bind_null(stmt_, i)); }
  Stmt& bindBlob(int i, const std::string& bytes) {
    // A zero-length blob must still be a blob, not NULL (the columns are NOT NULL).
    if (bytes.empty()) return check(sqlite3_bind_zeroblob(stmt_, i, 0));
    return check(sqlite3_bind_blob(stmt_, i, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT));
  }

  // True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    raise("query failed");
  }
  void run() {
    while (step()) {
    }
  }
  void reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  std::int64_t i64(int c) const { return sqlite3_column_int64(stmt_, c); }
  double f64(int c) const { return sqlite3_column_double(stmt_, c); }
  int type(int c) const { return sqlite3_column_type(stmt_, c); }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string();
  }
  std::string blob(int c) const {
    const void* p = sqlite3_column_blob(stmt_, c);
    const int n = sqlite3_column_bytes(stmt_, c);
    return p ? std::string(static_cast<const char*>(p), static_cast<std::size_t>(n)) : std::string();
  }

 private:
  Stmt& check(int rc) {
    if (rc != SQLITE_OK) raise("cannot bind a query parameter");
    return *this;
  }
  [[noreturn]] void raise(const char* what) {
    fail(path_, std::string(what) + ": " + sqlite3_errmsg(db_));
  }

  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(sqlite3* db, const std::string& path, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    fail(path, "SQL failed: " + msg);
  }
}

// BEGIN IMMEDIATE ... COMMIT; rolls back when left without commit() (an exception).
// IMMEDIATE takes the write lock up front, so two writers never deadlock upgrading.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& path) : db_(db), path_(path) { exec(db, path, "BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    exec(db_, path_, "COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  bool done_ = false;
};

// --- Little-endian BLOB encodings (independent of the host's byte order). -------------

template <typename UInt>
void putLE(std::string& out, UInt v) {
  for (std::size_t i = 0; i < sizeof(UInt); ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
template <typename UInt>
UInt getLE(const char* p) {
  UInt v = 0;
  for (std::size_t i = 0; i < sizeof(UInt); ++i) v |= static_cast<UInt>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

std::string encodePoints(const std::vector<Eigen::Vector3f>& points) {
  std::string out;
  out.reserve(points.size() * 12);
  for (const auto& p : points)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t bits;
      const float f = p[k];
      std::memcpy(&bits, &f, 4);
      putLE(out, bits);
    }
  return out;
}

bool decodePoints(const std::string& blob, std::vector<Eigen::Vector3f>* points) {
  if (blob.size() % 12 != 0) return false;
  points->resize(blob.size() / 12);
  for (std::size_t i = 0; i < points->size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t bits = getLE<std::uint32_t>(blob.data() + 12 * i + 4 * static_cast<std::size_t>(k));
      float f;
      std::memcpy(&f, &bits, 4);
      (*points)[i][k] = f;
    }
  return true;
}

std::string encodeJoints(const std::vector<double>& joints) {
  std::string out;
  out.reserve(joints.size() * 8);
  for (double q : joints) {
    std::uint64_t bits;
    std::memcpy(&bits, &q, 8);
    putLE(out, bits);
  }
  return out;
}

bool decodeJoints(const std::string& blob, std::vector<double>* joints) {
  if (blob.size() % 8 != 0) return false;
  joints->resize(blob.size() / 8);
  for (std::size_t i = 0; i < joints->size(); ++i) {
    const std::uint64_t bits = getLE<std::uint64_t>(blob.data() + 8 * i);
    std::memcpy(&(*joints)[i], &bits, 8);
  }
  return true;
}

std::string nowUtc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// --- Schema ------------------------------------------------------------------------

constexpr const char* kCreateSchemaV2 = R"sql(
CREATE TABLE schema_version (version INTEGER NOT NULL);
INSERT INTO schema_version (version) VALUES (2);
CREATE TABLE actions (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL UNIQUE CHECK (length(name) > 0),
  created_utc TEXT NOT NULL,
  modified_utc TEXT NOT NULL);
CREATE TABLE landmarks (
  action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE,
  idx INTEGER NOT NULL,
  name TEXT NOT NULL,
  type TEXT NOT NULL CHECK (type IN ('object', 'marker')),
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  width REAL NOT NULL, length REAL NOT NULL, height REAL NOT NULL,
  marker_id INTEGER NOT NULL,
  points BLOB NOT NULL,
  PRIMARY KEY (action_id, idx),
  UNIQUE (action_id, name));
CREATE TABLE steps (
  action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE,
  idx INTEGER NOT NULL,
  PRIMARY KEY (action_id, idx));
CREATE TABLE arm_states (
  action_id INTEGER NOT NULL,
  step INTEGER NOT NULL,
  arm TEXT NOT NULL CHECK (arm IN ('right', 'left')),
  frame TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  gripper TEXT NOT NULL CHECK (gripper IN ('open', 'closed')),
  joints BLOB NOT NULL,
  PRIMARY KEY (action_id, step, arm),
  FOREIGN KEY (action_id, step) REFERENCES steps(action_id, idx) ON DELETE CASCADE);
)sql";

// Version 1 -> 2, run inside the migration transaction. It spells out the v2 tables
// again on purpose rather than reusing the current schema text: a migration must keep
// producing exactly v2 when the current schema moves on to v3 (then v2 -> v3 follows). pbd_joints_blob() is a
// function this file registers on the connection (text radians -> float64 BLOB).
constexpr const char* kMigrateV1ToV2 = R"sql(
ALTER TABLE actions ADD COLUMN modified_utc TEXT NOT NULL DEFAULT '';
UPDATE actions SET modified_utc = created_utc;
CREATE TABLE steps (
  action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE,
  idx INTEGER NOT NULL,
  PRIMARY KEY (action_id, idx));
INSERT INTO steps (action_id, idx) SELECT DISTINCT action_id, step FROM arm_states;
ALTER TABLE arm_states RENAME TO arm_states_v1;
CREATE TABLE arm_states (
  action_id INTEGER NOT NULL,
  step INTEGER NOT NULL,
  arm TEXT NOT NULL CHECK (arm IN ('right', 'left')),
  frame TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  gripper TEXT NOT NULL CHECK (gripper IN ('open', 'closed')),
  joints BLOB NOT NULL,
  PRIMARY KEY (action_id, step, arm),
  FOREIGN KEY (action_id, step) REFERENCES steps(action_id, idx) ON DELETE CASCADE);
INSERT INTO arm_states
  SELECT action_id, step, arm, frame, px, py, pz, qx, qy, qz, qw, gripper, pbd_joints_blob(joints)
  FROM arm_states_v1;
DROP TABLE arm_states_v1;
UPDATE schema_version SET version = 2;
)sql";

// Version 2 -> 3: only ALTER TABLE ... ADD COLUMN ... DEFAULT and CREATE TABLE
// statements, one per line, grouped by the extension that needs them, so that a file of
// version 2 reads as the same actions with every extension off. migrate() sets the
// version afterwards.
constexpr const char* kMigrateV2ToV3 = R"sql(
-- Programs: sequences of actions with repeat flags.
CREATE TABLE programs (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE CHECK (length(name) > 0), created_utc TEXT NOT NULL, modified_utc TEXT NOT NULL);
CREATE TABLE program_items (program_id INTEGER NOT NULL REFERENCES programs(id) ON DELETE CASCADE, idx INTEGER NOT NULL, action_id INTEGER NOT NULL REFERENCES actions(id), repeat INTEGER NOT NULL DEFAULT 0 CHECK (repeat IN (0, 1)), PRIMARY KEY (program_id, idx));
-- Relaxed relativity: the free coordinates of an arm state's pose (FreeDimensions::bits).
ALTER TABLE arm_states ADD COLUMN free_dims INTEGER NOT NULL DEFAULT 0;
-- Safe motion: what a step may touch, landmark names and 'table' separated by newlines; NULL: derived from the demonstration (core/contact_intent.h).
ALTER TABLE arm_states ADD COLUMN contacts TEXT DEFAULT NULL;
)sql";

// Version 3 -> 4, with the same rules as 2 -> 3.
constexpr const char* kMigrateV3ToV4 = R"sql(
-- Recorded motions: the samples of an arm state's path, relative to its pose (core/motion.h); NULL: a keyframe.
ALTER TABLE arm_states ADD COLUMN motion BLOB DEFAULT NULL;
)sql";

// Version 4 -> 5, with the same rules as 2 -> 3. The default is the executor's behaviour
// before the setting existed, so an old file's actions run as they did.
constexpr const char* kMigrateV4ToV5 = R"sql(
-- Arm switching per action (Action::arm_switching): when the executor may run it with the other arm.
ALTER TABLE actions ADD COLUMN arm_switching TEXT NOT NULL DEFAULT 'auto' CHECK (arm_switching IN ('auto', 'never', 'always'));
)sql";

// The motion samples as 7 float64 per pose (position, then the quaternion x y z w).
std::vector<double> flattenMotion(const std::vector<Pose>& motion) {
  std::vector<double> out;
  out.reserve(motion.size() * 7);
  for (const Pose& m : motion) {
    const PositionQuaternion pq = toPositionQuaternion(m);  // as bindPose stores a pose
    for (double v : {pq.position.x(), pq.position.y(), pq.position.z(), pq.orientation.x(), pq.orientation.y(),
                     pq.orientation.z(), pq.orientation.w()})
      out.push_back(v);
  }
  return out;
}

// "a\nb" for {"a", "b"} (landmark names hold no newline: validateAction).
std::string encodeContacts(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : "\n") + n;
  return out;
}

std::vector<std::string> decodeContacts(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// The tables a file of each version must have.
const std::vector<std::string>& requiredTables(int version) {
  static const std::vector<std::string> v1 = {"schema_version", "actions", "landmarks", "arm_states"};
  static const std::vector<std::string> v2 = {"schema_version", "actions", "landmarks", "steps", "arm_states"};
  static const std::vector<std::string> v3 = {"schema_version", "actions",  "landmarks",    "steps",
                                              "arm_states",     "programs", "program_items"};
  return version == 1 ? v1 : version == 2 ? v2 : v3;
}

void jointsTextToBlob(sqlite3_context* ctx, int, sqlite3_value** argv) {
  const unsigned char* raw = sqlite3_value_text(argv[0]);
  const std::string text = raw ? reinterpret_cast<const char*>(raw) : "";
  std::istringstream in(text);
  std::vector<double> joints;
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      const std::string msg = "joints '" + text + "' is not a list of finite numbers";
      sqlite3_result_error(ctx, msg.c_str(), -1);
      return;
    }
    joints.push_back(v);
  }
  const std::string blob = encodeJoints(joints);
  if (blob.empty())
    sqlite3_result_zeroblob(ctx, 0);
  else
    sqlite3_result_blob(ctx, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
}

struct Connection {
  sqlite3* db = nullptr;
  ~Connection() { sqlite3_close_v2(db); }
};

void openConnection(Connection& c, const std::string& path, int flags) {
  // SQLITE_OPEN_NOFOLLOW is not used: a library behind a symlink is legitimate.
  const int rc = sqlite3_open_v2(path.c_str(), &c.db, flags | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = c.db ? sqlite3_errmsg(c.db) : sqlite3_errstr(rc);
    fail(path, "cannot open: " + msg);
  }
  sqlite3_extended_result_codes(c.db, 1);
  // Another process may hold the write lock for a moment (a CLI import while the
  // server saves): wait rather than fail.
  sqlite3_busy_timeout(c.db, 5000);
}

// A rollback journal left by a process that died inside a transaction (an older
// pbd, or a crash during a migration, which runs before the switch to WAL). A
// read-only connection cannot roll it back.
struct HotJournal {};

// Rolls back an interrupted transaction, as any SQLite client opening the file
// read-write would: this restores the file's last committed state.
void rollBackHotJournal(const std::string& path) {
  Connection c;
  openConnection(c, path, SQLITE_OPEN_READWRITE);
  exec(c.db, path, "SELECT count(*) FROM sqlite_master");
}

// Phase 1: inspects an existing file through a read-only connection and returns its
// schema version; refuses (LibraryError) anything that is not a sound pbd library.
int inspect(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(path, std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) fail(path, "not a regular file, not a pbd action library");
  if (st.st_size == 0) fail(path, "the file is empty (0 bytes), not a pbd action library");
  unsigned char header[100] = {};
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot read the file");
    in.read(reinterpret_cast<char*>(header), sizeof header);
    if (in.gcount() < 16 || std::memcmp(header, "SQLite format 3\0", 16) != 0)
      fail(path, "not an SQLite database (bad file header), not a pbd action library");
  }
  if (st.st_size < 512) fail(path, "the file is truncated (" + std::to_string(st.st_size) + " bytes)");
  // The header's page count is trustworthy when its "version-valid-for" matches the
  // change counter. Checked only without a WAL: while one holds frames, the main
  // file may legitimately be shorter (a checkpoint interrupted after writing page 1).
  {
    auto be32 = [&](int at) {
      return (std::uint32_t{header[at]} << 24) | (std::uint32_t{header[at + 1]} << 16) |
             (std::uint32_t{header[at + 2]} << 8) | std::uint32_t{header[at + 3]};
    };
    std::uint64_t page_size = (std::uint32_t{header[16]} << 8) | header[17];
    if (page_size == 1) page_size = 65536;
    const std::uint64_t pages = be32(28);
    // Nor with a rollback journal: a process that died inside a transaction may
    // have written the new page 1 first; SQLite rolls that back below.
    auto nonEmpty = [](const std::string& p) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(p, ec);
      return !ec && size > 0;
    };
    const bool has_side_file = nonEmpty(path + "-wal") || nonEmpty(path + "-journal");
    if (!has_side_file && pages > 0 && be32(24) == be32(92) && page_size * pages > static_cast<std::uint64_t>(st.st_size))
      fail(path, "the file is truncated: its header says " + std::to_string(page_size * pages) + " bytes, it has " +
                     std::to_string(st.st_size));
  }

  Connection c;
  openConnection(c, path, SQLITE_OPEN_READONLY);
  // A damaged file often makes the first query itself fail (SQLITE_NOTADB,
  // SQLITE_CORRUPT) before integrity_check can report anything.
  std::vector<std::string> problems;
  try {
    Stmt check(c.db, path, "PRAGMA integrity_check(20)");
    while (check.step()) problems.push_back(check.text(0));
  } catch (const LibraryError&) {
    if (sqlite3_extended_errcode(c.db) == SQLITE_READONLY_ROLLBACK) throw HotJournal{};
    const int code = sqlite3_errcode(c.db) & 0xFF;
    if (code == SQLITE_NOTADB) fail(path, "not an SQLite database (" + std::string(sqlite3_errmsg(c.db)) + ")");
    if (code == SQLITE_CORRUPT) fail(path, "the file is corrupt (" + std::string(sqlite3_errmsg(c.db)) + ")");
    throw;
  }
  if (problems.empty() || problems.front() != "ok") {
    const std::string first = problems.empty() ? "no result" : problems.front();
    fail(path, "failed the SQLite integrity check: " + first +
                   (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more problems)" : ""));
  }

  std::set<std::string> tables;
  {
    Stmt q(c.db, path, "SELECT name FROM sqlite_master WHERE type = 'table'");
    while (q.step()) tables.insert(q.text(0));
  }
  if (!tables.count("schema_version")) fail(path, "no table 'schema_version': not a pbd action library");
  int version = 0;
  {
    Stmt q(c.db, path, "SELECT version FROM schema_version");
    int rows = 0;
    while (q.step()) {
      ++rows;
      if (q.type(0) != SQLITE_INTEGER) fail(path, "table 'schema_version' holds a non-integer version");
      version = static_cast<int>(q.i64(0));
    }
    if (rows != 1) fail(path, "table 'schema_version' must hold exactly one row, has " + std::to_string(rows));
  }
  if (version > ActionLibrary::kSchemaVersion)
    fail(path, "schema version " + std::to_string(version) + " is newer than this build of pbd supports (" +
                   std::to_string(ActionLibrary::kSchemaVersion) + "); use a newer pbd");
  if (version < 1) fail(path, "invalid schema version " + std::to_string(version));
  for (const auto& t : requiredTables(version))
    if (!tables.count(t))
      fail(path, "missing table '" + t + "' (schema version " + std::to_string(version) +
                     "): not a pbd action library or a damaged one");
  return version;
}

void syncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// Creates a new library at `path` atomically: the schema is written to a temporary
// file in the same directory, made durable, then hard-linked into place. link()
// fails when `path` appeared meanwhile (another process won the race): that file is
// then used as it is.
void createLibraryFile(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.parent_path();
  std::error_code ec;
  if (!dir.empty()) {
    fs::create_directories(dir, ec);
    if (ec) fail(path, "cannot create the directory " + dir.string() + ": " + ec.message());
  }
  std::random_device rd;
  const fs::path tmp =
      dir / ("." + target.filename().string() + ".new-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  const std::string tmp_s = tmp.string();
  auto cleanup = [&] {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) ::unlink((tmp_s + suffix).c_str());
  };
  try {
    Connection c;
    openConnection(c, tmp_s, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    // WAL is a property of the file: set before any table exists.
    {
      Stmt q(c.db, path, "PRAGMA journal_mode = WAL");
      if (!q.step() || q.text(0) != "wal") fail(path, "cannot switch the new library to WAL mode");
    }
    exec(c.db, path, "PRAGMA synchronous = FULL");
    Transaction tx(c.db, path);
    exec(c.db, path, kCreateSchemaV2);
    exec(c.db, path, kMigrateV2ToV3);
    exec(c.db, path, kMigrateV3ToV4);
    exec(c.db, path, kMigrateV4ToV5);
    exec(c.db, path, "UPDATE schema_version SET version = 5");
    tx.commit();
    // Fold the WAL into the main file so that the file linked into place is complete
    // on its own (closing the last connection would do the same; be explicit).
    exec(c.db, path, "PRAGMA wal_checkpoint(TRUNCATE)");
  } catch (...) {
    cleanup();
    throw;
  }
  {
    const int fd = ::open(tmp_s.c_str(), O_RDONLY);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
  }
  if (::link(tmp_s.c_str(), path.c_str()) != 0) {
    const int err = errno;
    if (err != EEXIST) {
      // A file system without hard links: rename (which cannot detect the race).
      if (::rename(tmp_s.c_str(), path.c_str()) != 0) {
        const int err2 = errno;
        cleanup();
        fail(path, std::string("cannot create the library: ") + std::strerror(err2));
      }
    }
  }
  cleanup();
  syncDirectory(dir);
}

}  // namespace

// ---------------------------------------------------------------------------------------

struct ActionLibrary::Impl {
  std::string path;
  Connection conn;
  int opened_version = 0;
  bool read_only = false;

  sqlite3* db() const { return conn.db; }

  // The file the connection opened (st_dev, st_ino), to notice it deleted or replaced.
  dev_t device = 0;
  ino_t inode = 0;

  void requireWritable() const {
    if (read_only) fail(path, "the library was opened read-only");
    // SQLite keeps writing through its open descriptor to a file deleted or renamed away
    // under it, and everything written then is lost when the program ends (unlink(2)):
    // refuse instead, so no change is acknowledged that the library will not hold.
    struct stat now {};
    if (::stat(path.c_str(), &now) != 0)
      fail(path, "the library file was deleted while open (" + std::string(std::strerror(errno)) +
                     "); nothing was written: put it back or restart with another --db");
    if (now.st_dev != device || now.st_ino != inode)
      fail(path, "the library file was replaced by another file while open; nothing was written: restart to use it");
  }

  // Brings a file of an older schema to kSchemaVersion in one transaction.
  void migrate() {
    Transaction tx(db(), path);
    // Re-read inside the write lock: another process may have migrated meanwhile.
    int version = 0;
    {
      Stmt q(db(), path, "SELECT version FROM schema_version");
      if (q.step()) version = static_cast<int>(q.i64(0));
    }
    if (version == 1) {
      if (sqlite3_create_function(db(), "pbd_joints_blob", 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr,
                                  &jointsTextToBlob, nullptr, nullptr) != SQLITE_OK)
        fail(path, "cannot register the migration function");
      try {
        exec(db(), path, kMigrateV1ToV2);
      } catch (const LibraryError& e) {
        fail(path, std::string("migration from schema version 1 to 2 failed, file unchanged: ") + e.what());
      }
      version = 2;
    }
    if (version == 2) {
      try {
        exec(db(), path, kMigrateV2ToV3);
        exec(db(), path, "UPDATE schema_version SET version = 3");
      } catch (const LibraryError& e) {
        fail(path, std::string("migration from schema version 2 to 3 failed, file unchanged: ") + e.what());
      }
      version = 3;
    }
    if (version == 3) {
      try {
        exec(db(), path, kMigrateV3ToV4);
        exec(db(), path, "UPDATE schema_version SET version = 4");
      } catch (const LibraryError& e) {
        fail(path, std::string("migration from schema version 3 to 4 failed, file unchanged: ") + e.what());
      }
      version = 4;
    }
    if (version == 4) {
      try {
        exec(db(), path, kMigrateV4ToV5);
        exec(db(), path, "UPDATE schema_version SET version = 5");
      } catch (const LibraryError& e) {
        fail(path, std::string("migration from schema version 4 to 5 failed, file unchanged: ") + e.what());
      }
      version = 5;
    }
    // The migrated actions must be exactly as sound as freshly written ones.
    Stmt ids(db(), path, "SELECT id FROM actions ORDER BY id");
    while (ids.step()) {
      try {
        loadChecked(ids.i64(0));
      } catch (const LibraryError& e) {
        fail(path, "migration to schema version " + std::to_string(ActionLibrary::kSchemaVersion) +
                       " refused, file unchanged: " + e.what());
      }
    }
    tx.commit();
  }

  bool exists(std::int64_t id) const {
    Stmt q(db(), path, "SELECT 1 FROM actions WHERE id = ?");
    q.bind(1, id);
    return q.step();
  }

  // The id of the action called `name`, 0 when none.
  std::int64_t idOfName(const std::string& name) const {
    Stmt q(db(), path, "SELECT id FROM actions WHERE name = ?");
    q.bind(1, name);
    return q.step() ? q.i64(0) : 0;
  }

  void checkNewName(const std::string& name, std::int64_t except_id) const {
    if (name.empty()) fail(path, "an action name must not be empty");
    const std::int64_t other = idOfName(name);
    if (other != 0 && other != except_id)
      fail(path, "an action named '" + name + "' already exists (id " + std::to_string(other) + ")");
  }

  void checkValid(const Action& action) const {
    const Status s = validateAction(action);
    if (!s.ok()) fail(path, "action '" + action.name + "' is invalid: " + s.message());
  }

  static void bindPose(Stmt& q, int first, const Pose& pose) {
    const PositionQuaternion pq = toPositionQuaternion(pose);
    q.bind(first + 0, pq.position.x()).bind(first + 1, pq.position.y()).bind(first + 2, pq.position.z());
    q.bind(first + 3, pq.orientation.x()).bind(first + 4, pq.orientation.y());
    q.bind(first + 5, pq.orientation.z()).bind(first + 6, pq.orientation.w());
  }

  // Writes the landmarks and steps of action `id` (its old ones must be gone).
  void writeContents(std::int64_t id, const Action& action) {
    {
      Stmt q(db(), path,
             "INSERT INTO landmarks (action_id, idx, name, type, px, py, pz, qx, qy, qz, qw, width, length, height, "
             "marker_id, points) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
      for (std::size_t i = 0; i < action.landmarks.size(); ++i) {
        const Landmark& l = action.landmarks[i];
        q.reset();
        q.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, l.name).bind(4, std::string(toString(l.type)));
        bindPose(q, 5, l.pose);
        q.bind(12, l.dimensions.x()).bind(13, l.dimensions.y()).bind(14, l.dimensions.z());
        q.bind(15, l.marker_id).bindBlob(16, encodePoints(l.points));
        q.run();
      }
    }
    Stmt step_q(db(), path, "INSERT INTO steps (action_id, idx) VALUES (?, ?)");
    Stmt arm_q(db(), path,
               "INSERT INTO arm_states (action_id, step, arm, frame, px, py, pz, qx, qy, qz, qw, gripper, joints, "
               "free_dims, contacts, motion) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < action.steps.size(); ++i) {
      step_q.reset();
      step_q.bind(1, id).bind(2, static_cast<std::int64_t>(i));
      step_q.run();
      for (Arm arm : kArms) {
        const ArmState& s = action.steps[i].arm(arm);
        arm_q.reset();
        arm_q.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, std::string(toString(arm))).bind(4, s.frame);
        bindPose(arm_q, 5, s.pose);
        arm_q.bind(12, std::string(toString(s.gripper))).bindBlob(13, encodeJoints(s.joints));
        arm_q.bind(14, static_cast<std::int64_t>(s.free.bits));
        if (s.contacts) arm_q.bind(15, encodeContacts(*s.contacts));
        else arm_q.bindNull(15);
        if (!s.motion.empty()) arm_q.bindBlob(16, encodeJoints(flattenMotion(s.motion)));
        else arm_q.bindNull(16);
        arm_q.run();
      }
    }
  }

  void deleteContents(std::int64_t id) {
    // Explicit deletes rather than relying on the cascade alone: also correct on a
    // connection where foreign keys were left off.
    for (const char* sql : {"DELETE FROM arm_states WHERE action_id = ?", "DELETE FROM steps WHERE action_id = ?",
                            "DELETE FROM landmarks WHERE action_id = ?"}) {
      Stmt q(db(), path, sql);
      q.bind(1, id);
      q.run();
    }
  }

  std::int64_t insertOne(const Action& action) {
    checkValid(action);
    checkNewName(action.name, 0);
    const std::string now = nowUtc();
    Stmt q(db(), path, "INSERT INTO actions (name, created_utc, modified_utc, arm_switching) VALUES (?, ?, ?, ?)");
    q.bind(1, action.name).bind(2, now).bind(3, now).bind(4, std::string(toString(action.arm_switching)));
    q.run();
    const std::int64_t id = sqlite3_last_insert_rowid(db());
    writeContents(id, action);
    return id;
  }

  Pose readPose(const Stmt& q, int first, const std::string& where) const {
    const Eigen::Vector3d p(q.f64(first), q.f64(first + 1), q.f64(first + 2));
    const Eigen::Quaterniond o(q.f64(first + 6), q.f64(first + 3), q.f64(first + 4), q.f64(first + 5));
    if (!p.allFinite() || !isValidQuaternion(o, 1e-6))
      fail(path, where + ": stored pose is not finite or its quaternion is not unit length");
    return poseFromPositionQuaternion(p, o);
  }

  // The motion BLOB (flattenMotion's layout) as poses.
  std::vector<Pose> readMotion(const std::string& blob, const std::string& where) const {
    std::vector<double> v;
    if (!decodeJoints(blob, &v) || v.size() % 7 != 0)
      fail(path, where + ": motion BLOB size is not a multiple of 56 (7 float64 per sample)");
    std::vector<Pose> motion;
    for (std::size_t i = 0; i < v.size(); i += 7) {
      const Eigen::Vector3d p(v[i], v[i + 1], v[i + 2]);
      const Eigen::Quaterniond o(v[i + 6], v[i + 3], v[i + 4], v[i + 5]);
      if (!p.allFinite() || !isValidQuaternion(o, 1e-6))
        fail(path, where + ": motion sample " + std::to_string(i / 7 + 1) +
                       " is not finite or its quaternion is not unit length");
      motion.push_back(poseFromPositionQuaternion(p, o));
    }
    return motion;
  }

  // Loads action `id` and checks it; nullopt when there is none; LibraryError when
  // the stored rows do not make a valid action.
  std::optional<Action> loadChecked(std::int64_t id) const {
    Action a;
    {
      Stmt q(db(), path, "SELECT id, name, arm_switching FROM actions WHERE id = ?");
      q.bind(1, id);
      if (!q.step()) return std::nullopt;
      a.id = q.i64(0);
      a.name = q.text(1);
      // The column's CHECK keeps other text out; this guards a file written by other tools.
      const auto setting = armSwitchingSettingFromString(q.text(2));
      if (!setting)
        fail(path, "stored action " + std::to_string(id) + ": arm_switching '" + q.text(2) +
                       "' is not auto, never or always");
      a.arm_switching = *setting;
    }
    const std::string where = "stored action " + std::to_string(id);
    {
      Stmt q(db(), path,
             "SELECT idx, name, type, px, py, pz, qx, qy, qz, qw, width, length, height, marker_id, points "
             "FROM landmarks WHERE action_id = ? ORDER BY idx");
      q.bind(1, id);
      while (q.step()) {
        Landmark l;
        l.name = q.text(1);
        const std::string lw = where + ", landmark '" + l.name + "'";
        if (q.i64(0) != static_cast<std::int64_t>(a.landmarks.size())) fail(path, lw + ": landmark indices have a gap");
        const auto type = landmarkTypeFromString(q.text(2));
        if (!type || *type == LandmarkType::kBase) fail(path, lw + ": unknown type '" + q.text(2) + "'");
        l.type = *type;
        l.pose = readPose(q, 3, lw);
        l.dimensions = Eigen::Vector3d(q.f64(10), q.f64(11), q.f64(12));
        l.marker_id = static_cast<int>(q.i64(13));
        if (!decodePoints(q.blob(14), &l.points)) fail(path, lw + ": points BLOB size is not a multiple of 12");
        a.landmarks.push_back(std::move(l));
      }
    }
    std::size_t num_steps = 0;
    {
      Stmt q(db(), path, "SELECT count(*), coalesce(max(idx), -1) FROM steps WHERE action_id = ?");
      q.bind(1, id);
      q.step();
      num_steps = static_cast<std::size_t>(q.i64(0));
      if (q.i64(1) + 1 != q.i64(0)) fail(path, where + ": step indices have a gap");
    }
    a.steps.resize(num_steps);
    std::vector<std::array<bool, 2>> seen(num_steps, {false, false});
    {
      Stmt q(db(), path,
             "SELECT step, arm, frame, px, py, pz, qx, qy, qz, qw, gripper, joints, free_dims, contacts, motion FROM arm_states "
             "WHERE action_id = ? ORDER BY step");
      q.bind(1, id);
      while (q.step()) {
        const std::int64_t k = q.i64(0);
        const auto arm = armFromString(q.text(1));
        const std::string sw = where + ", step " + std::to_string(k + 1);
        if (k < 0 || static_cast<std::size_t>(k) >= num_steps || !arm) fail(path, sw + ": stray arm state");
        ArmState& s = a.steps[static_cast<std::size_t>(k)].arm(*arm);
        seen[static_cast<std::size_t>(k)][static_cast<std::size_t>(*arm)] = true;
        s.frame = q.text(2);
        s.pose = readPose(q, 3, sw);
        const auto g = gripperStateFromString(q.text(10));
        if (!g) fail(path, sw + ": unknown gripper state '" + q.text(10) + "'");
        s.gripper = *g;
        if (!decodeJoints(q.blob(11), &s.joints)) fail(path, sw + ": joints BLOB size is not a multiple of 8");
        const std::int64_t free = q.i64(12);
        if (free < 0 || free > kAllFreeDimensionBits)
          fail(path, sw + ": free_dims " + std::to_string(free) + " is not a mask of the six pose dimensions");
        s.free.bits = static_cast<std::uint8_t>(free);
        if (q.type(13) != SQLITE_NULL) s.contacts = decodeContacts(q.text(13));
        if (q.type(14) != SQLITE_NULL) s.motion = readMotion(q.blob(14), sw);
      }
    }
    for (std::size_t k = 0; k < num_steps; ++k)
      if (!seen[k][0] || !seen[k][1])
        fail(path, where + ", step " + std::to_string(k + 1) + ": an arm state is missing");
    const Status s = validateAction(a);
    if (!s.ok()) fail(path, where + " ('" + a.name + "') is invalid: " + s.message());
    return a;
  }

  // --- Programs (core/program.h) ---

  // The id of the program called `name`, 0 when none.
  std::int64_t programIdOfName(const std::string& name) const {
    Stmt q(db(), path, "SELECT id FROM programs WHERE name = ?");
    q.bind(1, name);
    return q.step() ? q.i64(0) : 0;
  }

  // Valid, its name new among programs (except `except_id`), every action stored.
  void checkProgram(const Program& program, std::int64_t except_id) const {
    if (const Status s = validateProgram(program); !s) fail(path, s.message());
    const std::int64_t other = programIdOfName(program.name);
    if (other != 0 && other != except_id)
      fail(path, "a program named '" + program.name + "' already exists (id " + std::to_string(other) + ")");
    for (std::size_t i = 0; i < program.items.size(); ++i)
      if (!exists(program.items[i].action_id))
        fail(path, "program '" + program.name + "', item " + std::to_string(i + 1) + ": no action with id " +
                       std::to_string(program.items[i].action_id));
  }

  void writeProgramItems(std::int64_t id, const Program& program) {
    Stmt del(db(), path, "DELETE FROM program_items WHERE program_id = ?");
    del.bind(1, id);
    del.run();
    Stmt q(db(), path, "INSERT INTO program_items (program_id, idx, action_id, repeat) VALUES (?, ?, ?, ?)");
    for (std::size_t i = 0; i < program.items.size(); ++i) {
      q.reset();
      q.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, program.items[i].action_id);
      q.bind(4, static_cast<std::int64_t>(program.items[i].repeat ? 1 : 0));
      q.run();
    }
  }

  std::optional<Program> loadProgram(std::int64_t id) const {
    Program p;
    {
      Stmt q(db(), path, "SELECT id, name FROM programs WHERE id = ?");
      q.bind(1, id);
      if (!q.step()) return std::nullopt;
      p.id = q.i64(0);
      p.name = q.text(1);
    }
    Stmt q(db(), path, "SELECT idx, action_id, repeat FROM program_items WHERE program_id = ? ORDER BY idx");
    q.bind(1, id);
    while (q.step()) {
      if (q.i64(0) != static_cast<std::int64_t>(p.items.size()))
        fail(path, "stored program " + std::to_string(id) + ": item indices have a gap");
      p.items.push_back({q.i64(1), q.i64(2) != 0});
    }
    if (const Status s = validateProgram(p); !s) fail(path, "stored program " + std::to_string(id) + ": " + s.message());
    return p;
  }

  // A program that uses action `id`, for the refusal to delete it.
  std::optional<std::string> programUsing(std::int64_t action_id) const {
    Stmt q(db(), path,
           "SELECT p.name FROM programs p JOIN program_items i ON i.program_id = p.id WHERE i.action_id = ? "
           "ORDER BY p.id LIMIT 1");
    q.bind(1, action_id);
    if (q.step()) return q.text(0);
    return std::nullopt;
  }
};

ActionLibrary::ActionLibrary(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ActionLibrary::ActionLibrary(ActionLibrary&&) noexcept = default;
ActionLibrary& ActionLibrary::operator=(ActionLibrary&&) noexcept = default;
ActionLibrary::~ActionLibrary() = default;

ActionLibrary ActionLibrary::open(const std::string& path, const OpenOptions& options) {
  if (path.empty()) throw LibraryError("(empty path): no library file given");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    if (!options.create_if_missing || options.read_only) fail(path, "the library does not exist");
    createLibraryFile(path);
  }
  int version = 0;
  try {
    version = inspect(path);
  } catch (const HotJournal&) {
    if (options.read_only)
      fail(path, "an interrupted transaction must be rolled back first, which a read-only open does not do");
    rollBackHotJournal(path);
    try {
      version = inspect(path);
    } catch (const HotJournal&) {
      fail(path, "cannot roll back the interrupted transaction in " + path + "-journal");
    }
  }
  if (options.read_only && version < kSchemaVersion)
    fail(path, "schema version " + std::to_string(version) + " needs migrating to " + std::to_string(kSchemaVersion) +
                   ", which a read-only open does not do");

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->opened_version = version;
  impl->read_only = options.read_only;
  openConnection(impl->conn, path, options.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE);
  struct stat opened {};
  if (::stat(path.c_str(), &opened) != 0) fail(path, std::string("cannot stat the library: ") + std::strerror(errno));
  impl->device = opened.st_dev;
  impl->inode = opened.st_ino;
  exec(impl->db(), path, "PRAGMA foreign_keys = ON");
  if (options.read_only) {
    exec(impl->db(), path, "PRAGMA query_only = ON");
  } else {
    exec(impl->db(), path, "PRAGMA synchronous = FULL");
    // Migrate before switching to WAL: an old file may still use a rollback journal,
    // and a migration that fails then leaves it exactly as it was.
    if (version < kSchemaVersion) impl->migrate();
    Stmt q(impl->db(), path, "PRAGMA journal_mode = WAL");
    if (!q.step() || q.text(0) != "wal") fail(path, "cannot switch the library to WAL mode");
  }
  return ActionLibrary(std::move(impl));
}

const std::string& ActionLibrary::path() const { return impl_->path; }
int ActionLibrary::openedSchemaVersion() const { return impl_->opened_version; }

std::vector<LibraryEntry> ActionLibrary::list() const {
  Stmt q(impl_->db(), impl_->path,
         "SELECT a.id, a.name, (SELECT count(*) FROM steps s WHERE s.action_id = a.id), "
         "(SELECT count(*) FROM landmarks l WHERE l.action_id = a.id), a.created_utc, a.modified_utc "
         "FROM actions a ORDER BY a.id");
  std::vector<LibraryEntry> out;
  while (q.step()) {
    LibraryEntry e;
    e.id = q.i64(0);
    e.name = q.text(1);
    e.num_steps = static_cast<std::size_t>(q.i64(2));
    e.num_landmarks = static_cast<std::size_t>(q.i64(3));
    e.created_utc = q.text(4);
    e.modified_utc = q.text(5);
    out.push_back(std::move(e));
  }
  return out;
}

std::optional<Action> ActionLibrary::load(std::int64_t id) const { return impl_->loadChecked(id); }

std::optional<Action> ActionLibrary::findByName(const std::string& name) const {
  const std::int64_t id = impl_->idOfName(name);
  if (id == 0) return std::nullopt;
  return impl_->loadChecked(id);
}

std::vector<Action> ActionLibrary::loadAll() const {
  // One read transaction: a consistent snapshot even while another process writes.
  exec(impl_->db(), impl_->path, "BEGIN");
  std::vector<Action> out;
  try {
    Stmt q(impl_->db(), impl_->path, "SELECT id FROM actions ORDER BY id");
    while (q.step())
      if (auto a = impl_->loadChecked(q.i64(0))) out.push_back(std::move(*a));
  } catch (...) {
    sqlite3_exec(impl_->db(), "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  exec(impl_->db(), impl_->path, "COMMIT");
  return out;
}

std::int64_t ActionLibrary::insert(const Action& action) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  const std::int64_t id = impl_->insertOne(action);
  tx.commit();
  return id;
}

std::vector<std::int64_t> ActionLibrary::insertAll(const std::vector<Action>& actions) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  std::vector<std::int64_t> ids;
  for (const Action& a : actions) ids.push_back(impl_->insertOne(a));
  tx.commit();
  return ids;
}

void ActionLibrary::save(const Action& action) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  if (!impl_->exists(action.id)) fail(impl_->path, "no action with id " + std::to_string(action.id) + " to save");
  impl_->checkValid(action);
  impl_->checkNewName(action.name, action.id);
  impl_->deleteContents(action.id);
  {
    Stmt q(impl_->db(), impl_->path,
           "UPDATE actions SET name = ?, modified_utc = ?, arm_switching = ? WHERE id = ?");
    q.bind(1, action.name).bind(2, nowUtc()).bind(3, std::string(toString(action.arm_switching))).bind(4, action.id);
    q.run();
  }
  impl_->writeContents(action.id, action);
  tx.commit();
}

bool ActionLibrary::remove(std::int64_t id) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  if (!impl_->exists(id)) return false;
  if (const auto program = impl_->programUsing(id))
    fail(impl_->path, "action " + std::to_string(id) + " is used by program '" + *program +
                          "': change or delete the program first");
  impl_->deleteContents(id);
  Stmt q(impl_->db(), impl_->path, "DELETE FROM actions WHERE id = ?");
  q.bind(1, id);
  q.run();
  tx.commit();
  return true;
}

void ActionLibrary::rename(std::int64_t id, const std::string& new_name) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  if (!impl_->exists(id)) fail(impl_->path, "no action with id " + std::to_string(id) + " to rename");
  impl_->checkNewName(new_name, id);
  Stmt q(impl_->db(), impl_->path, "UPDATE actions SET name = ?, modified_utc = ? WHERE id = ?");
  q.bind(1, new_name).bind(2, nowUtc()).bind(3, id);
  q.run();
  tx.commit();
}

std::int64_t ActionLibrary::duplicate(std::int64_t id, const std::string& new_name) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  std::optional<Action> a = impl_->loadChecked(id);
  if (!a) fail(impl_->path, "no action with id " + std::to_string(id) + " to duplicate");
  a->name = new_name;
  const std::int64_t new_id = impl_->insertOne(*a);
  tx.commit();
  return new_id;
}

std::vector<Program> ActionLibrary::programs() const {
  std::vector<Program> out;
  Stmt q(impl_->db(), impl_->path, "SELECT id FROM programs ORDER BY id");
  while (q.step())
    if (auto p = impl_->loadProgram(q.i64(0))) out.push_back(std::move(*p));
  return out;
}

std::optional<Program> ActionLibrary::loadProgram(std::int64_t id) const { return impl_->loadProgram(id); }

std::optional<Program> ActionLibrary::findProgramByName(const std::string& name) const {
  const std::int64_t id = impl_->programIdOfName(name);
  if (id == 0) return std::nullopt;
  return impl_->loadProgram(id);
}

std::int64_t ActionLibrary::insertProgram(const Program& program) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  impl_->checkProgram(program, 0);
  const std::string now = nowUtc();
  Stmt q(impl_->db(), impl_->path, "INSERT INTO programs (name, created_utc, modified_utc) VALUES (?, ?, ?)");
  q.bind(1, program.name).bind(2, now).bind(3, now);
  q.run();
  const std::int64_t id = sqlite3_last_insert_rowid(impl_->db());
  impl_->writeProgramItems(id, program);
  tx.commit();
  return id;
}

void ActionLibrary::saveProgram(const Program& program) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  if (!impl_->loadProgram(program.id))
    fail(impl_->path, "no program with id " + std::to_string(program.id) + " to save");
  impl_->checkProgram(program, program.id);
  Stmt q(impl_->db(), impl_->path, "UPDATE programs SET name = ?, modified_utc = ? WHERE id = ?");
  q.bind(1, program.name).bind(2, nowUtc()).bind(3, program.id);
  q.run();
  impl_->writeProgramItems(program.id, program);
  tx.commit();
}

bool ActionLibrary::removeProgram(std::int64_t id) {
  impl_->requireWritable();
  Transaction tx(impl_->db(), impl_->path);
  Stmt del(impl_->db(), impl_->path, "DELETE FROM program_items WHERE program_id = ?");
  del.bind(1, id);
  del.run();
  Stmt q(impl_->db(), impl_->path, "DELETE FROM programs WHERE id = ?");
  q.bind(1, id);
  q.run();
  const bool removed = sqlite3_changes(impl_->db()) > 0;
  tx.commit();
  return removed;
}

std::string defaultLibraryPath() {
  auto env = [](const char* name) -> std::string {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
  };
  if (const std::string p = env("PBD_LIBRARY"); !p.empty()) return p;
  if (const std::string x = env("XDG_DATA_HOME"); !x.empty()) return x + "/pbd/actions.db";
  std::string home = env("HOME");
  if (home.empty()) home = ".";
  return home + "/.local/share/pbd/actions.db";
}

std::string libraryIntegrity(const std::string& path) {
  sqlite3* db = nullptr;
  std::string out = "cannot open";
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
      out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return out;
}

}  // namespace pbd
