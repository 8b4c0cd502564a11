// `--collision-check` / `--no-collision-check` (commands.h).
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.h"

namespace pbd::cli {

CLI::Option* addCollisionCheckFlag(CLI::App* cmd, bool* on) {
  return cmd->add_flag("--collision-check,!--no-collision-check", *on,
                       std::string(kCollisionCheckHelp) + "; --no-collision-check moves unchecked (default " +
                           (*on ? "on" : "off") + ")");
}

void warnIfUnchecked(bool on) {
  if (on) return;
  std::cerr << "warning: --no-collision-check: the motion is not checked; an arm may sweep through the table, an "
               "object or the other arm\n";
}

}  // namespace pbd::cli
