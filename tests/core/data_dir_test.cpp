// The run-time file lookup: environment first, then the install beside the program, then the
// checkout, and a missing folder named where an installed pbd looks.
#include "pbd/core/data_dir.h"

#include <filesystem>
#include <map>
#include <string>

#include "util/test_util.h"

namespace pbd {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  test::TempDir tmp;
  std::map<std::string, std::string> env;
  fs::path prefix() const { return tmp.path() / "prefix"; }
  fs::path checkout() const { return tmp.path() / "checkout"; }

  DataDirSources sources() const {
    DataDirSources s;
    s.getenv = [this](const char* name) -> const char* {
      auto it = env.find(name);
      return it == env.end() ? nullptr : it->second.c_str();
    };
    s.program_dir = (prefix() / "bin").string();
    s.checkout_dir = checkout().string();
    return s;
  }
};

TEST(DataDir, FolderNamesAndVariables) {
  EXPECT_STREQ(toString(DataKind::kRobots), "robots");
  EXPECT_STREQ(toString(DataKind::kDatasets), "datasets");
  EXPECT_STREQ(toString(DataKind::kGui), "gui");
  EXPECT_EQ(environmentVariable(DataKind::kRobots), "PBD_ROBOTS_DIR");
  EXPECT_EQ(environmentVariable(DataKind::kDatasets), "PBD_DATASETS_DIR");
  EXPECT_EQ(environmentVariable(DataKind::kGui), "PBD_GUI_DIR");
}

TEST(DataDir, CheckoutWhenNothingIsInstalled) {
  Fixture f;
  fs::create_directories(f.checkout() / "robots");
  EXPECT_EQ(resolveDataDir(DataKind::kRobots, f.sources()), (f.checkout() / "robots").string());
}

TEST(DataDir, InstallBesideTheProgramComesBeforeTheCheckout) {
  Fixture f;
  fs::create_directories(f.checkout() / "datasets");
  fs::create_directories(f.prefix() / "share/pbd/datasets");
  EXPECT_EQ(resolveDataDir(DataKind::kDatasets, f.sources()), (f.prefix() / "share/pbd/datasets").string());
  // Only the kind that is installed: gui/ still comes from the checkout.
  fs::create_directories(f.checkout() / "gui");
  EXPECT_EQ(resolveDataDir(DataKind::kGui, f.sources()), (f.checkout() / "gui").string());
}

TEST(DataDir, EnvironmentComesFirst) {
  Fixture f;
  fs::create_directories(f.prefix() / "share/pbd/robots");
  f.env["PBD_DATA_DIR"] = "/opt/pbd/share/pbd";
  EXPECT_EQ(resolveDataDir(DataKind::kRobots, f.sources()), "/opt/pbd/share/pbd/robots");
  f.env["PBD_ROBOTS_DIR"] = "/my/robots";
  EXPECT_EQ(resolveDataDir(DataKind::kRobots, f.sources()), "/my/robots");
  // Another kind's variable does not apply; an empty one counts as unset.
  f.env["PBD_GUI_DIR"] = "";
  EXPECT_EQ(resolveDataDir(DataKind::kGui, f.sources()), "/opt/pbd/share/pbd/gui");
}

TEST(DataDir, MissingEverywhereNamesTheInstallPath) {
  Fixture f;
  EXPECT_EQ(resolveDataDir(DataKind::kGui, f.sources()), (f.prefix() / "share/pbd/gui").string());
  DataDirSources unknown_program = f.sources();
  unknown_program.program_dir.clear();
  EXPECT_EQ(resolveDataDir(DataKind::kGui, unknown_program), "gui");
}

TEST(DataDir, ThisProcessFindsTheCheckoutItWasBuiltFrom) {
  // The test runs from the build tree, where nothing is installed beside it.
  if (std::getenv("PBD_ROBOTS_DIR") || std::getenv("PBD_DATA_DIR")) GTEST_SKIP() << "PBD_ROBOTS_DIR/PBD_DATA_DIR set";
  EXPECT_EQ(fs::canonical(dataDir(DataKind::kRobots)), fs::canonical(fs::path(PBD_SOURCE_DIR) / "robots"));
}

}  // namespace
}  // namespace pbd
