// The action library: round trips, validation, names, migration from schema 1, and
// refusal of damaged or foreign files without touching them.
#include "pbd/core/action_library.h"
#include "pbd/core/program.h"

#include <sqlite3.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/library_test_support.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using test::TempDir;

// Raw SQL on a file, for building fixtures the library itself would never write.
void rawSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << msg;
}

std::int64_t rawInt(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  std::int64_t v = -1;
  if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return v;
}

std::vector<Action> someActions(std::mt19937& rng, int n, const std::string& prefix = "action ") {
  std::vector<Action> out;
  for (int i = 0; i < n; ++i) out.push_back(test::randomAction(rng, prefix + std::to_string(i + 1)));
  return out;
}

Action pickSponge() {
  Action a;
  a.name = "pick up sponge";
  std::vector<Eigen::Vector3f> pts = {{0.01f, 0.02f, 0.03f}, {-0.04f, 0.05f, 0.0f}, {0.1f, -0.1f, 0.025f}};
  a.landmarks.push_back(makeObjectLandmark("sponge", makePose(0.6, -0.1, 0.7, 0, 0, 0.3),
                                           Eigen::Vector3d(0.09, 0.14, 0.04), pts));
  a.landmarks.push_back(makeMarkerLandmark("tag 7", makePose(0.8, 0.3, 0.75), 7));
  Step s1;
  s1.arm(Arm::kRight).frame = "sponge";
  s1.arm(Arm::kRight).pose = makePose(0, 0, 0.15, 0, M_PI / 2, 0);
  s1.arm(Arm::kRight).joints = {-0.3, 0.2, -1.5, -1.7, 3.0, -0.6, 1.2};
  s1.arm(Arm::kLeft).pose = makePose(0.1, 0.6, 0.9);
  Step s2 = s1;
  s2.arm(Arm::kRight).gripper = GripperState::kClosed;
  s2.arm(Arm::kLeft).frame = "tag 7";
  a.steps = {s1, s2};
  return a;
}

TEST(ActionLibrary, CreatesFileInWalModeWithCurrentSchema) {
  TempDir dir;
  const std::string path = dir.file("sub/dir/actions.db");
  {
    auto lib = ActionLibrary::open(path);
    EXPECT_EQ(lib.openedSchemaVersion(), ActionLibrary::kSchemaVersion);
    EXPECT_EQ(lib.path(), path);
    EXPECT_TRUE(lib.list().empty());
  }
  const std::string bytes = test::readFile(path);
  ASSERT_GE(bytes.size(), 100u);
  // Header bytes 18 and 19 (file format read/write versions) are 2 for WAL.
  EXPECT_EQ(bytes[18], 2);
  EXPECT_EQ(bytes[19], 2);
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), ActionLibrary::kSchemaVersion);
  // Nothing but the library (and SQLite's own side files) is left in the directory.
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "sub/dir"))
    EXPECT_EQ(e.path().filename().string().rfind("actions.db", 0), 0u) << e.path();
}

TEST(ActionLibrary, RoundTripsEveryField) {
  TempDir dir;
  const std::string path = dir.file("actions.db");
  const Action sponge = pickSponge();
  std::mt19937 rng(7);
  std::vector<Action> random = someActions(rng, 6);
  std::vector<std::int64_t> ids;
  {
    auto lib = ActionLibrary::open(path);
    ids.push_back(lib.insert(sponge));
    for (const auto& a : random) ids.push_back(lib.insert(a));
  }
  // Reopen: the data came from the file, not from a cache.
  auto lib = ActionLibrary::open(path);
  ASSERT_EQ(lib.list().size(), 7u);
  auto loaded = lib.load(ids[0]);
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->id, ids[0]);
  EXPECT_EQ(test::differenceBetween(sponge, *loaded, 1e-12), "");
  for (std::size_t i = 0; i < random.size(); ++i) {
    auto a = lib.load(ids[i + 1]);
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(test::differenceBetween(random[i], *a, 1e-12), "") << "action " << i;
  }
  // loadAll and list: creation order, matching counts.
  const auto all = lib.loadAll();
  const auto entries = lib.list();
  ASSERT_EQ(all.size(), entries.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].id, ids[i]);
    EXPECT_EQ(entries[i].id, ids[i]);
    EXPECT_EQ(entries[i].name, all[i].name);
    EXPECT_EQ(entries[i].num_steps, all[i].steps.size());
    EXPECT_EQ(entries[i].num_landmarks, all[i].landmarks.size());
    EXPECT_EQ(entries[i].created_utc.size(), 20u) << entries[i].created_utc;
    EXPECT_EQ(entries[i].created_utc.back(), 'Z');
  }
  auto by_name = lib.findByName("pick up sponge");
  ASSERT_TRUE(by_name.has_value());
  EXPECT_EQ(by_name->id, ids[0]);
  EXPECT_FALSE(lib.findByName("Pick up sponge").has_value()) << "names are case-sensitive";
  EXPECT_FALSE(lib.load(9999).has_value());
}

TEST(ActionLibrary, RefusesInvalidActionsAndStoresNothing) {
  TempDir dir;
  auto lib = ActionLibrary::open(dir.file("a.db"));
  Action bad = pickSponge();
  bad.steps[1].arm(Arm::kLeft).frame = "cup";
  EXPECT_THROW_WITH_MESSAGE(lib.insert(bad), LibraryError,
                            AllOf(HasSubstr(dir.file("a.db")), HasSubstr("step 2, left arm"), HasSubstr("'cup'")));
  Action unnamed = pickSponge();
  unnamed.name.clear();
  EXPECT_THROW_WITH_MESSAGE(lib.insert(unnamed), LibraryError, HasSubstr("must not be empty"));
  EXPECT_TRUE(lib.list().empty());

  // insertAll is all or nothing: the second one clashes with the first.
  std::vector<Action> batch = {pickSponge(), pickSponge()};
  EXPECT_THROW_WITH_MESSAGE(lib.insertAll(batch), LibraryError, HasSubstr("already exists"));
  EXPECT_TRUE(lib.list().empty());
  batch[1].name = "pick up sponge again";
  EXPECT_EQ(lib.insertAll(batch).size(), 2u);
  EXPECT_EQ(lib.list().size(), 2u);
}

