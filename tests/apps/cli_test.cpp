// `pbd action ...`, run as the real build/bin/pbd binary: exit codes, messages, and
// what ends up in the library file.
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/library_test_support.h"
#include "pbd/core/action_library.h"
#include "pbd/core/json_exchange.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
namespace fs = std::filesystem;

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::ostream& operator<<(std::ostream& os, const CliResult& r) {
  return os << "exit " << r.exit_code << "\n--- stdout:\n" << r.out << "--- stderr:\n" << r.err;
}

// Runs build/bin/pbd with `args`; `env` sets (value) or unsets (nullopt) variables.
CliResult runPbd(const std::vector<std::string>& args, const std::map<std::string, std::optional<std::string>>& env = {},
                 const std::string& input = "") {
  int in[2], out[2], err[2];
  if (::pipe(in) != 0 || ::pipe(out) != 0 || ::pipe(err) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(in[0], STDIN_FILENO);
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(err[1], STDERR_FILENO);
    for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) ::close(fd);
    for (const auto& [name, value] : env) {
      if (value)
        ::setenv(name.c_str(), value->c_str(), 1);
      else
        ::unsetenv(name.c_str());
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(PBD_CLI_PATH));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(PBD_CLI_PATH, argv.data());
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  ::close(err[1]);
  if (!input.empty()) (void)!::write(in[1], input.data(), input.size());
  ::close(in[1]);
  CliResult r;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open_fds = 2;
  while (open_fds > 0) {
    if (::poll(fds, 2, 30000) <= 0) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP))) continue;
      char buf[8192];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n <= 0) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      } else {
        sinks[i]->append(buf, static_cast<std::size_t>(n));
      }
    }
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::vector<std::string> exampleFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(PBD_SOURCE_DIR) / "examples/actions"))
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<Action> exampleActions() {
  std::vector<Action> all;
  for (const auto& f : exampleFiles())
    for (auto& a : importActionsJson(test::readFile(f), f)) all.push_back(std::move(a));
  return all;
}

// A library with the examples imported through the CLI.
std::string importedExamples(const test::TempDir& dir) {
  const std::string db = dir.file("lib.db");
  for (const auto& f : exampleFiles()) {
    const CliResult r = runPbd({"action", "import", "--db", db, f});
    EXPECT_EQ(r.exit_code, 0) << r;
  }
  return db;
}

void expectError(const CliResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, StartsWith("pbd: error: ")) << r;
  EXPECT_THAT(r.err, HasSubstr(what)) << r;
}

TEST(Cli, CommandsOnAMissingLibraryFailWithoutCreatingIt) {
  test::TempDir dir;
  const std::string db = dir.file("none/lib.db");
  const std::vector<std::vector<std::string>> commands = {
      {"action", "list", "--db", db},      {"action", "list", "--json", "--db", db},
      {"action", "show", "1", "--db", db}, {"action", "export", "--db", db},
      {"action", "rename", "1", "x", "--db", db}, {"action", "delete", "1", "--db", db},
      {"action", "duplicate", "1", "--db", db}};
  for (const auto& c : commands) {
    const CliResult r = runPbd(c);
    expectError(r, db + " does not exist");
    EXPECT_TRUE(r.out.empty()) << r;
  }
  EXPECT_FALSE(fs::exists(db));
  EXPECT_FALSE(fs::exists(dir.file("none")));
}

