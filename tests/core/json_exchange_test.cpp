// JSON exchange: round trips, and strict import whose errors name the place.
#include "pbd/core/json_exchange.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <random>

#include "core/library_test_support.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using Json = nlohmann::ordered_json;

Action cupAction() {
  Action a;
  a.name = "pour";
  a.landmarks.push_back(makeObjectLandmark("cup", makePose(0.7, 0.0, 0.72), Eigen::Vector3d(0.08, 0.08, 0.1),
                                           {{0.1f, 0.2f, 0.3f}, {-0.01f, 0.0f, 0.09f}}));
  a.landmarks.push_back(makeMarkerLandmark("tag 2", makePose(0.9, 0.4, 0.75, 0, 0, 1.0), 2));
  for (int k = 0; k < 3; ++k) {
    Step s;
    s.arm(Arm::kRight).frame = "cup";
    s.arm(Arm::kRight).pose = makePose(-0.05, 0, 0.2 - 0.05 * k, 0, M_PI / 2, 0);
    s.arm(Arm::kRight).gripper = k == 2 ? GripperState::kClosed : GripperState::kOpen;
    s.arm(Arm::kRight).joints = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
    s.arm(Arm::kLeft).frame = k == 1 ? "tag 2" : "base";
    s.arm(Arm::kLeft).pose = makePose(0.2, 0.5, 0.9);
    a.steps.push_back(s);
  }
  return a;
}

// The exported document of cupAction() as JSON, for targeted breakage.
Json cupDocument() { return Json::parse(exportActionsJson({cupAction()})); }

// Imports `doc`, expecting failure with a message "src.json: <path>: ...<reason>...".
void expectImportError(const Json& doc, const std::string& path, const std::string& reason) {
  EXPECT_THROW_WITH_MESSAGE(importActionsJson(doc.dump(), "src.json"), JsonImportError,
                            AllOf(StartsWith("src.json: " + (path.empty() ? "" : path + ": ")), HasSubstr(reason)));
}

TEST(JsonExchange, RoundTripsExactly) {
  std::mt19937 rng(42);
  std::vector<Action> actions = {cupAction()};
  // Names with the characters the pretty-printer must not mistake for structure.
  actions[0].name = "pour [1, 2] \"quoted\" \\ {x}\n";
  actions[0].landmarks[0].name = "cup [a]";
  for (auto& s : actions[0].steps)
    if (s.arm(Arm::kRight).frame == "cup") s.arm(Arm::kRight).frame = "cup [a]";
  for (int i = 0; i < 20; ++i) actions.push_back(test::randomAction(rng, "random " + std::to_string(i), 50));
  for (int indent : {2, -1}) {
    const std::string text = exportActionsJson(actions, indent);
    const auto back = importActionsJson(text, "mem");
    ASSERT_EQ(back.size(), actions.size());
    for (std::size_t i = 0; i < actions.size(); ++i)
      EXPECT_EQ(test::differenceBetween(actions[i], back[i], 1e-12), "") << "action " << i;
  }
}

TEST(JsonExchange, EnvelopeAndFieldsAsDocumented) {
  const Json doc = cupDocument();
  EXPECT_EQ(doc["format"], "pbd-actions");
  EXPECT_EQ(doc["version"], 1);
  const Json& a = doc["actions"][0];
  EXPECT_FALSE(a.contains("id")) << "ids belong to a library";
  EXPECT_EQ(a["landmarks"][0]["type"], "object");
  EXPECT_EQ(a["landmarks"][0]["points"][0][0].get<double>(), 0.1) << "floats are written as their shortest decimal";
  EXPECT_EQ(a["landmarks"][1]["marker_id"], 2);
  EXPECT_FALSE(a["landmarks"][1].contains("dimensions"));
  const Json& right = a["steps"][2]["right"];
  EXPECT_EQ(right["frame"], "cup");
  EXPECT_EQ(right["gripper"], "closed");
  EXPECT_GE(right["pose"]["orientation"]["w"].get<double>(), 0.0);
  EXPECT_EQ(exportActionsJson({}, -1), "{\"format\":\"pbd-actions\",\"version\":1,\"actions\":[]}\n");
  // Indented output keeps a vector on one line.
  EXPECT_THAT(exportActionsJson({cupAction()}), HasSubstr("\"dimensions\": [0.08, 0.08, 0.1]"));
}