TEST(ActionLibrary, SaveRenameDuplicateRemove) {
  TempDir dir;
  auto lib = ActionLibrary::open(dir.file("a.db"));
  std::mt19937 rng(3);
  const std::int64_t a = lib.insert(pickSponge());
  const std::int64_t b = lib.insert(test::randomAction(rng, "wave"));

  Action edited = test::randomlyEdited(*lib.load(a), rng);
  edited.name = "pick up sponge (edited)";
  lib.save(edited);
  EXPECT_EQ(test::differenceBetween(edited, *lib.load(a), 1e-12), "");

  Action clash = edited;
  clash.name = "wave";
  EXPECT_THROW_WITH_MESSAGE(lib.save(clash), LibraryError, AllOf(HasSubstr("'wave'"), HasSubstr("already exists")));
  Action missing = edited;
  missing.id = 12345;
  EXPECT_THROW_WITH_MESSAGE(lib.save(missing), LibraryError, HasSubstr("no action with id 12345"));
  Action invalid = edited;
  invalid.steps[0].arm(Arm::kRight).pose.linear() *= 2.0;
  EXPECT_THROW(lib.save(invalid), LibraryError);
  EXPECT_EQ(test::differenceBetween(edited, *lib.load(a), 1e-12), "") << "a refused save changes nothing";

  lib.rename(b, "wave hello");
  EXPECT_EQ(lib.load(b)->name, "wave hello");
  EXPECT_THROW_WITH_MESSAGE(lib.rename(b, edited.name), LibraryError, HasSubstr("already exists"));
  EXPECT_THROW_WITH_MESSAGE(lib.rename(b, ""), LibraryError, HasSubstr("must not be empty"));
  EXPECT_THROW_WITH_MESSAGE(lib.rename(777, "x"), LibraryError, HasSubstr("no action with id 777"));
  lib.rename(b, "wave hello");  // renaming to its own name is fine

  const std::int64_t c = lib.duplicate(a, "copy");
  EXPECT_GT(c, b);
  Action copy = *lib.load(c);
  EXPECT_EQ(copy.name, "copy");
  copy.name = edited.name;
  EXPECT_EQ(test::differenceBetween(edited, copy, 1e-12), "");
  EXPECT_THROW(lib.duplicate(a, "wave hello"), LibraryError);

  EXPECT_TRUE(lib.remove(a));
  EXPECT_FALSE(lib.remove(a));
  EXPECT_FALSE(lib.load(a).has_value());
  EXPECT_EQ(lib.list().size(), 2u);
  // Contents of a removed action are gone too, not orphaned.
  EXPECT_EQ(rawInt(dir.file("a.db"), "SELECT count(*) FROM landmarks WHERE action_id = " + std::to_string(a)), 0);
  EXPECT_EQ(rawInt(dir.file("a.db"), "SELECT count(*) FROM arm_states WHERE action_id = " + std::to_string(a)), 0);
  // Ids are never reused.
  EXPECT_GT(lib.insert(pickSponge()), c);
}

TEST(ActionLibrary, ReadOnlyRefusesWritesAndMissingFiles) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  ActionLibrary::OpenOptions ro;
  ro.read_only = true;
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(path, ro), LibraryError,
                            AllOf(HasSubstr(path), HasSubstr("does not exist")));
  ActionLibrary::OpenOptions no_create;
  no_create.create_if_missing = false;
  EXPECT_THROW(ActionLibrary::open(path, no_create), LibraryError);
  EXPECT_FALSE(std::filesystem::exists(path));

  { ActionLibrary::open(path).insert(pickSponge()); }
  const std::string before = test::readFile(path);
  auto lib = ActionLibrary::open(path, ro);
  EXPECT_EQ(lib.list().size(), 1u);
  std::mt19937 rng(1);
  EXPECT_THROW_WITH_MESSAGE(lib.insert(test::randomAction(rng, "x")), LibraryError,
                            HasSubstr("read-only"));
  EXPECT_THROW(lib.remove(1), LibraryError);
  EXPECT_EQ(test::readFile(path), before);
}

// ---- Migration -------------------------------------------------------------------------

// kSchemaV1 (library_test_support.h): the documented version-1 layout, by hand.
using test::kSchemaV1;

