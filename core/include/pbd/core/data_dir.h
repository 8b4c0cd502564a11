// pbd/core/data_dir.h -- where pbd finds the files it needs at run time.
//
// One lookup for every run-time file pbd ships: the PR2 description (robots/), the scenes,
// examples and benchmark tasks (datasets/) and the browser GUI (gui/). A build tree finds
// them in the checkout it was built from; an installed pbd (`cmake --install`, the .deb)
// finds them under <prefix>/share/pbd, next to its bin/, so the checkout is not needed.
#pragma once

#include <functional>
#include <string>

namespace pbd {

enum class DataKind { kRobots, kDatasets, kGui };

// "robots", "datasets", "gui": the folder's name in the checkout and under <prefix>/share/pbd.
const char* toString(DataKind kind);
// The environment variable that names the folder of `kind` outright: "PBD_ROBOTS_DIR",
// "PBD_DATASETS_DIR", "PBD_GUI_DIR".
std::string environmentVariable(DataKind kind);

// Where the lookup may look. dataDir() fills it from the process; tests give their own.
struct DataDirSources {
  // Returns the value of an environment variable, or nullptr when it is unset.
  std::function<const char*(const char*)> getenv;
  // The folder of the running program ("" when unknown).
  std::string program_dir;
  // The checkout the libraries were built from ("" for none).
  std::string checkout_dir;
};

// The folder of `kind`, the first of:
//  1. $PBD_ROBOTS_DIR / $PBD_DATASETS_DIR / $PBD_GUI_DIR (that kind's variable), when set;
//  2. $PBD_DATA_DIR/<name>, when PBD_DATA_DIR is set (an installed tree's <prefix>/share/pbd);
//  3. <program_dir>/../share/pbd/<name>, when that folder exists (an installed pbd);
//  4. <checkout_dir>/<name>, when that folder exists (a build tree);
// else (3) (or <name> relative to the working directory when the program's folder is unknown),
// so that the error a missing file then causes names where an installed pbd looks.
std::string resolveDataDir(DataKind kind, const DataDirSources& sources);

// resolveDataDir() for this process: its environment, the folder of /proc/self/exe, and the
// checkout pbd was built from.
std::string dataDir(DataKind kind);

}  // namespace pbd