TEST(JsonExchange, OptionalFieldsTakeDefaults) {
  Json doc = cupDocument();
  doc["actions"][0]["landmarks"][0].erase("points");
  doc["actions"][0]["steps"][0]["right"].erase("joints");
  const auto a = importActionsJson(doc.dump(), "x").at(0);
  EXPECT_TRUE(a.landmarks[0].points.empty());
  EXPECT_TRUE(a.steps[0].arm(Arm::kRight).joints.empty());
  doc["actions"][0].erase("landmarks");
  for (auto& s : doc["actions"][0]["steps"])
    for (const char* arm : {"right", "left"}) s[arm]["frame"] = "base";
  EXPECT_TRUE(importActionsJson(doc.dump(), "x").at(0).landmarks.empty());
}

TEST(JsonExchange, FreeDimensionsAreNamesWrittenOnlyWhenSome) {
  Json doc = cupDocument();
  EXPECT_FALSE(doc["actions"][0]["steps"][0]["right"].contains("free")) << "the paper's representation exports as before";
  Action a = cupAction();
  a.steps[0].arm(Arm::kRight).free.set(PoseDimension::kYaw);
  a.steps[0].arm(Arm::kRight).free.set(PoseDimension::kY);
  doc = Json::parse(exportActionsJson({a}));
  EXPECT_EQ(doc["actions"][0]["steps"][0]["right"]["free"], Json::parse(R"(["y", "yaw"])"));
  const Action back = importActionsJson(doc.dump(), "x").at(0);
  EXPECT_EQ(back.steps[0].arm(Arm::kRight).free, a.steps[0].arm(Arm::kRight).free);
  EXPECT_TRUE(back.steps[1].arm(Arm::kRight).free.none());

  doc["actions"][0]["steps"][0]["right"]["free"] = Json::parse(R"(["y", "twist"])");
  expectImportError(doc, "actions[0].steps[0].right.free[1]", "unknown dimension 'twist'");
  doc["actions"][0]["steps"][0]["right"]["free"] = Json::parse(R"(["z", "z"])");
  expectImportError(doc, "actions[0].steps[0].right.free[1]", "listed twice");
  doc["actions"][0]["steps"][0]["right"]["free"] = "x";
  expectImportError(doc, "actions[0].steps[0].right.free", "");
}

TEST(JsonExchange, ArmSwitchingRoundTripsWrittenOnlyWhenNotAuto) {
  Json doc = cupDocument();
  EXPECT_FALSE(doc["actions"][0].contains("arm_switching")) << "an action set to auto exports as before";
  EXPECT_EQ(importActionsJson(doc.dump(), "x").at(0).arm_switching, ArmSwitchingSetting::kAuto);
  for (ArmSwitchingSetting setting : {ArmSwitchingSetting::kNever, ArmSwitchingSetting::kAlways}) {
    Action a = cupAction();
    a.arm_switching = setting;
    doc = Json::parse(exportActionsJson({a}));
    EXPECT_EQ(doc["actions"][0]["arm_switching"], toString(setting));
    EXPECT_EQ(importActionsJson(doc.dump(), "x").at(0).arm_switching, setting);
  }
  doc["actions"][0]["arm_switching"] = "sometimes";
  expectImportError(doc, "actions[0].arm_switching", "'sometimes' is not one of auto, never, always");
  doc["actions"][0]["arm_switching"] = true;
  expectImportError(doc, "actions[0].arm_switching", "");
}