TEST(ActionLibrary, MigratesVersion1AndKeepsEveryAction) {
  TempDir dir;
  const std::string path = dir.file("old.db");
  rawSql(path, kSchemaV1);
  {
    auto lib = ActionLibrary::open(path);
    EXPECT_EQ(lib.openedSchemaVersion(), 1);
    const auto entries = lib.list();
    ASSERT_EQ(entries.size(), 2u);
    EXPECT_EQ(entries[0].id, 1);
    EXPECT_EQ(entries[1].id, 3);
    EXPECT_EQ(entries[0].modified_utc, "2026-01-02T03:04:05Z") << "modified time starts as the creation time";
    EXPECT_EQ(entries[0].num_steps, 2u);

    const Action a = *lib.load(1);
    EXPECT_EQ(a.name, "pick sponge");
    ASSERT_EQ(a.landmarks.size(), 1u);
    EXPECT_EQ(a.landmarks[0].type, LandmarkType::kObject);
    EXPECT_POSE_NEAR(poseFromPositionQuaternion({0.6, -0.1, 0.7}, Eigen::Quaterniond(0.8, 0, 0, 0.6)),
                     a.landmarks[0].pose, 1e-12, 1e-12);
    ASSERT_EQ(a.landmarks[0].points.size(), 2u);
    EXPECT_EQ(a.landmarks[0].points[0], Eigen::Vector3f(0.5f, 0.25f, 1.0f));
    EXPECT_EQ(a.landmarks[0].points[1], Eigen::Vector3f(-0.5f, 0.25f, 0.5f));
    ASSERT_EQ(a.steps.size(), 2u);
    EXPECT_EQ(a.steps[1].arm(Arm::kRight).gripper, GripperState::kClosed);
    EXPECT_EQ(a.steps[0].arm(Arm::kRight).joints, (std::vector<double>{0.1, -0.2, 1.5, 0, 0, 0, 0.25}));
    EXPECT_TRUE(a.steps[0].arm(Arm::kLeft).joints.empty());
    EXPECT_EQ(a.steps[0].arm(Arm::kRight).frame, "sponge");
    const Action b = *lib.load(3);
    EXPECT_EQ(b.landmarks[0].marker_id, 4);
    EXPECT_EQ(b.steps[0].arm(Arm::kRight).joints, (std::vector<double>{1e-3}));

    // The migrated library takes writes like a new one, and ids continue after 3.
    EXPECT_EQ(lib.insert(pickSponge()), 4);
    EXPECT_TRUE(lib.remove(1));
  }
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), ActionLibrary::kSchemaVersion);
  EXPECT_EQ(rawInt(path, "SELECT count(*) FROM sqlite_master WHERE name = 'arm_states_v1'"), 0);
  auto again = ActionLibrary::open(path);
  EXPECT_EQ(again.openedSchemaVersion(), ActionLibrary::kSchemaVersion);
  EXPECT_EQ(again.list().size(), 2u);
  EXPECT_EQ(again.load(3)->name, "tap tag");
}

TEST(ActionLibrary, RefusesToMigrateReadOnlyOrBrokenVersion1Files) {
  TempDir dir;
  const std::string path = dir.file("old.db");
  rawSql(path, kSchemaV1);
  const std::string before = test::readFile(path);
  ActionLibrary::OpenOptions ro;
  ro.read_only = true;
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(path, ro), LibraryError,
                            AllOf(HasSubstr(path), HasSubstr("schema version 1 needs migrating")));
  EXPECT_EQ(test::readFile(path), before);

  // A version-1 file whose joints text is garbage: the migration rolls back.
  const std::string bad = dir.file("bad.db");
  rawSql(bad, kSchemaV1);
  rawSql(bad, "UPDATE arm_states SET joints = '0.1 zero' WHERE action_id = 3 AND arm = 'right'");
  const std::string bad_before = test::readFile(bad);
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(bad), LibraryError,
                            AllOf(HasSubstr(bad), HasSubstr("migration"), HasSubstr("'0.1 zero'")));
  EXPECT_EQ(test::readFile(bad), bad_before) << "a failed migration leaves the file as it was";
  EXPECT_EQ(rawInt(bad, "SELECT version FROM schema_version"), 1);
  EXPECT_EQ(rawInt(bad, "SELECT count(*) FROM sqlite_master WHERE name = 'steps'"), 0);

  // A version-1 file whose step references a landmark it does not have.
  const std::string dangling = dir.file("dangling.db");
  rawSql(dangling, kSchemaV1);
  rawSql(dangling, "UPDATE arm_states SET frame = 'cup' WHERE action_id = 1 AND step = 1 AND arm = 'left'");
  const std::string dangling_before = test::readFile(dangling);
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(dangling), LibraryError,
                            AllOf(HasSubstr("stored action 1"), HasSubstr("step 2, left arm"), HasSubstr("'cup'")));
  EXPECT_EQ(test::readFile(dangling), dangling_before);
}

// The documented version-2 layout, by hand: one action, "pick cup", an object landmark
// and two steps (joints as float64 LE: 1.0 = 000000000000F03F).
constexpr const char* kSchemaV2 = R"sql(
CREATE TABLE schema_version (version INTEGER NOT NULL);
INSERT INTO schema_version VALUES (2);
CREATE TABLE actions (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE, created_utc TEXT NOT NULL,
  modified_utc TEXT NOT NULL);
CREATE TABLE landmarks (
  action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE, idx INTEGER NOT NULL,
  name TEXT NOT NULL, type TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  width REAL NOT NULL, length REAL NOT NULL, height REAL NOT NULL,
  marker_id INTEGER NOT NULL, points BLOB NOT NULL,
  PRIMARY KEY (action_id, idx), UNIQUE (action_id, name));
CREATE TABLE steps (action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE, idx INTEGER NOT NULL,
  PRIMARY KEY (action_id, idx));
CREATE TABLE arm_states (
  action_id INTEGER NOT NULL, step INTEGER NOT NULL, arm TEXT NOT NULL, frame TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  gripper TEXT NOT NULL, joints BLOB NOT NULL,
  PRIMARY KEY (action_id, step, arm),
  FOREIGN KEY (action_id, step) REFERENCES steps(action_id, idx) ON DELETE CASCADE);
