// `pbd serve --robot ros` end to end: a real roscore on a free loopback port, the fake PR2
// (pbd's SimRobot behind the PR2's topics, actions and services), and the `pbd` binary
// serving the JSON API over the bridge; the test speaks HTTP to it as the GUI does.
#include <Eigen/Core>  // before httplib: see apps/serve_http.cpp
#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "pbd/core/action_library.h"
#include "pbd/sim/world.h"
#include "ros/fake_scene.h"
#include "ros/ros_test_util.h"
#include "util/test_util.h"

namespace {

using nlohmann::json;
using pbd::rostest::Child;
using ::testing::HasSubstr;

std::string readFile(const std::string& path) { return pbd::test::readFileIfAny(path); }

// Polls `done` every 50 ms for up to `timeout` s.
template <class F>
bool waitUntil(double timeout, F done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

// The pick-and-place of datasets/examples/pick_place, demonstrated in simulation
// (`pbd demo-script`) into the library at `db`. Returns the scene file; fails the test when
// the demonstration does not run.
std::string demonstratePickPlace(const std::string& db) {
  const std::string example = std::string(PBD_SOURCE_DIR) + "/datasets/examples/pick_place";
  const std::string scene = example + "/scene.json";
  const std::string demo = std::string(PBD_CLI_PATH) + " demo-script " + example + "/demo.txt --scene " + scene +
                           " --db " + db + " --name 'pick place' --quiet 2>&1";
  std::string out;
  FILE* p = ::popen(demo.c_str(), "r");
  if (p == nullptr) {
    ADD_FAILURE() << "cannot run " << demo;
    return scene;
  }
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  EXPECT_EQ(::pclose(p), 0) << out;
  return scene;
}

// The server's event stream (GET /api/events) read on a thread of its own, kept whole, so a
// test can wait for the session's answer to a command that ends later (EXECUTE ACTION).
class EventStream {
 public:
  explicit EventStream(int port) : client_("127.0.0.1", port) {
    client_.set_read_timeout(5, 0);
    reader_ = std::thread([this] {
      while (!stop_) {
        client_.Get("/api/events", [this](const char* data, std::size_t n) {
          std::lock_guard<std::mutex> lock(mutex_);
          text_.append(data, n);
          return !stop_.load();
        });
      }
    });
  }
  ~EventStream() {
    stop_ = true;
    reader_.join();
  }
  // The `response` events' data since the stream opened, in order.
  std::vector<json> responses() const {
    std::string text;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      text = text_;
    }
    std::vector<json> out;
    std::istringstream lines(text);
    bool response = false;
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("event: ", 0) == 0) response = line == "event: response";
      if (response && line.rfind("data: ", 0) == 0) out.push_back(json::parse(line.substr(6), nullptr, false));
    }
    return out;
  }

 private:
  httplib::Client client_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::string text_;
  std::thread reader_;
};

class ServeRosTest : public ::testing::Test {
 protected:
  // roscore, the fake PR2 (its stdout in fake_log_), then `pbd serve --robot ros` on a free
  // HTTP port; connects `client_` to it.
  void start(const std::vector<std::string>& fake_args = {}) {
    master_ = pbd::rostest::startRoscore(tmp_.path().string(), &core_, master_only_);
    fake_log_ = tmp_.file("fake.log");
    std::vector<std::string> fake = {PBD_FAKE_PR2_PATH};
    fake.insert(fake.end(), fake_args.begin(), fake_args.end());
    fake_ = std::make_unique<Child>(fake, fake_log_);
    // `pbd serve` checks the GUI is built; the test needs only the API.
    const auto gui = tmp_.path() / "gui";
    std::filesystem::create_directories(gui / "vendor" / "three");
    std::ofstream(gui / "vendor" / "three" / "three.module.js") << "// test\n";
    serve_log_ = tmp_.file("serve.log");
    std::vector<std::string> args = {PBD_CLI_PATH, "serve", "--robot", "ros", "--ros-master", master_,
                                     // roscore and the fake take a few seconds on a loaded 2-core machine
                                     "--ros-timeout", "30", "--port", "0", "--json", "--db", tmp_.file("actions.db"),
                                     "--gui-dir", gui.string()};
    serve_ = std::make_unique<Child>(args, serve_log_);
    int& http_port = http_port_;
    const bool up = waitUntil(90.0, [&] {
      std::istringstream lines(readFile(serve_log_));
      for (std::string line; std::getline(lines, line);) {
        if (line.rfind("{\"", 0) != 0) continue;
        const json j = json::parse(line, nullptr, false);
        if (j.is_object() && j.contains("port")) http_port = j["port"].get<int>();
      }
      return http_port != 0 || !serve_->running();
    });
    ASSERT_TRUE(up && http_port != 0) << "pbd serve --robot ros did not start:\n" << readFile(serve_log_);
    client_ = std::make_unique<httplib::Client>("127.0.0.1", http_port);
    client_->set_read_timeout(60, 0);
  }
  void TearDown() override {
    client_.reset();
    serve_.reset();
    fake_.reset();
    core_.reset();
  }

