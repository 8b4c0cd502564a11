// The JSON API of `pbd serve` (serve_api.h).
#include "serve_api.h"

#include "pbd/core/refusal.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "pbd/core/frame_warnings.h"
#include "pbd/core/motion.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/planning/ik.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"
#include "pbd/registration/registration.h"
#include "serve_json.h"
#include "serve_preview.h"

namespace pbd::serve {

using nlohmann::json;

bool ServeApiOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(robot_period > 0.0) || !std::isfinite(robot_period)) return fail("robot_period must be positive and finite");
  if (event_buffer < 1) return fail("event_buffer must be at least 1");
  return true;
}

namespace {

// A reply's body. Bytes that are not UTF-8 are written as U+FFFD instead of throwing:
// a message can quote the request, and the JSON parser's own message quotes the bytes it
// stopped at, so a body with a byte such as 0x93 made dump() throw type_error 316 out of
// the error path (a crash found by fuzz_serve_api).
std::string replyBody(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// A reply with an error message; every failure of the API goes through here.
ApiReply error(int status, const std::string& message) { return {status, replyBody(json{{"error", message}})}; }
ApiReply ok(json body = json::object()) { return {200, replyBody(body)}; }

// Thrown inside request parsing only; turned into a 4xx reply at the boundary. Its
// message is a refusal in the one wording (core/refusal.h): "<WHAT> refused: <reason>.
// <advice>.", WHAT the request ("edit", "world move").
struct RequestError : std::runtime_error {
  RequestError(int s, std::string_view what, const std::string& reason, std::string_view advice = {})
      : std::runtime_error(refusal(what, reason, advice)), status(s) {}
  int status;
};

// Thrown by a reachability request that a newer one of the same page overtook: answered 409
// with "superseded": true (the page that asked has asked again and drops this answer).
struct Superseded {};

// The name of an edit in refusals, as the session words it: "change reference frame" for
// "change_reference_frame".
std::string editName(std::string kind) {
  std::replace(kind.begin(), kind.end(), '_', ' ');
  return kind;
}

json parseBody(const std::string& body) {
  json j;
  try {
    j = json::parse(body.empty() ? std::string("{}") : body);
  } catch (const json::parse_error& e) {
    throw RequestError(400, "request", std::string("the body is not JSON: ") + e.what(), "Send a JSON object");
  }
  if (!j.is_object()) throw RequestError(400, "request", "the body must be a JSON object");
  return j;
}

// Refuses fields the endpoint does not know (a typo must not be silently ignored).
void onlyFields(const json& j, const std::set<std::string>& allowed, const std::string& what) {
  for (const auto& item : j.items()) {
    if (!allowed.count(item.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw RequestError(400, what, "unknown field '" + item.key() + "' (expected: " + list + ")");
    }
  }
}

const json& field(const json& j, const std::string& name, const std::string& what) {
  if (!j.contains(name)) throw RequestError(400, what, "missing field '" + name + "'");
  return j[name];
}

std::string stringField(const json& j, const std::string& name, const std::string& what) {
  const json& v = field(j, name, what);
  if (!v.is_string()) throw RequestError(400, what, "field '" + name + "' must be a string");
  return v.get<std::string>();
}

std::int64_t integerField(const json& j, const std::string& name, const std::string& what) {
  const json& v = field(j, name, what);
  if (!v.is_number_integer()) throw RequestError(400, what, "field '" + name + "' must be an integer");
  return v.get<std::int64_t>();
}

Arm armField(const json& j, const std::string& what) {
  const std::string text = stringField(j, "arm", what);
  auto arm = armFromString(text);
  if (!arm) throw RequestError(400, what, "arm '" + text + "' is not 'right' or 'left'");
  return *arm;
}

Pose poseField(const json& j, const std::string& what) {
  Pose pose;
  std::string why;
  if (!poseFromJson(field(j, "pose", what), what + ".pose", &pose, &why)) throw RequestError(400, what, why);
  return pose;
}

std::vector<double> jointsField(const json& j, const std::string& what, std::size_t expected) {
  const json& v = field(j, "joints", what);
  if (!v.is_array()) throw RequestError(400, what, "field 'joints' must be an array of numbers");
  if (expected && v.size() != expected)
    throw RequestError(400, what, "'joints' has " + std::to_string(v.size()) + " values, the arm has " +
                                std::to_string(expected) + " joints");
  std::vector<double> q;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      throw RequestError(400, what, "joints[" + std::to_string(i) + "] is not a finite number");
    q.push_back(v[i].get<double>());
  }
  return q;
}

// Relaxed relativity: "free": ["x", "yaw"], each name once.
FreeDimensions freeField(const json& j, const std::string& what) {
  const json& v = field(j, "free", what);
  if (!v.is_array()) throw RequestError(400, what, "field 'free' must be an array of dimension names");
  FreeDimensions free;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto d = v[i].is_string() ? poseDimensionFromString(v[i].get<std::string>()) : std::nullopt;
    if (!d)
      throw RequestError(400, what, "free[" + std::to_string(i) + "] is not one of x, y, z, roll, pitch, yaw");
    if (free.has(*d)) throw RequestError(400, what, "free[" + std::to_string(i) + "] is listed twice");
    free.set(*d);
  }
  return free;
}

json responseJson(const Response& r) {
  return {{"outcome", toString(r.outcome)},
          {"sentence", r.sentence},
          {"gaze", toString(r.gaze)},
          {"command", commandInfo(r.command).id}};
}

json armStateJson(const Action& action, const ArmState& s) {
  json j = {{"frame", s.frame}, {"pose", poseToJson(s.pose)}, {"gripper", toString(s.gripper)}, {"joints", s.joints}};
  json free = json::array();  // relaxed relativity: the free coordinates' names
  for (PoseDimension d : kPoseDimensions)
    if (s.free.has(d)) free.push_back(toString(d));
  j["free"] = std::move(free);
  // Recorded motion: the path's positions in the step's frame (the end, `pose`, last), for
  // the GUI's line; empty for a keyframe.
  json motion = json::array();
  if (!s.motion.empty())
    for (const Pose& p : motionPathInFrame(s))
      motion.push_back({p.translation().x(), p.translation().y(), p.translation().z()});
  j["motion"] = std::move(motion);
  auto absolute = absolutePose(action, s);
  j["absolute"] = absolute ? poseToJson(*absolute) : json(nullptr);
  return j;
}

// The current action's frame warnings (core/frame_warnings.h). Each names its step by
// index and id, and carries its fix as the body of a POST /api/edit that addresses the
// step by id (with the state's version, so a stale page's click is refused).
json warningsJson(const SessionSnapshot& s) {
  json out = json::array();
  for (const FrameWarning& w : frameWarnings(*s.current_action)) {
    const std::uint64_t id = s.step_ids.at(w.step);
    json fix = {{"step_id", id}, {"arm", toString(w.fix.arm)}, {"frame", w.fix.frame}, {"version", s.version}};
    if (w.fix.kind == EditRequest::Kind::kChangeReferenceFrames) {
      fix["kind"] = "change_reference_frames";
      fix["step_ids"] = json::array();
      for (std::size_t k : w.fix.steps) fix["step_ids"].push_back(s.step_ids.at(k));
    } else {
      fix["kind"] = "change_reference_frame";
    }
    out.push_back({{"step", w.step},
                   {"step_id", id},
                   {"arm", toString(w.arm)},
                   {"kind", toString(w.kind)},
                   {"sentence", w.sentence},
                   {"fix_label", w.fix_label},
                   {"fix", fix}});
  }
  return out;
}

// The current action with the session's step and landmark ids (SessionSnapshot).
json actionJson(const SessionSnapshot& s) {
  const Action& a = *s.current_action;
  json j = {{"id", a.id}, {"name", a.name}, {"arm_switching", toString(a.arm_switching)}};
  j["landmarks"] = json::array();
  for (std::size_t i = 0; i < a.landmarks.size(); ++i) {
    json l = landmarkToJson(a.landmarks[i]);
    l["id"] = s.landmark_ids.at(i);
    j["landmarks"].push_back(std::move(l));
  }
  j["steps"] = json::array();
  for (std::size_t k = 0; k < a.steps.size(); ++k)
    j["steps"].push_back({{"index", k},
                          {"id", s.step_ids.at(k)},
                          {"right", armStateJson(a, a.steps[k].arm(Arm::kRight))},
                          {"left", armStateJson(a, a.steps[k].arm(Arm::kLeft))}});
  j["warnings"] = warningsJson(s);
  return j;
}

std::uint64_t unsignedField(const json& j, const std::string& name, const std::string& what) {
  const json& v = field(j, name, what);
  if (!v.is_number_unsigned()) throw RequestError(400, what, "field '" + name + "' must be an integer >= 0");
  return v.get<std::uint64_t>();
}

// The optional "step_id", "landmark_id" and "version" of an edit (a page's view: ids of
// GET /api/state and the state "version" it drew), taken out of `body`.
EditAddress editAddress(json* body, const std::string& what) {
  EditAddress a;
  if (body->contains("step_id")) a.step_id = unsignedField(*body, "step_id", what);
  if (body->contains("landmark_id")) a.landmark_id = unsignedField(*body, "landmark_id", what);
  if (body->contains("version")) a.seen_version = unsignedField(*body, "version", what);
  for (const char* f : {"step_id", "landmark_id", "version"}) body->erase(f);
  return a;
}

json shapeJson(const planning::CollisionShape& s, const Pose& origin) {
  json j = {{"origin", poseToJson(origin)}};
  switch (s.type) {
    case planning::ShapeType::kBox:
      j["type"] = "box";
      j["size"] = vectorToJson(s.box_size);
      break;
    case planning::ShapeType::kSphere:
      j["type"] = "sphere";
      j["radius"] = s.radius;
      break;
    case planning::ShapeType::kCylinder:
    case planning::ShapeType::kCapsule:
      j["type"] = s.type == planning::ShapeType::kCylinder ? "cylinder" : "capsule";
      j["radius"] = s.radius;
      j["length"] = s.length;
      break;
    case planning::ShapeType::kMesh:
      return nullptr;  // pbd's PR2 description has primitives only; a mesh is not drawn
  }
  return j;
}

// The PR2's finger joint of an arm (the other finger joints mimic it) and its angle when
// the gripper is fully open, rad (robots/pr2/pr2.urdf).
std::string fingerJoint(Arm arm) { return std::string(arm == Arm::kRight ? "r" : "l") + "_gripper_l_finger_joint"; }
constexpr double kFingerOpen = 0.548;

// Forward kinematics of the links below `from` (at `at`), parents first: visit(link, pose)
// for each, with every joint at value(joint).
void walkLinks(const planning::RobotModel& model, const std::string& from, const Pose& at,
               const std::function<double(const planning::Joint&)>& value,
               const std::function<void(const planning::Link&, const Pose&)>& visit) {
  std::vector<std::pair<std::string, Pose>> stack = {{from, at}};
  while (!stack.empty()) {
    auto [name, pose] = stack.back();
    stack.pop_back();
    const planning::Link* link = model.findLink(name);
    if (!link) continue;
    visit(*link, pose);
    for (const std::string& jn : link->child_joints) {
      const planning::Joint* joint = model.findJoint(jn);
      if (!joint) continue;
      stack.push_back({joint->child_link, pose * joint->origin * planning::RobotModel::jointMotion(*joint, value(*joint))});
    }
  }
}

// {link: pose} in base_link of the links with shapes (of those in `only`, when given), the
// whole tree posed at the joint values `q` (joints not in q at 0; mimic joints follow).
json linkPosesJson(const planning::RobotModel& model, const std::map<std::string, double>& q,
                   const std::set<std::string>* only = nullptr) {
  std::function<double(const planning::Joint&)> value = [&](const planning::Joint& joint) -> double {
    if (joint.mimic) {
      const planning::Joint* driver = model.findJoint(joint.mimic->joint);
      return joint.mimic->multiplier * (driver ? value(*driver) : 0.0) + joint.mimic->offset;
    }
    auto it = q.find(joint.name);
    return it == q.end() ? 0.0 : it->second;
  };
  // The URDF's root may sit below base_link (base_footprint): poses are re-expressed in
  // base_link, the frame of landmarks and arm states.
  std::vector<std::pair<std::string, Pose>> poses;
  Pose base = Pose::Identity();
  walkLinks(model, model.rootLink(), Pose::Identity(), value, [&](const planning::Link& link, const Pose& pose) {
    if (link.name == "base_link") base = pose;
    if (!link.collisions.empty() && (!only || only->count(link.name))) poses.push_back({link.name, pose});
  });
  json links = json::object();
  const Pose base_inverse = base.inverse();
  for (const auto& [name, pose] : poses) links[name] = poseToJson(base_inverse * pose);
  return links;
}

// The links of one arm (those below its first joint) posed for a step's preview: the
// joint values `now` of the whole robot with that arm at `joints` and its fingers as
// the step has them.
json armPreviewLinksJson(const planning::RobotModel& model, std::map<std::string, double> now,
                         const planning::ChainModel& chain, Arm arm, const Eigen::VectorXd& joints, GripperState gripper) {
  for (int i = 0; i < chain.numJoints() && i < joints.size(); ++i)
    now[chain.jointNames()[static_cast<std::size_t>(i)]] = joints[i];
  now[fingerJoint(arm)] = gripper == GripperState::kOpen ? kFingerOpen : 0.0;
  std::set<std::string> arm_links;
  if (!chain.segmentLinks().empty())
    walkLinks(model, chain.segmentLinks().front(), Pose::Identity(), [](const planning::Joint&) { return 0.0; },
              [&](const planning::Link& link, const Pose&) { arm_links.insert(link.name); });
  return linkPosesJson(model, now, &arm_links);
}

}  // namespace