INSERT INTO actions VALUES (5, 'pick cup', '2026-02-01T00:00:00Z', '2026-02-02T00:00:00Z');
INSERT INTO landmarks VALUES (5, 0, 'cup', 'object', 0.6, 0.1, 0.75, 0, 0, 0, 1, 0.08, 0.08, 0.1, -1, X'');
INSERT INTO steps VALUES (5, 0);
INSERT INTO steps VALUES (5, 1);
INSERT INTO arm_states VALUES (5, 0, 'right', 'cup', 0, 0, 0.2, 0, 0, 0, 1, 'open', X'000000000000F03F');
INSERT INTO arm_states VALUES (5, 0, 'left', 'base', 0.1, 0.6, 0.9, 0, 0, 0, 1, 'open', X'');
INSERT INTO arm_states VALUES (5, 1, 'right', 'cup', 0, 0, 0.1, 0, 0, 0, 1, 'closed', X'');
INSERT INTO arm_states VALUES (5, 1, 'left', 'base', 0.1, 0.6, 0.9, 0, 0, 0, 1, 'open', X'');
)sql";

TEST(ActionLibrary, MigratesVersion2WithEveryExtensionOff) {
  TempDir dir;
  const std::string path = dir.file("v2.db");
  rawSql(path, kSchemaV2);
  {
    auto lib = ActionLibrary::open(path);
    EXPECT_EQ(lib.openedSchemaVersion(), 2);
    const Action a = *lib.load(5);
    EXPECT_EQ(a.name, "pick cup");
    ASSERT_EQ(a.steps.size(), 2u);
    EXPECT_EQ(a.steps[0].arm(Arm::kRight).joints, (std::vector<double>{1.0}));
    for (const Step& s : a.steps)
      for (Arm arm : kArms) EXPECT_TRUE(s.arm(arm).free.none()) << "a version-2 step fixes every coordinate";
    // The new column takes writes: a relaxed step survives a reopen.
    Action relaxed = a;
    relaxed.steps[1].arm(Arm::kRight).free.set(PoseDimension::kYaw);
    relaxed.steps[1].arm(Arm::kRight).free.set(PoseDimension::kX);
    lib.save(relaxed);
  }
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), ActionLibrary::kSchemaVersion);
  auto again = ActionLibrary::open(path);
  EXPECT_EQ(again.openedSchemaVersion(), ActionLibrary::kSchemaVersion);
  const Action b = *again.load(5);
  EXPECT_EQ(formatFreeDimensions(b.steps[1].arm(Arm::kRight).free), "x, yaw");
  EXPECT_TRUE(b.steps[0].arm(Arm::kRight).free.none());
}

TEST(ActionLibrary, RefusesAStoredFreeDimensionsMaskOutOfRange) {
  TempDir dir;
  const std::string path = dir.file("v2.db");
  rawSql(path, kSchemaV2);
  { auto lib = ActionLibrary::open(path); }  // migrated to the current version
  rawSql(path, "UPDATE arm_states SET free_dims = 64 WHERE step = 1 AND arm = 'right'");
  auto lib = ActionLibrary::open(path);
  EXPECT_THROW_WITH_MESSAGE(lib.load(5), LibraryError,
                            AllOf(HasSubstr("step 2"), HasSubstr("free_dims 64")));
}

// A process that dies inside a transaction on a version-1 file (rollback journal,
// not WAL) leaves a hot journal; a crash during our own migration does the same.
TEST(ActionLibrary, MigratesAfterACrashLeftAHotJournal) {
  TempDir dir;
  const std::string path = dir.file("old.db");
  rawSql(path, kSchemaV1);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    // A tiny cache makes SQLite spill changed pages into the database file before
    // the commit, so the file itself is mid-transaction when the process dies.
    sqlite3_exec(db,
                 "PRAGMA journal_mode = DELETE; PRAGMA cache_size = 1; BEGIN;"
                 "UPDATE actions SET name = 'half-written ' || id;"
                 "DELETE FROM arm_states WHERE action_id = 1;"
                 "INSERT INTO landmarks SELECT action_id, idx + 10, name || ' copy', type, px, py, pz, qx, qy, qz, qw,"
                 "  width, length, height, marker_id, zeroblob(200000) FROM landmarks;",
                 nullptr, nullptr, nullptr);
    ::raise(SIGKILL);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_TRUE(std::filesystem::exists(path + "-journal")) << "the child did not leave a journal";

  ActionLibrary::OpenOptions ro;
  ro.read_only = true;
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(path, ro), LibraryError, HasSubstr("interrupted transaction"));
  auto lib = ActionLibrary::open(path);
  EXPECT_EQ(lib.openedSchemaVersion(), 1);
  ASSERT_EQ(lib.list().size(), 2u);
  EXPECT_EQ(lib.load(1)->name, "pick sponge");
  EXPECT_EQ(lib.load(1)->steps.size(), 2u);
  EXPECT_EQ(lib.load(1)->landmarks.size(), 1u);
}

// ---- Refusal of files that are not sound pbd libraries --------------------------------

struct Refused {
  std::string name;
  std::string expected_reason;
};

void expectRefusedUntouched(const std::string& path, const std::string& reason) {
  const std::string before = test::readFile(path);
  struct stat st_before {};
  ::stat(path.c_str(), &st_before);
  for (bool read_only : {false, true}) {
    ActionLibrary::OpenOptions o;
    o.read_only = read_only;
    EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(path, o), LibraryError, AllOf(HasSubstr(path), HasSubstr(reason)));
  }
  EXPECT_EQ(test::readFile(path), before) << path << " was modified";
  struct stat st_after {};
  ::stat(path.c_str(), &st_after);
  EXPECT_EQ(st_before.st_size, st_after.st_size);
  EXPECT_EQ(st_before.st_mtim.tv_sec, st_after.st_mtim.tv_sec);
  EXPECT_EQ(st_before.st_mtim.tv_nsec, st_after.st_mtim.tv_nsec);
}