  json get(const std::string& path, int expect_status = 200) {
    auto res = client_->Get(path.c_str());
    if (!res) {
      ADD_FAILURE() << "GET " << path << ": no answer";
      return json();
    }
    EXPECT_EQ(res->status, expect_status) << "GET " << path << ": " << res->body;
    return json::parse(res->body, nullptr, false);
  }
  json post(const std::string& path, const json& body, int expect_status = 200) {
    auto res = client_->Post(path.c_str(), body.dump(), "application/json");
    if (!res) {
      ADD_FAILURE() << "POST " << path << ": no answer";
      return json();
    }
    if (expect_status >= 0) {
      EXPECT_EQ(res->status, expect_status) << "POST " << path << " " << body.dump() << ": " << res->body;
    }
    return json::parse(res->body, nullptr, false);
  }
  // A negative `expect_status` takes any status.
  json command(const std::string& phrase, int expect_status = 200) {
    return post("/api/command", {{"command", phrase}}, expect_status);
  }

  pbd::test::TempDir tmp_;
  int http_port_ = 0;
  bool master_only_ = false;  // rosmaster without roscore's roslaunch, to be killed for real
  std::string master_, fake_log_, serve_log_;
  std::unique_ptr<Child> core_, fake_, serve_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(ServeRosTest, CommandsOverHttpDriveTheFakePr2) {
  ASSERT_NO_FATAL_FAILURE(start());
  json state = get("/api/state");
  ASSERT_TRUE(state.is_object());
  EXPECT_TRUE(state["robot"]["stiff"]["right"].get<bool>());
  EXPECT_TRUE(state["world"]["table"].is_null());  // no simulated world
  // The fake's SimRobot starts at its default configuration: the API shows it.
  EXPECT_NEAR(state["robot"]["joints"]["right"][0].get<double>(), -1.0, 1e-6);

  // RELEASE RIGHT ARM goes to the fake's controller manager: loose controller started.
  json r = command("release right arm");
  EXPECT_EQ(r["outcome"], "done") << r.dump();
  EXPECT_TRUE(waitUntil(10.0, [&] {
    return readFile(fake_log_).find("switch_controller start r_arm_controller_loose stop r_arm_controller ok") !=
           std::string::npos;
  })) << readFile(fake_log_);
  EXPECT_FALSE(get("/api/state")["robot"]["stiff"]["right"].get<bool>());

  // RECORD OBJECT POSES perceives the fake's head-Kinect cloud (tf to base_link): one
  // landmark per box, each within 2 cm of the box centre.
  r = command("record object poses");
  EXPECT_EQ(r["sentence"], "Object poses recorded.") << r.dump();
  state = get("/api/state");
  const pbd::sim::Scene scene = pbd::rostest::fakeScene();
  ASSERT_EQ(state["world_landmarks"].size(), scene.objects.size()) << state["world_landmarks"].dump();
  for (const auto& object : scene.objects) {
    double best = 1e9;
    for (const auto& l : state["world_landmarks"]) {
      const auto& p = l["pose"]["position"];
      best = std::min(best, std::hypot(p[0].get<double>() - object.pose.translation().x(),
                                       p[1].get<double>() - object.pose.translation().y()));
    }
    EXPECT_LT(best, 0.02) << object.id;
  }

  // An action of one pose, saved from the real (fake) arm, and it is reachable now.
  EXPECT_EQ(command("create new action")["outcome"], "done");
  EXPECT_EQ(command("save pose")["outcome"], "done");
  state = get("/api/state");
  ASSERT_EQ(state["current_action"]["steps"].size(), 1u);
  const json reach = get("/api/reachability");
  EXPECT_TRUE(reach["steps"][0]["right"]["reachable"].get<bool>()) << reach.dump();

  // What only a simulated robot and world allow is refused with the reason.
  r = post("/api/world/shuffle", json::object(), 409);
  EXPECT_THAT(r["error"].get<std::string>(), HasSubstr("no simulated world with --robot ros"));
  r = post("/api/world/move", {{"name", "a"}, {"pose", {{"position", {0.6, 0, 0.8}}, {"orientation", {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}}}}}}, 409);
  EXPECT_THAT(r["error"].get<std::string>(), HasSubstr("no simulated world with --robot ros"));
  r = post("/api/arm/joints", {{"arm", "right"}, {"joints", {0, 0, 0, 0, 0, 0, 0}}}, 409);
  EXPECT_THAT(r["error"].get<std::string>(), HasSubstr("moved by hand"));