TEST(JsonExchange, RecordedMotionRoundTripsRelativeToItsStep) {
  Json doc = cupDocument();
  EXPECT_FALSE(doc["actions"][0]["steps"][0]["right"].contains("motion")) << "a keyframe exports as before";
  Action a = cupAction();
  for (int i = 0; i < 3; ++i) a.steps[1].arm(Arm::kRight).motion.push_back(makePose(-0.03 * i, 0.02, 0.0, 0, 0, 0.2 * i));
  doc = Json::parse(exportActionsJson({a}));
  ASSERT_EQ(doc["actions"][0]["steps"][1]["right"]["motion"].size(), 3u);
  EXPECT_NEAR(doc["actions"][0]["steps"][1]["right"]["motion"][2]["position"][0].get<double>(), -0.06, 1e-12);
  const Action back = importActionsJson(doc.dump(), "x").at(0);
  ASSERT_EQ(back.steps[1].arm(Arm::kRight).motion.size(), 3u);
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(back.steps[1].arm(Arm::kRight).motion[i].isApprox(a.steps[1].arm(Arm::kRight).motion[i], 1e-12));
  EXPECT_TRUE(back.steps[0].arm(Arm::kRight).motion.empty());

  doc["actions"][0]["steps"][1]["right"]["motion"][1]["orientation"]["w"] = 3.0;
  expectImportError(doc, "actions[0].steps[1].right.motion[1].orientation", "not unit length");
  doc = Json::parse(exportActionsJson({a}));
  doc["actions"][0]["steps"][1]["right"]["free"] = Json::parse(R"(["x"])");
  expectImportError(doc, "actions[0].steps[1].right.motion", "cannot leave dimensions free");
}

TEST(JsonExchange, ContactsRoundTripAndNameLandmarksOrTheTable) {
  Action a = cupAction();
  a.steps[0].arm(Arm::kRight).contacts = std::vector<std::string>{"cup", "table"};
  a.steps[1].arm(Arm::kRight).contacts = std::vector<std::string>{};
  const std::string text = exportActionsJson({a});
  const Json doc = Json::parse(text);
  EXPECT_EQ(doc["actions"][0]["steps"][0]["right"]["contacts"], Json::array({"cup", "table"}));
  EXPECT_FALSE(doc["actions"][0]["steps"][0]["left"].contains("contacts")) << "unset: derived, not written";
  const Action back = importActionsJson(text, "mem").at(0);
  EXPECT_EQ(test::differenceBetween(a, back, 1e-12), "");
  EXPECT_FALSE(back.steps[0].arm(Arm::kLeft).contacts);
  Json bad = doc;
  bad["actions"][0]["steps"][0]["right"]["contacts"][0] = "plate";
  expectImportError(bad, "actions[0].steps[0].right.contacts[0]", "'plate' is neither a landmark");
}

TEST(JsonExchange, RejectsMissingLandmarkFrame) {
  Json doc = cupDocument();
  doc["actions"][0]["landmarks"].erase(0);  // "cup" is gone; steps still use it
  expectImportError(doc, "actions[0].steps[0].right.frame", "landmark 'cup' is not defined in this action");
  doc = cupDocument();
  doc["actions"][0]["steps"][2]["left"]["frame"] = "bowl";
  expectImportError(doc, "actions[0].steps[2].left.frame", "landmark 'bowl' is not defined in this action");
}

TEST(JsonExchange, RejectsUnknownFields) {
  Json doc = cupDocument();
  doc["extra"] = 1;
  expectImportError(doc, "extra", "unknown field");
  doc = cupDocument();
  doc["actions"][0]["steps"][1]["left"]["speed"] = 0.5;
  expectImportError(doc, "actions[0].steps[1].left.speed", "unknown field");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][1]["dimensions"] = {1, 1, 1};
  expectImportError(doc, "actions[0].landmarks[1].dimensions", "unknown field");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["pose"]["orientation"]["v"] = 0;
  expectImportError(doc, "actions[0].landmarks[0].pose.orientation.v", "unknown field");
}