TEST(Cli, ImportThenListAndShow) {
  test::TempDir dir;
  const std::string db = importedExamples(dir);
  const std::vector<Action> examples = exampleActions();
  ASSERT_GE(examples.size(), 2u);

  const CliResult list = runPbd({"action", "list", "--db", db});
  ASSERT_EQ(list.exit_code, 0) << list;
  EXPECT_TRUE(list.err.empty()) << list;
  for (std::size_t i = 0; i < examples.size(); ++i)
    EXPECT_THAT(list.out, HasSubstr(std::to_string(i + 1) + "   " + examples[i].name)) << list;

  const CliResult json = runPbd({"action", "list", "--db", db, "--json"});
  ASSERT_EQ(json.exit_code, 0) << json;
  const auto entries = nlohmann::json::parse(json.out);
  ASSERT_EQ(entries.size(), examples.size());
  for (std::size_t i = 0; i < examples.size(); ++i) {
    EXPECT_EQ(entries[i]["id"], static_cast<std::int64_t>(i + 1));
    EXPECT_EQ(entries[i]["name"], examples[i].name);
    EXPECT_EQ(entries[i]["steps"], examples[i].steps.size());
    EXPECT_EQ(entries[i]["landmarks"], examples[i].landmarks.size());
  }

  // The poses as stored (the file's 6-digit quaternions, normalized), which is what
  // `show` prints.
  const std::vector<Action> stored = ActionLibrary::open(db).loadAll();
  ASSERT_EQ(stored.size(), examples.size());
  for (std::size_t i = 0; i < examples.size(); ++i) {
    const Action& a = stored[i];
    ASSERT_EQ(test::differenceBetween(examples[i], a, 1e-9), "");
    const CliResult show = runPbd({"action", "show", std::to_string(i + 1), "--db", db});
    ASSERT_EQ(show.exit_code, 0) << show;
    EXPECT_THAT(show.out, HasSubstr("Action " + std::to_string(i + 1) + ": " + a.name));
    for (const auto& l : a.landmarks) {
      EXPECT_THAT(show.out, HasSubstr(l.name));
      EXPECT_THAT(show.out, HasSubstr(toString(l.type)));
      EXPECT_THAT(show.out, HasSubstr(formatPose(l.pose)));
      if (l.type == LandmarkType::kMarker) {
        EXPECT_THAT(show.out, HasSubstr("marker id " + std::to_string(l.marker_id)));
      }
    }
    for (const auto& s : a.steps)
      for (Arm arm : kArms) EXPECT_THAT(show.out, HasSubstr(formatPose(s.arm(arm).pose)));
    // One table row per arm state: step count * 2 lines name an arm.
    std::size_t rows = 0;
    for (std::size_t p = 0; (p = show.out.find(" right ", p)) != std::string::npos; ++p) ++rows;
    EXPECT_EQ(rows, a.steps.size()) << show;
    // By name gives the same.
    const CliResult by_name = runPbd({"action", "show", a.name, "--db", db});
    EXPECT_EQ(by_name.exit_code, 0);
    EXPECT_EQ(by_name.out, show.out);
    // --json is an exchange document of exactly this action.
    const CliResult sj = runPbd({"action", "show", a.name, "--json", "--db", db});
    ASSERT_EQ(sj.exit_code, 0) << sj;
    const auto back = importActionsJson(sj.out, "show --json");
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(test::differenceBetween(a, back[0], 1e-12), "");
  }

  expectError(runPbd({"action", "show", "99", "--db", db}), "no action '99'");
  expectError(runPbd({"action", "show", "no such action", "--db", db}), "no action 'no such action'");
}

TEST(Cli, ExportImportRoundTrip) {
  test::TempDir dir;
  const std::string db = importedExamples(dir);
  const std::string file = dir.file("all.json");
  const CliResult exp = runPbd({"action", "export", "--db", db, "-o", file});
  ASSERT_EQ(exp.exit_code, 0) << exp;
  EXPECT_THAT(exp.out, HasSubstr(file));
  const CliResult to_stdout = runPbd({"action", "export", "--db", db});
  ASSERT_EQ(to_stdout.exit_code, 0);
  EXPECT_EQ(to_stdout.out, test::readFile(file));

  const std::string db2 = dir.file("copy.db");
  const CliResult imp = runPbd({"action", "import", "--db", db2, file});
  ASSERT_EQ(imp.exit_code, 0) << imp;
  const auto original = ActionLibrary::open(db).loadAll();
  const auto copied = ActionLibrary::open(db2).loadAll();
  ASSERT_EQ(original.size(), copied.size());
  for (std::size_t i = 0; i < original.size(); ++i)
    EXPECT_EQ(test::differenceBetween(original[i], copied[i], 1e-12), "");

  // A selection, by id and by name, in the order given, without repeats.
  const CliResult some = runPbd({"action", "export", "--db", db, "2", original[0].name, "2"});
  ASSERT_EQ(some.exit_code, 0) << some;
  const auto selected = importActionsJson(some.out, "stdout");
  ASSERT_EQ(selected.size(), 2u);
  EXPECT_EQ(selected[0].name, original[1].name);
  EXPECT_EQ(selected[1].name, original[0].name);
  expectError(runPbd({"action", "export", "--db", db, "1", "nope"}), "no action 'nope'");

  // Import from standard input.
  const std::string db3 = dir.file("stdin.db");
  const CliResult piped = runPbd({"action", "import", "--db", db3, "-"}, {}, test::readFile(file));
  ASSERT_EQ(piped.exit_code, 0) << piped;
  EXPECT_EQ(ActionLibrary::open(db3).list().size(), original.size());
}