// A real library with enough content to span many pages.
std::string makeLibrary(const TempDir& dir, const std::string& name) {
  const std::string path = dir.file(name);
  std::mt19937 rng(11);
  auto lib = ActionLibrary::open(path);
  for (int i = 0; i < 20; ++i) lib.insert(test::randomAction(rng, "a" + std::to_string(i), 400));
  return path;
}

TEST(ActionLibrary, RefusesTextFileUntouched) {
  TempDir dir;
  const std::string path = dir.file("notes.db");
  test::writeFile(path, "These are my notes, not a database.\n");
  expectRefusedUntouched(path, "not an SQLite database");
}

TEST(ActionLibrary, RefusesGarbageBytesUntouched) {
  TempDir dir;
  const std::string path = dir.file("garbage.db");
  std::mt19937 rng(5);
  std::string bytes(64 * 1024, '\0');
  for (auto& c : bytes) c = static_cast<char>(rng() & 0xFF);
  test::writeFile(path, bytes);
  expectRefusedUntouched(path, "not an SQLite database");

  // Garbage behind a valid SQLite header.
  std::string with_header = bytes;
  std::memcpy(with_header.data(), "SQLite format 3\0", 16);
  test::writeFile(path, with_header);
  expectRefusedUntouched(path, "");
}

TEST(ActionLibrary, RefusesEmptyFileUntouched) {
  TempDir dir;
  const std::string path = dir.file("empty.db");
  test::writeFile(path, "");
  expectRefusedUntouched(path, "empty");
}

TEST(ActionLibrary, RefusesTruncatedFileUntouched) {
  TempDir dir;
  const std::string path = makeLibrary(dir, "cut.db");
  const std::string full = test::readFile(path);
  ASSERT_GT(full.size(), 64u * 1024) << "fixture too small to truncate meaningfully";
  for (std::size_t keep : {full.size() / 2, full.size() - 4096, std::size_t{300}}) {
    test::writeFile(path, full.substr(0, keep));
    expectRefusedUntouched(path, "truncated");
  }
}

TEST(ActionLibrary, RefusesIntegrityCheckFailureUntouched) {
  TempDir dir;
  const std::string path = makeLibrary(dir, "bad-index.db");
  // An index whose declared expression no longer matches its contents: the pages
  // are all well-formed, only integrity_check notices.
  rawSql(path, "PRAGMA journal_mode = DELETE; CREATE INDEX extra ON actions(name);");
  rawSql(path,
         "PRAGMA writable_schema = ON;"
         "UPDATE sqlite_master SET sql = 'CREATE INDEX extra ON actions(created_utc)' WHERE name = 'extra';");
  expectRefusedUntouched(path, "integrity check");
}

TEST(ActionLibrary, RefusesOverwrittenPagesUntouched) {
  TempDir dir;
  const std::string path = makeLibrary(dir, "scribbled.db");
  std::string bytes = test::readFile(path);
  std::mt19937 rng(9);
  for (std::size_t i = 8192; i < 8192 + 4096 && i < bytes.size(); ++i) bytes[i] = static_cast<char>(rng() & 0xFF);
  test::writeFile(path, bytes);
  expectRefusedUntouched(path, "");
}

TEST(ActionLibrary, RefusesForeignDatabaseUntouched) {
  TempDir dir;
  const std::string path = dir.file("other.db");
  rawSql(path, "CREATE TABLE recipes (name TEXT); INSERT INTO recipes VALUES ('soup');");
  expectRefusedUntouched(path, "no table 'schema_version'");

  const std::string partial = dir.file("partial.db");
  rawSql(partial, "CREATE TABLE schema_version (version INTEGER); INSERT INTO schema_version VALUES (2);"
                  "CREATE TABLE actions (id INTEGER PRIMARY KEY, name TEXT);");
  expectRefusedUntouched(partial, "missing table 'landmarks'");
}

TEST(ActionLibrary, RefusesNewerSchemaUntouched) {
  TempDir dir;
  const std::string path = makeLibrary(dir, "future.db");
  const std::string future = std::to_string(ActionLibrary::kSchemaVersion + 1);
  rawSql(path, "UPDATE schema_version SET version = " + future);
  expectRefusedUntouched(path, "schema version " + future + " is newer");
}

TEST(ActionLibrary, StoredInvalidRowsAreReportedNotReturned) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  std::int64_t id = 0;
  { id = ActionLibrary::open(path).insert(pickSponge()); }
  rawSql(path, "UPDATE landmarks SET points = X'0102' WHERE action_id = " + std::to_string(id));
  auto lib = ActionLibrary::open(path);
  EXPECT_THROW_WITH_MESSAGE(lib.load(id), LibraryError, AllOf(HasSubstr(path), HasSubstr("points BLOB")));
}

TEST(ActionLibrary, DefaultPathFollowsEnvironment) {
  const char* keep_lib = std::getenv("PBD_LIBRARY");
  const char* keep_xdg = std::getenv("XDG_DATA_HOME");
  const char* keep_home = std::getenv("HOME");
  const std::string lib_s = keep_lib ? keep_lib : "", xdg_s = keep_xdg ? keep_xdg : "", home_s = keep_home ? keep_home : "";
  ::setenv("PBD_LIBRARY", "/x/lib.db", 1);
  ::setenv("XDG_DATA_HOME", "/xdg", 1);
  ::setenv("HOME", "/home/u", 1);
  EXPECT_EQ(defaultLibraryPath(), "/x/lib.db");
  ::unsetenv("PBD_LIBRARY");
  EXPECT_EQ(defaultLibraryPath(), "/xdg/pbd/actions.db");
  ::setenv("XDG_DATA_HOME", "", 1);
  EXPECT_EQ(defaultLibraryPath(), "/home/u/.local/share/pbd/actions.db");
  auto restore = [](const char* n, const char* was, const std::string& v) {
    if (was) ::setenv(n, v.c_str(), 1); else ::unsetenv(n);
  };
  restore("PBD_LIBRARY", keep_lib, lib_s);
  restore("XDG_DATA_HOME", keep_xdg, xdg_s);
  restore("HOME", keep_home, home_s);
}