struct ServeApi::Impl {
  // One API request at a time: a check and its change are atomic. Timed, so a request
  // waiting for it can give up when an action starts executing (lockRequest).
  std::timed_mutex request_mutex;
  // GET /api/reachability: the landmarks its previews plan against, and its requests by
  // arrival, so an older one waiting for its turn gives up (apps/serve_preview.h).
  PreviewLandmarks preview_landmarks;
  SupersededRequests reachability_requests;
  std::uint64_t reachability_ticket = 0;  // of the request running (under request_mutex)
  std::string reachability_client;        // and its client
  KeyframeExecutor& executor;
  // IK of a hand dragged in the page (/api/arm/pose); the steps' reachability and arm
  // previews are the executor's (KeyframeExecutor::preview).
  // From the robot model, as sim's SimRobot and ros' RosRobot extract them: each arm from
  // torso_lift_link to its wrist roll link (the end-effector frame arm states are in),
  // and the torso from base_link (its one joint is torso_lift_joint).
  std::array<planning::ChainModel, 2> chains;
  planning::ChainModel torso_chain;
  std::array<std::unique_ptr<planning::IkSolver>, 2> ik;

  // The generalization check (POST /api/generalization): one at a time, in `check_thread`.
  GeneralizationRunner runner;
  mutable std::mutex check_mutex;
  std::thread check_thread;
  bool check_running = false;
  int check_done = 0, check_total = 0;
  std::int64_t check_action = 0;
  json check_situations = json::array();
  json check_report = nullptr;
  json check_error = nullptr;

