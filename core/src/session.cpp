#include "pbd/core/session.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>
#include <utility>

#include "pbd/core/refusal.h"

namespace pbd {
namespace {

const char* armWord(Arm arm) { return arm == Arm::kRight ? "Right" : "Left"; }

GazeGesture glanceAt(Arm arm) { return arm == Arm::kRight ? GazeGesture::kGlanceRightHand : GazeGesture::kGlanceLeftHand; }

std::string lowerFirst(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(s[0])));
  return s;
}

std::string withoutFinalPeriod(std::string s) {
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

// The same arm states (frames, poses, grippers, joints): a step saved twice.
bool sameArmStates(const Step& a, const Step& b) {
  for (Arm arm : kArms) {
    const ArmState& x = a.arm(arm);
    const ArmState& y = b.arm(arm);
    if (x.frame != y.frame || x.gripper != y.gripper || x.joints != y.joints || !x.pose.isApprox(y.pose, 1e-12))
      return false;
  }
  return true;
}

// The same landmark as recorded (name, type, pose, descriptor, model points).
bool sameLandmark(const Landmark& a, const Landmark& b) {
  return a.name == b.name && a.type == b.type && a.pose.isApprox(b.pose, 1e-12) && a.dimensions == b.dimensions &&
         a.marker_id == b.marker_id && a.points == b.points;
}

// A refusal in the one wording (refusal.h): "<WHAT> refused: <reason>. <advice>.", WHAT
// the command's phrase unless `what` names the request (an edit, rename, redo).
Response refuse(Command command, std::string_view reason, std::string_view advice = {},
                GazeGesture gaze = GazeGesture::kShake, std::string_view what = {}) {
  Response r;
  r.command = command;
  r.outcome = Response::Outcome::kRefused;
  r.sentence = refusal(what.empty() ? commandInfo(command).phrase : what, reason, advice);
  r.gaze = gaze;
  return r;
}

// The refusal while an action executes, one wording for every command and edit.
Response busy(Command command, std::string_view what = {}, GazeGesture gaze = GazeGesture::kShake) {
  return refuse(command, "an action is executing", kStopExecutionFirst, gaze, what);
}

}  // namespace

const char* toString(Response::Outcome outcome) {
  switch (outcome) {
    case Response::Outcome::kDone: return "done";
    case Response::Outcome::kNoChange: return "no_change";
    case Response::Outcome::kRefused: return "refused";
    case Response::Outcome::kAsked: return "asked";
  }
  return "refused";
}

bool SessionOptions::IsValid(std::string* error) const {
  if (!frames.IsValid(error)) return false;
  if (!naming.IsValid(error)) return false;
  if (undo_depth == 0) {
    if (error) *error = "undo_depth must be at least 1";
    return false;
  }
  if (std::string why; !repeat.IsValid(&why)) {
    if (error) *error = "repeat: " + why;
    return false;
  }
  if (std::string why; !motion.IsValid(&why)) {
    if (error) *error = "motion: " + why;
    return false;
  }
  return true;
}

Session::Session(Robot& robot, LandmarkSource& landmarks, Executor& executor, Voice* voice, ActionLibrary& library,
                 SessionOptions options)
    : robot_(robot), landmarks_(landmarks), executor_(executor), voice_(voice), library_(library),
      options_(std::move(options)), motion_(options_.motion) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("session options: " + error);
  for (const auto& entry : library_.list()) action_ids_.push_back(entry.id);
  if (!action_ids_.empty()) {
    current_index_ = 0;
    if (!loadCurrent(&error)) throw LibraryError(error);
  }
}

Session::~Session() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (executing_) executor_.stop();
}

Response Session::respond(Command command, Response::Outcome outcome, std::string sentence, GazeGesture gaze) {
  Response r;
  r.command = command;
  r.outcome = outcome;
  r.sentence = std::move(sentence);
  r.gaze = gaze;
  return r;
}

void Session::emit(const SessionEvent& event) {
  // Readers that find the lock taken get the published state: publish it before anyone
  // hears of the event, so that a client acting on the event never reads an older state
  // (mutex_ is held: every emit is made under a Lock).
  publishSnapshot();
  for (const auto& listener : listeners_) listener(event);
}

void Session::addListener(std::function<void(const SessionEvent&)> listener) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  listeners_.push_back(std::move(listener));
}

Response Session::handle(std::string_view text) {
  if (auto command = parseCommand(text)) return handle(*command);
  Lock lock(*this);
  Response r;
  r.outcome = Response::Outcome::kRefused;
  r.sentence = refusal("command", "'" + std::string(text) + "' is not a command",
                       "Use one of the command buttons (their labels are the phrases to say)");
  r.gaze = GazeGesture::kShake;
  robot_.gesture(r.gaze);
  if (voice_) voice_->say(r.sentence);
  emit({SessionEvent::Kind::kResponse, r});
  return r;
}