TEST(ActionLibrary, IntegrityCheckSaysOkBrokenOrCannotOpen) {
  TempDir dir;
  const std::string path = dir.file("actions.db");
  {
    auto lib = ActionLibrary::open(path);
    lib.insert(pickSponge());
  }
  EXPECT_EQ(libraryIntegrity(path), "ok");
  EXPECT_EQ(libraryIntegrity(dir.file("absent.db")), "cannot open");
  EXPECT_FALSE(std::filesystem::exists(dir.file("absent.db"))) << "the check creates no file";
  // Overwrite the middle of the file (past the header page) with garbage: not ok any more.
  const auto size = std::filesystem::file_size(path);
  ASSERT_GT(size, 8192u);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(4096);
    const std::string junk(static_cast<std::size_t>(size) - 4096, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  EXPECT_NE(libraryIntegrity(path), "ok");
}

// ---- Programs (schema 3) ---------------------------------------------------------------

TEST(ActionLibrary, StoresProgramsAndRefusesBadOnes) {
  TempDir dir;
  auto lib = ActionLibrary::open(dir.file("p.db"));
  const std::int64_t a = lib.insert(pickSponge());
  Action other = pickSponge();
  other.name = "wipe";
  const std::int64_t b = lib.insert(other);
  Program p;
  p.name = "tidy";
  p.items = {{a, true}, {b, false}, {a, false}};
  const std::int64_t id = lib.insertProgram(p);
  const auto loaded = lib.loadProgram(id);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->name, "tidy");
  ASSERT_EQ(loaded->items.size(), 3u);
  EXPECT_EQ(loaded->items[0].action_id, a);
  EXPECT_TRUE(loaded->items[0].repeat);
  EXPECT_FALSE(loaded->items[1].repeat);
  EXPECT_EQ(loaded->items[2].action_id, a);
  EXPECT_EQ(lib.findProgramByName("tidy")->id, id);
  EXPECT_FALSE(lib.findProgramByName("nothing"));

  // Refused, nothing stored: a taken name, no items, an action that is not stored.
  EXPECT_THROW_WITH_MESSAGE(lib.insertProgram(p), LibraryError, HasSubstr("already exists"));
  Program empty{0, "empty", {}};
  EXPECT_THROW_WITH_MESSAGE(lib.insertProgram(empty), LibraryError, HasSubstr("no actions"));
  Program dangling{0, "dangling", {{a, false}, {999, true}}};
  EXPECT_THROW_WITH_MESSAGE(lib.insertProgram(dangling), LibraryError, AllOf(HasSubstr("item 2"), HasSubstr("999")));
  EXPECT_EQ(lib.programs().size(), 1u);

  // An action a program uses is not deleted; once the program no longer uses it, it is.
  EXPECT_THROW_WITH_MESSAGE(lib.remove(b), LibraryError, HasSubstr("used by program 'tidy'"));
  EXPECT_TRUE(lib.load(b));
  Program changed = *loaded;
  changed.items = {{a, true}};
  changed.name = "stack";
  lib.saveProgram(changed);
  EXPECT_EQ(lib.loadProgram(id)->items.size(), 1u);
  EXPECT_EQ(lib.loadProgram(id)->name, "stack");
  EXPECT_TRUE(lib.remove(b));
  EXPECT_TRUE(lib.removeProgram(id));
  EXPECT_FALSE(lib.removeProgram(id));
  EXPECT_TRUE(lib.programs().empty());
  EXPECT_EQ(rawInt(dir.file("p.db"), "SELECT count(*) FROM program_items"), 0);
  EXPECT_TRUE(lib.remove(a));
}

// The documented version-2 layout, by hand, with one action (no joints, no points).
const char* const kSchemaV2OneAction = R"sql(
CREATE TABLE schema_version (version INTEGER NOT NULL);
INSERT INTO schema_version (version) VALUES (2);
CREATE TABLE actions (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE CHECK (length(name) > 0),
  created_utc TEXT NOT NULL, modified_utc TEXT NOT NULL);
CREATE TABLE landmarks (action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE, idx INTEGER NOT NULL,
  name TEXT NOT NULL, type TEXT NOT NULL CHECK (type IN ('object', 'marker')),
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  qw REAL NOT NULL, width REAL NOT NULL, length REAL NOT NULL, height REAL NOT NULL, marker_id INTEGER NOT NULL,
  points BLOB NOT NULL, PRIMARY KEY (action_id, idx), UNIQUE (action_id, name));
CREATE TABLE steps (action_id INTEGER NOT NULL REFERENCES actions(id) ON DELETE CASCADE, idx INTEGER NOT NULL,
  PRIMARY KEY (action_id, idx));
CREATE TABLE arm_states (action_id INTEGER NOT NULL, step INTEGER NOT NULL,
  arm TEXT NOT NULL CHECK (arm IN ('right', 'left')), frame TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  qw REAL NOT NULL, gripper TEXT NOT NULL CHECK (gripper IN ('open', 'closed')), joints BLOB NOT NULL,
  PRIMARY KEY (action_id, step, arm),
  FOREIGN KEY (action_id, step) REFERENCES steps(action_id, idx) ON DELETE CASCADE);