  // HOLD RIGHT ARM switches back; EXECUTE ACTION runs through the trajectory actions and ends.
  EXPECT_EQ(command("hold right arm")["outcome"], "done");
  EXPECT_TRUE(waitUntil(10.0, [&] {
    return readFile(fake_log_).find("switch_controller start r_arm_controller stop r_arm_controller_loose ok") !=
           std::string::npos;
  })) << readFile(fake_log_);
  r = command("execute action");
  EXPECT_EQ(r["outcome"], "done") << r.dump();
  EXPECT_TRUE(waitUntil(30.0, [&] { return !get("/api/state")["executing"].get<bool>(); }));
  state = get("/api/state");
  const json step_joints = state["current_action"]["steps"][0]["right"]["joints"];
  ASSERT_EQ(step_joints.size(), 7u);
  for (std::size_t j = 0; j < 7; ++j)
    EXPECT_NEAR(state["robot"]["joints"]["right"][j].get<double>(), step_joints[j].get<double>(), 0.02) << j;
}

// The end-to-end test: the pick-and-place of datasets/examples/pick_place, demonstrated
// in simulation (`pbd demo-script`), executed on the fake PR2 through `pbd serve --robot ros`:
// the objects are perceived in the fake's rendered cloud, the arms move through the trajectory
// and gripper actions, and sim's judgeSuccess (printed by the fake on exit) finds the snack box
// at its target.
TEST_F(ServeRosTest, PickAndPlaceThroughTheBridge) {
  const std::string scene = demonstratePickPlace(tmp_.file("actions.db"));
  ASSERT_FALSE(HasFailure());
  ASSERT_NO_FATAL_FAILURE(start({"--scene", scene}));
  json state = get("/api/state");
  ASSERT_FALSE(state["current_action"].is_null()) << state.dump();
  EXPECT_EQ(state["current_action"]["name"], "pick place");

  // The fake renders the scene's objects: RECORD OBJECT POSES finds one landmark each.
  pbd::sim::World world;
  ASSERT_TRUE(pbd::sim::loadWorld(scene, &world).ok());
  json r = command("record object poses");
  EXPECT_EQ(r["sentence"], "Object poses recorded.") << r.dump();
  EXPECT_EQ(get("/api/state")["world_landmarks"].size(), world.objects.size());

  r = command("execute action");
  ASSERT_EQ(r["outcome"], "done") << r.dump();
  EXPECT_TRUE(waitUntil(100.0, [&] { return !get("/api/state")["executing"].get<bool>(); }));
  // The fake judges its world when it ends.
  serve_.reset();
  fake_.reset();
  const std::string log = readFile(fake_log_);
  EXPECT_THAT(log, HasSubstr("pbd_fake_pr2: success criterion met")) << log;
}

