// The JSON API of `pbd serve` (apps/serve_api.h) on the real stack: the simulated PR2,
// the keyframe executor, a SQLite library and the simulated tabletop world (the shipped
// datasets/scenes/tabletop.json: snack box, cup, plate; perceived by the head Kinect); and its
// HTTP layer (apps/serve_http.h) on a real socket.
#include <Eigen/Core>  // before httplib: see apps/serve_http.cpp

#include "serve_api.h"
#include "serve_http.h"
#include "serve_stack.h"
#include "serve_world.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <set>
#include <regex>
#include <thread>

#include "pbd/core/commands.h"
#include "pbd/planning/ik.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"
#include "pbd/sim/world.h"
#include "util/test_util.h"

namespace pbd::serve {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

struct Reply {
  int status = 0;
  json body;
};

class ServeApiTest : public ::testing::Test {
 protected:
  void SetUp() override { start(0.0); }

  void start(double real_time_factor) {
    stack.reset();
    ServeStackOptions o;
    o.library_path = dir.file("actions-" + std::to_string(++libraries) + ".db");
    o.real_time_factor = real_time_factor;
    o.gripper_motion_time = 0.0;
    ASSERT_THAT(ServeStack::create(o, &stack), IsOk());
  }

  Reply call(const std::string& method, const std::string& path, const std::string& body = "",
             const std::string& client = "") {
    const ApiReply r = stack->api().handle({method, path, body, client});
    Reply out;
    out.status = r.status;
    out.body = json::parse(r.body);
    return out;
  }
  Reply post(const std::string& path, const json& body) { return call("POST", path, body.dump()); }
  Reply command(const std::string& id) { return post("/api/command", {{"command", id}}); }
  json state() { return call("GET", "/api/state").body; }

  static json pose(double x, double y, double z, double qx = 0, double qy = M_SQRT1_2, double qz = 0,
                   double qw = M_SQRT1_2) {
    return {{"position", {x, y, z}}, {"orientation", {{"x", qx}, {"y", qy}, {"z", qz}, {"w", qw}}}};
  }
  static Pose toPose(const json& j) {
    return poseFromPositionQuaternion(
        Eigen::Vector3d(j["position"][0], j["position"][1], j["position"][2]),
        Eigen::Quaterniond(j["orientation"]["w"], j["orientation"]["x"], j["orientation"]["y"], j["orientation"]["z"]));
  }

  // Create, record, release the right arm and save `n` poses above the snack box (moved by IK).
  // n poses of the right wrist, 3 cm apart, `height` m above the base (the fingertips about
  // 9 mm above the box at the default 1.0 m).
  void demonstrate(int n, double height = 1.0) {
    ASSERT_EQ(command("create_new_action").status, 200);
    ASSERT_EQ(command("record_object_poses").body["sentence"], "Object poses recorded.");
    ASSERT_EQ(command("release_right_arm").status, 200);
    for (int k = 0; k < n; ++k) {
      Reply r = post("/api/arm/pose", {{"arm", "right"}, {"pose", pose(0.60, -0.22 + 0.03 * k, height)}});
      ASSERT_EQ(r.status, 200) << r.body.dump();
      ASSERT_EQ(command("save_pose").status, 200);
    }
    ASSERT_EQ(command("hold_right_arm").status, 200);
  }

  // The landmark the perception made of the object called `object` in the last RECORD
  // OBJECT POSES: the one nearest its true centre (perception names landmarks itself).
  std::string landmarkOf(const std::string& object) {
    const json s = state();
    Eigen::Vector3d centre = Eigen::Vector3d::Constant(1e9);
    for (const auto& o : s["world"]["objects"])
      if (o["name"] == object) centre = toPose(o["pose"]).translation();
    std::string best;
    double best_d = 0.05;  // within 5 cm, else none
    for (const auto& l : s["world_landmarks"]) {
      const double d = (toPose(l["pose"]).translation() - centre).head<2>().norm();
      if (d < best_d) best_d = d, best = l["name"].get<std::string>();
    }
    return best;
  }

  // The parts of the state a refused request must not change.
  json stored() {
    json s = state();
    return {s["actions"], s["current_action"], s["world"], s["robot"]["joints"], s["current_index"]};
  }

  test::TempDir dir;
  int libraries = 0;
  std::unique_ptr<ServeStack> stack;
};

TEST_F(ServeApiTest, StateHasTheWorldTheRobotAndNoActionAtFirst) {
  const json s = state();
  EXPECT_TRUE(s["actions"].empty());
  EXPECT_TRUE(s["current_action"].is_null());
  EXPECT_EQ(s["world"]["objects"].size(), 3u);  // snack box, cup, plate
  EXPECT_EQ(s["world"]["frame"], "base_link");
  EXPECT_EQ(s["robot"]["joints"]["right"].size(), 7u);
  EXPECT_EQ(s["robot"]["grippers"]["left"], "open");
  EXPECT_TRUE(s["robot"]["links"].contains("base_link"));
  EXPECT_TRUE(s["robot"]["links"].contains("r_wrist_roll_link"));
  // The wrist link pose agrees with the robot's own end-effector pose.
  EXPECT_POSE_NEAR(toPose(s["robot"]["end_effectors"]["right"]), toPose(s["robot"]["links"]["r_wrist_roll_link"]),
                   1e-9, 1e-9);
}

// The default scene through the real perception: the landmarks are named by what they
// are, and a RECORD OBJECT POSES after the objects moved gives each the same name.
TEST_F(ServeApiTest, LandmarksAreNamedByKindAndKeepTheirNamesAcrossReRecords) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("record_object_poses").status, 200);
  EXPECT_EQ(landmarkOf("snack box"), "box");
  EXPECT_EQ(landmarkOf("cup"), "cup");
  EXPECT_EQ(landmarkOf("plate"), "plate");
  for (int seed : {1, 2}) {
    ASSERT_EQ(post("/api/world/shuffle", {{"seed", seed}}).status, 200);
    ASSERT_EQ(command("record_object_poses").status, 200);
    EXPECT_EQ(landmarkOf("snack box"), "box") << "after shuffle " << seed;
    EXPECT_EQ(landmarkOf("cup"), "cup") << "after shuffle " << seed;
    EXPECT_EQ(landmarkOf("plate"), "plate") << "after shuffle " << seed;
  }
}

TEST_F(ServeApiTest, CommandsAndRobotModel) {
  const Reply c = call("GET", "/api/commands");
  ASSERT_EQ(c.status, 200);
  ASSERT_EQ(c.body.size(), allCommands().size());
  EXPECT_EQ(c.body[0]["id"], std::string(allCommands()[0].id));
  const Reply m = call("GET", "/api/robot/model");
  ASSERT_EQ(m.status, 200);
  EXPECT_GT(m.body["links"].size(), 10u);
  for (const char* arm : {"right", "left"}) {
    const json& open = m.body["grippers"][arm]["open"];
    const json& closed = m.body["grippers"][arm]["closed"];
    ASSERT_FALSE(open.empty());
    ASSERT_EQ(open.size(), closed.size());
    EXPECT_NE(open.dump(), closed.dump()) << "fingers must differ between open and closed";
  }
}

TEST_F(ServeApiTest, UnknownPathsAndMethods) {
  EXPECT_EQ(call("GET", "/api/nothing").status, 404);
  EXPECT_EQ(call("POST", "/api/state", "{}").status, 405);
  EXPECT_EQ(call("GET", "/api/command").status, 405);
}

TEST_F(ServeApiTest, CommandsSayWhatHappened) {
  Reply r = command("create_new_action");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["sentence"], "Created action 1.");
  EXPECT_EQ(r.body["outcome"], "done");
  r = post("/api/command", {{"command", "Release Right Arm"}});  // a phrase works too
  EXPECT_EQ(r.body["sentence"], "Right arm released.");
  EXPECT_EQ(state()["actions"].size(), 1u);
}

TEST_F(ServeApiTest, BadCommandRequestsChangeNothing) {
  ASSERT_EQ(command("create_new_action").status, 200);
  const json before = stored();
  Reply r = command("make coffee");
  EXPECT_EQ(r.status, 404);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("'make coffee' is not a command"));
  r = call("POST", "/api/command", "{\"command\": ");
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("not JSON"));
  EXPECT_EQ(call("POST", "/api/command", "[1]").status, 400);
  EXPECT_EQ(post("/api/command", {{"command", 3}}).status, 400);
  r = post("/api/command", {{"command", "save_pose"}, {"extra", 1}});
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("unknown field 'extra'"));
  EXPECT_EQ(post("/api/command", json::object()).status, 400);
  EXPECT_EQ(stored(), before);
}