Response Session::handle(Command command) {
  Lock lock(*this);
  confirmation_.clear();
  std::optional<Response> recording = refuseWhileRecording(command);
  Response r = (executing_ && command != Command::kStopExecution) ? busy(command)
               : recording                                        ? *recording
                                                                  : dispatch(command);
  robot_.gesture(r.gaze);
  if (voice_) voice_->say(r.sentence);
  emit({SessionEvent::Kind::kResponse, r});
  return r;
}

Response Session::dispatch(Command command) {
  switch (command) {
    case Command::kTestMicrophone:
      if (!options_.microphone)
        return refuse(command, "there is no microphone: speech is off",
                      "Start pbd serve with --speech to talk to the robot");
      return respond(command, Response::Outcome::kDone, "Microphone working.", GazeGesture::kNod);
    case Command::kReleaseRightArm: return releaseOrHold(command, Arm::kRight, false);
    case Command::kReleaseLeftArm: return releaseOrHold(command, Arm::kLeft, false);
    case Command::kHoldRightArm: return releaseOrHold(command, Arm::kRight, true);
    case Command::kHoldLeftArm: return releaseOrHold(command, Arm::kLeft, true);
    case Command::kOpenRightHand: return openOrClose(command, Arm::kRight, GripperState::kOpen);
    case Command::kOpenLeftHand: return openOrClose(command, Arm::kLeft, GripperState::kOpen);
    case Command::kCloseRightHand: return openOrClose(command, Arm::kRight, GripperState::kClosed);
    case Command::kCloseLeftHand: return openOrClose(command, Arm::kLeft, GripperState::kClosed);
    case Command::kCreateNewAction: return createNewAction();
    case Command::kRecordObjectPoses: return recordObjectPoses();
    case Command::kSavePose: return savePose(command);
    case Command::kExecuteAction: return executeAction(false);
    case Command::kExecuteWithOtherArm: return executeAction(true);
    case Command::kStopExecution: return stopExecution();
    case Command::kDeleteLastPose: return deleteLastPose();
    case Command::kDeleteAllPoses: return deleteAllPoses();
    case Command::kNextAction: return switchAction(command, +1);
    case Command::kPreviousAction: return switchAction(command, -1);
    case Command::kUndo: return undo();
    case Command::kRepeatActionUntilDone: return repeatAction();
    case Command::kRecordMotion: return recordMotion();
    case Command::kStopRecordingMotion: return stopRecordingMotion();
  }
  return refuse(command, "unknown command");
}

Response Session::releaseOrHold(Command command, Arm arm, bool stiff) {
  const std::string who = armWord(arm);
  if (robot_.isArmStiff(arm) == stiff)
    return respond(command, Response::Outcome::kNoChange,
                   who + (stiff ? " arm is already holding." : " arm is already released."), glanceAt(arm));
  if (Status s = robot_.setArmStiff(arm, stiff); !s)
    return refuse(command, s.message());
  if (!stiff) released_since_step_[static_cast<std::size_t>(arm)] = true;
  return respond(command, Response::Outcome::kDone, who + (stiff ? " arm holding." : " arm released."), glanceAt(arm));
}

Response Session::openOrClose(Command command, Arm arm, GripperState target) {
  const std::string who = armWord(arm);
  const bool open = target == GripperState::kOpen;
  if (robot_.gripperState(arm) == target)
    return respond(command, Response::Outcome::kNoChange,
                   who + (open ? " hand is already open." : " hand is already closed."), glanceAt(arm));
  if (Status s = robot_.setGripper(arm, target); !s)
    return refuse(command, s.message());
  std::string sentence = who + (open ? " hand opening." : " hand closing.");
  if (options_.save_step_on_gripper_change && current_) {
    // Record the grasp (or release) where it happened: the new step carries the
    // commanded gripper state, since the gripper is still moving.
    Step step = currentStep();
    step.arm(arm).gripper = target;
    const std::size_t number = current_->steps.size() + 1;
    Status saved = changeCurrent("Saved pose " + std::to_string(number) + ".", [&](Action& a) {
      if (Status m = mergeLandmarks(a, world_); !m) return m;
      return appendStep(a, step);
    });
    if (!saved) sentence += " The pose was not saved: " + saved.message();
    else released_since_step_ = {false, false};
  }
  return respond(command, Response::Outcome::kDone, sentence, glanceAt(arm));
}

Response Session::createNewAction() {
  // A second CREATE NEW ACTION right after the first (a double-click, a repeated word)
  // would leave an empty action behind: the new, empty one is already current.
  if (current_ && current_->steps.empty() && current_->landmarks.empty() && current_->id == created_action_)
    return respond(Command::kCreateNewAction, Response::Outcome::kNoChange,
                   current_->name + " is new and has no poses yet; it is the current action.", GazeGesture::kNod);
  // "Action N" with N the new action's number; skip names already taken (an action
  // renamed or imported under that name).
  std::size_t number = action_ids_.size() + 1;
  std::string name;
  for (std::size_t n = number;; ++n) {
    name = "Action " + std::to_string(n);
    if (!library_.findByName(name)) break;
  }
  Action action;
  action.name = name;
  std::int64_t id = 0;
  try {
    id = library_.insert(action);
  } catch (const LibraryError& e) {
    return refuse(Command::kCreateNewAction, std::string("the library could not store it: ") + e.what());
  }
  action.id = id;
  action_ids_.push_back(id);
  index_before_creation_ = current_index_;
  created_action_ = id;
  current_index_ = action_ids_.size() - 1;
  current_ = std::move(action);
  noteChange(nullptr);
  return respond(Command::kCreateNewAction, Response::Outcome::kDone, "Created action " + std::to_string(number) + ".",
                 GazeGesture::kNod);
}