TEST(Cli, MalformedImportChangesNothing) {
  test::TempDir dir;
  const std::string db = importedExamples(dir);
  const std::string before = test::readFile(db);

  auto doc = nlohmann::json::parse(exportActionsJson(exampleActions()));
  // The second action is broken: the first must not be imported either.
  doc["actions"][0]["name"] = "fresh name";
  doc["actions"][1]["steps"][0]["left"]["frame"] = "ghost";
  const std::string bad = dir.file("bad.json");
  test::writeFile(bad, doc.dump(2));
  expectError(runPbd({"action", "import", "--db", db, bad}),
              bad + ": actions[1].steps[0].left.frame: landmark 'ghost' is not defined in this action");

  const std::string syntax = dir.file("syntax.json");
  test::writeFile(syntax, "{\"format\": \"pbd-actions\", \"version\": 1, \"actions\": [");
  expectError(runPbd({"action", "import", "--db", db, syntax}), syntax + ": invalid JSON");
  expectError(runPbd({"action", "import", "--db", db, dir.file("missing.json")}), dir.file("missing.json"));
  EXPECT_EQ(test::readFile(db), before);
  EXPECT_EQ(ActionLibrary::open(db).list().size(), exampleActions().size());

  // A bad file does not create a library either.
  const std::string fresh = dir.file("fresh.db");
  expectError(runPbd({"action", "import", "--db", fresh, bad}), "ghost");
  EXPECT_FALSE(fs::exists(fresh));
}

TEST(Cli, NameClashesAreRefusedOrRenamed) {
  test::TempDir dir;
  const std::string db = importedExamples(dir);
  const std::string before = test::readFile(db);
  const std::string file = exampleFiles().front();
  const std::string name = importActionsJson(test::readFile(file), file).front().name;
  const CliResult again = runPbd({"action", "import", "--db", db, file});
  expectError(again, "an action named '" + name + "' already exists");
  EXPECT_THAT(again.err, HasSubstr("--rename-duplicates"));
  EXPECT_EQ(test::readFile(db), before);

  const std::size_t count = exampleActions().size();
  for (int round = 2; round <= 3; ++round) {
    const CliResult renamed = runPbd({"action", "import", "--db", db, "--rename-duplicates", file});
    ASSERT_EQ(renamed.exit_code, 0) << renamed;
    const std::string new_name = name + " (" + std::to_string(round) + ")";
    EXPECT_THAT(renamed.out, HasSubstr(new_name));
    auto lib = ActionLibrary::open(db);
    ASSERT_TRUE(lib.findByName(new_name).has_value());
    EXPECT_EQ(lib.list().size(), count + static_cast<std::size_t>(round) - 1);
  }
}