TEST(JsonExchange, RejectsMissingRequiredFields) {
  Json doc = cupDocument();
  doc["actions"][0].erase("name");
  expectImportError(doc, "actions[0].name", "missing required field");
  doc = cupDocument();
  doc["actions"][0]["steps"][1].erase("left");
  expectImportError(doc, "actions[0].steps[1].left", "missing required field");
  doc = cupDocument();
  doc["actions"][0]["steps"][0]["right"]["pose"]["orientation"].erase("w");
  expectImportError(doc, "actions[0].steps[0].right.pose.orientation.w", "missing required field");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][1].erase("marker_id");
  expectImportError(doc, "actions[0].landmarks[1].marker_id", "missing required field");
  doc = cupDocument();
  doc.erase("actions");
  expectImportError(doc, "actions", "missing required field");
}

TEST(JsonExchange, RejectsWrongTypes) {
  Json doc = cupDocument();
  doc["actions"][0]["steps"][0]["right"]["pose"]["position"][1] = "0.5";
  expectImportError(doc, "actions[0].steps[0].right.pose.position[1]", "expected a number, got a string");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][1]["marker_id"] = 2.5;
  expectImportError(doc, "actions[0].landmarks[1].marker_id", "expected an integer");
  doc = cupDocument();
  doc["actions"][0]["steps"] = Json::object();
  expectImportError(doc, "actions[0].steps", "expected an array, got an object");
  doc = cupDocument();
  doc["actions"][0]["steps"][0]["left"]["gripper"] = true;
  expectImportError(doc, "actions[0].steps[0].left.gripper", "expected a string, got a boolean");
  doc = cupDocument();
  doc["actions"][0]["steps"][0]["left"]["gripper"] = "half";
  expectImportError(doc, "actions[0].steps[0].left.gripper", "unknown gripper state 'half'");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["type"] = "table";
  expectImportError(doc, "actions[0].landmarks[0].type", "unknown landmark type 'table'");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["dimensions"] = {0.1, 0.2};
  expectImportError(doc, "actions[0].landmarks[0].dimensions", "expected 3 numbers");
  expectImportError(Json::array(), "", "expected a JSON object");
}

TEST(JsonExchange, RejectsNanAndInfinity) {
  // nlohmann-json (and JavaScript) write NaN and infinity as null.
  Json doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["pose"]["position"][2] = std::nan("");
  ASSERT_TRUE(Json::parse(doc.dump())["actions"][0]["landmarks"][0]["pose"]["position"][2].is_null());
  expectImportError(doc, "actions[0].landmarks[0].pose.position[2]", "got null");
  doc = cupDocument();
  doc["actions"][0]["steps"][1]["right"]["joints"][3] = std::numeric_limits<double>::infinity();
  expectImportError(doc, "actions[0].steps[1].right.joints[3]", "got null");
  // Literals JSON does not have are a syntax error that names the line.
  std::string text = cupDocument().dump(2);
  const std::string needle = "\"marker_id\": 2";
  text.replace(text.find(needle), needle.size(), "\"marker_id\": NaN");
  EXPECT_THROW_WITH_MESSAGE(importActionsJson(text, "src.json"), JsonImportError,
                            AllOf(StartsWith("src.json: invalid JSON: "), HasSubstr("line ")));
  // A number too large for a double.
  text = cupDocument().dump();
  const std::size_t open = text.find("\"position\":[") + 12;
  text.replace(open, text.find(']', open) - open, "1e999,0,0");
  EXPECT_THROW(importActionsJson(text, "src.json"), JsonImportError);
  // A point coordinate that no float can hold.
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["points"][1][0] = 1e300;
  expectImportError(doc, "actions[0].landmarks[0].points[1]", "32-bit float");
}

