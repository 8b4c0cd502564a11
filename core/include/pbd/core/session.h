// pbd/core/session.h -- the session (dialog) engine of the paper's Tables I and II.
//
// A Session holds the experiment state (the actions of the library, the current
// one), reads the robot state through Robot (arm stiffness, grippers, end-effector
// poses) and keeps the world state (the landmarks last perceived). Every command,
// whether spoken, clicked in the GUI, sent over HTTP or issued by a test, goes
// through handle() and gets one Response: what changed, the sentence the robot
// says and the head gesture it makes.
//
// Rules:
// - While an action executes, only STOP EXECUTION is accepted; anything else
//   (commands and edits) is refused with a sentence saying why.
// - A command that makes no sense in the current state (SAVE POSE with no action,
//   NEXT ACTION at the last action, EXECUTE ACTION with no steps) is refused with a
//   sentence that says why, and changes nothing.
// - Every change to an action (saved pose, deleted pose, GUI edit, undo) is written
//   to the library in one transaction before it is acknowledged; if the write fails
//   the change is dropped and the answer says so.
// - A spoken command that moves the robot or deletes, or that the recognizer was unsure
//   of, is asked back (confirmation.h): handleSpoken() says "Did you say ...?" and
//   keeps it pending until answer() or expireQuestion(); any other handle() drops the
//   pending question. handle() itself (the GUI, the HTTP API, tests) never asks back.
// - Thread-safe: one lock serializes commands, edits and execution callbacks, so
//   several front ends may drive one session; requests apply in arrival order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/action_library.h"
#include "pbd/core/commands.h"
#include "pbd/core/confirmation.h"
#include "pbd/core/edits.h"
#include "pbd/core/frame_assignment.h"
#include "pbd/core/history.h"
#include "pbd/core/robot.h"

namespace pbd {

struct SessionOptions {
  FrameAssignmentOptions frames;
  // Undoable changes kept per action.
  std::size_t undo_depth = 200;
  // OPEN/CLOSE HAND during a demonstration also saves a step (with the new gripper
  // state), as the paper's own code did: the moment of grasping is then recorded
  // exactly where the person closed the hand. Default true.
  bool save_step_on_gripper_change = true;

  bool IsValid(std::string* error) const;
};

struct Response {
  enum class Outcome {
    kDone,     // carried out; the state changed as asked
    kNoChange, // nothing to do (the arm was already released, ...); not an error
    kRefused,  // makes no sense now, or failed; nothing changed; the sentence says why
    kAsked,    // a spoken command asked back: nothing changed yet; the sentence is the
               // question, `command` waits for Session::answer()
  };
  Command command = Command::kTestMicrophone;  // meaningless for edits
  Outcome outcome = Outcome::kDone;
  std::string sentence;
  GazeGesture gaze = GazeGesture::kNone;

  bool accepted() const { return outcome != Outcome::kRefused; }
};
const char* toString(Response::Outcome outcome);

// A copy of the session's state, for front ends.
struct SessionSnapshot {
  struct ActionSummary {
    std::int64_t id = 0;
    std::string name;
    std::size_t num_steps = 0;
  };
  std::vector<ActionSummary> actions;
  // Index into `actions` of the current action; nullopt when there is none.
  std::optional<std::size_t> current_index;
  std::optional<Action> current_action;
  std::vector<Landmark> world_landmarks;
  bool executing = false;
  bool can_undo = false;
  bool can_redo = false;
  // The spoken command waiting for YES or NO (Session::handleSpoken), if any.
  std::optional<Command> question;
};

// What listeners hear: every response (to commands, edits and the end of an
// execution), in order.
struct SessionEvent {
  enum class Kind { kResponse, kExecutionFinished };
  Kind kind = Kind::kResponse;
  Response response;
};

class Session {
 public:
  // The session keeps references: all of them must outlive it. `voice` may be null
  // (silent). Loads the list of actions from `library`; the current action is the
  // first one, if any. Throws std::invalid_argument when options are invalid.
  Session(Robot& robot, LandmarkSource& landmarks, Executor& executor, Voice* voice, ActionLibrary& library,
          SessionOptions options = {});
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  Response handle(Command command);
  // A phrase or an id (see parseCommand); an unknown one is refused with a sentence
  // that quotes it.
  Response handle(std::string_view text);

  // A command heard by speech; `uncertain`: the recognizer's margin was low. Carried out
  // as handle() does, unless it must be asked back (asksBack(), or uncertain, and not
  // while executing, where handle()'s rules apply at once): then the answer is the
  // question (kAsked) and the command waits for answer().
  Response handleSpoken(Command command, bool uncertain);
  // The answer to the pending question: YES carries its command out (handle()), NO
  // cancels it (kNoChange). Refused when no question is pending.
  Response answer(Answer answer);
  // No answer came in time: the pending question is cancelled (kNoChange; also when
  // there is none, with an empty sentence and nothing said).
  Response expireQuestion();

  // Applies a GUI edit to the current action (undoable with UNDO or undo()).
  Response edit(const EditRequest& request);
  // "Move to current arm configuration": sets the pose of (step, arm) to the arm's
  // current end-effector pose and joints, in its current frame.
  Response setPoseToCurrentArm(std::size_t step, Arm arm);
  // Redo of the last undone change of the current action (the GUI's redo button).
  Response redo();

  SessionSnapshot snapshot() const;
  bool executing() const;

  // Registers a listener, called (under the session's lock, so it must not call back
  // into the session from another thread and wait) for every event.
  void addListener(std::function<void(const SessionEvent&)> listener);

 private:
  Response dispatch(Command command);
  Response releaseOrHold(Command command, Arm arm, bool stiff);
  Response openOrClose(Command command, Arm arm, GripperState target);
  Response createNewAction();
  Response recordObjectPoses();
  Response savePose(Command command);
  Response executeAction();
  Response stopExecution();
  Response deleteLastPose();
  Response deleteAllPoses();
  Response switchAction(Command command, int direction);
  Response undo();
  Response applyHistory(bool undo, Command command);

  // Applies `change` to the current action through its history and stores it.
  Status changeCurrent(const std::string& description, const std::function<Status(Action&)>& change);
  Step currentStep() const;
  EditHistory& historyOfCurrent();
  bool loadCurrent(std::string* error);
  void onExecutionFinished(const ExecutionReport& report);
  Response respond(Command command, Response::Outcome outcome, std::string sentence, GazeGesture gaze);
  void emit(const SessionEvent& event);
  // Gestures, says and emits `r` (what handle() does with every answer).
  Response deliver(Response r);
  Response cancelled(Command command, const std::string& why);

  Robot& robot_;
  LandmarkSource& landmarks_;
  Executor& executor_;
  Voice* voice_;
  ActionLibrary& library_;
  SessionOptions options_;

  mutable std::recursive_mutex mutex_;
  std::vector<std::int64_t> action_ids_;
  std::optional<std::size_t> current_index_;
  std::optional<Action> current_;
  std::map<std::int64_t, EditHistory> histories_;
  std::vector<Landmark> world_;
  bool executing_ = false;
  bool stop_requested_ = false;
  Confirmation confirmation_;
  std::vector<std::function<void(const SessionEvent&)>> listeners_;
};

}  // namespace pbd