// A body with bytes that are not UTF-8 is a 400 whose message is JSON (the bytes written
// as U+FFFD), not an exception out of the error path. The first body is the input
// fuzz_serve_api found (its first byte chose /api/answer): a key broken by 0x93 0x92 0x92 0x88.
TEST_F(ServeApiTest, ABodyThatIsNotUtf8IsRefusedWithAReadableMessage) {
  ASSERT_EQ(command("create_new_action").status, 200);
  const json before = stored();
  const std::string found = "{\"answerobjecmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmm\x93\x92\x92\x88\"yes\"}";
  for (const auto& [path, body] : {std::pair<std::string, std::string>{"/api/answer", found},
                                   {"/api/command", "{\"command\": \"save\xff_pose\"}"},
                                   {"/api/edit", "{\"\xc3\": 1}"}}) {
    const ApiReply r = stack->api().handle({"POST", path, body, ""});
    EXPECT_EQ(r.status, 400) << path;
    json j;
    ASSERT_NO_THROW(j = json::parse(r.body)) << path;
    EXPECT_THAT(j["error"].get<std::string>(), HasSubstr("the body is not JSON")) << path;
  }
  EXPECT_EQ(stored(), before);
}

TEST_F(ServeApiTest, CommandAtTheWrongTimeIsRefusedWithTheSentence) {
  const Reply r = command("save_pose");
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.body["error"], "SAVE POSE refused: there is no action to save the pose to. Create a new action first.");
  EXPECT_TRUE(state()["actions"].empty());
}

// Every refusal, of a command, an edit or a malformed request, in one form (core/refusal.h):
// "<WHAT> refused: <reason>. <what to do>." in the page's words (no "say ...").
TEST_F(ServeApiTest, RefusalsHaveOneForm) {
  const std::regex form("^[A-Z][A-Z ]* refused: [^ ].*\\.( [A-Z].*\\.)?$");
  std::vector<std::pair<Reply, std::string>> refusals;
  refusals.push_back({command("execute_action"), "EXECUTE ACTION refused: there is no action to execute. Create a new action first."});
  refusals.push_back({post("/api/edit", {{"kind", "delete_step"}, {"step", 0}}),
                      "DELETE STEP refused: there is no action to edit. Create a new action first."});
  refusals.push_back({post("/api/world/shuffle", {{"seed", -1}}), "WORLD SHUFFLE refused: \"seed\" must be >= 0."});
  refusals.push_back({call("POST", "/api/command", "{not json"), ""});
  refusals.push_back({post("/api/command", {{"command", "make coffee"}}),
                      "COMMAND refused: 'make coffee' is not a command. GET /api/commands lists them."});
  refusals.push_back({post("/api/arm/pose", {{"arm", "right"}, {"pose", pose(0.6, -0.2, 1.0)}}),
                      "ARM POSE refused: the right arm is stiff. Release the right arm first."});
  ASSERT_EQ(command("create_new_action").status, 200);
  refusals.push_back({command("delete_last_pose"), "DELETE LAST POSE refused: there are no poses to delete."});
  for (const auto& [reply, expected] : refusals) {
    ASSERT_GE(reply.status, 400) << reply.body.dump();
    const std::string said = reply.body["error"].get<std::string>();
    EXPECT_TRUE(std::regex_match(said, form)) << said;
    EXPECT_EQ(said.find("say "), std::string::npos) << said;
    if (!expected.empty()) {
      EXPECT_EQ(said, expected);
    }
  }
}

// A spoken command asked back (core/confirmation.h) shows in the state as "question";
// POST /api/answer answers it as saying YES or NO would; the page's own commands are
// never asked back.
TEST_F(ServeApiTest, TheQuestionOfASpokenCommandIsAnsweredFromThePage) {
  demonstrate(2);
  EXPECT_TRUE(state()["question"].is_null());
  ASSERT_EQ(stack->session().handleSpoken(Command::kDeleteLastPose, false).outcome, Response::Outcome::kAsked);
  const json q = state()["question"];
  EXPECT_EQ(q["command"], "delete_last_pose");
  EXPECT_EQ(q["sentence"], "Did you say delete last pose?");
  EXPECT_EQ(state()["current_action"]["steps"].size(), 2u);

  Reply r = post("/api/answer", {{"answer", "maybe"}});
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("'maybe' is not 'yes' or 'no'"));
  EXPECT_EQ(post("/api/answer", {{"answer", "yes"}, {"extra", 1}}).status, 400);
  EXPECT_EQ(call("GET", "/api/answer").status, 405);
  EXPECT_FALSE(state()["question"].is_null()) << "a bad request changes nothing";

  r = post("/api/answer", {{"answer", "yes"}});
  EXPECT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["sentence"], "Last pose deleted.");
  EXPECT_EQ(state()["current_action"]["steps"].size(), 1u);
  EXPECT_TRUE(state()["question"].is_null());

  stack->session().handleSpoken(Command::kDeleteAllPoses, false);
  r = post("/api/answer", {{"answer", "no"}});
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body["sentence"], "Delete all poses cancelled.");
  EXPECT_EQ(state()["current_action"]["steps"].size(), 1u);
  r = post("/api/answer", {{"answer", "yes"}});
  EXPECT_EQ(r.status, 409) << "nothing is asked";

  r = command("delete_last_pose");  // from the page: at once
  EXPECT_EQ(r.body["outcome"], "done");
  EXPECT_TRUE(state()["current_action"]["steps"].empty());
}

