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
  // Worded for both ways of getting here: --no-collision-check, or a command whose default is off.
  std::cerr << "warning: collision checking is off: the motion between keyframes is not checked, so an arm may "
               "sweep through the table, an object or the other arm (--collision-check turns it on)\n";
}

}  // namespace pbd::cli
