// apps/serve_api.h -- the JSON HTTP API of `pbd serve`, independent of the HTTP library.
//
// One ServeApi wraps one Session (the dialog engine every front end shares), the
// robot it drives (core's Robot: the simulated PR2, or the real one over ROS), the
// world provider and the executor's progress. It answers
// requests given as (method, path, body) so tests can call it without sockets, and it
// publishes every state change as an event for the server-sent-event stream.
//
// Endpoints (bodies and answers are JSON; errors are {"error": "<message>"}):
//   GET  /api/state           everything the GUI draws (see stateJson()); the current action
//                             has "warnings" (core/frame_warnings.h): [{"step", "step_id", "arm",
//                             "kind", "sentence", "fix_label", "fix"}], "fix" the body of the
//                             POST /api/edit that applies the suggested frame (undoable)
//   GET  /api/robot/model     the robot's links and their primitive shapes (URDF collisions)
//                             and per arm the gripper's shapes open and closed ("finger" marks
//                             the fingers) and "tool_frames" (the tool point in the wrist frame)
//   GET  /api/commands        [{"id", "phrase"}] in the order of core/commands.h
//   GET  /api/reachability    {"version", "registration": <report>, "steps": [{"right": R, "left": R}, ...]}
//                             for the current action ("version": the state's version it was
//                             planned for) against the landmarks of the previews (kept while
//                             nothing changed, a record's of the unchanged world, else perceived
//                             now: apps/serve_preview.h; a request overtaken while it waited by
//                             a newer one of the same page, ?client=ID, answers 409 with
//                             "superseded": true): the
//                             executor's partial plan (KeyframeExecutor::preview: registration,
//                             refinement, IK, IK cache, as EXECUTE ACTION would run it). R is
//                             {"reachable", "target" (absolute wrist pose now; absent when the
//                             step's landmark is not found)} and, reachable: "joints" ([7], the
//                             IK solution) and "links" ({link: pose} in base_link, that arm's
//                             links posed at those joints, fingers as the step has them: the
//                             GUI's arm preview); unreachable: "reason" (why); always
//                             "may_touch" (what the step may touch: landmark names, "table").
//                             Each step also has "move": the path check of the move into it
//                             ({"outcome": not_checked|clear|replanned|collides} and, unless
//                             clear, "arm", "link", "obstacle", "fraction" along the move)
//   POST /api/command         {"command": "<id or phrase>"} (carried out at once: never asked back)
//   POST /api/answer          {"answer": "yes" | "no"}: answers the pending question of a spoken
//                             command (state "question": {"command", "sentence"}, null when
//                             none; core/confirmation.h); 409 when nothing is asked
//   POST /api/edit            {"kind": "<kind>", ...} on the current action; kinds and fields:
//                               change_reference_frame: step, arm, frame
//                               change_reference_frames: steps (or step_ids), arm, frame (one undo)
//                               set_relative_pose:      step, arm, pose
//                               set_absolute_pose:      step, arm, pose[, joints]
//                               set_gripper:            step, arm, gripper ("open" | "closed")
//                               set_free_dimensions:    step, arm, free (names of x, y, z, roll, pitch, yaw)
//                               set_arm_switching:      arm_switching ("auto" | "never" | "always"; the action's)
//                               move_to_current_arm:    step, arm
//                               delete_step:            step
//                               delete_landmark:        landmark
//                               rename_landmark:        landmark, name (the steps' frames follow; undoable;
//                                                       409 when the name is empty, taken or unchanged)
//                             steps are numbered from 0 (the GUI labels them from 1).
//                             A page names what it showed instead: "step_id" for step and
//                             "landmark_id" for landmark (the ids of GET /api/state), with
//                             "version" (the state's "version" it drew); 409 when that step
//                             or landmark is gone or changed after that version.
//   POST /api/redo            {}
//   POST /api/select_action   {"id": <library id>}: NEXT/PREVIOUS ACTION until it is current
//   POST /api/action/rename   {"id", "name"}: renames an action of the library (names unique)
//   POST /api/action/delete   {"id"}: deletes an action from the library (not undoable);
//                             (404 no such id; 409 a taken name, executing)
//   POST /api/arm/joints      {"arm", "joints": [7]}: moves a released simulated arm (demonstration);
//                             409 on a robot without ServeRobot::move_arm_by_hand (a real PR2)
//   POST /api/arm/pose        {"arm", "pose"}: IK to that wrist pose (base_link), then as above
//   POST /api/world/move      {"name", "pose"}: moves an object of the world
//   POST /api/world/shuffle   {"seed": n >= 0 (optional, default 1)}: a new situation before
//                             EXECUTE ACTION, drawn from the scene's own variation ranges as
//                             `pbd trial` draws them (WorldProvider::drawSituation); answers the
//                             world and "sentence" (what moved), also sent as a "note" event;
//                             409 when the scene has no ranges or an object is in a hand
//                             Both 409 when the world cannot be rearranged from the page
//                             (WorldProvider::rearrangeRefusal(): a real robot's world)
//   POST /api/generalization  {"situations": n (optional, 1..100, default 10)}: starts the
//                             generalization check of the current action (apps/generalization.h)
//                             in the background, in situations made from the world as it is
//                             now; 409 while one runs, while executing, without an action or
//                             on a robot without a simulated world
//   GET  /api/generalization  the check's progress and result: {"running", "done", "total",
//                             "action_id", "situations" (so far, generalization.h's
//                             documents), "report" (when finished, else null), "error"}
// Status codes: 200 done; 400 malformed body (not JSON, missing or unknown field, wrong
// type); 404 unknown path, action, step, arm, landmark or object; 405 wrong method; 409
// refused by the session or the robot (wrong time: executing, arm stiff, no action;
// no IK solution); the message says why. A request that fails changes nothing.
//
// Events (nextEvents()): "state" (the full stateJson() after every session answer, world
// change and arm move), "response" ({"outcome", "sentence", "gaze", "command"}: what the
// robot said), "robot" (robotJson(), at most every robot_period while the joints change,
// e.g. live during execution), "world" (the world snapshot, whenever an object moved:
// carried in a gripper), "progress" (executor phases: {"step", "num_steps",
// "phase", "detail"}), "note" ({"sentence", "ok", "about": "shuffle" | "success"}: what a
// shuffle did, and after an execution in simulation whether the scene's success criterion
// holds; shown by the page, not said), "generalization" (GET /api/generalization's
// document after each situation of a check and at its end).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <functional>