Status Session::perceiveNamed(std::vector<Landmark>* seen) {
  if (Status s = landmarks_.perceive(seen); !s) return s;
  std::vector<Landmark> known = current_ ? current_->landmarks : std::vector<Landmark>{};
  known.insert(known.end(), world_.begin(), world_.end());
  nameLandmarksStably(seen, known, options_.naming);
  return Status::Ok();
}

Response Session::recordObjectPoses() {
  std::vector<Landmark> seen;
  if (Status s = perceiveNamed(&seen); !s)
    return refuse(Command::kRecordObjectPoses, s.message(), "Check the camera and record again");
  world_ = std::move(seen);
  ++version_;
  if (world_.empty())
    return respond(Command::kRecordObjectPoses, Response::Outcome::kDone, "No objects detected.", GazeGesture::kShake);
  return respond(Command::kRecordObjectPoses, Response::Outcome::kDone, "Object poses recorded.",
                 GazeGesture::kLookAtTable);
}

Step Session::currentStep() const {
  // Frames are assigned among the action's landmarks after the world's landmarks
  // are merged in (the caller merges inside the same change), so the relative pose
  // is taken against the very landmark pose the action stores.
  Action merged = *current_;
  (void)mergeLandmarks(merged, world_);
  Step step;
  for (Arm arm : kArms) {
    ArmState& state = step.arm(arm);
    // An arm that stayed stiff since the previous step was not part of this part of the
    // demonstration: it keeps its previous state (the base at the first step), not a
    // frame of whatever object happens to be near it. Relative to a landmark it would
    // swing with that object at execution.
    if (robot_.isArmStiff(arm) && !released_since_step_[static_cast<std::size_t>(arm)]) {
      if (!current_->steps.empty()) {
        state = current_->steps.back().arm(arm);
      } else {
        state.pose = robot_.endEffectorPose(arm);
        state.joints = robot_.armJointPositions(arm);
      }
      state.gripper = robot_.gripperState(arm);
      continue;
    }
    state = makeArmState(robot_.endEffectorPose(arm), robot_.gripperState(arm), merged.landmarks, options_.frames,
                         robot_.armJointPositions(arm));
  }
  return step;
}

Response Session::savePose(Command command) {
  if (!current_)
    return refuse(command, "there is no action to save the pose to", "Create a new action first");
  const Step step = currentStep();
  if (!current_->steps.empty() && sameArmStates(current_->steps.back(), step))
    return respond(command, Response::Outcome::kNoChange,
                   "Pose " + std::to_string(current_->steps.size()) + " is this pose already.", GazeGesture::kNod);
  return appendCurrentStep(command, step, "Saved pose " + std::to_string(current_->steps.size() + 1) + ".");
}

Response Session::appendCurrentStep(Command command, const Step& step, const std::string& sentence) {
  if (Status s = changeCurrent(sentence,
                               [&](Action& a) {
                                 if (Status m = mergeLandmarks(a, world_); !m) return m;
                                 return appendStep(a, step);
                               });
      !s)
    return refuse(command, s.message());
  released_since_step_ = {false, false};
  return respond(command, Response::Outcome::kDone, sentence, GazeGesture::kNod);
}

std::optional<Response> Session::refuseWhileRecording(Command command) const {
  if (!motion_.recording()) return std::nullopt;
  switch (command) {
    case Command::kTestMicrophone:
    case Command::kReleaseRightArm:
    case Command::kReleaseLeftArm:
    case Command::kHoldRightArm:
    case Command::kHoldLeftArm:
    case Command::kRecordMotion:
    case Command::kStopRecordingMotion: return std::nullopt;
    default: break;
  }
  return refuse(command, "a motion is being recorded", "Say STOP RECORDING MOTION first");
}

std::array<Pose, 2> Session::armPoses() const {
  return {robot_.endEffectorPose(Arm::kRight), robot_.endEffectorPose(Arm::kLeft)};
}

Response Session::recordMotion() {
  const Command c = Command::kRecordMotion;
  if (!current_) return refuse(c, "there is no action to record the motion to", "Create a new action first");
  if (motion_.recording())
    return respond(c, Response::Outcome::kNoChange, "Already recording motion.", GazeGesture::kNod);
  motion_.start(armPoses());
  ++version_;
  return respond(c, Response::Outcome::kDone, "Recording motion.", GazeGesture::kNod);
}