TEST(Cli, RenameDeleteDuplicate) {
  test::TempDir dir;
  const std::string db = importedExamples(dir);
  const auto names = [&] {
    std::vector<std::string> n;
    for (const auto& e : ActionLibrary::open(db).list()) n.push_back(e.name);
    return n;
  };
  const std::vector<std::string> start = names();

  CliResult r = runPbd({"action", "rename", "--db", db, "1", "wipe the table"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(names()[0], "wipe the table");
  expectError(runPbd({"action", "rename", "--db", db, "wipe the table", start[1]}), "already exists");
  expectError(runPbd({"action", "rename", "--db", db, "1", ""}), "must not be empty");
  EXPECT_EQ(names()[0], "wipe the table");

  r = runPbd({"action", "duplicate", "--db", db, "wipe the table"});
  ASSERT_EQ(r.exit_code, 0) << r;
  r = runPbd({"action", "duplicate", "--db", db, "1", "second copy"});
  ASSERT_EQ(r.exit_code, 0) << r;
  auto after = names();
  ASSERT_EQ(after.size(), start.size() + 2);
  EXPECT_EQ(after[after.size() - 2], "wipe the table (copy)");
  EXPECT_EQ(after.back(), "second copy");
  {
    auto lib = ActionLibrary::open(db);
    Action copy = *lib.findByName("second copy");
    copy.name = "wipe the table";
    EXPECT_EQ(test::differenceBetween(*lib.load(1), copy, 1e-12), "");
  }
  expectError(runPbd({"action", "duplicate", "--db", db, "1", start[1]}), "already exists");

  r = runPbd({"action", "delete", "--db", db, "second copy"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(names().size(), start.size() + 1);
  expectError(runPbd({"action", "delete", "--db", db, "second copy"}), "no action 'second copy'");
}

TEST(Cli, HelpOnEverySubcommand) {
  for (const std::string sub : {"list", "show", "export", "import", "rename", "delete", "duplicate"}) {
    const CliResult r = runPbd({"action", sub, "--help"});
    EXPECT_EQ(r.exit_code, 0) << sub << "\n" << r;
    EXPECT_THAT(r.out, AllOf(HasSubstr("action " + sub), HasSubstr("--db"))) << r;
  }
  const CliResult r = runPbd({"action", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r;
  for (const char* sub : {"list", "show", "export", "import", "rename", "delete", "duplicate"})
    EXPECT_THAT(r.out, HasSubstr(sub));
}

TEST(Cli, UsageErrorsExitOneWithThePrefix) {
  test::TempDir dir;
  expectError(runPbd({"action", "show", "--db", dir.file("x.db")}), "ACTION");
  expectError(runPbd({"action", "list", "--frobnicate"}), "frobnicate");
  expectError(runPbd({"action", "import"}), "FILE");
  expectError(runPbd({"action"}), "subcommand");
  EXPECT_FALSE(fs::exists(dir.file("x.db")));
}

TEST(Cli, DefaultLibraryPathComesFromTheEnvironment) {
  test::TempDir dir;
  const std::string file = exampleFiles().front();
  const std::string via_env = dir.file("env/lib.db");
  CliResult r = runPbd({"action", "import", file}, {{"PBD_LIBRARY", via_env}});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(fs::exists(via_env));
  r = runPbd({"action", "list"}, {{"PBD_LIBRARY", via_env}});
  EXPECT_THAT(r.out, HasSubstr(importActionsJson(test::readFile(file), file).front().name));

  const std::string xdg = dir.file("xdg");
  r = runPbd({"action", "import", file}, {{"PBD_LIBRARY", std::nullopt}, {"XDG_DATA_HOME", xdg}});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(fs::exists(xdg + "/pbd/actions.db"));

  const std::string home = dir.file("home");
  r = runPbd({"action", "list"}, {{"PBD_LIBRARY", std::nullopt}, {"XDG_DATA_HOME", std::nullopt}, {"HOME", home}});
  expectError(r, home + "/.local/share/pbd/actions.db does not exist");
}

TEST(Cli, DamagedLibraryIsRefusedUntouched) {
  test::TempDir dir;
  const std::string db = dir.file("junk.db");
  test::writeFile(db, std::string(8192, 'x'));
  for (const std::vector<std::string>& c :
       {std::vector<std::string>{"action", "list", "--db", db},
        std::vector<std::string>{"action", "import", "--db", db, exampleFiles().front()}}) {
    const CliResult r = runPbd(c);
    expectError(r, db + ": not an SQLite database");
  }
  EXPECT_EQ(test::readFile(db), std::string(8192, 'x'));
}

}  // namespace
}  // namespace pbd

namespace pbd {
namespace {

// `pbd serve` refuses a start it cannot make safe, before anything opens the library.
TEST(CliServe, RefusedStartsSayWhyAndCreateNoLibrary) {
  test::TempDir dir;
  const std::string db = dir.file("lib.db");
  expectError(runPbd({"serve", "--db", db, "--bind", "0.0.0.0"}), "give a --token");
  expectError(runPbd({"serve", "--db", db, "--gui-dir", dir.file("nogui")}), "does not exist");
  expectError(runPbd({"serve", "--db", db, "--gui-dir", dir.path().string()}), "run scripts/build-gui.sh");
  expectError(runPbd({"serve", "--db", db, "--port", "70000"}), "70000");
  expectError(runPbd({"serve", "--db", db, "--scene", "moon"}), "scene file 'moon': cannot be opened");
  EXPECT_FALSE(fs::exists(db));
  const CliResult help = runPbd({"serve", "--help"});
  EXPECT_EQ(help.exit_code, 0) << help;
  EXPECT_THAT(help.out, AllOf(HasSubstr("--db"), HasSubstr("--port"), HasSubstr("--bind"), HasSubstr("--token")));
}

}  // namespace
}  // namespace pbd