#include <nlohmann/json_fwd.hpp>

#include "pbd/core/session.h"
#include "serve_world.h"

namespace pbd {
class KeyframeExecutor;
namespace planning {
class RobotModel;
}
}  // namespace pbd

namespace pbd::serve {

struct ApiRequest {
  ApiRequest() = default;
  ApiRequest(std::string method_in, std::string path_in, std::string body_in = "", std::string client_in = "")
      : method(std::move(method_in)), path(std::move(path_in)), body(std::move(body_in)), client(std::move(client_in)) {}
  std::string method;  // "GET", "POST"
  std::string path;    // "/api/state" (no query string)
  std::string body;
  // The page that asks (the query's "client": an id each page makes for itself), or "" when
  // not given. GET /api/reachability supersedes only the same client's older requests.
  std::string client;
};

struct ApiReply {
  int status = 200;
  std::string body;  // JSON
};

struct ServeEvent {
  std::uint64_t seq = 0;  // 1, 2, ... in publication order
  std::string type;       // "state", "response", "robot", "world", "progress", "note", "generalization"
  std::string data;       // one line of JSON
};

// The robot as the API drives it: core's Robot plus the two things a front end needs
// that the interface does not carry. The arms' kinematics (IK for /api/arm/pose and
// /api/reachability, the links the GUI draws) come from the RobotModel given to ServeApi.
struct ServeRobot {
  Robot* robot = nullptr;  // required
  // torso_lift_joint now, m: where the arm chains hang from base_link. Required.
  std::function<double()> torso_height;
  // Moves a released arm to joint positions (simulation: the page stands in for the
  // demonstrator's hand). Empty for a real robot, where a person moves the arm.
  std::function<Status(Arm, const Eigen::VectorXd&)> move_arm_by_hand;
  // Why /api/arm/* is refused when move_arm_by_hand is empty.
  std::string no_move_by_hand_reason = "this robot's arms are moved by hand, not from the page";
};

// Runs the generalization check of `action` in `situations` situations made from the
// world the server shows; the stack gives it (the API itself knows no simulator).
// `on_situation` hears each situation's JSON as it finishes; *report receives the
// report's JSON (apps/generalization.h documents both).
using GeneralizationRunner =
    std::function<Status(const Action& action, int situations,
                         const std::function<void(const std::string& situation)>& on_situation, std::string* report)>;

struct ServeApiOptions {
  // Period of the robot watcher that publishes "robot" events while joints change, s. Default 0.05.
  double robot_period = 0.05;
  // Events kept for slow subscribers; one that falls further behind gets a fresh "state". Default 512.
  std::size_t event_buffer = 512;
  bool IsValid(std::string* error) const;
};

class ServeApi {
 public:
  // All references (and robot.robot) must outlive the ServeApi. `model` is the URDF
  // `robot` is described by (arm chains torso_lift_link -> {r,l}_wrist_roll_link, the
  // link poses the GUI draws). Installs a session listener and the executor's progress
  // listener, and starts the robot watcher thread. Throws std::invalid_argument for bad
  // options, a ServeRobot without robot or torso_height, or a model without the arm chains.
  ServeApi(Session& session, ServeRobot robot, KeyframeExecutor& executor, WorldProvider& world,
           const planning::RobotModel& model, ServeApiOptions options = {});
  ~ServeApi();
  ServeApi(const ServeApi&) = delete;
  ServeApi& operator=(const ServeApi&) = delete;