int Session::sampleMotion() {
  Lock lock(*this);
  if (!motion_.recording()) return 0;
  const int kept = motion_.sample(armPoses());
  if (kept > 0) ++version_;
  return kept;
}

Response Session::stopRecordingMotion() {
  const Command c = Command::kStopRecordingMotion;
  if (!motion_.recording()) return refuse(c, "no motion is being recorded", "Say RECORD MOTION first");
  const std::array<std::vector<Pose>, 2> paths = motion_.stop(armPoses());
  ++version_;
  if (!current_) return refuse(c, "the action the motion was recorded for is gone", "Create a new action first");
  Step step = currentStep();
  // The frames are those SAVE POSE gives the end; the path is expressed in them.
  Action merged = *current_;
  (void)mergeLandmarks(merged, world_);
  std::size_t samples = 0;
  for (Arm arm : kArms) {
    const std::vector<Pose>& path = paths[static_cast<std::size_t>(arm)];
    if (!MotionRecorder::moved(path, options_.motion)) continue;
    ArmState& state = step.arm(arm);
    const Pose frame = findLandmark(merged, state.frame)->pose;
    std::vector<Pose> in_frame;
    for (const Pose& p : path) in_frame.push_back(expressInFrame(p, frame));
    setMotionPath(state, in_frame);
    samples = std::max(samples, path.size());
  }
  if (samples == 0)
    return respond(c, Response::Outcome::kNoChange, "No arm moved; no motion was saved.", GazeGesture::kShake);
  return appendCurrentStep(c, step, "Saved motion as pose " + std::to_string(current_->steps.size() + 1) + ".");
}

std::optional<Response> Session::refuseExecution(Command c) {
  if (!current_)
    return refuse(c, "there is no action to execute", "Create a new action first");
  if (current_->steps.empty())
    return refuse(c, current_->name + " has no poses to execute", "Save a pose first");
  return std::nullopt;
}

Response Session::executeAction(bool other_arm) {
  const Command c = other_arm ? Command::kExecuteWithOtherArm : Command::kExecuteAction;
  if (auto refused = refuseExecution(c)) return *refused;
  // Set before perceiving and planning (executing() reads it without the lock), and before
  // start(): the executor may finish before start() returns.
  executing_ = true;
  // DESIGN.md Execution step 1: perceive the landmarks now, when the action needs any.
  if (!usedLandmarks(*current_).empty()) {
    std::vector<Landmark> seen;
    if (Status s = perceiveNamed(&seen); !s) {
      executing_ = false;
      return refuse(c, s.message(), "Check the camera and execute again");
    }
    world_ = std::move(seen);
  }
  ++version_;
  stop_requested_ = false;
  auto finished = [this](const ExecutionReport& report) { onExecutionFinished(report); };
  Status started = other_arm ? executor_.startWithOtherArm(*current_, world_, finished)
                             : executor_.start(*current_, world_, finished);
  if (!started) {
    executing_ = false;
    return refuse(c, started.message());
  }
  return respond(c, Response::Outcome::kDone,
                 other_arm ? "Starting execution with the arms switched." : "Starting execution.",
                 GazeGesture::kLookForward);
}

Response Session::repeatAction() {
  const Command c = Command::kRepeatActionUntilDone;
  if (auto refused = refuseExecution(c)) return *refused;
  executing_ = true;  // before the start: the executor may finish before it returns
  ++version_;
  stop_requested_ = false;
  // The executor perceives before each repetition itself (it must, between them).
  Status started = executor_.startRepeated(*current_, landmarks_, options_.repeat,
                                           [this](const ExecutionReport& report) { onExecutionFinished(report); });
  if (!started) {
    executing_ = false;
    return refuse(c, started.message());
  }
  return respond(c, Response::Outcome::kDone, "Starting to repeat the action until it is done.",
                 GazeGesture::kLookForward);
}

std::string Session::repeatSentence(const RepeatSummary& summary) {
  const std::string times = std::to_string(summary.completed) + (summary.completed == 1 ? " time" : " times");
  switch (summary.outcome) {
    case RepeatOutcome::kDone: return "Done after " + times + ". Nothing left to do: " + summary.reason;
    case RepeatOutcome::kMaxRepetitions: return "Stopped after " + times + ": the most repetitions allowed.";
    case RepeatOutcome::kStopped: return "Execution stopped after " + times + ".";
    case RepeatOutcome::kFailed: return "Execution failed after " + times + ". " + summary.reason;
  }
  return "";
}

