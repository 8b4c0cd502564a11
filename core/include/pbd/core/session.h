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
//   snapshot() does not wait for that lock: EXECUTE ACTION perceives and plans under it
//   (up to a few hundred ms), and a reader then gets the state as the last change left
//   it (published when each holder of the lock lets go), which is what every answer
//   given so far has acknowledged.
#pragma once

#include <array>
#include <atomic>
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
#include "pbd/core/landmark_naming.h"
#include "pbd/core/motion.h"
#include "pbd/core/repeat.h"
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
  // Whether a microphone listens to this session (a speech front end); TEST MICROPHONE
  // answers by it rather than claim a microphone that is not there. Default false.
  bool microphone = false;
  // How the landmarks perceived at RECORD OBJECT POSES (and EXECUTE ACTION) keep the
  // names the action and the last recording gave the same objects (landmark_naming.h).
  LandmarkNamingOptions naming;
  // REPEAT ACTION UNTIL DONE: its bound and what counts as an object already used (its defaults).
  RepeatOptions repeat;
  // RECORD MOTION: which samples of the arms' path are kept (its defaults).
  MotionRecordingOptions motion;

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
  // Grows with every change of the actions, the current action or the landmarks
  // perceived: what a front end drew, for EditAddress::seen_version.
  std::uint64_t version = 0;
  // Names of current_action's steps and landmarks (parallel to its `steps` and
  // `landmarks`) that stay while others are added or deleted, for the life of the
  // session (not stored in the library). A step or landmark whose content an edit or
  // undo replaced may get a new one.
  std::vector<std::uint64_t> step_ids;
  std::vector<std::uint64_t> landmark_ids;
  // The spoken command waiting for YES or NO (Session::handleSpoken), if any.
  std::optional<Command> question;
  // RECORD MOTION is on (until STOP RECORDING MOTION), and the samples kept per arm so far.
  bool recording_motion = false;
  std::array<std::size_t, 2> motion_samples = {0, 0};
};

// How a front end that may hold an older picture names what an edit applies to: the step
// and landmark it showed (SessionSnapshot::step_ids, landmark_ids), and the
// SessionSnapshot::version it drew. The edit is refused when the step or landmark is gone or changed after that
// version, so a stale view never edits another step than the one it showed.
struct EditAddress {
  std::optional<std::uint64_t> step_id;      // replaces EditRequest::step when given
  std::optional<std::uint64_t> landmark_id;  // replaces EditRequest::landmark when given
  std::optional<std::uint64_t> seen_version;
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
  Response edit(const EditRequest& request, const EditAddress& address = {});
  // "Move to current arm configuration": sets the pose of (step, arm) to the arm's
  // current end-effector pose and joints, in its current frame.
  Response setPoseToCurrentArm(std::size_t step, Arm arm, const EditAddress& address = {});
  // Redo of the last undone change of the current action (the GUI's redo button).
  Response redo();
  // Renames the action with library id `id` (names are unique and not empty).
  Response renameAction(std::int64_t id, const std::string& name);
  // Deletes the action with library id `id` from the library (not undoable); the current
  // action stays current unless it is the one deleted (then the one before it is).
  Response deleteAction(std::int64_t id);

  // While RECORD MOTION is on: adds the arms' end-effector poses now to the recording
  // (MotionRecorder::sample: kept once an arm moved the spacing). Front ends call it at
  // their own rate while the person moves the arms (pbd serve with every joint update,
  // demo scripts along every scripted move). Returns the samples kept (0 when not
  // recording); emits nothing (the snapshot counts the samples).
  int sampleMotion();