TEST(JsonExchange, RejectsNonUnitQuaternion) {
  Json doc = cupDocument();
  auto& o = doc["actions"][0]["steps"][1]["left"]["pose"]["orientation"];
  o = {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 0.5}};
  expectImportError(doc, "actions[0].steps[1].left.pose.orientation", "not unit length");
  o = {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 0.0}};
  expectImportError(doc, "actions[0].steps[1].left.pose.orientation", "not unit length");
  // Four decimals, as people write them by hand, are accepted and normalized.
  o = {{"x", 0.0}, {"y", 0.7071}, {"z", 0.0}, {"w", 0.7071}};
  const auto a = importActionsJson(doc.dump(), "x").at(0);
  EXPECT_TRUE(isRigidTransform(a.steps[1].arm(Arm::kLeft).pose, 1e-12));
}

TEST(JsonExchange, RejectsDuplicates) {
  Json doc = cupDocument();
  doc["actions"].push_back(doc["actions"][0]);
  expectImportError(doc, "actions[1].name", "duplicate action name 'pour' (also actions[0])");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][1]["name"] = "cup";
  expectImportError(doc, "actions[0].landmarks[1].name", "landmark 'cup' is defined twice");
  // A repeated key inside one object: the parser would keep only the last one.
  std::string text = cupDocument().dump();
  const std::string g = "\"gripper\":\"open\"";
  text.insert(text.find(g), g + ",");
  EXPECT_THROW_WITH_MESSAGE(importActionsJson(text, "src.json"), JsonImportError,
                            HasSubstr("src.json: actions[0].steps[0].right.gripper: duplicate key 'gripper'"));
}

TEST(JsonExchange, RejectsBadValues) {
  Json doc = cupDocument();
  doc["actions"][0]["name"] = "";
  expectImportError(doc, "actions[0].name", "must not be empty");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["name"] = "base";
  expectImportError(doc, "actions[0].landmarks[0].name", "reserved");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["type"] = "base";
  expectImportError(doc, "actions[0].landmarks[0].type", "implied");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][0]["dimensions"][2] = 0.0;
  expectImportError(doc, "actions[0].landmarks[0].dimensions", "positive");
  doc = cupDocument();
  doc["actions"][0]["landmarks"][1]["marker_id"] = -3;
  expectImportError(doc, "actions[0].landmarks[1].marker_id", ">= 0");
}

TEST(JsonExchange, RejectsWrongFormatOrVersion) {
  Json doc = cupDocument();
  doc["format"] = "pr2-pbd";
  expectImportError(doc, "format", "expected \"pbd-actions\"");
  doc = cupDocument();
  doc["version"] = 2;
  expectImportError(doc, "version", "unsupported version 2");
  doc = cupDocument();
  doc.erase("format");
  expectImportError(doc, "format", "missing required field");
  EXPECT_THROW_WITH_MESSAGE(importActionsJson("{\"format\": ", "f.json"), JsonImportError,
                            StartsWith("f.json: invalid JSON: "));
  EXPECT_THROW_WITH_MESSAGE(importActionsJson("", "f.json"), JsonImportError, StartsWith("f.json: invalid JSON"));
}

TEST(JsonExchange, ExampleActionsImport) {
  const std::filesystem::path dir = std::filesystem::path(PBD_SOURCE_DIR) / "examples/actions";
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    ++files;
    const auto actions = importActionsJson(test::readFile(e.path().string()), e.path().string());
    ASSERT_FALSE(actions.empty()) << e.path();
    for (const auto& a : actions) {
      EXPECT_THAT(validateAction(a), IsOk()) << e.path();
      EXPECT_FALSE(a.steps.empty()) << e.path();
      // Each example exercises relative poses: at least one step uses a landmark.
      EXPECT_FALSE(usedLandmarks(a).empty()) << e.path() << " " << a.name;
    }
  }
  EXPECT_GE(files, 2);
}

}  // namespace
}  // namespace pbd