void Session::onExecutionFinished(const ExecutionReport& report) {
  Lock lock(*this);
  if (!executing_) return;  // a second call would break the executor's contract; ignore it
  executing_ = false;
  ++version_;
  Response r;
  r.command = report.repeat ? Command::kRepeatActionUntilDone : Command::kExecuteAction;
  r.outcome = Response::Outcome::kDone;
  switch (report.outcome) {
    case ExecutionReport::Outcome::kCompleted:
      r.sentence = "Execution ended.";
      r.gaze = GazeGesture::kNod;
      break;
    case ExecutionReport::Outcome::kStopped:
      r.sentence = "Execution stopped.";
      r.gaze = GazeGesture::kNod;
      break;
    case ExecutionReport::Outcome::kFailed:
      r.outcome = Response::Outcome::kRefused;
      r.sentence = "Execution failed. " + report.message;
      r.gaze = GazeGesture::kShake;
      break;
  }
  if (report.repeat) r.sentence = repeatSentence(*report.repeat);
  robot_.gesture(r.gaze);
  if (voice_) voice_->say(r.sentence);
  emit({SessionEvent::Kind::kExecutionFinished, r});
}

Response Session::stopExecution() {
  if (!executing_)
    return respond(Command::kStopExecution, Response::Outcome::kNoChange, "There is no execution to stop.",
                   GazeGesture::kShake);
  if (!stop_requested_) {
    stop_requested_ = true;
    executor_.stop();
  }
  return respond(Command::kStopExecution, Response::Outcome::kDone, "Stopping execution.", GazeGesture::kNod);
}

Response Session::deleteLastPose() {
  const Command c = Command::kDeleteLastPose;
  if (!current_) return refuse(c, "there is no action to delete poses from", "Create a new action first");
  if (current_->steps.empty()) return refuse(c, "there are no poses to delete");
  const std::size_t last = current_->steps.size() - 1;
  if (Status s = changeCurrent("Deleted pose " + std::to_string(last + 1) + ".",
                               [last](Action& a) { return deleteStep(a, last); });
      !s)
    return refuse(c, s.message());
  return respond(c, Response::Outcome::kDone, "Last pose deleted.", GazeGesture::kNod);
}

Response Session::deleteAllPoses() {
  const Command c = Command::kDeleteAllPoses;
  if (!current_) return refuse(c, "there is no action to delete poses from", "Create a new action first");
  if (current_->steps.empty()) return refuse(c, "there are no poses to delete");
  if (Status s = changeCurrent("Deleted all poses.",
                               [](Action& a) {
                                 a.steps.clear();
                                 return Status::Ok();
                               });
      !s)
    return refuse(c, s.message());
  return respond(c, Response::Outcome::kDone, "All poses deleted.", GazeGesture::kNod);
}

Response Session::switchAction(Command command, int direction) {
  if (!current_index_)
    return refuse(command, "there are no actions yet", "Create a new action first");
  const std::size_t index = *current_index_;
  if (direction > 0 && index + 1 >= action_ids_.size())
    return refuse(command, "action " + std::to_string(index + 1) + " is the last action");
  if (direction < 0 && index == 0)
    return refuse(command, "action 1 is the first action");
  current_index_ = direction > 0 ? index + 1 : index - 1;
  std::string error;
  if (!loadCurrent(&error)) {
    current_index_ = index;
    std::string ignored;
    loadCurrent(&ignored);
    return refuse(command, error);
  }
  return respond(command, Response::Outcome::kDone, "Switched to action " + std::to_string(*current_index_ + 1) + ".",
                 GazeGesture::kNod);
}

bool Session::loadCurrent(std::string* error) {
  const std::int64_t id = action_ids_.at(*current_index_);
  try {
    std::optional<Action> a = library_.load(id);
    if (!a) {
      *error = "action id " + std::to_string(id) + " is no longer in the library " + library_.path();
      return false;
    }
    current_ = std::move(a);
  } catch (const LibraryError& e) {
    *error = e.what();
    return false;
  }
  noteChange(nullptr);
  return true;
}

void Session::noteChange(const Action* before) {
  ++version_;
  const std::vector<Step>& now = current_->steps;
  // Which old step each step now is (or none): in place when the count is unchanged,
  // else around the one step added or deleted; anything else starts afresh.
  std::vector<std::optional<std::size_t>> from(now.size());
  if (before) {
    const std::vector<Step>& old = before->steps;
    std::size_t k = 0;  // the first position where the two differ
    while (k < now.size() && k < old.size() && sameArmStates(now[k], old[k])) ++k;
    auto sameFrom = [&](std::size_t a, std::size_t b) {  // now[a..] == old[b..]
      if (now.size() - a != old.size() - b) return false;
      for (; a < now.size(); ++a, ++b)
        if (!sameArmStates(now[a], old[b])) return false;
      return true;
    };
    if (now.size() == old.size()) {
      for (std::size_t i = 0; i < now.size(); ++i) from[i] = i;
    } else if (now.size() == old.size() + 1 && sameFrom(k + 1, k)) {
      for (std::size_t i = 0; i < now.size(); ++i)
        if (i != k) from[i] = i < k ? i : i - 1;
    } else if (now.size() + 1 == old.size() && sameFrom(k, k + 1)) {
      for (std::size_t i = 0; i < now.size(); ++i) from[i] = i < k ? i : i + 1;
    }
  }
  std::map<std::uint64_t, std::uint64_t> revision;
  auto keep = [&](std::optional<std::uint64_t> id, bool same) {
    const std::uint64_t kept = id ? *id : ++next_id_;
    auto it = revision_.find(kept);
    revision[kept] = same && it != revision_.end() ? it->second : version_;
    return kept;
  };
  std::vector<std::uint64_t> step_ids(now.size());
  for (std::size_t i = 0; i < now.size(); ++i) {
    const bool known = from[i] && *from[i] < step_ids_.size();
    step_ids[i] = keep(known ? std::optional<std::uint64_t>(step_ids_[*from[i]]) : std::nullopt,
                       known && sameArmStates(now[i], before->steps[*from[i]]));
  }
  std::vector<std::uint64_t> landmark_ids(current_->landmarks.size());
  for (std::size_t i = 0; i < landmark_ids.size(); ++i) {
    const std::optional<std::size_t> j = before ? formerLandmark(*before, i) : std::nullopt;
    const bool known = j && *j < landmark_ids_.size();
    landmark_ids[i] = keep(known ? std::optional<std::uint64_t>(landmark_ids_[*j]) : std::nullopt,
                           known && sameLandmark(before->landmarks[*j], current_->landmarks[i]));
  }
  step_ids_ = std::move(step_ids);
  landmark_ids_ = std::move(landmark_ids);
  revision_ = std::move(revision);
}