TEST_F(ServeApiTest, ArmMovesByJointsAndByIk) {
  // Stiff arm: refused.
  Reply r = post("/api/arm/joints", {{"arm", "right"}, {"joints", {-0.4, 0.3, -0.6, -1.3, 0.2, -0.9, 0.1}}});
  EXPECT_EQ(r.status, 409);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("stiff"));
  ASSERT_EQ(command("release_right_arm").status, 200);
  r = post("/api/arm/joints", {{"arm", "right"}, {"joints", {-0.4, 0.3, -0.6, -1.3, 0.2, -0.9, 0.1}}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_NEAR(state()["robot"]["joints"]["right"][0].get<double>(), -0.4, 1e-12);
  const json before = stored();
  EXPECT_EQ(post("/api/arm/joints", {{"arm", "right"}, {"joints", {0.1, 0.2}}}).status, 400);
  EXPECT_EQ(post("/api/arm/joints", {{"arm", "middle"}, {"joints", {0, 0, 0, 0, 0, 0, 0}}}).status, 400);
  r = post("/api/arm/joints", {{"arm", "right"}, {"joints", {9.0, 0, 0, 0, 0, 0, 0}}});  // beyond the limits
  EXPECT_EQ(r.status, 409);
  r = post("/api/arm/pose", {{"arm", "right"}, {"pose", pose(3.0, 0.0, 1.0)}});  // 3 m away
  EXPECT_EQ(r.status, 409);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("cannot reach"));
  EXPECT_EQ(post("/api/arm/pose", {{"arm", "right"}, {"pose", pose(0.6, 0, 1, 0, 0, 0, 2)}}).status, 400);
  EXPECT_EQ(stored(), before);
  // IK to a reachable wrist pose: the arm goes there.
  const json target = pose(0.62, -0.2, 0.95);
  r = post("/api/arm/pose", {{"arm", "right"}, {"pose", target}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_POSE_NEAR(toPose(target), toPose(state()["robot"]["end_effectors"]["right"]), 1e-4, 1e-3);
}

TEST_F(ServeApiTest, EditsApplyAndBadEditsChangeNothing) {
  demonstrate(3);
  json s = state();
  const json& a = s["current_action"];
  ASSERT_EQ(a["steps"].size(), 3u);
  const std::string box = landmarkOf("snack box");
  ASSERT_FALSE(box.empty()) << "the snack box was not perceived";
  ASSERT_EQ(a["steps"][0]["right"]["frame"], box);
  const Pose absolute = toPose(a["steps"][0]["right"]["absolute"]);

  const json before = stored();
  auto expectRefused = [&](const json& body, int status, const std::string& words) {
    const Reply r = post("/api/edit", body);
    EXPECT_EQ(r.status, status) << body.dump() << " -> " << r.body.dump();
    EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr(words)) << body.dump();
  };
  expectRefused({{"kind", "change_reference_frame"}, {"step", 0}, {"arm", "right"}, {"frame", "piano"}}, 404,
                "frame 'piano' is not a landmark");
  expectRefused({{"kind", "change_reference_frame"}, {"step", 7}, {"arm", "right"}, {"frame", "base"}}, 404,
                "step 7 does not exist");
  expectRefused({{"kind", "delete_step"}, {"step", -1}}, 404, "step -1");
  expectRefused({{"kind", "delete_step"}, {"step", "one"}}, 400, "must be an integer");
  expectRefused({{"kind", "change_reference_frame"}, {"step", 0}, {"arm", "up"}, {"frame", "base"}}, 400, "arm 'up'");
  expectRefused({{"kind", "fold"}}, 400, "unknown kind 'fold'");
  expectRefused({{"kind", "delete_step"}, {"step", 0}, {"arm", "right"}}, 400, "unknown field 'arm'");
  expectRefused({{"kind", "set_relative_pose"}, {"step", 0}, {"arm", "right"}, {"pose", pose(0, 0, 0, 0, 0, 0, 3)}},
                400, "not a unit quaternion");
  expectRefused({{"kind", "set_relative_pose"}, {"step", 0}, {"arm", "right"}}, 400, "missing field 'pose'");
  expectRefused({{"kind", "set_gripper"}, {"step", 0}, {"arm", "right"}, {"gripper", "half"}}, 400, "gripper 'half'");
  expectRefused({{"kind", "delete_landmark"}, {"landmark", "piano"}}, 404, "'piano' is not a landmark");
  expectRefused({{"kind", "delete_landmark"}, {"landmark", "base"}}, 409, "base");
  EXPECT_EQ(stored(), before);

  // Change the reference frame: the absolute pose stays where it is (paper Sec. II-C).
  Reply r = post("/api/edit", {{"kind", "change_reference_frame"}, {"step", 0}, {"arm", "right"}, {"frame", "base"}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  s = state();
  EXPECT_EQ(s["current_action"]["steps"][0]["right"]["frame"], "base");
  EXPECT_POSE_NEAR(absolute, toPose(s["current_action"]["steps"][0]["right"]["absolute"]), 1e-9, 1e-9);

  // Relative pose, absolute pose, gripper, current arm configuration.
  r = post("/api/edit", {{"kind", "set_relative_pose"}, {"step", 1}, {"arm", "right"}, {"pose", pose(0.0, 0.0, 0.2)}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_POSE_NEAR(toPose(pose(0.0, 0.0, 0.2)), toPose(state()["current_action"]["steps"][1]["right"]["pose"]));
  r = post("/api/edit",
           {{"kind", "set_absolute_pose"}, {"step", 1}, {"arm", "right"}, {"pose", pose(0.6, -0.1, 1.05)}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_POSE_NEAR(toPose(pose(0.6, -0.1, 1.05)), toPose(state()["current_action"]["steps"][1]["right"]["absolute"]),
                   1e-9, 1e-9);
  r = post("/api/edit", {{"kind", "set_gripper"}, {"step", 2}, {"arm", "left"}, {"gripper", "closed"}});
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(state()["current_action"]["steps"][2]["left"]["gripper"], "closed");
  // Relaxed relativity: the free dimensions of a step, by name; bad names refused.
  EXPECT_EQ(state()["current_action"]["steps"][2]["left"]["free"], json::array());
  r = post("/api/edit", {{"kind", "set_free_dimensions"}, {"step", 2}, {"arm", "left"}, {"free", {"yaw", "x"}}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(state()["current_action"]["steps"][2]["left"]["free"], json({"x", "yaw"}));
  EXPECT_EQ(post("/api/edit", {{"kind", "set_free_dimensions"}, {"step", 2}, {"arm", "left"}, {"free", {"twist"}}}).status,
            400);
  EXPECT_EQ(state()["current_action"]["steps"][2]["left"]["free"], json({"x", "yaw"})) << "a refused edit changes nothing";
  // Arm switching: the action's stored setting, by name; a bad name refused naming the field.
  EXPECT_EQ(state()["current_action"]["arm_switching"], "auto");
  r = post("/api/edit", {{"kind", "set_arm_switching"}, {"arm_switching", "never"}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(state()["current_action"]["arm_switching"], "never");
  r = post("/api/edit", {{"kind", "set_arm_switching"}, {"arm_switching", "sometimes"}});
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body.dump(), HasSubstr("arm_switching 'sometimes' is not one of auto, never, always"));
  EXPECT_EQ(state()["current_action"]["arm_switching"], "never") << "a refused edit changes nothing";
  r = post("/api/edit", {{"kind", "move_to_current_arm"}, {"step", 2}, {"arm", "right"}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  s = state();
  EXPECT_POSE_NEAR(toPose(s["robot"]["end_effectors"]["right"]),
                   toPose(s["current_action"]["steps"][2]["right"]["absolute"]), 1e-9, 1e-9);

  // Delete a landmark: the steps that used it keep their absolute poses.
  const json box1_users = s["current_action"]["steps"][2]["right"];
  ASSERT_EQ(box1_users["frame"], box);
  r = post("/api/edit", {{"kind", "delete_landmark"}, {"landmark", box}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  s = state();
  EXPECT_NE(s["current_action"]["steps"][2]["right"]["frame"], box);
  EXPECT_POSE_NEAR(toPose(box1_users["absolute"]), toPose(s["current_action"]["steps"][2]["right"]["absolute"]), 1e-9,
                   1e-9);

  // Delete a step; undo brings it back, redo removes it again.
  ASSERT_EQ(post("/api/edit", {{"kind", "delete_step"}, {"step", 0}}).status, 200);
  EXPECT_EQ(state()["current_action"]["steps"].size(), 2u);
  ASSERT_EQ(command("undo").status, 200);
  EXPECT_EQ(state()["current_action"]["steps"].size(), 3u);
  ASSERT_EQ(post("/api/redo", json::object()).status, 200);
  EXPECT_EQ(state()["current_action"]["steps"].size(), 2u);
  EXPECT_EQ(post("/api/redo", json::object()).status, 409);  // nothing left to redo
}

// The state carries the frame warnings of the current action; a warning's fix is the
// body of an ordinary edit, undoable like any.
TEST_F(ServeApiTest, FrameWarningsAreInTheStateAndTheirFixIsAnUndoableEdit) {
  demonstrate(3);
  EXPECT_TRUE(state()["current_action"]["warnings"].empty()) << state()["current_action"]["warnings"].dump();
  const std::string box = landmarkOf("snack box"), cup = landmarkOf("cup");
  ASSERT_FALSE(box.empty());
  ASSERT_FALSE(cup.empty());
  // Step 1 (above the snack box) relative to the cup, 0.5 m away: only an edit does that.
  ASSERT_EQ(post("/api/edit", {{"kind", "change_reference_frame"}, {"step", 0}, {"arm", "right"}, {"frame", cup}}).status,
            200);
  json s = state();
  const json warnings = s["current_action"]["warnings"];
  ASSERT_EQ(warnings.size(), 1u) << warnings.dump();
  const json& w = warnings[0];
  EXPECT_EQ(w["step"], 0);
  EXPECT_EQ(w["step_id"], s["current_action"]["steps"][0]["id"]);
  EXPECT_EQ(w["arm"], "right");
  EXPECT_EQ(w["kind"], "far_from_frame");
  EXPECT_THAT(w["sentence"].get<std::string>(), HasSubstr("Step 1, right arm: relative to " + cup));
  EXPECT_EQ(w["fix_label"], "relative to " + box);
  EXPECT_EQ(w["fix"]["version"], s["version"]);
  const Reply r = post("/api/edit", w["fix"]);
  ASSERT_EQ(r.status, 200) << r.body.dump();
  s = state();
  EXPECT_EQ(s["current_action"]["steps"][0]["right"]["frame"], box);
  EXPECT_TRUE(s["current_action"]["warnings"].empty());
  // A second click on the same (now stale) fix is refused, not applied twice.
  EXPECT_EQ(post("/api/edit", w["fix"]).status, 409);
  ASSERT_EQ(command("undo").status, 200);
  EXPECT_EQ(state()["current_action"]["warnings"].size(), 1u);
}

// The generalization check runs in the background; its progress and result are polled
// (and published as "generalization" events).
TEST_F(ServeApiTest, GeneralizationCheckRunsInTheBackgroundWithProgress) {
  EXPECT_EQ(post("/api/generalization", json::object()).status, 409);  // no action yet
  demonstrate(2);
  EXPECT_EQ(post("/api/generalization", {{"situations", 0}}).status, 400);
  EXPECT_EQ(post("/api/generalization", {{"count", 2}}).status, 400);
  const std::uint64_t seq = stack->api().lastSeq();
  Reply r = post("/api/generalization", {{"situations", 2}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["situations"], 2);
  json g;
  for (int i = 0; i < 600; ++i) {
    g = call("GET", "/api/generalization").body;
    if (!g["running"].get<bool>()) break;
    // A second check while one runs is refused.
    if (i == 0) {
      EXPECT_EQ(post("/api/generalization", json::object()).status, 409);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_FALSE(g["running"].get<bool>()) << g.dump();
  EXPECT_TRUE(g["error"].is_null()) << g.dump();
  EXPECT_EQ(g["done"], 2);
  EXPECT_EQ(g["total"], 2);
  ASSERT_EQ(g["situations"].size(), 2u);
  ASSERT_TRUE(g["report"].is_object());
  EXPECT_EQ(g["report"]["trials"], 2);
  // Two poses above the snack box never put it on the plate (the scene's criterion).
  EXPECT_EQ(g["report"]["successes"], 0);
  for (const auto& x : g["situations"]) {
    EXPECT_FALSE(x["success"].get<bool>());
    EXPECT_TRUE(x.contains("reason"));
    EXPECT_FALSE(x["objects"].empty());
    // The final state from above, what the GUI shows per situation.
    EXPECT_THAT(x["thumbnail_svg"].get<std::string>(), ::testing::StartsWith("<svg xmlns="));
  }
  int events = 0;
  for (const auto& e : stack->api().nextEvents(seq, std::chrono::milliseconds(0)))
    if (e.type == "generalization") ++events;
  EXPECT_EQ(events, 3);  // after each situation and at the end
}

TEST_F(ServeApiTest, ReachabilityPerStepAgainstTheLandmarksSeenNow) {
  EXPECT_EQ(call("GET", "/api/reachability").status, 409);  // no action yet
  demonstrate(2);
  Reply r = call("GET", "/api/reachability");
  ASSERT_EQ(r.status, 200) << r.body.dump();
  ASSERT_EQ(r.body["steps"].size(), 2u);
  for (const auto& step : r.body["steps"]) EXPECT_TRUE(step["right"]["reachable"].get<bool>()) << step.dump();
  // The snack box to the far corner of the table: the right-arm poses relative to it are out of reach.
  ASSERT_EQ(state()["current_action"]["steps"][0]["right"]["frame"], landmarkOf("snack box"));
  Reply m = post("/api/world/move", {{"name", "snack box"}, {"pose", pose(1.12, -0.56, 0.74, 0, 0, 0, 1)}});
  ASSERT_EQ(m.status, 200) << m.body.dump();
  r = call("GET", "/api/reachability");
  ASSERT_EQ(r.status, 200);
  EXPECT_FALSE(r.body["steps"][0]["right"]["reachable"].get<bool>());
  EXPECT_FALSE(r.body["steps"][0]["right"]["reason"].get<std::string>().empty());
  EXPECT_EQ(call("POST", "/api/reachability", "{}").status, 405);
}

TEST_F(ServeApiTest, AnEditsPreviewPlansAgainstTheSameLandmarksAndSaysItsVersion) {
  demonstrate(2);
  Reply before = call("GET", "/api/reachability");
  ASSERT_EQ(before.status, 200) << before.body.dump();
  EXPECT_EQ(before.body["version"], state()["version"]);
  ASSERT_EQ(state()["current_action"]["steps"][0]["right"]["frame"], landmarkOf("snack box"));
  // Step 2 moved 1 cm up in its frame, as a drag in the page does.
  json moved = state()["current_action"]["steps"][1]["right"]["pose"];
  moved["position"][2] = moved["position"][2].get<double>() + 0.01;
  ASSERT_EQ(post("/api/edit", {{"kind", "set_relative_pose"}, {"step", 1}, {"arm", "right"}, {"pose", moved}}).status, 200);
  Reply after = call("GET", "/api/reachability");
  ASSERT_EQ(after.status, 200) << after.body.dump();
  EXPECT_EQ(after.body["version"], state()["version"]);
  EXPECT_NE(after.body["version"], before.body["version"]);
  // Step 1, relative to the snack box and not edited, has bit for bit the same target and
  // IK solution: the landmarks were not perceived again (a new noisy frame would move it).
  EXPECT_EQ(after.body["steps"][0]["right"]["target"], before.body["steps"][0]["right"]["target"]);
  EXPECT_EQ(after.body["steps"][0]["right"]["joints"], before.body["steps"][0]["right"]["joints"]);
  // Step 2 moved with its edit.
  const Pose t0 = toPose(before.body["steps"][1]["right"]["target"]);
  const Pose t1 = toPose(after.body["steps"][1]["right"]["target"]);
  EXPECT_NEAR((t1.translation() - t0.translation()).norm(), 0.01, 1e-6);
  EXPECT_NE(after.body["steps"][1]["right"]["joints"], before.body["steps"][1]["right"]["joints"]);
}

// Requests for the reachability of one page that arrive together while one is being
// computed: the ones a newer request of the same page overtook while they waited are
// answered at once as superseded (409, "superseded": true), not computed in turn
// (apps/serve_preview.h); another page's request (and one without a page) is answered.
TEST_F(ServeApiTest, ReachabilityRequestsOvertakenWhileWaitingAreSuperseded) {
  demonstrate(2);
  // A new world: the first request perceives and refines anew (hundreds of ms), so the
  // others arrive while it runs.
  ASSERT_EQ(post("/api/world/move", {{"name", "cup"}, {"pose", pose(0.72, 0.30, 0.75, 0, 0, 0, 1)}}).status, 200);
  constexpr int kSamePage = 6;
  const std::vector<std::string> clients = {"page-1", "page-1", "page-1", "page-1", "page-1", "page-1", "page-2", ""};
  std::vector<Reply> replies(clients.size());
  std::vector<std::thread> threads;
  std::atomic<int> ready{0};
  const int n = static_cast<int>(clients.size());
  for (int i = 0; i < n; ++i)
    threads.emplace_back([&, i] {
      ++ready;
      while (ready.load() < n) std::this_thread::yield();
      replies[i] = call("GET", "/api/reachability", "", clients[i]);
    });
  for (auto& t : threads) t.join();
  int computed = 0, superseded = 0;
  for (int i = 0; i < kSamePage; ++i) {
    const Reply& r = replies[i];
    if (r.status == 200) {
      ++computed;
      EXPECT_EQ(r.body["version"], state()["version"]);
    } else {
      ASSERT_EQ(r.status, 409) << r.body.dump();
      EXPECT_EQ(r.body["superseded"], true) << r.body.dump();
      EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("a newer reachability request has arrived"));
      ++superseded;
    }
  }
  EXPECT_GE(computed, 1);
  EXPECT_GE(superseded, 1);
  EXPECT_EQ(computed + superseded, kSamePage);
  // The other page's request and the one without a page are answered, whatever came after.
  EXPECT_EQ(replies[6].status, 200) << replies[6].body.dump();
  EXPECT_EQ(replies[7].status, 200) << replies[7].body.dump();
  // A request on its own is computed; an overlong page id is refused by name.
  EXPECT_EQ(call("GET", "/api/reachability", "", "page-1").status, 200);
  const Reply overlong = call("GET", "/api/reachability", "", std::string(65, 'x'));
  EXPECT_EQ(overlong.status, 400);
  EXPECT_THAT(overlong.body["error"].get<std::string>(), HasSubstr("client"));
}

TEST_F(ServeApiTest, ReachableStepsCarryTheirIkSolutionAndTheArmPosedThere) {
  demonstrate(2);
  // Step 2's right pose made absolute: its target now is exactly the stored absolute pose.
  ASSERT_EQ(post("/api/edit", {{"kind", "change_reference_frame"}, {"step", 1}, {"arm", "right"}, {"frame", "base"}}).status,
            200);
  const json s = state();
  Reply r = call("GET", "/api/reachability");
  ASSERT_EQ(r.status, 200) << r.body.dump();
  ASSERT_EQ(r.body["steps"].size(), 2u);
  ASSERT_EQ(s["current_action"]["steps"][1]["right"]["frame"], "base");
  // Forward kinematics of the reported joints, independently of the server: pbd's PR2
  // arm chain from the torso, placed where the state draws the torso link.
  planning::RobotModel model;
  ASSERT_THAT(planning::RobotModel::fromUrdfFile(planning::defaultPr2UrdfPath(), &model), IsOk());
  const Pose torso = toPose(s["robot"]["links"]["torso_lift_link"]);
  const planning::IkOptions tolerance;  // the executor's IK keeps the default tolerances
  for (const std::string arm : {"right", "left"}) {
    planning::ChainModel chain;
    const std::string p = arm == "right" ? "r" : "l";
    ASSERT_THAT(planning::ChainModel::extract(model, "torso_lift_link", p + "_wrist_roll_link", &chain), IsOk());
    for (std::size_t k = 0; k < 2; ++k) {
      SCOPED_TRACE("step " + std::to_string(k + 1) + ", " + arm + " arm");
      const json& e = r.body["steps"][k][arm];
      ASSERT_TRUE(e["reachable"].get<bool>()) << e.dump();
      EXPECT_FALSE(e.contains("reason"));
      ASSERT_EQ(e["joints"].size(), 7u);
      Eigen::VectorXd q(7);
      for (int i = 0; i < 7; ++i) q[i] = e["joints"][i].get<double>();
      planning::ChainData data(chain);
      planning::forwardKinematics(chain, data, q);
      const Pose wrist = torso * data.tip;
      EXPECT_POSE_NEAR(toPose(e["target"]), wrist, tolerance.position_tolerance, tolerance.orientation_tolerance);
      // A pose in the base frame is reached where it is stored. (One relative to a landmark
      // is re-anchored on the landmark perceived now, whose yaw is not stable for the
      // symmetric snack box and the round cup and plate: not compared here.)
      const json& stored = s["current_action"]["steps"][k][arm];
      if (stored["frame"] == "base") {
        EXPECT_POSE_NEAR(toPose(stored["absolute"]), toPose(e["target"]), 1e-9, 1e-9);
        EXPECT_POSE_NEAR(toPose(stored["absolute"]), wrist, tolerance.position_tolerance, tolerance.orientation_tolerance);
      }
      // The preview: that arm's links posed at those joints, nothing of the rest of the robot.
      const json& links = e["links"];
      EXPECT_POSE_NEAR(wrist, toPose(links[p + "_wrist_roll_link"]), 1e-9, 1e-9);
      EXPECT_TRUE(links.contains(p + "_shoulder_pan_link"));
      EXPECT_TRUE(links.contains(p + "_gripper_l_finger_tip_link")) << links.dump();
      EXPECT_FALSE(links.contains(std::string(arm == "right" ? "l" : "r") + "_wrist_roll_link"));
      EXPECT_FALSE(links.contains("torso_lift_link"));
    }
  }
  ASSERT_EQ(s["current_action"]["steps"][0]["right"]["frame"], landmarkOf("snack box"));
  // Out of reach (the snack box to the far corner): step 1, relative to it, has no
  // solution and says why; step 2, absolute now, still has its preview.
  ASSERT_EQ(post("/api/world/move", {{"name", "snack box"}, {"pose", pose(1.12, -0.56, 0.74, 0, 0, 0, 1)}}).status, 200);
  r = call("GET", "/api/reachability");
  ASSERT_EQ(r.status, 200) << r.body.dump();
  const json& far = r.body["steps"][0]["right"];
  EXPECT_FALSE(far["reachable"].get<bool>());
  EXPECT_THAT(far["reason"].get<std::string>(), HasSubstr("no IK solution")) << far.dump();
  EXPECT_FALSE(far.contains("joints"));
  EXPECT_FALSE(far.contains("links"));
  EXPECT_TRUE(far.contains("target"));  // where it would be ("Move arm here" uses it)
  EXPECT_TRUE(r.body["steps"][1]["right"]["reachable"].get<bool>());
  EXPECT_EQ(r.body["steps"][1]["right"]["joints"].size(), 7u);
}

TEST_F(ServeApiTest, EditWithoutAnActionIsRefused) {
  const Reply r = post("/api/edit", {{"kind", "delete_step"}, {"step", 0}});
  EXPECT_EQ(r.status, 409);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("no action"));
}

TEST_F(ServeApiTest, SelectActionByLibraryId) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("save_pose").status, 200);  // an empty new action is not created twice
  ASSERT_EQ(command("create_new_action").status, 200);
  json s = state();
  ASSERT_EQ(s["actions"].size(), 2u);
  ASSERT_EQ(s["current_index"], 1);
  const std::int64_t first = s["actions"][0]["id"];
  Reply r = post("/api/select_action", {{"id", first}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(state()["current_index"], 0);
  EXPECT_EQ(state()["current_action"]["id"], first);
  r = post("/api/select_action", {{"id", first}});
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body["outcome"], "no_change");
  EXPECT_EQ(post("/api/select_action", {{"id", 999}}).status, 404);
  EXPECT_EQ(post("/api/select_action", {{"id", "1"}}).status, 400);
  EXPECT_EQ(state()["current_index"], 0);
}

TEST_F(ServeApiTest, WorldMoveAndShuffle) {
  const json objects = state()["world"]["objects"];
  const std::string name = objects[0]["name"];
  Pose p = toPose(objects[0]["pose"]);
  p.translation().x() += 0.05;
  const Eigen::Vector3d t = p.translation();
  const Eigen::Quaterniond q(p.linear());
  Reply r = post("/api/world/move",
           {{"name", name}, {"pose", {{"position", {t.x(), t.y(), t.z()}}, {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}}}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_POSE_NEAR(p, toPose(state()["world"]["objects"][0]["pose"]), 1e-9, 1e-9);
  // RECORD OBJECT POSES sees it there.
  ASSERT_EQ(command("record_object_poses").status, 200);
  // The real perception on a noisy Kinect frame: the landmark is where the object now is
  // (its centre within 2 cm across the table; the landmark's height depends on what is seen).
  const std::string seen = landmarkOf(name);
  ASSERT_FALSE(seen.empty()) << "no landmark within 5 cm of '" << name << "'";
  // The state is kept in a variable: a range-for over a member of a temporary reads it after
  // the temporary is destroyed (C++17; ThreadSanitizer reported the heap-use-after-free).
  const json now = state();
  for (const auto& l : now["world_landmarks"]) {
    if (l["name"] == seen) {
      EXPECT_LT((toPose(l["pose"]).translation() - t).head<2>().norm(), 0.02);
    }
  }

  const json before = stored();
  r = post("/api/world/move", {{"name", "piano"}, {"pose", pose(0.6, 0, 0.8)}});
  EXPECT_EQ(r.status, 404);
  r = post("/api/world/move", {{"name", name}, {"pose", pose(3.0, 0, 0.8)}});
  EXPECT_EQ(r.status, 409);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("not above the table"));
  EXPECT_EQ(post("/api/world/move", {{"name", name}}).status, 400);
  EXPECT_EQ(post("/api/world/shuffle", {{"seed", "x"}}).status, 400);
  EXPECT_EQ(stored(), before);

  EXPECT_EQ(post("/api/world/shuffle", {{"seed", -1}}).status, 400);
  const json moved_by_hand = state()["world"]["objects"];
  r = post("/api/world/shuffle", {{"seed", 4}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  // A situation from the scene's own ranges (datasets/scenes/tabletop.json): only the snack
  // box varies, x and y within 4 and 5 cm of the file's pose, yaw within 40 deg; the cup
  // and the plate stay where they are (the object moved by hand above included).
  sim::World scene;
  ASSERT_THAT(sim::loadWorld(sim::defaultScenePath(), &scene), IsOk());
  const json after = state()["world"]["objects"];
  ASSERT_EQ(after.size(), scene.objects.size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    const sim::WorldObject* file = scene.find(after[i]["name"]);
    ASSERT_NE(file, nullptr);
    const Pose now = toPose(after[i]["pose"]);
    if (file->vary.none()) {
      EXPECT_POSE_NEAR(now, toPose(moved_by_hand[i]["pose"]), 1e-9, 1e-9) << file->name() << " has no range";
      continue;
    }
    const Eigen::Vector3d d = now.translation() - file->body.pose.translation();
    EXPECT_GE(d.x(), file->vary.x[0] - 1e-9);
    EXPECT_LE(d.x(), file->vary.x[1] + 1e-9);
    EXPECT_GE(d.y(), file->vary.y[0] - 1e-9);
    EXPECT_LE(d.y(), file->vary.y[1] + 1e-9);
    const double yaw = std::remainder(std::atan2(now(1, 0), now(0, 0)) -
                                          std::atan2(file->body.pose(1, 0), file->body.pose(0, 0)), 2 * M_PI);
    EXPECT_GE(yaw, file->vary.yaw[0] - 1e-9);
    EXPECT_LE(yaw, file->vary.yaw[1] + 1e-9);
    EXPECT_THAT(r.body["sentence"].get<std::string>(), HasSubstr(file->name() + " "));
  }
  EXPECT_THAT(r.body["sentence"].get<std::string>(), HasSubstr("Situation 4 from the scene's ranges: "));
  EXPECT_THAT(r.body["sentence"].get<std::string>(), HasSubstr("Not varied: cup, plate."));
  // The same seed draws the same situation; another seed another one.
  ASSERT_EQ(post("/api/world/shuffle", {{"seed", 4}}).status, 200);
  EXPECT_EQ(state()["world"]["objects"], after);
  ASSERT_EQ(post("/api/world/shuffle", {{"seed", 5}}).status, 200);
  EXPECT_NE(state()["world"]["objects"], after);
}

TEST_F(ServeApiTest, EventsCarrySentencesAndState) {
  const std::uint64_t after = stack->api().lastSeq();
  ASSERT_EQ(command("create_new_action").status, 200);
  std::vector<ServeEvent> events;
  for (int i = 0; i < 20 && events.size() < 2; ++i) {
    auto more = stack->api().nextEvents(events.empty() ? after : events.back().seq, std::chrono::milliseconds(100));
    events.insert(events.end(), more.begin(), more.end());
  }
  bool said = false, got_state = false;
  for (const auto& e : events) {
    EXPECT_GT(e.seq, after);
    if (e.type == "response") said = said || json::parse(e.data)["sentence"] == "Created action 1.";
    if (e.type == "state") got_state = got_state || json::parse(e.data)["actions"].size() == 1u;
  }
  EXPECT_TRUE(said);
  EXPECT_TRUE(got_state);
}

// RECORD MOTION: the page shows the samples kept so far, so a kept sample is published as
// a state event without any command (a hand moved by /api/arm/pose, sampled by the
// server's robot watcher).
TEST_F(ServeApiTest, AMotionSampleKeptWhileRecordingIsPublishedInTheState) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("release_right_arm").status, 200);
  ASSERT_EQ(command("record_motion").body["sentence"], "Recording motion.");
  const int before = state()["motion_samples"]["right"].get<int>();
  const std::uint64_t after = stack->api().lastSeq();
  ASSERT_EQ(post("/api/arm/pose", {{"arm", "right"}, {"pose", pose(0.60, -0.25, 1.0)}}).status, 200);
  int published = -1;
  std::uint64_t seq = after;
  for (int i = 0; i < 50 && published <= before; ++i)
    for (const auto& e : stack->api().nextEvents(seq, std::chrono::milliseconds(100))) {
      seq = e.seq;
      if (e.type == "state") published = json::parse(e.data)["motion_samples"]["right"].get<int>();
    }
  EXPECT_GT(published, before) << "no state event counted the new sample (before: " << before << ")";
  EXPECT_EQ(published, state()["motion_samples"]["right"].get<int>());
}

TEST_F(ServeApiTest, ExecutionEndsAndIsReportedWithProgress) {
  demonstrate(2);
  const std::uint64_t after = stack->api().lastSeq();
  Reply r = command("execute_action");
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["sentence"], "Starting execution.");
  bool ended = false, progress = false;
  json judged;
  std::uint64_t seq = after;
  for (int i = 0; i < 100 && (!ended || judged.is_null()); ++i) {
    for (const auto& e : stack->api().nextEvents(seq, std::chrono::milliseconds(100))) {
      seq = e.seq;
      if (e.type == "progress") progress = true;
      if (e.type == "response" && json::parse(e.data)["sentence"] == "Execution ended.") ended = true;
      if (e.type == "note") judged = json::parse(e.data);
    }
  }
  EXPECT_TRUE(ended);
  EXPECT_TRUE(progress);
  // The scene's success criterion (the snack box on the plate) judged after the run: two
  // poses above the box leave it where it was, so it is not met, and the note says by how much.
  ASSERT_FALSE(judged.is_null()) << "no note after the execution";
  EXPECT_EQ(judged["about"], "success");
  EXPECT_EQ(judged["ok"], false);
  EXPECT_THAT(judged["sentence"].get<std::string>(), HasSubstr("The scene's success criterion is not met: "));
}

TEST_F(ServeApiTest, NothingButStopDuringExecution) {
  start(1.0);  // real time: the motion takes seconds
  // 3 cm higher than the other tests' poses: checked (the default), the first pose's
  // fingertips 8.8 mm above the box are within the 1 cm margin of it, which a start next to
  // it keeps (it is where the robot stands) but the far start below does not.
  demonstrate(2, 1.03);
  // Start far from the first step so the motion lasts.
  ASSERT_EQ(command("release_right_arm").status, 200);
  ASSERT_EQ(post("/api/arm/joints", {{"arm", "right"}, {"joints", {-1.0, 0.4, -1.2, -1.6, 0.0, -0.8, 0.0}}}).status, 200);
  ASSERT_EQ(command("hold_right_arm").status, 200);
  const Reply started = command("execute_action");
  ASSERT_EQ(started.status, 200) << started.body.dump();
  const json before = state()["current_action"];
  EXPECT_EQ(post("/api/edit", {{"kind", "delete_step"}, {"step", 0}}).status, 409);
  EXPECT_EQ(command("save_pose").status, 409);
  EXPECT_EQ(post("/api/world/shuffle", json::object()).status, 409);
  EXPECT_EQ(state()["current_action"], before);
  EXPECT_EQ(command("stop_execution").status, 200);
  for (int i = 0; i < 200 && state()["executing"].get<bool>(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(state()["executing"].get<bool>());
}

// EXECUTE ACTION holds the request lock while it perceives and plans; an edit sent then is
// refused at once. Shown by the published state: it still says "not executing" until that
// command lets go of the session, so a refusal seen while it says so came during the
// planning (before the fix such an edit waited for the lock and was refused after it).
TEST_F(ServeApiTest, AnEditDuringThePlanningOfAnExecutionIsRefusedAtOnce) {
  start(1.0);  // real time: the motion lasts seconds, so "executing" stays true once published
  demonstrate(2);
  const json edit = {{"kind", "set_gripper"}, {"step", 0}, {"arm", "right"}, {"gripper", "closed"}};
  int refused_during_planning = 0;
  for (int attempt = 0; attempt < 10 && refused_during_planning == 0; ++attempt) {
    ASSERT_FALSE(state()["executing"].get<bool>());
    std::future<Reply> execute = std::async(std::launch::async, [&] { return command("execute_action"); });
    while (execute.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      const Reply r = post("/api/edit", edit);
      if (r.status == 200) continue;  // before EXECUTE ACTION took the lock
      ASSERT_EQ(r.status, 409) << r.body.dump();
      EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("an action is executing"));
      if (!state()["executing"].get<bool>()) ++refused_during_planning;
    }
    ASSERT_EQ(execute.get().status, 200);
    EXPECT_EQ(command("stop_execution").status, 200);
    for (int i = 0; i < 500 && state()["executing"].get<bool>(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GT(refused_during_planning, 0) << "every edit sent while EXECUTE ACTION planned waited for its planning";
}

TEST_F(ServeApiTest, SeveralClientsEditsApplyInOrder) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("release_right_arm").status, 200);
  constexpr int kClients = 4, kEach = 5;
  std::vector<std::thread> clients;
  std::vector<std::vector<std::string>> sentences(kClients);
  for (int c = 0; c < kClients; ++c)
    clients.emplace_back([&, c] {
      for (int i = 0; i < kEach; ++i) {
        // Each client moves the arm to a configuration of its own, then saves; another
        // client's move may come between (its save then finds that pose saved already).
        const double q0 = -0.6 + 0.02 * (c * kEach + i);
        post("/api/arm/joints", {{"arm", "right"}, {"joints", {q0, 0.3, -1.0, -1.5, 0.0, -0.5, 0.0}}});
        sentences[c].push_back(command("save_pose").body["sentence"]);
      }
    });
  for (auto& t : clients) t.join();
  std::set<std::string> saved;
  std::size_t answers = 0;
  for (const auto& list : sentences)
    for (const std::string& sentence : list) {
      ++answers;
      if (sentence.rfind("Saved pose ", 0) == 0) EXPECT_TRUE(saved.insert(sentence).second) << sentence << " twice";
      else EXPECT_THAT(sentence, ::testing::EndsWith("is this pose already."));
    }
  EXPECT_EQ(answers, static_cast<std::size_t>(kClients * kEach));
  const std::size_t steps = state()["current_action"]["steps"].size();
  EXPECT_EQ(saved.size(), steps) << "every save got its own number";
  EXPECT_GE(steps, static_cast<std::size_t>(kEach));
  for (std::size_t n = 1; n <= steps; ++n) EXPECT_TRUE(saved.count("Saved pose " + std::to_string(n) + "."));
}

// ---- A novice's GUI: stale views, idle arms, honest answers --------------------------------

TEST_F(ServeApiTest, EditsNameStepsByIdAndAStaleViewIsRefused) {
  demonstrate(4);
  const json a = state();  // tab A's picture
  const json& steps = a["current_action"]["steps"];
  ASSERT_EQ(steps.size(), 4u);
  std::set<std::uint64_t> ids;
  for (const auto& st : steps) ids.insert(st["id"].get<std::uint64_t>());
  EXPECT_EQ(ids.size(), 4u) << "every step has its own id";
  const std::uint64_t version = a["version"];
  // Tab B deletes step 3; A then deletes what it showed as step 4, by id: that one goes.
  ASSERT_EQ(post("/api/edit", {{"kind", "delete_step"}, {"step", 2}}).status, 200);
  Reply r = post("/api/edit", {{"kind", "delete_step"}, {"step_id", steps[3]["id"]}, {"version", version}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  json now = state()["current_action"]["steps"];
  ASSERT_EQ(now.size(), 2u);
  EXPECT_EQ(now[0]["id"], steps[0]["id"]);
  EXPECT_EQ(now[1]["id"], steps[1]["id"]);
  // A drags the step B deleted: refused, nothing changes.
  const json before = stored();
  r = post("/api/edit", {{"kind", "set_absolute_pose"}, {"step_id", steps[2]["id"]}, {"arm", "right"},
                         {"pose", pose(0.6, -0.1, 1.05)}, {"version", version}});
  EXPECT_EQ(r.status, 409);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("no longer in"));
  // B changes step 2; A's menu on it (drawn before) is refused, a fresh view's is not.
  ASSERT_EQ(post("/api/edit", {{"kind", "set_gripper"}, {"step", 1}, {"arm", "left"}, {"gripper", "closed"}}).status, 200);
  const json changed = stored();
  r = post("/api/edit", {{"kind", "change_reference_frame"}, {"step_id", steps[1]["id"]}, {"arm", "right"},
                         {"frame", "base"}, {"version", version}});
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.body["error"],
            "CHANGE REFERENCE FRAME refused: step 2 changed since this view was drawn. Look at the view again and repeat "
            "the edit.");
  EXPECT_EQ(stored(), changed);
  EXPECT_NE(stored(), before);
  r = post("/api/edit", {{"kind", "change_reference_frame"}, {"step_id", steps[1]["id"]}, {"arm", "right"},
                         {"frame", "base"}, {"version", state()["version"]}});
  EXPECT_EQ(r.status, 200) << r.body.dump();
  // Step index and id together are ambiguous.
  EXPECT_EQ(post("/api/edit", {{"kind", "delete_step"}, {"step", 0}, {"step_id", steps[0]["id"]}}).status, 400);
}

TEST_F(ServeApiTest, DeletingALandmarkSaysWhatMovedToTheBaseAndUndoRestoresIt) {
  demonstrate(2);
  const json s = state();
  const std::string box = landmarkOf("snack box");
  ASSERT_EQ(s["current_action"]["steps"][0]["right"]["frame"], box);
  std::uint64_t id = 0;
  for (const auto& l : s["current_action"]["landmarks"])
    if (l["name"] == box) id = l["id"];
  ASSERT_NE(id, 0u);
  const Reply r = post("/api/edit", {{"kind", "delete_landmark"}, {"landmark_id", id}, {"version", s["version"]}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["sentence"], "Deleted landmark " + box + ". Steps 1 and 2 (right arm) are now relative to base.");
  const json after = state();
  for (const auto& st : after["current_action"]["steps"]) EXPECT_EQ(st["right"]["frame"], "base");
  ASSERT_EQ(command("undo").status, 200);
  EXPECT_EQ(state()["current_action"]["steps"][1]["right"]["frame"], box);
}

TEST_F(ServeApiTest, ALandmarkIsRenamedByIdKeepsTheNameAcrossReRecordsAndUndoRestoresIt) {
  demonstrate(2);
  json s = state();
  const std::string box = landmarkOf("snack box");
  std::uint64_t id = 0;
  for (const auto& l : s["current_action"]["landmarks"])
    if (l["name"] == box) id = l["id"];
  ASSERT_NE(id, 0u);
  auto rename = [&](const std::string& name, const json& version) {
    return post("/api/edit", {{"kind", "rename_landmark"}, {"landmark_id", id}, {"name", name}, {"version", version}});
  };
  Reply r = rename("", s["version"]);
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.body["error"], "RENAME LANDMARK refused: the new name is empty.");
  r = rename("plate", s["version"]);
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.body["error"], "RENAME LANDMARK refused: the name plate is taken by another landmark.");
  EXPECT_EQ(state()["version"], s["version"]) << "a refused rename changes nothing";
  r = rename("snack box", s["version"]);
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["sentence"], "Renamed landmark " + box + " to snack box.");
  s = state();
  for (const auto& st : s["current_action"]["steps"]) EXPECT_EQ(st["right"]["frame"], "snack box");
  bool same_id = false;
  for (const auto& l : s["current_action"]["landmarks"]) same_id = same_id || (l["name"] == "snack box" && l["id"] == id);
  EXPECT_TRUE(same_id) << s["current_action"]["landmarks"].dump();
  // Registration to the action's landmarks keeps the person's name in a new situation.
  ASSERT_EQ(post("/api/world/shuffle", {{"seed", 1}}).status, 200);
  ASSERT_EQ(command("record_object_poses").status, 200);
  EXPECT_EQ(landmarkOf("snack box"), "snack box");
  ASSERT_EQ(command("undo").status, 200);
  EXPECT_EQ(state()["current_action"]["steps"][1]["right"]["frame"], box);
}

TEST_F(ServeApiTest, TheArmNotDemonstratedStaysInTheBaseAsItWas) {
  demonstrate(3);  // the right arm only
  const json steps = state()["current_action"]["steps"];
  for (const auto& st : steps) {
    EXPECT_EQ(st["left"]["frame"], "base");
    EXPECT_EQ(st["left"]["pose"], steps[0]["left"]["pose"]);
  }
}

TEST_F(ServeApiTest, DoubleClicksMakeOneStepAndOneAction) {
  ASSERT_EQ(command("create_new_action").status, 200);
  Reply again = command("create_new_action");
  EXPECT_EQ(again.status, 200);
  EXPECT_EQ(again.body["outcome"], "no_change");
  EXPECT_EQ(state()["actions"].size(), 1u);
  ASSERT_EQ(command("save_pose").body["sentence"], "Saved pose 1.");
  again = command("save_pose");
  EXPECT_EQ(again.body["outcome"], "no_change");
  EXPECT_EQ(state()["current_action"]["steps"].size(), 1u);
}

TEST_F(ServeApiTest, ActionsAreRenamedAndDeletedFromThePage) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("save_pose").status, 200);
  ASSERT_EQ(command("create_new_action").status, 200);
  const json s = state();
  const std::int64_t first = s["actions"][0]["id"], second = s["actions"][1]["id"];
  Reply r = post("/api/action/rename", {{"id", first}, {"name", "pick the box"}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(state()["actions"][0]["name"], "pick the box");
  EXPECT_EQ(post("/api/action/rename", {{"id", second}, {"name", "pick the box"}}).status, 409);  // taken
  EXPECT_EQ(post("/api/action/rename", {{"id", second}, {"name", "  "}}).status, 400);
  EXPECT_EQ(post("/api/action/rename", {{"id", 999}, {"name", "x"}}).status, 404);
  EXPECT_EQ(post("/api/action/delete", {{"id", first}, {"name", "x"}}).status, 400);
  r = post("/api/action/delete", {{"id", first}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["sentence"], "Deleted pick the box.");
  const json after = state();
  ASSERT_EQ(after["actions"].size(), 1u);
  EXPECT_EQ(after["current_action"]["id"], second);
  // UNDO right after a creation takes the (empty) action back.
  ASSERT_EQ(command("undo").status, 200);
  EXPECT_TRUE(state()["actions"].empty());
}

TEST_F(ServeApiTest, TestMicrophoneWithoutSpeechSaysThereIsNone) {
  const Reply r = command("test_microphone");
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.body["sentence"],
            "TEST MICROPHONE refused: there is no microphone: speech is off. Start pbd serve with --speech to talk to the "
            "robot.");
}

TEST_F(ServeApiTest, AnObjectCarriedInTheGripperIsPublishedAsItMoves) {
  // Grasp the snack box from above (as the browser test's demonstration) and lift it.
  const json down_across = {{"x", -0.5}, {"y", 0.5}, {"z", 0.5}, {"w", 0.5}};
  auto moveTo = [&](double x, double y, double z) {
    json p = pose(x, y, z);
    p["orientation"] = down_across;
    return post("/api/arm/pose", {{"arm", "right"}, {"pose", p}}).status;
  };
  ASSERT_EQ(command("release_right_arm").status, 200);
  ASSERT_EQ(moveTo(0.62, -0.20, 1.04), 200);
  ASSERT_EQ(moveTo(0.62, -0.20, 0.935), 200);
  ASSERT_EQ(command("close_right_hand").status, 200);
  json box;
  for (int i = 0; i < 100 && (box.is_null() || box["held_by"].is_null()); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the fingers close in the simulation's time
    const json now = state();
    for (const auto& o : now["world"]["objects"])
      if (o["name"] == "snack box") box = o;
  }
  ASSERT_EQ(box["held_by"], "right") << box.dump();
  const double z0 = box["pose"]["position"][2];
  const std::uint64_t after = stack->api().lastSeq();
  ASSERT_EQ(moveTo(0.62, -0.20, 1.07), 200);
  bool lifted = false;
  std::uint64_t seq = after;
  for (int i = 0; i < 20 && !lifted; ++i)
    for (const auto& e : stack->api().nextEvents(seq, std::chrono::milliseconds(100))) {
      seq = e.seq;
      if (e.type != "world") continue;
      const json world = json::parse(e.data);
      for (const auto& o : world["objects"])
        if (o["name"] == "snack box") lifted = lifted || o["pose"]["position"][2].get<double>() > z0 + 0.1;
    }
  EXPECT_TRUE(lifted) << "no \"world\" event with the box lifted 13.5 cm in the hand";
}

// ---- HTTP layer ------------------------------------------------------------------------------

// pbd serve (both robots) checks its motion unless told not to (docs/safety.md).
TEST(ServeStackOptionsTest, CollisionCheckingIsOnByDefaultWhenBuilt) {
  EXPECT_EQ(ServeStackOptions{}.collision_check, PBD_WITH_COLLISION != 0);
}

TEST(ServeStackOptionsTest, RobotIsSimOrRos) {
  ServeStackOptions o;
  o.library_path = "actions.db";
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.robot = "moon";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("robot 'moon' is not 'sim' or 'ros'"));
  o.robot = "ros";
  o.ros_connect_timeout = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("ros_connect_timeout"));
}

TEST(ServeHttp, GuiPathsStayInsideTheFolder) {
  test::TempDir dir;
  const auto gui = dir.path() / "gui";
  std::filesystem::create_directories(gui / "js");
  std::ofstream(gui / "index.html") << "<html></html>";
  std::ofstream(gui / "js" / "app.js") << "1";
  std::ofstream(dir.path() / "secret.txt") << "no";
  std::filesystem::create_symlink(dir.path() / "secret.txt", gui / "link.txt");
  std::string file;
  EXPECT_THAT(resolveGuiPath(gui.string(), "/", &file), IsOk());
  EXPECT_EQ(std::filesystem::path(file).filename(), "index.html");
  EXPECT_THAT(resolveGuiPath(gui.string(), "/js/app.js", &file), IsOk());
  EXPECT_THAT(resolveGuiPath(gui.string(), "/../secret.txt", &file), IsErrorWith(HasSubstr("'..' segment")));
  EXPECT_THAT(resolveGuiPath(gui.string(), "/js/../../secret.txt", &file), IsErrorWith(HasSubstr("'..'")));
  EXPECT_THAT(resolveGuiPath(gui.string(), "/js//app.js", &file), IsErrorWith(HasSubstr("segment")));
  EXPECT_THAT(resolveGuiPath(gui.string(), "/link.txt", &file), IsErrorWith(HasSubstr("outside the GUI folder")));
  EXPECT_THAT(resolveGuiPath(gui.string(), "/js\\..\\x", &file), IsErrorWith(HasSubstr("backslash")));
  EXPECT_THAT(resolveGuiPath(gui.string(), "/missing.js", &file), IsErrorWith(HasSubstr("no such file")));
  EXPECT_THAT(resolveGuiPath(gui.string(), "js/app.js", &file), IsErrorWith(HasSubstr("not absolute")));
}

TEST(ServeHttp, NonLoopbackBindNeedsAToken) {
  EXPECT_TRUE(isLoopbackAddress("127.0.0.1"));
  EXPECT_TRUE(isLoopbackAddress("::1"));
  EXPECT_FALSE(isLoopbackAddress("0.0.0.0"));
  test::TempDir dir;
  HttpServerOptions o;
  o.gui_dir = dir.path().string();
  o.bind = "0.0.0.0";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("--token"));
  o.token = "s3cret";
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.gui_dir = dir.file("nope");
  EXPECT_FALSE(o.IsValid(&why));
}

class ServeHttpTest : public ServeApiTest {};

TEST_F(ServeHttpTest, ServesFilesApiTokenAndEvents) {
  const auto gui = dir.path() / "gui";
  std::filesystem::create_directories(gui);
  std::ofstream(gui / "index.html") << "<html>pbd</html>";
  std::ofstream(dir.path() / "outside.txt") << "secret";
  HttpServerOptions o;
  o.port = 0;
  o.gui_dir = gui.string();
  o.token = "s3cret";
  HttpServer server(stack->api(), o);
  ASSERT_THAT(server.start(), IsOk());
  httplib::Client client("127.0.0.1", server.port());
  auto res = client.Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, "<html>pbd</html>");
  res = client.Get("/../outside.txt");
  ASSERT_TRUE(res);
  EXPECT_NE(res->status, 200);
  EXPECT_EQ(res->body.find("secret"), std::string::npos);
  res = client.Get("/api/state");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  res = client.Get("/api/state?token=wrong");
  EXPECT_EQ(res->status, 401);
  res = client.Get("/api/state?token=s3cret");
  EXPECT_EQ(res->status, 200);
  res = client.Post("/api/command", {{"Authorization", "Bearer s3cret"}}, R"({"command":"create_new_action"})",
                    "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_THAT(res->body, HasSubstr("Created action 1."));
  res = client.Post("/api/command", {{"Authorization", "Bearer s3cret"}}, "{", "application/json");
  EXPECT_EQ(res->status, 400);
  // The event stream starts with the state as it is.
  std::string stream;
  client.Get("/api/events?token=s3cret", [&](const char* data, std::size_t n) {
    stream.append(data, n);
    return stream.find("\n\n") == std::string::npos;  // stop after the first event
  });
  EXPECT_EQ(stream.rfind("event: state\ndata: {", 0), 0u) << stream.substr(0, 80);
  EXPECT_THAT(stream, HasSubstr("\"Action 1\""));
  server.stop();
}

}  // namespace
}  // namespace pbd::serve