  explicit Impl(KeyframeExecutor& e) : executor(e) {}
};

namespace {
Robot& requireRobot(const ServeRobot& r) {
  if (!r.robot) throw std::invalid_argument("ServeApi: no robot given");
  if (!r.torso_height) throw std::invalid_argument("ServeApi: the robot's torso_height is not given");
  return *r.robot;
}

// How often a request waiting for the request lock looks whether an action started
// executing: the most an edit refused during EXECUTE ACTION's planning waits for its answer.
constexpr std::chrono::milliseconds kBusyPoll{2};

// The name a request of `path` is refused as while an action executes, when its handler
// refuses it for that before changing anything; nullopt for the others (commands, which
// the session answers itself, and requests the handlers check differently).
std::optional<std::string> refusedWhileExecutingAs(const std::string& path, const json& body) {
  if (path == "/api/select_action") return std::string("select action");
  if (path == "/api/edit") return editName(stringField(body, "kind", "edit"));
  return std::nullopt;
}

// Takes the request lock. EXECUTE ACTION holds it while it perceives and plans (seconds
// under load: docs/reliability.md, "Edits during an execution"), so a request its handler
// would refuse as executing once it got the lock (`busy_what`) is refused as soon as the
// session says an action executes, rather than after that planning.
void lockRequest(std::unique_lock<std::timed_mutex>& lock, const Session& session,
                 const std::optional<std::string>& busy_what) {
  if (!busy_what) return lock.lock();
  // try_lock_until on the system clock, not try_lock_for: libstdc++ 12 implements the
  // steady-clock wait with pthread_mutex_clocklock, which GCC 12's ThreadSanitizer does not
  // intercept (libtsan.so.2 has pthread_mutex_timedlock only), so under TSan every unlock of
  // this mutex was reported as the unlock of an unlocked mutex. A jump of the system clock
  // changes only how long one poll waits, and the lock is taken as soon as it is free.
  while (!lock.try_lock_until(std::chrono::system_clock::now() + kBusyPoll))
    if (session.executing()) throw RequestError(409, *busy_what, "an action is executing", kStopExecutionFirst);
}
}  // namespace

ServeApi::ServeApi(Session& session, ServeRobot robot, KeyframeExecutor& executor, WorldProvider& world,
                   const planning::RobotModel& model, ServeApiOptions options)
    : session_(session), serve_robot_(std::move(robot)), robot_(requireRobot(serve_robot_)), world_(world),
      model_(model), options_(options), impl_(std::make_unique<Impl>(executor)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ServeApiOptions: " + why);
  if (Status s = planning::ChainModel::extract(model_, "base_link", "torso_lift_link", &impl_->torso_chain); !s)
    throw std::invalid_argument("ServeApi: robot model: " + s.message());
  for (Arm arm : kArms) {
    const std::string tip = std::string(arm == Arm::kRight ? "r" : "l") + "_wrist_roll_link";
    auto& chain = impl_->chains[static_cast<std::size_t>(arm)];
    if (Status s = planning::ChainModel::extract(model_, "torso_lift_link", tip, &chain); !s)
      throw std::invalid_argument("ServeApi: robot model: " + s.message());
    planning::IkOptions ik;
    ik.time_budget = 0.05;  // an interactive drag: a few restarts are fine, 50 ms is not felt
    // On the thread's CPU time, so a drag gets the same answer on a loaded machine: on the
    // wall clock, a solver preempted during its first attempt ran out of budget before any
    // restart and refused a pose it reaches unloaded (seen at load average 20).
    ik.budget_clock = planning::IkOptions::BudgetClock::kThreadCpuTime;
    impl_->ik[static_cast<std::size_t>(arm)] = std::make_unique<planning::IkSolver>(chain, ik);
  }
  // The session cannot remove listeners and may outlive this API: the listener checks
  // that the API is still there.
  auto alive = alive_;
  session_.addListener([this, alive](const SessionEvent& e) {
    if (!*alive) return;
    publish("response", responseJson(e.response).dump());
    publish("state", stateJson());
    if (e.kind == SessionEvent::Kind::kExecutionFinished) publishSuccessJudgement();
  });
  executor.setProgressListener([this](const ExecutionProgress& p) {
    publish("progress",
            json{{"step", p.step}, {"num_steps", p.num_steps}, {"phase", toString(p.phase)}, {"detail", p.detail}}.dump());
  });
  watcher_ = std::thread([this] { watchRobot(); });
}

// After an execution in a world that knows the scene's success criterion (simulation):
// whether it holds, as a "note" the page shows (the robot does not say it).
void ServeApi::publishSuccessJudgement() {
  const std::optional<Status> judged = world_.judgeSuccessNow();
  if (!judged) return;
  const std::string sentence = judged->ok() ? "The scene's success criterion holds."
                                            : "The scene's success criterion is not met: " + judged->message() + ".";
  publish("note", json{{"sentence", sentence}, {"ok", judged->ok()}, {"about", "success"}}.dump());
}

ServeApi::~ServeApi() {
  *alive_ = false;
  close();
  if (watcher_.joinable()) watcher_.join();
  // A check still running finishes its current situation's work first (it owns no
  // session state: its rigs are its own).
  if (impl_->check_thread.joinable()) impl_->check_thread.join();
  impl_->executor.setProgressListener(nullptr);
}

void ServeApi::close() {
  {
    std::lock_guard<std::mutex> lock(events_mutex_);
    closed_ = true;
  }
  events_cv_.notify_all();
}