// Faults of the ROS backend mid-execution: the controller process (the fake PR2) or the
// master killed with SIGKILL while the arms follow the pick-and-place. The execution must
// end, within the bridge's timeouts, with an answer naming the backend and the reason, and
// the library must keep the action whole.
class ServeRosFaultTest : public ServeRosTest {
 protected:
  // Demonstrates the pick-and-place, serves it on the fake PR2, perceives the objects and
  // starts EXECUTE ACTION; returns once the arms move (the step count in *steps).
  void startExecuting(std::size_t* steps) {
    scene_ = demonstratePickPlace(tmp_.file("actions.db"));
    ASSERT_FALSE(HasFailure());
    ASSERT_NO_FATAL_FAILURE(start({"--scene", scene_}));
    events_ = std::make_unique<EventStream>(http_port_);
    json state = get("/api/state");
    ASSERT_FALSE(state["current_action"].is_null()) << state.dump();
    *steps = state["current_action"]["steps"].size();
    ASSERT_GT(*steps, 1u);
    ASSERT_EQ(command("record object poses")["sentence"], "Object poses recorded.");
    ASSERT_EQ(command("execute action")["outcome"], "done");
    ASSERT_TRUE(waitUntil(60.0, [&] { return get("/api/state")["robot"]["moving"].get<bool>(); }))
        << "the arms never moved:\n" << readFile(serve_log_);
  }
  // The session's answer to EXECUTE ACTION ending: the last response whose sentence starts
  // with "Execution" (null when none came within `timeout` s).
  json executionAnswer(double timeout) {
    json answer;
    waitUntil(timeout, [&] {
      for (const json& r : events_->responses())
        if (r.is_object() && r["sentence"].get<std::string>().rfind("Execution", 0) == 0) answer = r;
      return !answer.is_null();
    });
    return answer;
  }
  // After the server stopped: the library file passes PRAGMA integrity_check and holds the
  // demonstrated action with all its `steps`.
  void expectLibraryIntact(std::size_t steps) {
    events_.reset();
    client_.reset();
    serve_.reset();
    const std::string db = tmp_.file("actions.db");
    EXPECT_EQ(pbd::libraryIntegrity(db), "ok");
    pbd::ActionLibrary library = pbd::ActionLibrary::open(db);
    ASSERT_EQ(library.list().size(), 1u);
    const auto action = library.load(library.list()[0].id);
    ASSERT_TRUE(action);
    EXPECT_EQ(action->name, "pick place");
    EXPECT_EQ(action->steps.size(), steps);
  }

  std::string scene_;
  std::unique_ptr<EventStream> events_;
};

TEST_F(ServeRosFaultTest, ControllerKilledMidExecutionIsAClearErrorAndLosesNothing) {
  std::size_t steps = 0;
  ASSERT_NO_FATAL_FAILURE(startExecuting(&steps));
  fake_->signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  // Bounded by the bridge: /joint_states silent for joint_state_timeout (1 s) ends the motion.
  const json answer = executionAnswer(20.0);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  ASSERT_FALSE(answer.is_null()) << "no answer 20 s after the kill:\n" << readFile(serve_log_);
  const std::string sentence = answer["sentence"].get<std::string>();
  EXPECT_THAT(sentence, HasSubstr("Execution failed")) << sentence;
  EXPECT_THAT(sentence, HasSubstr("ROS")) << sentence;
  EXPECT_THAT(sentence, HasSubstr("/joint_states")) << sentence;
  EXPECT_LT(took, 10.0) << sentence;
  std::cerr << "controller killed: answer after " << took << " s: " << sentence << "\n";
  EXPECT_FALSE(get("/api/state")["executing"].get<bool>());
  EXPECT_EQ(get("/api/state")["current_action"]["steps"].size(), steps);

  // With the controller gone (its camera with it), EXECUTE ACTION is refused, saying why.
  json r = command("execute action", 409);
  EXPECT_EQ(r["outcome"], "refused") << r.dump();
  EXPECT_THAT(r["sentence"].get<std::string>(), HasSubstr("no point cloud on /head_mount_kinect")) << r.dump();

  // The controller back: EXECUTE ACTION runs again and ends.
  fake_ = std::make_unique<Child>(std::vector<std::string>{PBD_FAKE_PR2_PATH, "--scene", scene_}, fake_log_);
  EXPECT_TRUE(waitUntil(60.0, [&] { return command("execute action", -1)["outcome"] == "done"; }))
      << readFile(serve_log_);
  EXPECT_TRUE(waitUntil(100.0, [&] { return !get("/api/state")["executing"].get<bool>(); }));
  expectLibraryIntact(steps);
}

