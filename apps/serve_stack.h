// apps/serve_stack.h -- everything `pbd serve` runs, wired once (the command and the tests share it).
//
// One Session over the simulated PR2 and its world as apps/sim_pipeline.h wires them
// (apps::SimRig: SimRobot, SimWorld with grasping, the head-Kinect perception, the
// KeyframeExecutor: the same set-up as `pbd demo-script/execute/trial`), the action
// library, the world provider over the rig (serve_sim_world.h) and the ServeApi.
// With robot "ros" the Session drives the PR2 over ROS 1 instead: RosRobot,
// the head Kinect's cloud through RosCloudSource, speech through sound_play, and a
// KeyframeExecutor over that robot; there is no simulated world to show or rearrange.
#pragma once

#include <memory>
#include <string>

#include "pbd/core/status.h"
#include "pbd/planning/config.h"

namespace pbd {
class Session;
class Voice;
}  // namespace pbd

namespace pbd::serve {

class ServeApi;
class WorldProvider;

struct ServeStackOptions {
  // The action library file (created when missing). Required.
  std::string library_path;
  // The world: a scene file (sim/world.h schema), or "tabletop" (default) for the
  // shipped datasets/scenes/tabletop.json (sim::defaultScenePath()).
  std::string scene = "tabletop";
  // Kinect noise in the simulated head camera. Default true (as `pbd execute`).
  bool camera_noise = true;
  // Simulated seconds per wall-clock second; 1 (default) plays motions at real speed,
  // 0 as fast as possible (tests).
  double real_time_factor = 1.0;
  // Time a simulated gripper takes to open or close, s. Default 0.5.
  double gripper_motion_time = 0.5;
  // "sim" (default): the simulated PR2 and world above. "ros": the PR2 over ROS 1 (needs a
  // build with the bridge, pbd/ros/config.h); scene, camera_noise, real_time_factor and
  // gripper_motion_time are then unused.
  std::string robot = "sim";
  // robot "ros": the master (empty: $ROS_MASTER_URI), the head Kinect's PointCloud2 topic
  // (empty: ros::RosCloudSourceOptions' default) and how long to wait for the robot's
  // topics, actions and services, s. Defaults "", "", 5.
  std::string ros_master;
  std::string ros_cloud_topic;
  double ros_connect_timeout = 5.0;
  // The robot's voice: every answer of the session (to the HTTP API and to spoken
  // commands alike) is said through it. Not owned; must outlive the stack. Default
  // null (silent), as `pbd serve` without --speech.
  Voice* voice = nullptr;
  // Whether spoken commands reach the session (`pbd serve --speech`): TEST MICROPHONE says
  // so. Default false.
  bool microphone = false;
  // Collision checking of the executor (collision-aware IK and checked moves between
  // keyframes, execution/keyframe_executor.h), for both robots; on "ros" the scene is the
  // robot's own body and every object landmark seen now (no table box: the real table's
  // extent is not known to pbd). Default true whenever the collision world is built, as
  // apps::SimRigOptions (docs/safety.md); `pbd serve --no-collision-check` turns it off and
  // warns.
  bool collision_check = PBD_WITH_COLLISION != 0;
  bool IsValid(std::string* error) const;
};

// The scene file `scene` names: "tabletop" or "" -> the shipped default, else the path itself.
std::string serveScenePath(const std::string& scene);

class ServeStack {
 public:
  // Opens the library, loads the robot, starts the session. An error saying what
  // failed (bad options, unreadable library, unknown scene). Library errors (a damaged
  // file) are reported, not thrown.
  static Status create(const ServeStackOptions& options, std::unique_ptr<ServeStack>* out);
  ~ServeStack();

  ServeApi& api();
  // The one session behind the API: `pbd serve --speech` hands spoken commands to it
  // (speech/session_voice.h), so they show up in the state and the event stream.
  Session& session();
  WorldProvider& world();
  // "sim" or "ros".
  const std::string& robotKind() const;
  // The scene's name and file as loaded (robot "ros": "", "").
  const std::string& sceneName() const;
  const std::string& scenePath() const;

 private:
  struct Impl;
  explicit ServeStack(std::unique_ptr<Impl> impl);
  // The "ros" half of create().
  static Status createRos(const ServeStackOptions& options, Impl* impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::serve