void ServeApi::publish(const std::string& type, std::string data) {
  {
    std::lock_guard<std::mutex> lock(events_mutex_);
    events_.push_back({++seq_, type, std::move(data)});
    while (events_.size() > options_.event_buffer) events_.pop_front();
  }
  events_cv_.notify_all();
}

std::uint64_t ServeApi::lastSeq() const {
  std::lock_guard<std::mutex> lock(events_mutex_);
  return seq_;
}

std::vector<ServeEvent> ServeApi::nextEvents(std::uint64_t after, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(events_mutex_);
  events_cv_.wait_for(lock, timeout, [&] { return closed_ || seq_ > after; });
  std::vector<ServeEvent> out;
  if (closed_ || seq_ <= after) return out;
  const bool missed = events_.empty() || events_.front().seq > after + 1;
  if (missed) {
    const std::uint64_t now = seq_;
    lock.unlock();
    // Too far behind: a fresh picture replaces what was dropped.
    out.push_back({now, "state", stateJson()});
    return out;
  }
  for (const ServeEvent& e : events_)
    if (e.seq > after) out.push_back(e);
  return out;
}

void ServeApi::watchRobot() {
  // Publishes the robot whenever its joints or grippers changed since the last look:
  // the execution plays live in every browser (paper Sec. III-D: the visualization
  // shows the robot's current state). The world too: an object carried in a gripper
  // (during execution, or a released arm moved from the page) is drawn where it is.
  std::string last;
  std::string last_world = world_.snapshotJson();
  const auto period = std::chrono::duration<double>(options_.robot_period);
  while (true) {
    {
      std::unique_lock<std::mutex> lock(events_mutex_);
      if (events_cv_.wait_for(lock, period, [&] { return closed_.load(); })) return;
    }
    std::string now = robotJson();
    if (now != last) {
      publish("robot", now);
      last = std::move(now);
      // RECORD MOTION: the arms' path is sampled with every joint update (Session::sampleMotion
      // keeps the samples that moved far enough). A kept sample changes the state's
      // motion_samples, which the page shows while recording: it is published.
      if (session_.sampleMotion() > 0) publish("state", stateJson());
    }
    std::string world = world_.snapshotJson();
    if (world != last_world) {
      publish("world", world);
      last_world = std::move(world);
    }
  }
}

Pose ServeApi::torsoPose() const {
  planning::ChainData data(impl_->torso_chain);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(impl_->torso_chain.numJoints(), serve_robot_.torso_height());
  planning::forwardKinematics(impl_->torso_chain, data, q);
  return data.tip;
}

std::map<std::string, double> ServeApi::jointValues() const {
  std::map<std::string, double> q;
  q["torso_lift_joint"] = serve_robot_.torso_height();
  for (Arm arm : kArms) {
    const auto joints = robot_.armJointPositions(arm);
    const auto& names = impl_->chains[static_cast<std::size_t>(arm)].jointNames();
    for (std::size_t i = 0; i < names.size() && i < joints.size(); ++i) q[names[i]] = joints[i];
    // Fingers drawn at the commanded state.
    q[fingerJoint(arm)] = robot_.gripperState(arm) == GripperState::kOpen ? kFingerOpen : 0.0;
  }
  return q;
}

std::string ServeApi::robotJson() const {
  json j;
  const std::map<std::string, double> q = jointValues();
  for (Arm arm : kArms) {
    const std::string a = toString(arm);
    j["joints"][a] = robot_.armJointPositions(arm);
    j["joint_names"][a] = impl_->chains[static_cast<std::size_t>(arm)].jointNames();
    j["stiff"][a] = robot_.isArmStiff(arm);
    j["grippers"][a] = toString(robot_.gripperState(arm));
    j["end_effectors"][a] = poseToJson(robot_.endEffectorPose(arm));
  }
  j["moving"] = robot_.isMoving();
  j["links"] = linkPosesJson(model_, q);
  return j.dump();
}

std::string ServeApi::robotModelJson() const {
  json j;
  j["root"] = model_.rootLink();
  j["links"] = json::array();
  for (const planning::Link& link : model_.links()) {
    if (link.collisions.empty()) continue;
    json shapes = json::array();
    for (const auto& s : link.collisions)
      if (json sj = shapeJson(s, s.origin); !sj.is_null()) shapes.push_back(sj);
    j["links"].push_back({{"name", link.name}, {"shapes", shapes}});
  }
  // The gripper model the GUI draws at each step: every shape below the wrist
  // (the end-effector frame arm states are recorded in), open and closed.
  for (Arm arm : kArms) {
    const std::string tip = impl_->chains[static_cast<std::size_t>(arm)].tipLink();
    for (const auto& [state, binding] : {std::pair<const char*, double>{"open", kFingerOpen}, {"closed", 0.0}}) {
      json shapes = json::array();
      // A copy: C++17 lambdas cannot capture a structured binding (clang refuses it).
      const double angle = binding;
      auto value = [&](const planning::Joint& joint) {
        const bool finger = joint.name == fingerJoint(arm) || (joint.mimic && joint.mimic->joint == fingerJoint(arm));
        return finger ? (joint.mimic ? joint.mimic->multiplier * angle + joint.mimic->offset : angle) : 0.0;
      };
      const std::string tool = std::string(arm == Arm::kRight ? "r" : "l") + "_gripper_tool_frame";
      walkLinks(model_, tip, Pose::Identity(), value, [&](const planning::Link& link, const Pose& pose) {
        // The GUI shades the fingers apart from the palm, and puts the gizmo at the tool point.
        const bool finger = link.name.find("finger") != std::string::npos;
        for (const auto& s : link.collisions)
          if (json sj = shapeJson(s, pose * s.origin); !sj.is_null()) {
            sj["finger"] = finger;
            shapes.push_back(sj);
          }
        if (link.name == tool) j["tool_frames"][toString(arm)] = poseToJson(pose);
      });
      j["grippers"][toString(arm)][state] = shapes;
    }
    j["end_effector_frames"][toString(arm)] = tip;
  }
  return j.dump();
}