INSERT INTO actions VALUES (5, 'stack one cup', '2026-12-01T00:00:00Z', '2026-12-02T00:00:00Z');
INSERT INTO landmarks VALUES (5, 0, 'cup', 'object', 0.6, -0.1, 0.75, 0, 0, 0, 1, 0.07, 0.07, 0.09, -1, X'');
INSERT INTO steps VALUES (5, 0);
INSERT INTO arm_states VALUES (5, 0, 'right', 'cup', 0, 0, 0.15, 0, 0, 0, 1, 'open', X'');
INSERT INTO arm_states VALUES (5, 0, 'left', 'base', 0.1, 0.6, 0.9, 0, 0, 0, 1, 'open', X'');
)sql";

TEST(ActionLibrary, MigratesVersion2ToVersion3WithProgramTables) {
  TempDir dir;
  const std::string path = dir.file("v2.db");
  rawSql(path, kSchemaV2OneAction);
  {
    auto lib = ActionLibrary::open(path);
    EXPECT_EQ(lib.openedSchemaVersion(), 2);
    const auto entries = lib.list();
    ASSERT_EQ(entries.size(), 1u);
    EXPECT_EQ(entries[0].id, 5);
    EXPECT_EQ(entries[0].modified_utc, "2026-12-02T00:00:00Z") << "the migration leaves actions as they were";
    EXPECT_EQ(lib.load(5)->landmarks[0].name, "cup");
    EXPECT_TRUE(lib.programs().empty());
    Program p{0, "stack all", {{5, true}}};
    EXPECT_GT(lib.insertProgram(p), 0);
  }
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), ActionLibrary::kSchemaVersion);
  EXPECT_EQ(rawInt(path, "SELECT repeat FROM program_items"), 1);
  auto again = ActionLibrary::open(path);
  EXPECT_EQ(again.openedSchemaVersion(), ActionLibrary::kSchemaVersion);
  EXPECT_EQ(again.findProgramByName("stack all")->items[0].action_id, 5);
  // A read-only open of a version-2 file is refused rather than migrated.
  const std::string other = dir.file("v2b.db");
  rawSql(other, kSchemaV2OneAction);
  ActionLibrary::OpenOptions ro;
  ro.read_only = true;
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(other, ro), LibraryError, HasSubstr("schema version 2 needs migrating to 5"));
  EXPECT_EQ(rawInt(other, "SELECT version FROM schema_version"), 2);
}

// A version-2 file: a new library taken back to the version-2 layout (what version 3
// added dropped, the version row 2), as every build before version 3 wrote it.
constexpr const char* kBackToVersion2 =
    "DROP TABLE program_items; DROP TABLE programs; ALTER TABLE arm_states DROP COLUMN contacts; "
    "ALTER TABLE arm_states DROP COLUMN free_dims; ALTER TABLE arm_states DROP COLUMN motion; "
    "ALTER TABLE actions DROP COLUMN arm_switching; UPDATE schema_version SET version = 2;";

TEST(ActionLibrary, MigratesVersion2ToStoreContactsAndKeepsEveryAction) {
  TempDir dir;
  const std::string path = makeLibrary(dir, "v2.db");
  const std::size_t before = ActionLibrary::open(path).list().size();
  ASSERT_GT(before, 0u);
  const Action first = *ActionLibrary::open(path).load(ActionLibrary::open(path).list()[0].id);
  rawSql(path, kBackToVersion2);
  ASSERT_EQ(rawInt(path, "SELECT count(*) FROM pragma_table_info('arm_states') WHERE name = 'contacts'"), 0);
  auto lib = ActionLibrary::open(path);
  EXPECT_EQ(lib.openedSchemaVersion(), 2);
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), ActionLibrary::kSchemaVersion);
  EXPECT_EQ(lib.list().size(), before);
  const Action migrated = *lib.load(lib.list()[0].id);
  EXPECT_EQ(migrated.steps.size(), first.steps.size());
  for (const auto& step : migrated.steps)
    for (Arm arm : kArms) EXPECT_FALSE(step.arm(arm).contacts) << "a migrated step's contacts stay derived";
  // Edited contacts are stored and read back; an empty list (touch nothing) is not unset.
  Action edited = pickSponge();
  edited.name = "edited contacts";
  edited.steps[0].arm(Arm::kRight).contacts = std::vector<std::string>{"sponge", "table"};
  edited.steps[1].arm(Arm::kRight).contacts = std::vector<std::string>{};
  const auto id = lib.insert(edited);
  const Action back = *ActionLibrary::open(path).load(id);
  ASSERT_TRUE(back.steps[0].arm(Arm::kRight).contacts);
  EXPECT_EQ(*back.steps[0].arm(Arm::kRight).contacts, (std::vector<std::string>{"sponge", "table"}));
  ASSERT_TRUE(back.steps[1].arm(Arm::kRight).contacts);
  EXPECT_TRUE(back.steps[1].arm(Arm::kRight).contacts->empty());
  EXPECT_FALSE(back.steps[0].arm(Arm::kLeft).contacts);
  // A contact that is not a landmark of the action is refused, nothing stored.
  Action wrong = pickSponge();
  wrong.name = "wrong contact";
  wrong.steps[0].arm(Arm::kRight).contacts = std::vector<std::string>{"cup"};
  EXPECT_ANY_THROW(lib.insert(wrong));
  EXPECT_FALSE(lib.findByName("wrong contact"));
}

// A version-3 file: a new library taken back to the version-3 layout (the motion column
// dropped, the version row 3), as every build before version 4 wrote it.
constexpr const char* kBackToVersion3 =
    "ALTER TABLE arm_states DROP COLUMN motion; ALTER TABLE actions DROP COLUMN arm_switching; "
    "UPDATE schema_version SET version = 3;";

