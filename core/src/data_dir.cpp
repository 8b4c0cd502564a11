// The run-time file lookup (data_dir.h).
#include "pbd/core/data_dir.h"

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace pbd {

namespace fs = std::filesystem;

const char* toString(DataKind kind) {
  switch (kind) {
    case DataKind::kRobots: return "robots";
    case DataKind::kDatasets: return "datasets";
    case DataKind::kGui: return "gui";
  }
  return "?";
}

std::string environmentVariable(DataKind kind) {
  std::string name = toString(kind);
  for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return "PBD_" + name + "_DIR";
}

namespace {

const char* nonEmpty(const char* value) { return value && *value ? value : nullptr; }

bool isDirectory(const fs::path& p) {
  std::error_code ec;  // an unreadable path is simply not the one
  return fs::is_directory(p, ec);
}

}  // namespace

std::string resolveDataDir(DataKind kind, const DataDirSources& sources) {
  const std::string name = toString(kind);
  if (sources.getenv) {
    if (const char* dir = nonEmpty(sources.getenv(environmentVariable(kind).c_str()))) return dir;
    if (const char* root = nonEmpty(sources.getenv("PBD_DATA_DIR"))) return (fs::path(root) / name).string();
  }
  // The install layout (cmake/PbdInstall.cmake): <prefix>/bin/pbd and <prefix>/share/pbd/<name>.
  const fs::path installed = sources.program_dir.empty()
                                 ? fs::path(name)
                                 : (fs::path(sources.program_dir) / ".." / "share" / "pbd" / name).lexically_normal();
  if (!sources.program_dir.empty() && isDirectory(installed)) return installed.string();
  if (!sources.checkout_dir.empty()) {
    const fs::path checkout = fs::path(sources.checkout_dir) / name;
    if (isDirectory(checkout)) return checkout.string();
  }
  return installed.string();
}

std::string dataDir(DataKind kind) {
  DataDirSources sources;
  sources.getenv = [](const char* variable) -> const char* { return std::getenv(variable); };
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) sources.program_dir = exe.parent_path().string();
  sources.checkout_dir = PBD_CHECKOUT_DIR;
  return resolveDataDir(kind, sources);
}

}  // namespace pbd