std::string ServeApi::reachabilityJson() {
  // What later PbD systems added: each step coloured by whether it is
  // reachable now, and a preview of the arm at its IK solution. It is the executor's own
  // plan, partial (KeyframeExecutor::preview): the landmarks registered to what is
  // perceived now and refined as for execution, IK per step seeded by the previous step,
  // through its IK cache (DESIGN.md Execution 2-4). What the page shows is what EXECUTE
  // ACTION would do, and executing right after solves nothing again.
  const SessionSnapshot s = session_.snapshot();
  if (!s.current_action) throw RequestError(409, "reachability", "there is no current action");
  const Action& action = *s.current_action;
  if (action.steps.empty())
    return json{{"version", s.version}, {"registration", ""}, {"steps", json::array()}}.dump();
  // The landmarks of the last preview while the world and the recorded landmarks are
  // unchanged (an edit changes neither), those of a record of the unchanged world, else
  // perceived now (apps/serve_preview.h); the executor's refiner answers refinements of
  // views it refined before from the ones it kept (execution/refinement_reuse.h).
  std::vector<Landmark> seen;
  if (Status st = impl_->preview_landmarks.landmarks(world_.snapshotJson(), s.world_landmarks, world_.landmarkSource(),
                                                      &seen);
      !st)
    throw RequestError(409, "reachability", "perception failed: " + st.message());
  if (impl_->reachability_requests.superseded(impl_->reachability_client, impl_->reachability_ticket))
    throw Superseded{};
  ExecutionPlan plan;
  if (Status st = impl_->executor.preview(action, seen, &plan); !st) throw RequestError(409, "reachability", st.message());
  const std::map<std::string, double> now = jointValues();
  json steps = json::array();
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    json step = json::object();
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(arm);
      const ArmState& state = action.steps[k].arm(arm);
      const std::string& why = plan.unreachable[k][a];
      json r = {{"reachable", why.empty()}};
      // What the step may touch (derived from the demonstration or edited), for "may touch: sponge".
      r["may_touch"] = k < plan.contacts.size() ? plan.contacts[k][a] : std::vector<std::string>{};
      // The target is known unless the step's landmark was not found now.
      bool located = state.frame == kBaseLandmarkName;
      for (const Landmark& l : plan.located) located = located || l.name == state.frame;
      if (located) r["target"] = poseToJson(plan.targets[k][a]);
      if (why.empty()) {
        const Eigen::VectorXd& q = plan.configurations[k][a];
        r["joints"] = std::vector<double>(q.data(), q.data() + q.size());
        r["links"] = armPreviewLinksJson(model_, now, impl_->chains[static_cast<std::size_t>(arm)], arm, q, state.gripper);
      } else {
        r["reason"] = why;
      }
      step[toString(arm)] = std::move(r);
    }
    // The path check of the move into this step (keyframe_executor.h "Checked paths"):
    // a colliding move is drawn red with its obstacle.
    if (k < plan.segments.size()) {
      const SegmentCheck& c = plan.segments[k];
      json move = {{"outcome", toString(c.outcome)}};
      if (c.arm >= 0) {
        move["arm"] = toString(c.arm == 0 ? Arm::kRight : Arm::kLeft);
        move["link"] = c.link;
        move["obstacle"] = c.obstacle;
        move["fraction"] = c.fraction;
      }
      if (c.lift > 0.0) move["lift"] = c.lift;  // re-planned through a lifted keyframe
      step["move"] = std::move(move);
    }
    steps.push_back(std::move(step));
  }
  return json{{"version", s.version}, {"registration", plan.registration.briefReport()}, {"steps", steps}}.dump();
}

Response ServeApi::libraryEdit(const std::string& path, const json& body) {
  const std::string what = path == "/api/action/rename" ? "rename action" : "delete action";
  const std::int64_t id = integerField(body, "id", what);
  bool known = false;
  for (const auto& a : session_.snapshot().actions) known = known || a.id == id;
  if (!known) throw RequestError(404, what, "no action with id " + std::to_string(id));
  if (path == "/api/action/rename") {
    onlyFields(body, {"id", "name"}, "rename action");
    const std::string name = stringField(body, "name", "rename action");
    if (name.find_first_not_of(" \t") == std::string::npos)
      throw RequestError(400, "rename action", "the name is empty");
    return session_.renameAction(id, name);
  }
  onlyFields(body, {"id"}, "delete action");
  return session_.deleteAction(id);
}

std::string ServeApi::stateJson() const {
  const SessionSnapshot s = session_.snapshot();
  json j;
  j["actions"] = json::array();
  for (const auto& a : s.actions) j["actions"].push_back({{"id", a.id}, {"name", a.name}, {"num_steps", a.num_steps}});
  j["current_index"] = s.current_index ? json(*s.current_index) : json(nullptr);
  j["current_action"] = s.current_action ? actionJson(s) : json(nullptr);
  j["world_landmarks"] = json::array();
  for (const Landmark& l : s.world_landmarks) j["world_landmarks"].push_back(landmarkToJson(l));
  j["executing"] = s.executing;
  j["can_undo"] = s.can_undo;
  j["can_redo"] = s.can_redo;
  j["version"] = s.version;
  // A spoken command asked back, waiting for YES or NO (POST /api/answer).
  j["question"] = s.question ? json{{"command", commandInfo(*s.question).id}, {"sentence", questionFor(*s.question)}}
                             : json(nullptr);
  // RECORD MOTION on, and the samples kept per arm so far.
  j["recording_motion"] = s.recording_motion;
  j["motion_samples"] = {{"right", s.motion_samples[0]}, {"left", s.motion_samples[1]}};
  j["robot"] = json::parse(robotJson());
  j["world"] = json::parse(world_.snapshotJson());
  return j.dump();
}

