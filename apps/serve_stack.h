// apps/serve_stack.h -- everything `pbd serve` runs, wired once (the command and the tests share it).
//
// One Session with the simulated PR2 (sim::SimRobot), the KeyframeExecutor, the
// action library and the world provider, plus the ServeApi over them.
#pragma once

#include <memory>
#include <string>

#include "pbd/core/status.h"

namespace pbd::serve {

class ServeApi;
class WorldProvider;

struct ServeStackOptions {
  // The action library file (created when missing). Required.
  std::string library_path;
  // The world: "tabletop" (default) is the built-in table with two boxes (TEMPORARY,
  // see serve_temporary_world.h); scene files come with sim/world.h.
  std::string scene = "tabletop";
  // Simulated seconds per wall-clock second; 1 (default) plays motions at real speed,
  // 0 as fast as possible (tests).
  double real_time_factor = 1.0;
  // Time a simulated gripper takes to open or close, s. Default 0.5.
  double gripper_motion_time = 0.5;
  bool IsValid(std::string* error) const;
};

// Builds the world named by `scene`: the one place where the world provider is chosen.
Status makeServeWorld(const std::string& scene, std::unique_ptr<WorldProvider>* out);

class ServeStack {
 public:
  // Opens the library, loads the robot, starts the session. An error saying what
  // failed (bad options, unreadable library, unknown scene). Library errors (a damaged
  // file) are reported, not thrown.
  static Status create(const ServeStackOptions& options, std::unique_ptr<ServeStack>* out);
  ~ServeStack();

  ServeApi& api();
  WorldProvider& world();

 private:
  struct Impl;
  explicit ServeStack(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::serve