namespace pbd {
namespace {

// The example in docs/json-format.md is a valid document (the docs cannot drift).
TEST(JsonExchange, DocumentedExampleImports) {
  const std::string doc = test::readFile(std::string(PBD_SOURCE_DIR) + "/docs/json-format.md");
  const std::size_t section = doc.find("## Example");
  ASSERT_NE(section, std::string::npos);
  const std::size_t begin = doc.find("```json\n", section);
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = doc.find("```", begin + 8);
  const auto actions = importActionsJson(doc.substr(begin + 8, end - begin - 8), "docs/json-format.md");
  ASSERT_EQ(actions.size(), 1u);
  EXPECT_EQ(actions[0].steps.size(), 2u);
  EXPECT_EQ(usedLandmarks(actions[0]), std::vector<std::string>{"sponge"});
}

// ---- Programs ------------------------------------------------------------------------

TEST(JsonExchange, ProgramsRoundTripAndNameActionsOfTheDocument) {
  Action wipe = cupAction();
  wipe.name = "wipe";
  ExchangeDocument doc{{cupAction(), wipe}, {NamedProgram{"tidy", {{"pour", true}, {"wipe", false}}}}};
  const std::string text = exportDocumentJson(doc);
  const Json j = Json::parse(text);
  EXPECT_EQ(j["programs"][0]["name"], "tidy");
  EXPECT_EQ(j["programs"][0]["items"][0]["repeat"], true);
  const ExchangeDocument back = importDocumentJson(text, "mem");
  ASSERT_EQ(back.actions.size(), 2u);
  ASSERT_EQ(back.programs.size(), 1u);
  ASSERT_EQ(back.programs[0].items.size(), 2u);
  EXPECT_EQ(back.programs[0].items[0].action, "pour");
  EXPECT_TRUE(back.programs[0].items[0].repeat);
  EXPECT_FALSE(back.programs[0].items[1].repeat);
  // Without programs the document is exactly what exportActionsJson writes.
  EXPECT_EQ(exportDocumentJson(ExchangeDocument{{cupAction()}, {}}), exportActionsJson({cupAction()}));
  // "repeat" is optional (false).
  Json minimal = cupDocument();
  minimal["programs"] = Json::array({Json{{"name", "p"}, {"items", Json::array({Json{{"action", "pour"}}})}}});
  EXPECT_FALSE(importDocumentJson(minimal.dump(), "mem").programs[0].items[0].repeat);
}

TEST(JsonExchange, RejectsProgramsThatNameNoActionOfTheDocument) {
  auto expectProgramError = [](const Json& doc, const std::string& path, const std::string& reason) {
    EXPECT_THROW_WITH_MESSAGE(importDocumentJson(doc.dump(), "src.json"), JsonImportError,
                              AllOf(StartsWith("src.json: " + path + ": "), HasSubstr(reason)));
  };
  Json doc = cupDocument();
  doc["programs"] = Json::array({Json{{"name", "p"}, {"items", Json::array({Json{{"action", "stir"}}})}}});
  expectProgramError(doc, "programs[0].items[0].action", "action 'stir' is not in this document");
  doc["programs"][0]["items"] = Json::array();
  expectProgramError(doc, "programs[0].items", "at least one item");
  doc["programs"][0]["items"] = Json::array({Json{{"action", "pour"}, {"repeat", "yes"}}});
  expectProgramError(doc, "programs[0].items[0].repeat", "expected true or false");
  doc["programs"][0]["items"] = Json::array({Json{{"action", "pour"}, {"times", 3}}});
  expectProgramError(doc, "programs[0].items[0].times", "unknown field");
  doc["programs"] = Json::array({Json{{"name", "p"}, {"items", Json::array({Json{{"action", "pour"}}})}},
                                 Json{{"name", "p"}, {"items", Json::array({Json{{"action", "pour"}}})}}});
  expectProgramError(doc, "programs[1].name", "duplicate program name 'p'");
}

}  // namespace
}  // namespace pbd