  ApiReply handle(const ApiRequest& request);
  // Enables POST /api/generalization (without a runner it answers 409 saying why).
  void setGeneralizationRunner(GeneralizationRunner runner);

  // JSON documents (one line).
  std::string stateJson() const;
  std::string robotJson() const;
  std::string robotModelJson() const;

  // Events with seq > after, waiting up to `timeout` for one; empty on timeout or after
  // close(). When `after` is older than the buffer, the first returned event is a fresh
  // "state" (so a subscriber is never left with a stale picture).
  std::vector<ServeEvent> nextEvents(std::uint64_t after, std::chrono::milliseconds timeout);
  // The seq of the latest event (0 before any).
  std::uint64_t lastSeq() const;
  // Wakes every waiting subscriber; nextEvents returns at once from then on.
  void close();
  bool closed() const { return closed_; }

 private:
  struct Impl;
  // The endpoints: a table of (method, path, handler) and one handler per endpoint (serve_api.cpp).
  struct Routes;
  // GET /api/reachability; throws the request error handle() turns into a 409.
  std::string reachabilityJson();
  // POST /api/action/rename and /api/action/delete (body: the parsed request).
  Response libraryEdit(const std::string& path, const nlohmann::json& body);
  // The robot's joint values now by name (torso, arms, fingers at the commanded gripper
  // state): what robotJson() and the arm previews are posed from.
  std::map<std::string, double> jointValues() const;
  void publish(const std::string& type, std::string data);
  void publishSuccessJudgement();
  // GET /api/generalization's document.
  std::string generalizationJson() const;
  void watchRobot();
  // base_link <- torso_lift_link at the robot's torso height now.
  Pose torsoPose() const;

  Session& session_;
  ServeRobot serve_robot_;
  Robot& robot_;
  WorldProvider& world_;
  const planning::RobotModel& model_;
  ServeApiOptions options_;
  std::unique_ptr<Impl> impl_;

  mutable std::mutex events_mutex_;
  std::condition_variable events_cv_;
  std::deque<ServeEvent> events_;
  std::uint64_t seq_ = 0;
  std::atomic<bool> closed_{false};
  std::shared_ptr<std::atomic<bool>> alive_ = std::make_shared<std::atomic<bool>>(true);
  std::thread watcher_;
};

}  // namespace pbd::serve