  // The state now; while another thread holds the session's lock (a command or edit in
  // progress), the state the last finished one left, without waiting.
  SessionSnapshot snapshot() const;
  // Whether an action executes, without waiting for the lock: true from the moment EXECUTE
  // ACTION (or REPEAT) is taken up, while it still perceives and plans, so that a request
  // that would be refused as "executing" is refused at once rather than after the planning.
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
  // Perceives the landmarks now, named as the action and the last recording named the
  // same objects (landmark_naming.h).
  Status perceiveNamed(std::vector<Landmark>* seen);
  Response savePose(Command command);
  // SAVE POSE and STOP RECORDING MOTION's common end: merges the landmarks perceived into
  // the current action and appends `step` in one stored change; answers `sentence` (nod),
  // or the refusal when the change could not be stored.
  Response appendCurrentStep(Command command, const Step& step, const std::string& sentence);
  // EXECUTE ACTION, or with `other_arm` EXECUTE WITH OTHER ARM (Executor::startWithOtherArm).
  Response executeAction(bool other_arm);
  Response repeatAction();
  Response recordMotion();
  Response stopRecordingMotion();
  // While a motion is recorded only the arm commands (release, hold), TEST MICROPHONE and
  // the two motion commands are carried out: a refusal for any other, or nullopt.
  std::optional<Response> refuseWhileRecording(Command command) const;
  // Both arms' end-effector poses now (right, left).
  std::array<Pose, 2> armPoses() const;
  // The checks EXECUTE ACTION and REPEAT ACTION UNTIL DONE share: a refusal, or nullopt.
  std::optional<Response> refuseExecution(Command command);
  Response stopExecution();
  Response deleteLastPose();
  Response deleteAllPoses();
  Response switchAction(Command command, int direction);
  Response undo();
  Response undoCreation();
  Response applyHistory(bool undo, Command command);
  Response deleteLandmarkOfCurrent(const std::string& name);
  // Runs `change` on library action `id` under the lock unless executing or unknown (refused
  // as `what`: "rename action", "delete action"); emits its answer.
  Response changeAction(std::int64_t id, const std::string& what, const std::function<Response()>& change);
  // Removes action `id` from the library and the session; `next_current` (an index
  // before the removal) becomes current, else the one before it.
  Status removeAction(std::int64_t id, std::optional<std::size_t> next_current);

  // Applies `change` to the current action through its history and stores it.
  Status changeCurrent(const std::string& description, const std::function<Status(Action&)>& change);
  Step currentStep() const;
  // Resolves `address` into `request` (step index, landmark name); the reason for a
  // refusal when what it names is gone or changed since the version it saw, else empty.
  std::string resolve(const EditAddress& address, EditRequest* request) const;
  // Which landmark of `before` the current action's landmark `i` was: the one of its name,
  // else (a rename) the one at the same place whose name is gone; none when it is new.
  std::optional<std::size_t> formerLandmark(const Action& before, std::size_t i) const;
  // After a change of the current action from `before` (nullptr: a new one): keeps the
  // ids of the steps that stayed (in place, or around one step added or deleted) and
  // the landmarks by name, gives the others new ones, and records those whose content
  // differs as changed at a new version.
  void noteChange(const Action* before);
  EditHistory& historyOfCurrent();
  bool loadCurrent(std::string* error);
  void onExecutionFinished(const ExecutionReport& report);
  // The sentence ending a repeated execution: how many repetitions and why it stopped.
  static std::string repeatSentence(const RepeatSummary& summary);
  Response respond(Command command, Response::Outcome outcome, std::string sentence, GazeGesture gaze);
  void emit(const SessionEvent& event);
  // Gestures, says and emits `r` (what handle() does with every answer).
  Response deliver(Response r);
  Response cancelled(Command command, const std::string& why);

  // Holds mutex_; when the outermost holder lets go, publishes the state it leaves
  // (publishSnapshot) for snapshot() callers that find the lock taken.
  class Lock {
   public:
    explicit Lock(const Session& session);
    ~Lock();
    Lock(const Lock&) = delete;
    Lock& operator=(const Lock&) = delete;

   private:
    const Session& session_;
  };
  // The snapshot of the state now (mutex_ held).
  SessionSnapshot buildSnapshot() const;
  // Stores buildSnapshot() as the published snapshot (mutex_ held); when the library
  // cannot be read, none is published and snapshot() waits for the lock instead.
  void publishSnapshot() const;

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
  // Written under mutex_, read without it by executing().
  std::atomic<bool> executing_{false};
  bool stop_requested_ = false;
  // Released since the last saved step: an arm that was not keeps its previous state.
  std::array<bool, 2> released_since_step_ = {false, false};
  std::uint64_t version_ = 0;
  std::uint64_t next_id_ = 0;
  // The action CREATE NEW ACTION made last and the index current before it (UNDO of a creation).
  std::optional<std::int64_t> created_action_;
  std::optional<std::size_t> index_before_creation_;
  // The current action's step and landmark ids (SessionSnapshot::step_ids, landmark_ids)
  // and the version each last changed at.
  std::vector<std::uint64_t> step_ids_;
  std::vector<std::uint64_t> landmark_ids_;
  std::map<std::uint64_t, std::uint64_t> revision_;
  Confirmation confirmation_;
  MotionRecorder motion_;
  std::vector<std::function<void(const SessionEvent&)>> listeners_;
  // How many Locks the thread holding mutex_ holds (changed only under mutex_).
  mutable int lock_depth_ = 0;
  // The state as the last holder of mutex_ left it (snapshot() without the lock).
  mutable std::mutex published_mutex_;
  mutable std::optional<SessionSnapshot> published_;
};

}  // namespace pbd