TEST(ActionLibrary, MigratesVersion3ToStoreRecordedMotions) {
  TempDir dir;
  const std::string path = dir.file("v3.db");
  std::vector<Action> stored;
  {
    auto lib = ActionLibrary::open(path);
    Action a = pickSponge();
    a.name = "kept as keyframes";
    a.steps[0].arm(Arm::kRight).free.bits = 1;  // a version-3 column keeps its value
    stored.push_back(a);
    lib.insert(a);
  }
  rawSql(path, kBackToVersion3);
  ASSERT_EQ(rawInt(path, "SELECT count(*) FROM pragma_table_info('arm_states') WHERE name = 'motion'"), 0);
  auto lib = ActionLibrary::open(path);
  EXPECT_EQ(lib.openedSchemaVersion(), 3);
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), ActionLibrary::kSchemaVersion);
  EXPECT_EQ(rawInt(path, "SELECT count(*) FROM arm_states WHERE motion IS NOT NULL"), 0);
  const Action migrated = *lib.findByName("kept as keyframes");
  EXPECT_EQ(test::differenceBetween(migrated, stored[0], 1e-12), "");
  for (const auto& step : migrated.steps)
    for (Arm arm : kArms) EXPECT_TRUE(step.arm(arm).motion.empty()) << "a migrated step is a keyframe";
  // A motion is stored and read back sample by sample.
  Action wipe = pickSponge();
  wipe.name = "wipe";
  for (int i = 0; i < 5; ++i)
    wipe.steps[1].arm(Arm::kRight).motion.push_back(
        makePose(-0.02 * i, 0.01 * (i % 2), 0.0, 0.0, 0.1 * i, 0.0));
  const auto id = lib.insert(wipe);
  const Action back = *ActionLibrary::open(path).load(id);
  EXPECT_EQ(test::differenceBetween(back, wipe, 1e-12), "");
  EXPECT_EQ(rawInt(path, "SELECT length(motion) FROM arm_states WHERE motion IS NOT NULL"), 5 * 7 * 8);
  // A stored motion BLOB of the wrong size is refused with the step named.
  rawSql(path, "UPDATE arm_states SET motion = X'00' WHERE motion IS NOT NULL");
  EXPECT_THROW_WITH_MESSAGE(ActionLibrary::open(path).load(id), LibraryError,
                            HasSubstr("step 2: motion BLOB size is not a multiple of 56"));
}

// A version-4 file: a new library taken back to the version-4 layout (the actions'
// arm_switching column dropped, the version row 4), as every build before version 5 wrote it.
constexpr const char* kBackToVersion4 =
    "ALTER TABLE actions DROP COLUMN arm_switching; UPDATE schema_version SET version = 4;";

TEST(ActionLibrary, MigratesVersion4ToStoreArmSwitchingAndKeepsEveryAction) {
  TempDir dir;
  const std::string path = dir.file("v4.db");
  Action wipe = pickSponge();
  wipe.name = "wipe with a path";
  wipe.steps[1].arm(Arm::kRight).motion = {makePose(-0.02, 0.01, 0.0, 0.0, 0.0, 0.0)};  // a version-4 column
  Action pushed = pickSponge();
  pushed.name = "free x";
  pushed.steps[0].arm(Arm::kRight).free.bits = 1;  // a version-3 column
  {
    auto lib = ActionLibrary::open(path);
    lib.insert(wipe);
    lib.insert(pushed);
  }
  rawSql(path, kBackToVersion4);
  ASSERT_EQ(rawInt(path, "SELECT count(*) FROM pragma_table_info('actions') WHERE name = 'arm_switching'"), 0);
  auto lib = ActionLibrary::open(path);
  EXPECT_EQ(lib.openedSchemaVersion(), 4);
  EXPECT_EQ(rawInt(path, "SELECT version FROM schema_version"), 5);
  ASSERT_EQ(lib.list().size(), 2u);
  // Everything kept, and the setting is the behaviour those actions had: auto.
  for (const Action& before : {wipe, pushed}) {
    const Action migrated = *lib.findByName(before.name);
    EXPECT_EQ(migrated.arm_switching, ArmSwitchingSetting::kAuto) << before.name;
    EXPECT_EQ(test::differenceBetween(migrated, before, 1e-12), "") << before.name;
  }
  // Each setting is stored by insert and by save, and read back.
  Action never = pickSponge();
  never.name = "never switch";
  never.arm_switching = ArmSwitchingSetting::kNever;
  const auto id = lib.insert(never);
  EXPECT_EQ(ActionLibrary::open(path).load(id)->arm_switching, ArmSwitchingSetting::kNever);
  never.id = id;
  never.arm_switching = ArmSwitchingSetting::kAlways;
  lib.save(never);
  EXPECT_EQ(ActionLibrary::open(path).load(id)->arm_switching, ArmSwitchingSetting::kAlways);
  // Text the schema does not know is refused by the column's CHECK.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    char* err = nullptr;
    const int rc = sqlite3_exec(db, "UPDATE actions SET arm_switching = 'sometimes'", nullptr, nullptr, &err);
    const std::string msg = err ? err : "";
    sqlite3_free(err);
    sqlite3_close(db);
    EXPECT_NE(rc, SQLITE_OK);
    EXPECT_THAT(msg, HasSubstr("CHECK constraint failed"));
  }
  EXPECT_EQ(ActionLibrary::open(path).load(id)->arm_switching, ArmSwitchingSetting::kAlways);
}

}  // namespace
}  // namespace pbd