namespace {

// A session's answer as a reply: 200 with the response when accepted, else 409 with the sentence.
ApiReply replyOf(const Response& r) {
  if (r.accepted()) return ok(responseJson(r));
  return {409, json{{"error", r.sentence}, {"outcome", "refused"}, {"sentence", r.sentence}}.dump()};
}

// The "step" field of an edit: an index into `action`'s steps (404 when there is none).
// An edit that names its step by "step_id" has no index: the session finds the step (or
// refuses a stale view), and 0 stands in.
std::size_t stepField(const json& body, const std::string& what, const Action& action, const EditAddress& address) {
  if (address.step_id) {
    if (body.contains("step")) throw RequestError(400, what, "give 'step' or 'step_id', not both");
    return 0;
  }
  const std::int64_t k = integerField(body, "step", what);
  if (k < 0 || static_cast<std::size_t>(k) >= action.steps.size())
    throw RequestError(404, what, "step " + std::to_string(k) + " does not exist (action '" + action.name +
                                "' has " + std::to_string(action.steps.size()) + " steps, numbered from 0)");
  return static_cast<std::size_t>(k);
}

// The session's edit for an /api/edit body of a kind other than move_to_current_arm,
// checked against the current action (unknown step, frame or landmark is a 404).
// The "steps" (indices) or "step_ids" (ids of GET /api/state) of a change_reference_frames
// edit, as indices into `action` (404 for one that does not exist).
std::vector<std::size_t> stepsField(const json& body, const std::string& what, const Action& action,
                                    const std::vector<std::uint64_t>& step_ids) {
  const bool by_id = body.contains("step_ids");
  if (by_id == body.contains("steps")) throw RequestError(400, what, "give 'steps' or 'step_ids' (one of them)");
  const json& list = body[by_id ? "step_ids" : "steps"];
  if (!list.is_array() || list.empty())
    throw RequestError(400, what, std::string("'") + (by_id ? "step_ids" : "steps") + "' must be a non-empty array");
  std::vector<std::size_t> out;
  for (const json& v : list) {
    if (!v.is_number_unsigned()) throw RequestError(400, what, "every step must be an integer >= 0");
    const std::uint64_t x = v.get<std::uint64_t>();
    if (by_id) {
      const auto it = std::find(step_ids.begin(), step_ids.end(), x);
      if (it == step_ids.end()) throw RequestError(404, what, "no step has id " + std::to_string(x));
      out.push_back(static_cast<std::size_t>(it - step_ids.begin()));
    } else {
      if (x >= action.steps.size())
        throw RequestError(404, what, "step " + std::to_string(x) + " does not exist (action '" + action.name +
                                    "' has " + std::to_string(action.steps.size()) + " steps, numbered from 0)");
      out.push_back(static_cast<std::size_t>(x));
    }
  }
  return out;
}

EditRequest editRequestOf(const json& body, const std::string& kind, const Action& action,
                          const std::vector<std::uint64_t>& step_ids, const EditAddress& address) {
  const std::string what = editName(kind);
  auto stepOf = [&] { return stepField(body, what, action, address); };
  EditRequest e;
  if (kind == "change_reference_frame" || kind == "change_reference_frames") {
    const bool several = kind == "change_reference_frames";
    if (several) {
      onlyFields(body, {"kind", "steps", "step_ids", "arm", "frame"}, what);
      e.kind = EditRequest::Kind::kChangeReferenceFrames;
      e.steps = stepsField(body, what, action, step_ids);
      e.step = address.step_id ? 0 : e.steps.front();  // a step_id (the step shown) is resolved by the session
    } else {
      onlyFields(body, {"kind", "step", "arm", "frame"}, what);
      e.kind = EditRequest::Kind::kChangeReferenceFrame;
      e.step = stepOf();
    }
    e.arm = armField(body, what);
    e.frame = stringField(body, "frame", what);
    if (!findLandmark(action, e.frame)) {
      std::string names = std::string(kBaseLandmarkName);
      for (const Landmark& l : action.landmarks) names += ", " + l.name;
      throw RequestError(404, what, "frame '" + e.frame + "' is not a landmark of action '" + action.name +
                                  "' (landmarks: " + names + ")");
    }
  } else if (kind == "set_relative_pose" || kind == "set_absolute_pose") {
    const bool absolute = kind == "set_absolute_pose";
    if (absolute)
      onlyFields(body, {"kind", "step", "arm", "pose", "joints"}, what);
    else
      onlyFields(body, {"kind", "step", "arm", "pose"}, what);
    e.kind = absolute ? EditRequest::Kind::kSetAbsolutePose : EditRequest::Kind::kSetRelativePose;
    e.step = stepOf();
    e.arm = armField(body, what);
    e.pose = poseField(body, what);
    if (absolute && body.contains("joints")) e.joints = jointsField(body, what, 0);
  } else if (kind == "set_gripper") {
    onlyFields(body, {"kind", "step", "arm", "gripper"}, what);
    e.kind = EditRequest::Kind::kSetGripper;
    e.step = stepOf();
    e.arm = armField(body, what);
    const std::string g = stringField(body, "gripper", what);
    auto gs = gripperStateFromString(g);
    if (!gs) throw RequestError(400, what, "gripper '" + g + "' is not 'open' or 'closed'");
    e.gripper = *gs;
  } else if (kind == "set_free_dimensions") {
    onlyFields(body, {"kind", "step", "arm", "free"}, what);
    e.kind = EditRequest::Kind::kSetFreeDimensions;
    e.step = stepOf();
    e.arm = armField(body, what);
    e.free = freeField(body, what);
  } else if (kind == "set_arm_switching") {
    onlyFields(body, {"kind", "arm_switching"}, what);
    e.kind = EditRequest::Kind::kSetArmSwitching;
    const std::string text = stringField(body, "arm_switching", what);
    const auto setting = armSwitchingSettingFromString(text);
    if (!setting)
      throw RequestError(400, what, "arm_switching '" + text + "' is not one of auto, never, always");
    e.arm_switching = *setting;
  } else if (kind == "delete_step") {
    onlyFields(body, {"kind", "step"}, what);
    e.kind = EditRequest::Kind::kDeleteStep;
    e.step = stepOf();
  } else if (kind == "delete_landmark") {
    onlyFields(body, {"kind", address.landmark_id ? "kind" : "landmark"}, what);
    e.kind = EditRequest::Kind::kDeleteLandmark;
    if (!address.landmark_id) e.landmark = stringField(body, "landmark", what);
    if (!address.landmark_id && e.landmark != kBaseLandmarkName && !findLandmark(action, e.landmark))
      throw RequestError(404, what, "'" + e.landmark + "' is not a landmark of action '" + action.name + "'");
  } else if (kind == "rename_landmark") {
    onlyFields(body, {"kind", "name", address.landmark_id ? "kind" : "landmark"}, what);
    e.kind = EditRequest::Kind::kRenameLandmark;
    if (!address.landmark_id) e.landmark = stringField(body, "landmark", what);
    e.name = stringField(body, "name", what);
  } else {
    throw RequestError(400, "edit", "unknown kind '" + kind +
                                "' (expected change_reference_frame, change_reference_frames, set_relative_pose, set_absolute_pose, "
                                "set_gripper, set_free_dimensions, set_arm_switching, move_to_current_arm, delete_step, "
                                "delete_landmark, rename_landmark)");
  }
  return e;
}

}  // namespace

// One handler per endpoint (the endpoint list is in serve_api.h). A handler gets the
// request body (a JSON object for POST, {} for GET), throws RequestError for a request
// it refuses, and changes nothing when it does.
struct ServeApi::Routes {
  using Handler = ApiReply (*)(ServeApi& api, const json& body);
  struct Route {
    const char* method;
    const char* path;
    // Holds the request mutex while running: one API request at a time, so a check and
    // its change are atomic and the shared IK solvers are used by one caller.
    bool serialized;
    Handler run;
  };
  static const std::vector<Route>& table();

  static ApiReply state(ServeApi& api, const json&) { return {200, api.stateJson()}; }
  static ApiReply robotModel(ServeApi& api, const json&) { return {200, api.robotModelJson()}; }
  static ApiReply reachability(ServeApi& api, const json&) { return {200, api.reachabilityJson()}; }
  static ApiReply commands(ServeApi&, const json&) {
    json list = json::array();
    for (const auto& c : allCommands()) list.push_back({{"id", c.id}, {"phrase", c.phrase}});
    return ok(list);
  }
  static ApiReply command(ServeApi& api, const json& body);
  static ApiReply answer(ServeApi& api, const json& body);
  static ApiReply redo(ServeApi& api, const json& body);
  static ApiReply selectAction(ServeApi& api, const json& body);
  static ApiReply edit(ServeApi& api, const json& body);
  static ApiReply renameAction(ServeApi& api, const json& body) {
    return replyOf(api.libraryEdit("/api/action/rename", body));
  }
  static ApiReply deleteAction(ServeApi& api, const json& body) {
    return replyOf(api.libraryEdit("/api/action/delete", body));
  }
  static ApiReply armJoints(ServeApi& api, const json& body) { return moveArm(api, body, false); }
  static ApiReply armPose(ServeApi& api, const json& body) { return moveArm(api, body, true); }
  static ApiReply moveArm(ServeApi& api, const json& body, bool by_pose);
  static ApiReply worldMove(ServeApi& api, const json& body);
  static ApiReply startGeneralization(ServeApi& api, const json& body);
  static ApiReply generalization(ServeApi& api, const json&) { return {200, api.generalizationJson()}; }
  static ApiReply worldShuffle(ServeApi& api, const json& body);
};