std::optional<std::size_t> Session::formerLandmark(const Action& before, std::size_t i) const {
  const std::vector<Landmark>& now = current_->landmarks;
  for (std::size_t j = 0; j < before.landmarks.size(); ++j)
    if (before.landmarks[j].name == now[i].name) return j;
  // Renamed (RENAME LANDMARK, or its undo): the same place in a list of the same length,
  // under a name the other list does not have.
  if (before.landmarks.size() != now.size() || findLandmark(*current_, before.landmarks[i].name)) return std::nullopt;
  if (findLandmark(before, now[i].name)) return std::nullopt;
  return i;
}

std::string Session::resolve(const EditAddress& address, EditRequest* request) const {
  const std::uint64_t seen = address.seen_version.value_or(version_);
  auto changed = [&](std::uint64_t id) {
    auto it = revision_.find(id);
    return it == revision_.end() || it->second > seen;
  };
  if (address.step_id) {
    auto it = std::find(step_ids_.begin(), step_ids_.end(), *address.step_id);
    if (it == step_ids_.end())
      return "that step is no longer in " + current_->name;
    request->step = static_cast<std::size_t>(it - step_ids_.begin());
    if (changed(*it))
      return "step " + std::to_string(request->step + 1) + " changed since this view was drawn";
  }
  if (address.landmark_id) {
    auto it = std::find(landmark_ids_.begin(), landmark_ids_.end(), *address.landmark_id);
    if (it == landmark_ids_.end())
      return "that landmark is no longer in " + current_->name;
    request->landmark = current_->landmarks[static_cast<std::size_t>(it - landmark_ids_.begin())].name;
    if (changed(*it))
      return "landmark " + request->landmark + " changed since this view was drawn";
  }
  return {};
}

EditHistory& Session::historyOfCurrent() {
  auto it = histories_.find(current_->id);
  if (it == histories_.end()) it = histories_.emplace(current_->id, EditHistory(options_.undo_depth)).first;
  return it->second;
}

Status Session::changeCurrent(const std::string& description, const std::function<Status(Action&)>& change) {
  const Action before = *current_;
  Status s = historyOfCurrent().apply(*current_, description, [&](Action& a) {
    if (Status s = change(a); !s) return s;
    if (Status s = validateAction(a); !s) return s;
    try {
      library_.save(a);
    } catch (const LibraryError& e) {
      return Status::Error(std::string("the library could not store it: ") + e.what());
    }
    return Status::Ok();
  });
  if (s) noteChange(&before);
  return s;
}

Response Session::applyHistory(bool is_undo, Command command) {
  const char* verb = is_undo ? "undo" : "redo";
  const char* what_name = is_undo ? "UNDO" : "REDO";
  if (!current_)
    return refuse(command, std::string("there is no action to ") + verb, "Create a new action first", GazeGesture::kShake,
                  what_name);
  EditHistory& history = historyOfCurrent();
  if (is_undo && !history.canUndo() && current_->id == created_action_ && current_->steps.empty())
    return undoCreation();
  const Action before = *current_;
  std::optional<std::string> what = is_undo ? history.undo(*current_) : history.redo(*current_);
  if (!what)
    return refuse(command, std::string("there is nothing to ") + verb, "", GazeGesture::kShake, what_name);
  try {
    library_.save(*current_);
  } catch (const LibraryError& e) {
    // Put memory back in line with the library.
    if (is_undo) history.redo(*current_); else history.undo(*current_);
    return refuse(command, std::string("the library could not store it: ") + e.what(), "", GazeGesture::kShake,
                  what_name);
  }
  noteChange(&before);
  return respond(command, Response::Outcome::kDone,
                 std::string(is_undo ? "Undid: " : "Redid: ") + lowerFirst(withoutFinalPeriod(*what)) + ".",
                 GazeGesture::kNod);
}