TEST_F(ServeRosFaultTest, MasterKilledMidExecutionEndsClearlyAndLosesNothing) {
  master_only_ = true;
  std::size_t steps = 0;
  ASSERT_NO_FATAL_FAILURE(startExecuting(&steps));
  core_->signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  const json answer = executionAnswer(120.0);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  ASSERT_FALSE(answer.is_null()) << "no answer 120 s after the kill:\n" << readFile(serve_log_);
  const std::string sentence = answer["sentence"].get<std::string>();
  std::cerr << "master killed: answer after " << took << " s: " << sentence << "\n";
  // ROS 1 nodes talk to each other directly once connected: without the master the topics and
  // actions already joined go on, so the motion may end as planned; if it does not, the
  // answer names the bridge.
  if (sentence != "Execution ended.") {
    EXPECT_THAT(sentence, HasSubstr("Execution failed")) << sentence;
    EXPECT_THAT(sentence, HasSubstr("ROS bridge")) << sentence;
  }
  EXPECT_FALSE(get("/api/state")["executing"].get<bool>());
  // A later command with the master still gone works or is refused with the reason.
  const std::size_t answers = events_->responses().size();
  json r = command("execute action", -1);
  std::cerr << "master gone, EXECUTE ACTION: " << r.dump() << "\n";
  if (r["outcome"] == "done") {
    json later;
    EXPECT_TRUE(waitUntil(120.0, [&] {
      const auto all = events_->responses();
      for (std::size_t i = answers; i < all.size(); ++i)
        if (all[i]["sentence"].get<std::string>().rfind("Execution", 0) == 0) later = all[i];
      return !later.is_null();
    })) << readFile(serve_log_);
    std::cerr << "master gone, its answer: " << later.dump() << "\n";
    if (later["sentence"] != "Execution ended.") {
      EXPECT_THAT(later["sentence"].get<std::string>(), HasSubstr("ROS"));
    }
  } else {
    EXPECT_EQ(r["outcome"], "refused") << r.dump();
    EXPECT_FALSE(r["sentence"].get<std::string>().empty()) << r.dump();
  }
  expectLibraryIntact(steps);
}

TEST(ServeRosCli, NoMasterIsAClearError) {
  pbd::test::TempDir tmp;
  const std::string master = "http://127.0.0.1:" + std::to_string(pbd::rostest::freePort());
  const auto gui = tmp.path() / "gui";
  std::filesystem::create_directories(gui / "vendor" / "three");
  std::ofstream(gui / "vendor" / "three" / "three.module.js") << "// test\n";
  const std::string cmd = std::string(PBD_CLI_PATH) + " serve --robot ros --ros-master " + master +
                          " --ros-timeout 0.5 --port 0 --db " + tmp.file("a.db") + " --gui-dir " + gui.string() +
                          " 2>&1";
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int rc = ::pclose(p);
  EXPECT_NE(rc, 0);
  EXPECT_THAT(out, HasSubstr("no ROS master at " + master));
  // --scene is the simulated robot's.
  p = ::popen((std::string(PBD_CLI_PATH) + " serve --robot ros --scene tabletop --db " + tmp.file("a.db") +
               " --gui-dir " + gui.string() + " 2>&1")
                  .c_str(),
              "r");
  ASSERT_NE(p, nullptr);
  out.clear();
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  EXPECT_NE(::pclose(p), 0);
  EXPECT_THAT(out, HasSubstr("--scene is for the simulated robot"));
}

}  // namespace