const std::vector<ServeApi::Routes::Route>& ServeApi::Routes::table() {
  static const std::vector<Route> kTable = {
      {"GET", "/api/state", false, &state},
      {"GET", "/api/robot/model", false, &robotModel},
      {"GET", "/api/commands", false, &commands},
      {"GET", "/api/reachability", true, &reachability},
      {"POST", "/api/command", true, &command},
      {"POST", "/api/answer", true, &answer},
      {"POST", "/api/edit", true, &edit},
      {"POST", "/api/redo", true, &redo},
      {"POST", "/api/select_action", true, &selectAction},
      {"POST", "/api/action/rename", true, &renameAction},
      {"POST", "/api/action/delete", true, &deleteAction},
      {"POST", "/api/arm/joints", true, &armJoints},
      {"POST", "/api/arm/pose", true, &armPose},
      {"POST", "/api/world/move", true, &worldMove},
      {"POST", "/api/world/shuffle", true, &worldShuffle},
      {"POST", "/api/generalization", true, &startGeneralization},
      {"GET", "/api/generalization", false, &generalization},
  };
  return kTable;
}

ApiReply ServeApi::Routes::command(ServeApi& api, const json& body) {
  onlyFields(body, {"command"}, "command");
  const std::string text = stringField(body, "command", "command");
  auto command = parseCommand(text);
  if (!command) throw RequestError(404, "command", "'" + text + "' is not a command", "GET /api/commands lists them");
  return replyOf(api.session_.handle(*command));
}

ApiReply ServeApi::Routes::answer(ServeApi& api, const json& body) {
  onlyFields(body, {"answer"}, "answer");
  const std::string text = stringField(body, "answer", "answer");
  const std::optional<Answer> a = parseAnswer(text);
  if (!a) throw RequestError(400, "answer", "'" + text + "' is not 'yes' or 'no'");
  return replyOf(api.session_.answer(*a));
}

ApiReply ServeApi::Routes::redo(ServeApi& api, const json& body) {
  onlyFields(body, {}, "redo");
  return replyOf(api.session_.redo());
}

ApiReply ServeApi::Routes::selectAction(ServeApi& api, const json& body) {
  onlyFields(body, {"id"}, "select_action");
  const std::int64_t id = integerField(body, "id", "select_action");
  SessionSnapshot s = api.session_.snapshot();
  std::optional<std::size_t> target;
  for (std::size_t i = 0; i < s.actions.size(); ++i)
    if (s.actions[i].id == id) target = i;
  if (!target) throw RequestError(404, "select action", "no action with id " + std::to_string(id));
  if (api.session_.executing()) throw RequestError(409, "select action", "an action is executing", kStopExecutionFirst);
  Response last;
  last.outcome = Response::Outcome::kNoChange;
  last.sentence = "Action " + std::to_string(id) + " is already the current action.";
  // The dialog only has NEXT and PREVIOUS ACTION (paper Table I): step through.
  while (s.current_index && *s.current_index != *target) {
    last = api.session_.handle(*s.current_index < *target ? Command::kNextAction : Command::kPreviousAction);
    if (!last.accepted()) return replyOf(last);
    s = api.session_.snapshot();
  }
  return replyOf(last);
}

ApiReply ServeApi::Routes::edit(ServeApi& api, const json& request_body) {
  const std::string kind = stringField(request_body, "kind", "edit");
  const std::string what = editName(kind);
  json body = request_body;  // without its address fields
  const EditAddress address = editAddress(&body, what);
  const SessionSnapshot s = api.session_.snapshot();
  if (api.session_.executing()) throw RequestError(409, what, "an action is executing", kStopExecutionFirst);
  if (!s.current_action) throw RequestError(409, what, "there is no action to edit", "Create a new action first");
  const Action& action = *s.current_action;
  if (kind == "move_to_current_arm") {
    onlyFields(body, {"kind", "step", "arm"}, what);
    const std::size_t step = stepField(body, what, action, address);
    return replyOf(api.session_.setPoseToCurrentArm(step, armField(body, what), address));
  }
  return replyOf(api.session_.edit(editRequestOf(body, kind, action, s.step_ids, address), address));
}