Response Session::undo() { return applyHistory(true, Command::kUndo); }

Response Session::undoCreation() {
  // UNDO right after CREATE NEW ACTION (nothing saved to it since): the action goes and
  // the one current before comes back.
  const std::string name = current_->name;
  if (Status s = removeAction(*created_action_, index_before_creation_); !s)
    return refuse(Command::kUndo, s.message());
  return respond(Command::kUndo, Response::Outcome::kDone, "Undid: created " + lowerFirst(name) + ".", GazeGesture::kNod);
}

Status Session::removeAction(std::int64_t id, std::optional<std::size_t> next_current) {
  try {
    if (!library_.remove(id)) return Status::Error("action id " + std::to_string(id) + " is not in the library");
  } catch (const LibraryError& e) {
    return Status::Error(std::string("the library could not delete it: ") + e.what());
  }
  auto it = std::find(action_ids_.begin(), action_ids_.end(), id);
  const std::size_t removed = static_cast<std::size_t>(it - action_ids_.begin());
  action_ids_.erase(it);
  histories_.erase(id);
  if (created_action_ == id) created_action_.reset();
  if (action_ids_.empty()) {
    current_index_.reset();
    current_.reset();
    step_ids_.clear();
    landmark_ids_.clear();
    revision_.clear();
    ++version_;
    return Status::Ok();
  }
  std::size_t index = next_current.value_or(removed > 0 ? removed - 1 : 0);
  if (index > removed) --index;
  current_index_ = std::min(index, action_ids_.size() - 1);
  std::string error;
  if (!loadCurrent(&error)) return Status::Error(error);
  return Status::Ok();
}

Response Session::changeAction(std::int64_t id, const std::string& what, const std::function<Response()>& change) {
  Lock lock(*this);
  Response r;
  // Renaming and deleting share these checks; each refusal names what was asked.
  if (executing_)
    r = busy(Command::kUndo, what);
  else if (std::find(action_ids_.begin(), action_ids_.end(), id) == action_ids_.end())
    r = refuse(Command::kUndo, "there is no action with id " + std::to_string(id), "", GazeGesture::kShake, what);
  else
    r = change();
  emit({SessionEvent::Kind::kResponse, r});
  return r;
}

Response Session::renameAction(std::int64_t id, const std::string& name) {
  return changeAction(id, "rename action", [&] {
    try {
      library_.rename(id, name);
    } catch (const LibraryError& e) {
      return refuse(Command::kUndo, e.what(), "", GazeGesture::kShake, "rename action");
    }
    if (current_ && current_->id == id) current_->name = name;
    ++version_;
    return respond(Command::kUndo, Response::Outcome::kDone, "Renamed the action to " + name + ".", GazeGesture::kNod);
  });
}

Response Session::deleteAction(std::int64_t id) {
  return changeAction(id, "delete action", [&] {
    std::string name;
    if (auto a = library_.load(id)) name = a->name;
    // The current action stays current unless it is the one deleted.
    std::optional<std::size_t> keep;
    if (current_ && current_->id != id)
      keep = static_cast<std::size_t>(std::find(action_ids_.begin(), action_ids_.end(), current_->id) - action_ids_.begin());
    if (Status s = removeAction(id, keep); !s)
      return refuse(Command::kUndo, s.message(), "", GazeGesture::kShake, "delete action");
    return respond(Command::kUndo, Response::Outcome::kDone, "Deleted " + name + ".", GazeGesture::kNod);
  });
}

Response Session::redo() {
  Lock lock(*this);
  Response r = executing_ ? busy(Command::kUndo, "redo") : applyHistory(false, Command::kUndo);
  emit({SessionEvent::Kind::kResponse, r});
  return r;
}

Response Session::edit(const EditRequest& asked, const EditAddress& address) {
  Lock lock(*this);
  Response r;
  EditRequest request = asked;
  std::string stale;
  const std::string what = toString(asked.kind);
  if (executing_) {
    r = busy(Command::kUndo, what, GazeGesture::kNone);
  } else if (!current_) {
    r = refuse(Command::kUndo, "there is no action to edit", "Create a new action first", GazeGesture::kNone, what);
  } else if (stale = resolve(address, &request); !stale.empty()) {
    r = refuse(Command::kUndo, stale, "Look at the view again and repeat the edit", GazeGesture::kNone, what);
  } else if (request.kind == EditRequest::Kind::kDeleteLandmark) {
    r = deleteLandmarkOfCurrent(request.landmark);
  } else {
    const std::string description = describeEdit(request);
    Status s = changeCurrent(description, [&](Action& a) { return applyEdit(a, request); });
    r = s ? respond(Command::kUndo, Response::Outcome::kDone, description, GazeGesture::kNone)
          : refuse(Command::kUndo, s.message(), "", GazeGesture::kNone, what);
  }
  emit({SessionEvent::Kind::kResponse, r});
  return r;
}

