// The version `pbd --version` prints: the project's version (project() in the top-level
// CMakeLists.txt, the one place it is written) and the git commit pbd was built from.
#pragma once

namespace pbd::cli {

// "0.2.0".
const char* version();
// 12 hex digits of the commit, with "-dirty" when the build had uncommitted changes to tracked
// files, or "unknown" when built outside a git checkout.
const char* gitCommit();

}  // namespace pbd::cli