ApiReply ServeApi::Routes::moveArm(ServeApi& api, const json& body, bool by_pose) {
  const std::string what = by_pose ? "arm pose" : "arm joints";
  onlyFields(body, {"arm", by_pose ? "pose" : "joints"}, what);
  const Arm arm = armField(body, what);
  const auto& chain = api.impl_->chains[static_cast<std::size_t>(arm)];
  if (!api.serve_robot_.move_arm_by_hand) throw RequestError(409, what, api.serve_robot_.no_move_by_hand_reason);
  if (api.session_.executing()) throw RequestError(409, what, "an action is executing", kStopExecutionFirst);
  if (api.robot_.isArmStiff(arm))
    throw RequestError(409, what, "the " + std::string(toString(arm)) + " arm is stiff",
                       "Release the " + std::string(toString(arm)) + " arm first");
  Eigen::VectorXd q;
  if (by_pose) {
    const Pose target = poseField(body, what);
    const auto now = api.robot_.armJointPositions(arm);
    const Eigen::VectorXd seed = Eigen::Map<const Eigen::VectorXd>(now.data(), static_cast<Eigen::Index>(now.size()));
    const planning::IkResult r =
        api.impl_->ik[static_cast<std::size_t>(arm)]->solve(api.torsoPose().inverse() * target, seed);
    if (!r.success)
      throw RequestError(409, what, "the " + std::string(toString(arm)) + " wrist cannot reach " +
                                  formatPose(target) + ": " + toString(r.reason) +
                                  (r.message.empty() ? "" : " (" + r.message + ")"));
    q = r.q;
  } else {
    const auto v = jointsField(body, what, static_cast<std::size_t>(chain.numJoints()));
    q = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  if (Status st = api.serve_robot_.move_arm_by_hand(arm, q); !st) throw RequestError(409, what, st.message());
  api.publish("robot", api.robotJson());
  return ok({{"arm", toString(arm)}, {"joints", std::vector<double>(q.data(), q.data() + q.size())}});
}

ApiReply ServeApi::Routes::worldMove(ServeApi& api, const json& body) {
  onlyFields(body, {"name", "pose"}, "world move");
  const std::string name = stringField(body, "name", "world move");
  const Pose pose = poseField(body, "world move");
  if (const std::string why = api.world_.rearrangeRefusal(); !why.empty()) throw RequestError(409, "world move", why);
  bool known = false;
  const json world = json::parse(api.world_.snapshotJson());
  for (const auto& o : world["objects"]) known = known || o["name"] == name;
  if (!known) throw RequestError(404, "world move", "no object called '" + name + "'");
  if (api.session_.executing()) throw RequestError(409, "world move", "an action is executing", kStopExecutionFirst);
  if (Status st = api.world_.moveObject(name, pose); !st) throw RequestError(409, "world move", st.message());
  api.publish("state", api.stateJson());
  return ok();
}

ApiReply ServeApi::Routes::worldShuffle(ServeApi& api, const json& body) {
  onlyFields(body, {"seed"}, "world shuffle");
  const std::int64_t seed = body.contains("seed") ? integerField(body, "seed", "world shuffle") : 1;
  if (seed < 0) throw RequestError(400, "world shuffle", "\"seed\" must be >= 0");
  if (const std::string why = api.world_.rearrangeRefusal(); !why.empty())
    throw RequestError(409, "world shuffle", why);
  if (api.session_.executing()) throw RequestError(409, "world shuffle", "an action is executing", kStopExecutionFirst);
  std::vector<std::pair<std::string, Pose>> poses;
  std::string sentence;
  if (Status s = api.world_.drawSituation(static_cast<std::uint64_t>(seed), &poses, &sentence); !s)
    throw RequestError(409, "world shuffle", s.message());
  const json world = json::parse(api.world_.snapshotJson());
  std::vector<std::pair<std::string, Pose>> old_poses;
  for (const auto& o : world["objects"]) {
    Pose p;
    std::string why;
    if (!poseFromJson(o["pose"], "world", &p, &why)) return error(500, "world snapshot: " + why);
    old_poses.push_back({o["name"].get<std::string>(), p});
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (Status st = api.world_.moveObject(poses[i].first, poses[i].second); !st) {
      // All or nothing: the objects already moved go back.
      for (std::size_t k = 0; k < i; ++k)
        for (const auto& [name, p] : old_poses)
          if (name == poses[k].first) (void)api.world_.moveObject(name, p);
      throw RequestError(409, "world shuffle", st.message());
    }
  }
  api.publish("state", api.stateJson());
  api.publish("note", json{{"sentence", sentence}, {"ok", true}, {"about", "shuffle"}}.dump());
  json reply = json::parse(api.world_.snapshotJson());
  reply["sentence"] = sentence;
  return ok(reply);
}

void ServeApi::setGeneralizationRunner(GeneralizationRunner runner) {
  std::lock_guard<std::mutex> lock(impl_->check_mutex);
  impl_->runner = std::move(runner);
}

std::string ServeApi::generalizationJson() const {
  std::lock_guard<std::mutex> lock(impl_->check_mutex);
  return json{{"running", impl_->check_running},
              {"done", impl_->check_done},
              {"total", impl_->check_total},
              {"action_id", impl_->check_action},
              {"situations", impl_->check_situations},
              {"report", impl_->check_report},
              {"error", impl_->check_error}}
      .dump();
}

ApiReply ServeApi::Routes::startGeneralization(ServeApi& api, const json& body) {
  const std::string what = "generalization";
  onlyFields(body, {"situations"}, what);
  const std::int64_t n = body.contains("situations") ? integerField(body, "situations", what) : 10;
  if (n < 1 || n > 100) throw RequestError(400, what, "situations must be in 1..100 (got " + std::to_string(n) + ")");
  const SessionSnapshot s = api.session_.snapshot();
  if (api.session_.executing()) throw RequestError(409, what, "an action is executing", kStopExecutionFirst);
  if (!s.current_action || s.current_action->steps.empty())
    throw RequestError(409, what, "there is no action with steps to test", "Demonstrate one first");
  Impl& impl = *api.impl_;
  std::lock_guard<std::mutex> lock(impl.check_mutex);
  if (!impl.runner) throw RequestError(409, what, "this robot has no simulated world to test actions in");
  if (impl.check_running) throw RequestError(409, what, "a check is already running");
  if (impl.check_thread.joinable()) impl.check_thread.join();  // the last one, finished
  impl.check_running = true;
  impl.check_done = 0;
  impl.check_total = static_cast<int>(n);
  impl.check_action = s.current_action->id;
  impl.check_situations = json::array();
  impl.check_report = nullptr;
  impl.check_error = nullptr;
  impl.check_thread = std::thread([&api, &impl, action = *s.current_action, n] {
    std::string report;
    const Status st = impl.runner(action, static_cast<int>(n), [&](const std::string& situation) {
      {
        std::lock_guard<std::mutex> l(impl.check_mutex);
        impl.check_situations.push_back(json::parse(situation));
        ++impl.check_done;
      }
      api.publish("generalization", api.generalizationJson());
    }, &report);
    {
      std::lock_guard<std::mutex> l(impl.check_mutex);
      impl.check_running = false;
      if (st) impl.check_report = json::parse(report);
      else impl.check_error = st.message();
    }
    api.publish("generalization", api.generalizationJson());
  });
  return ok({{"started", true}, {"situations", n}, {"action_id", s.current_action->id}});
}

ApiReply ServeApi::handle(const ApiRequest& request) {
  const Routes::Route* route = nullptr;
  std::string allowed;  // the methods `request.path` has, for a 405
  for (const Routes::Route& r : Routes::table()) {
    if (request.path != r.path) continue;
    if (request.method == r.method) route = &r;
    allowed += (allowed.empty() ? "" : ", ") + std::string(r.method);
  }
  if (allowed.empty()) return error(404, "no API endpoint " + request.path);
  if (!route) return error(405, request.method + " " + request.path + ": method not allowed (use " + allowed + ")");
  try {
    const json body = request.method == "POST" ? parseBody(request.body) : json::object();
    // A reachability request counts its arrival before it waits for its turn: one that a
    // newer one of the same page overtook while it waited is not computed
    // (apps/serve_preview.h).
    const bool supersedable = route->run == &Routes::reachability;
    if (supersedable && request.client.size() > 64)
      return error(400, "client: an id of at most 64 characters (got " + std::to_string(request.client.size()) + ")");
    const std::uint64_t ticket = supersedable ? impl_->reachability_requests.arrive(request.client) : 0;
    std::unique_lock<std::timed_mutex> lock(impl_->request_mutex, std::defer_lock);
    if (route->serialized) lockRequest(lock, session_, refusedWhileExecutingAs(request.path, body));
    if (supersedable) {
      if (impl_->reachability_requests.superseded(request.client, ticket)) throw Superseded{};
      impl_->reachability_ticket = ticket;
      impl_->reachability_client = request.client;
    }
    return route->run(*this, body);
  } catch (const Superseded&) {
    return {409, replyBody(json{{"error", refusal("reachability", "a newer reachability request has arrived", {})},
                                {"superseded", true}})};
  } catch (const RequestError& e) {
    return error(e.status, e.what());
  } catch (const json::exception& e) {
    return error(400, std::string("request: ") + e.what());
  }
}

}  // namespace pbd::serve