Response Session::setPoseToCurrentArm(std::size_t step, Arm arm, const EditAddress& address) {
  Lock lock(*this);
  EditRequest request;
  request.kind = EditRequest::Kind::kSetAbsolutePose;
  request.step = step;
  request.arm = arm;
  request.pose = robot_.endEffectorPose(arm);
  request.joints = robot_.armJointPositions(arm);
  return edit(request, address);
}

Response Session::deleteLandmarkOfCurrent(const std::string& name) {
  std::vector<ArmStateRef> moved;
  Status s = changeCurrent("Deleted landmark " + name + ".", [&](Action& a) {
    moved.clear();
    return deleteLandmark(a, name, &moved);
  });
  if (!s)
    return refuse(Command::kUndo, s.message(), "", GazeGesture::kNone, "delete landmark");
  std::string sentence = "Deleted landmark " + name + ".";
  if (!moved.empty()) sentence += " " + describeReassigned(moved, kBaseLandmarkName);
  return respond(Command::kUndo, Response::Outcome::kDone, sentence, GazeGesture::kNone);
}

Session::Lock::Lock(const Session& session) : session_(session) {
  session_.mutex_.lock();
  ++session_.lock_depth_;
}

Session::Lock::~Lock() {
  if (--session_.lock_depth_ == 0) session_.publishSnapshot();
  session_.mutex_.unlock();
}

void Session::publishSnapshot() const {
  std::optional<SessionSnapshot> now;
  try {
    now = buildSnapshot();
  } catch (const std::exception&) {
    // The library could not list its actions: readers wait for the lock and get the error.
  }
  std::lock_guard<std::mutex> lock(published_mutex_);
  published_ = std::move(now);
}

SessionSnapshot Session::snapshot() const {
  std::unique_lock<std::recursive_mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) {
    {
      std::lock_guard<std::mutex> published(published_mutex_);
      if (published_) return *published_;
    }
    lock.lock();
  }
  return buildSnapshot();
}

SessionSnapshot Session::buildSnapshot() const {
  SessionSnapshot s;
  for (const auto& entry : library_.list()) {
    for (std::int64_t id : action_ids_)
      if (id == entry.id) s.actions.push_back({entry.id, entry.name, entry.num_steps});
  }
  s.current_index = current_index_;
  s.current_action = current_;
  s.world_landmarks = world_;
  s.executing = executing_;
  s.version = version_;
  s.step_ids = step_ids_;
  s.landmark_ids = landmark_ids_;
  s.question = confirmation_.pending();
  s.recording_motion = motion_.recording();
  s.motion_samples = motion_.sizes();
  if (current_) {
    auto it = histories_.find(current_->id);
    if (it != histories_.end()) {
      s.can_undo = it->second.canUndo();
      s.can_redo = it->second.canRedo();
    }
    // UNDO right after CREATE NEW ACTION takes the creation back (undoCreation).
    s.can_undo = s.can_undo || (current_->id == created_action_ && current_->steps.empty());
  }
  return s;
}

bool Session::executing() const { return executing_.load(); }

// ---- Confirmation of spoken commands (confirmation.h) ----------------------------

Response Session::deliver(Response r) {
  robot_.gesture(r.gaze);
  if (voice_ && !r.sentence.empty()) voice_->say(r.sentence);
  emit({SessionEvent::Kind::kResponse, r});
  return r;
}

Response Session::cancelled(Command command, const std::string& why) {
  // "Execute action cancelled." / "No answer: execute action cancelled."
  std::string phrase(commandInfo(command).phrase);
  for (char& c : phrase) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (why.empty()) phrase[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(phrase[0])));
  return deliver(respond(command, Response::Outcome::kNoChange, why + phrase + " cancelled.", GazeGesture::kShake));
}

Response Session::handleSpoken(Command command, bool uncertain) {
  Lock lock(*this);
  if (executing_) return handle(command);
  const Confirmation::Decision d = confirmation_.spoken(command, uncertain);
  if (d.kind != Confirmation::Decision::Kind::kAsk) return handle(command);
  return deliver(respond(command, Response::Outcome::kAsked, questionFor(command), GazeGesture::kNone));
}

Response Session::answer(Answer answer) {
  Lock lock(*this);
  const Confirmation::Decision d = confirmation_.answer(answer);
  switch (d.kind) {
    case Confirmation::Decision::Kind::kCarryOut: return handle(d.command);
    case Confirmation::Decision::Kind::kCancel: return cancelled(d.command, "");
    default: break;
  }
  Response r = refuse(Command::kTestMicrophone, "there is no question to answer", "", GazeGesture::kShake,
                      toString(answer));
  return deliver(r);
}

Response Session::expireQuestion() {
  Lock lock(*this);
  const Confirmation::Decision d = confirmation_.expire();
  if (d.kind == Confirmation::Decision::Kind::kCancel) return cancelled(d.command, "No answer: ");
  return respond(Command::kTestMicrophone, Response::Outcome::kNoChange, "", GazeGesture::kNone);
}

}  // namespace pbd
