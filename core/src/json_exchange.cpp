// JSON export and strict import of actions (format: docs/json-format.md).
//
// ordered_json keeps the keys in the order written, so exported files read in the
// natural order (name, landmarks, steps) instead of alphabetically.
#include "pbd/core/json_exchange.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <utility>

namespace pbd {
namespace {

using Json = nlohmann::ordered_json;
constexpr const char* kFormatName = "pbd-actions";

// --- Export ---------------------------------------------------------------------------

// The shortest decimal that reads back as the same float, as a double: a point
// stored as 0.1f is written 0.1, not 0.10000000149011612, and still round-trips.
double floatForJson(float f) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, f);
  *res.ptr = '\0';
  return std::strtod(buf, nullptr);
}

Json poseToJson(const Pose& pose) {
  const PositionQuaternion pq = toPositionQuaternion(pose);
  Json j;
  j["position"] = Json::array({pq.position.x(), pq.position.y(), pq.position.z()});
  j["orientation"] = Json{{"x", pq.orientation.x()},
                          {"y", pq.orientation.y()},
                          {"z", pq.orientation.z()},
                          {"w", pq.orientation.w()}};
  return j;
}

Json landmarkToJson(const Landmark& l) {
  Json j;
  j["name"] = l.name;
  j["type"] = toString(l.type);
  j["pose"] = poseToJson(l.pose);
  if (l.type == LandmarkType::kObject) {
    j["dimensions"] = Json::array({l.dimensions.x(), l.dimensions.y(), l.dimensions.z()});
    Json points = Json::array();
    for (const auto& p : l.points)
      points.push_back(Json::array({floatForJson(p.x()), floatForJson(p.y()), floatForJson(p.z())}));
    j["points"] = std::move(points);
  } else if (l.type == LandmarkType::kMarker) {
    j["marker_id"] = l.marker_id;
  }
  return j;
}

Json armStateToJson(const ArmState& s) {
  Json j;
  j["frame"] = s.frame;
  j["pose"] = poseToJson(s.pose);
  j["gripper"] = toString(s.gripper);
  j["joints"] = s.joints;
  // Written only when some dimension is free, so actions of the paper's representation
  // export exactly as before.
  if (!s.free.none()) {
    Json free = Json::array();
    for (PoseDimension d : kPoseDimensions)
      if (s.free.has(d)) free.push_back(toString(d));
    j["free"] = std::move(free);
  }
  if (s.contacts) j["contacts"] = *s.contacts;  // absent: derived from the demonstration
  // Recorded motion (core/motion.h): written only for a motion, samples relative to "pose".
  if (!s.motion.empty()) {
    Json motion = Json::array();
    for (const Pose& m : s.motion) motion.push_back(poseToJson(m));
    j["motion"] = std::move(motion);
  }
  return j;
}

// --- Import ---------------------------------------------------------------------------

class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}

  [[noreturn]] void error(const std::string& path, const std::string& message) const {
    throw JsonImportError(source_ + ": " + (path.empty() ? "" : path + ": ") + message);
  }

  static const char* typeName(const Json& j) {
    switch (j.type()) {
      case Json::value_t::null: return "null";
      case Json::value_t::object: return "an object";
      case Json::value_t::array: return "an array";
      case Json::value_t::string: return "a string";
      case Json::value_t::boolean: return "a boolean";
      case Json::value_t::number_integer:
      case Json::value_t::number_unsigned:
      case Json::value_t::number_float: return "a number";
      default: return "an unsupported value";
    }
  }

  // Refuses unknown fields and reports the first missing required one.
  void checkFields(const Json& obj, const std::string& path, const std::vector<std::string>& required,
                   const std::vector<std::string>& optional) const {
    if (!obj.is_object()) error(path, std::string("expected an object, got ") + typeName(obj));
    for (const auto& item : obj.items()) {
      const std::string& key = item.key();
      bool known = false;
      for (const auto* list : {&required, &optional})
        for (const auto& k : *list) known = known || k == key;
      if (!known) {
        std::string expected;
        for (const auto* list : {&required, &optional})
          for (const auto& k : *list) expected += (expected.empty() ? "" : ", ") + k;
        error(join(path, key), "unknown field (expected: " + expected + ")");
      }
    }
    for (const auto& k : required)
      if (!obj.contains(k)) error(join(path, k), "missing required field");
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

  double number(const Json& j, const std::string& path) const {
    if (j.is_null())
      error(path, "expected a finite number, got null (JSON has no NaN or infinity; writers such as "
                  "nlohmann-json and JavaScript emit them as null)");
    if (!j.is_number()) error(path, std::string("expected a number, got ") + typeName(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) error(path, "number is not finite");
    return v;
  }

  int integer(const Json& j, const std::string& path) const {
    if (!j.is_number_integer()) error(path, std::string("expected an integer, got ") + typeName(j));
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) error(path, "integer out of range");
      return static_cast<int>(v);
    }
    const auto v = j.get<std::int64_t>();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) error(path, "integer out of range");
    return static_cast<int>(v);
  }

  std::string string(const Json& j, const std::string& path) const {
    if (!j.is_string()) error(path, std::string("expected a string, got ") + typeName(j));
    return j.get<std::string>();
  }

  const Json& array(const Json& j, const std::string& path) const {
    if (!j.is_array()) error(path, std::string("expected an array, got ") + typeName(j));
    return j;
  }

  Eigen::Vector3d vec3(const Json& j, const std::string& path) const {
    array(j, path);
    if (j.size() != 3) error(path, "expected 3 numbers [x, y, z], got " + std::to_string(j.size()));
    return Eigen::Vector3d(number(j[0], index(path, 0)), number(j[1], index(path, 1)), number(j[2], index(path, 2)));
  }

  Pose pose(const Json& j, const std::string& path) const {
    checkFields(j, path, {"position", "orientation"}, {});
    const Eigen::Vector3d p = vec3(j["position"], join(path, "position"));
    const std::string opath = join(path, "orientation");
    const Json& o = j["orientation"];
    checkFields(o, opath, {"x", "y", "z", "w"}, {});
    const Eigen::Quaterniond q(number(o["w"], join(opath, "w")), number(o["x"], join(opath, "x")),
                               number(o["y"], join(opath, "y")), number(o["z"], join(opath, "z")));
    if (!isValidQuaternion(q))
      error(opath, "quaternion is not unit length (norm " + std::to_string(q.norm()) + ", tolerance 1e-3)");
    return poseFromPositionQuaternion(p, q);
  }

  Landmark landmark(const Json& j, const std::string& path) const {
    if (!j.is_object()) error(path, std::string("expected an object, got ") + typeName(j));
    Landmark l;
    // The type decides which fields are allowed: read it first.
    if (!j.contains("type")) error(join(path, "type"), "missing required field");
    const std::string type = string(j["type"], join(path, "type"));
    const auto t = landmarkTypeFromString(type);
    if (!t) error(join(path, "type"), "unknown landmark type '" + type + "' (expected 'object' or 'marker')");
    if (*t == LandmarkType::kBase)
      error(join(path, "type"), "the robot base is implied in every action and must not be listed as a landmark");
    l.type = *t;
    if (l.type == LandmarkType::kObject)
      checkFields(j, path, {"name", "type", "pose", "dimensions"}, {"points"});
    else
      checkFields(j, path, {"name", "type", "pose", "marker_id"}, {});
    l.name = string(j["name"], join(path, "name"));
    if (l.name.empty()) error(join(path, "name"), "must not be empty");
    if (l.name == kBaseLandmarkName)
      error(join(path, "name"), "the name 'base' is reserved for the robot base");
    l.pose = pose(j["pose"], join(path, "pose"));
    if (l.type == LandmarkType::kObject) {
      const std::string dpath = join(path, "dimensions");
      l.dimensions = vec3(j["dimensions"], dpath);
      if ((l.dimensions.array() <= 0.0).any()) error(dpath, "box dimensions must be positive (metres)");
      if (j.contains("points")) {
        const std::string ppath = join(path, "points");
        const Json& pts = array(j["points"], ppath);
        l.points.reserve(pts.size());
        for (std::size_t i = 0; i < pts.size(); ++i) {
          const Eigen::Vector3d p = vec3(pts[i], index(ppath, i));
          const Eigen::Vector3f pf = p.cast<float>();
          if (!pf.allFinite()) error(index(ppath, i), "coordinate does not fit a 32-bit float");
          l.points.push_back(pf);
        }
      }
    } else {
      l.marker_id = integer(j["marker_id"], join(path, "marker_id"));
      if (l.marker_id < 0) error(join(path, "marker_id"), "marker id must be >= 0");
    }
    return l;
  }

  ArmState armState(const Json& j, const std::string& path, const std::set<std::string>& landmark_names) const {
    checkFields(j, path, {"frame", "pose", "gripper"}, {"joints", "free", "contacts", "motion"});
    ArmState s;
    s.frame = string(j["frame"], join(path, "frame"));
    if (s.frame != kBaseLandmarkName && !landmark_names.count(s.frame))
      error(join(path, "frame"), "landmark '" + s.frame + "' is not defined in this action");
    s.pose = pose(j["pose"], join(path, "pose"));
    const std::string g = string(j["gripper"], join(path, "gripper"));
    const auto gs = gripperStateFromString(g);
    if (!gs) error(join(path, "gripper"), "unknown gripper state '" + g + "' (expected 'open' or 'closed')");
    s.gripper = *gs;
    if (j.contains("joints")) {
      const std::string jpath = join(path, "joints");
      const Json& joints = array(j["joints"], jpath);
      for (std::size_t i = 0; i < joints.size(); ++i) s.joints.push_back(number(joints[i], index(jpath, i)));
    }
    if (j.contains("free")) s.free = freeDimensions(j["free"], join(path, "free"));
    if (j.contains("motion")) {
      const std::string mpath = join(path, "motion");
      const Json& samples = array(j["motion"], mpath);
      for (std::size_t i = 0; i < samples.size(); ++i) s.motion.push_back(pose(samples[i], index(mpath, i)));
      if (!s.motion.empty() && !s.free.none())
        error(mpath, "a recorded motion cannot leave dimensions free (the path fixes them all)");
    }
    if (j.contains("contacts")) {
      const std::string cpath = join(path, "contacts");
      const Json& contacts = array(j["contacts"], cpath);
      s.contacts.emplace();
      for (std::size_t i = 0; i < contacts.size(); ++i) {
        const std::string name = string(contacts[i], index(cpath, i));
        if (name != "table" && !landmark_names.count(name))
          error(index(cpath, i), "'" + name + "' is neither a landmark of this action nor 'table'");
        s.contacts->push_back(name);
      }
    }
    return s;
  }

  // Relaxed relativity: a list of distinct dimension names.
  FreeDimensions freeDimensions(const Json& j, const std::string& path) const {
    FreeDimensions free;
    const Json& names = array(j, path);
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string name = string(names[i], index(path, i));
      const auto d = poseDimensionFromString(name);
      if (!d) error(index(path, i), "unknown dimension '" + name + "' (expected x, y, z, roll, pitch or yaw)");
      if (free.has(*d)) error(index(path, i), "dimension '" + name + "' is listed twice");
      free.set(*d);
    }
    return free;
  }

  Action action(const Json& j, const std::string& path) const {
    checkFields(j, path, {"name", "steps"}, {"landmarks", "arm_switching"});
    Action a;
    a.name = string(j["name"], join(path, "name"));
    if (a.name.empty()) error(join(path, "name"), "must not be empty");
    if (j.contains("arm_switching")) {
      const std::string apath = join(path, "arm_switching");
      const std::string text = string(j["arm_switching"], apath);
      const auto setting = armSwitchingSettingFromString(text);
      if (!setting) error(apath, "'" + text + "' is not one of auto, never, always");
      a.arm_switching = *setting;
    }
    std::map<std::string, std::size_t> names;
    if (j.contains("landmarks")) {
      const std::string lpath = join(path, "landmarks");
      const Json& ls = array(j["landmarks"], lpath);
      for (std::size_t i = 0; i < ls.size(); ++i) {
        Landmark l = landmark(ls[i], index(lpath, i));
        const auto [it, added] = names.emplace(l.name, i);
        if (!added)
          error(join(index(lpath, i), "name"),
                "landmark '" + l.name + "' is defined twice (also landmarks[" + std::to_string(it->second) + "])");
        a.landmarks.push_back(std::move(l));
      }
    }
    std::set<std::string> landmark_names;
    for (const auto& [n, i] : names) landmark_names.insert(n);
    const std::string spath = join(path, "steps");
    const Json& steps = array(j["steps"], spath);
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const std::string p = index(spath, i);
      checkFields(steps[i], p, {"right", "left"}, {});
      Step step;
      for (Arm arm : kArms) step.arm(arm) = armState(steps[i][toString(arm)], join(p, toString(arm)), landmark_names);
      a.steps.push_back(std::move(step));
    }
    // Everything above is checked field by field; this is the safety net for the
    // invariants of action.h (it must never fire for a document that got this far).
    const Status s = validateAction(a);
    if (!s.ok()) error(path, s.message());
    return a;
  }

 private:
  const std::string& source_;
};

// Rejects an object with a repeated key (nlohmann-json would silently keep the last
// one, so a hand-edited file could lose a field without a word). Tracks the JSON
// path of the value being parsed so that the message can name the place.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const Reader& reader) : reader_(reader) {}

  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    using E = Json::parse_event_t;
    switch (event) {
      case E::object_start: frames_.push_back(Frame{true, {}, {}, 0}); break;
      case E::array_start: frames_.push_back(Frame{false, {}, {}, 0}); break;
      case E::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) reader_.error(path(), "duplicate key '" + f.key + "' in an object");
        break;
      }
      case E::object_end:
      case E::array_end:
        frames_.pop_back();
        childDone();
        break;
      case E::value: childDone(); break;
    }
    return true;
  }

 private:
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;
  };
  void childDone() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
  }
  std::string path() const {
    std::string out;
    for (const Frame& f : frames_)
      out += f.object ? (out.empty() ? "" : ".") + f.key : "[" + std::to_string(f.index) + "]";
    return out;
  }

  const Reader& reader_;
  std::vector<Frame> frames_;
};

// Puts arrays that hold only scalars on one line ("position": [0.5, 0.1, 0.8]):
// nlohmann-json's indented output gives every number its own line, which makes a
// pose five lines and a point cloud unreadable.
std::string collapseScalarArrays(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') in_string = true;
    if (c != '[') {
      out += c;
      continue;
    }
    std::size_t j = i + 1;
    while (j < text.size() && std::string_view("[]{}\"").find(text[j]) == std::string_view::npos) ++j;
    if (j >= text.size() || text[j] != ']') {
      out += c;
      continue;
    }
    out += '[';
    bool first = true;
    std::string token;
    auto flush = [&] {
      if (token.empty()) return;
      out += first ? "" : ", ";
      out += token;
      token.clear();
      first = false;
    };
    for (std::size_t k = i + 1; k < j; ++k) {
      if (text[k] == ',') flush();
      else if (text[k] != ' ' && text[k] != '\n') token += text[k];
    }
    flush();
    out += ']';
    i = j;
  }
  return out;
}

}  // namespace

std::string exportActionsJson(const std::vector<Action>& actions, int indent) {
  return exportDocumentJson(ExchangeDocument{actions, {}}, indent);
}

namespace {

Json programToJson(const NamedProgram& p) {
  Json items = Json::array();
  for (const auto& item : p.items) items.push_back(Json{{"action", item.action}, {"repeat", item.repeat}});
  return Json{{"name", p.name}, {"items", std::move(items)}};
}

// The programs of a document, their items checked against the document's action names.
std::vector<NamedProgram> readPrograms(const Reader& reader, const Json& list, const std::vector<Action>& actions) {
  std::set<std::string> action_names;
  for (const auto& a : actions) action_names.insert(a.name);
  std::vector<NamedProgram> programs;
  std::map<std::string, std::size_t> names;
  reader.array(list, "programs");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = Reader::index("programs", i);
    reader.checkFields(list[i], path, {"name", "items"}, {});
    NamedProgram p;
    p.name = reader.string(list[i]["name"], path + ".name");
    if (p.name.empty()) reader.error(path + ".name", "must not be empty");
    if (const auto [it, added] = names.emplace(p.name, i); !added)
      reader.error(path + ".name",
                   "duplicate program name '" + p.name + "' (also programs[" + std::to_string(it->second) + "])");
    const std::string ipath = path + ".items";
    const Json& items = reader.array(list[i]["items"], ipath);
    if (items.empty()) reader.error(ipath, "a program needs at least one item");
    for (std::size_t k = 0; k < items.size(); ++k) {
      const std::string kpath = Reader::index(ipath, k);
      reader.checkFields(items[k], kpath, {"action"}, {"repeat"});
      NamedProgramItem item;
      item.action = reader.string(items[k]["action"], kpath + ".action");
      if (!action_names.count(item.action))
        reader.error(kpath + ".action", "action '" + item.action + "' is not in this document");
      if (items[k].contains("repeat")) {
        if (!items[k]["repeat"].is_boolean())
          reader.error(kpath + ".repeat", std::string("expected true or false, got ") + Reader::typeName(items[k]["repeat"]));
        item.repeat = items[k]["repeat"].get<bool>();
      }
      p.items.push_back(std::move(item));
    }
    programs.push_back(std::move(p));
  }
  return programs;
}

}  // namespace

std::string exportDocumentJson(const ExchangeDocument& document, int indent) {
  const std::vector<Action>& actions = document.actions;
  Json doc;
  doc["format"] = kFormatName;
  doc["version"] = kJsonFormatVersion;
  Json list = Json::array();
  for (const Action& a : actions) {
    Json j;
    j["name"] = a.name;
    // Written only when not the default, as "free" is: an action of the paper's
    // representation exports as it did before the setting existed.
    if (a.arm_switching != ArmSwitchingSetting::kAuto) j["arm_switching"] = toString(a.arm_switching);
    Json landmarks = Json::array();
    for (const auto& l : a.landmarks) landmarks.push_back(landmarkToJson(l));
    j["landmarks"] = std::move(landmarks);
    Json steps = Json::array();
    for (const auto& s : a.steps)
      steps.push_back(Json{{"right", armStateToJson(s.arm(Arm::kRight))}, {"left", armStateToJson(s.arm(Arm::kLeft))}});
    j["steps"] = std::move(steps);
    list.push_back(std::move(j));
  }
  doc["actions"] = std::move(list);
  if (!document.programs.empty()) {
    Json programs = Json::array();
    for (const auto& p : document.programs) programs.push_back(programToJson(p));
    doc["programs"] = std::move(programs);
  }
  std::string out = indent < 0 ? doc.dump() : collapseScalarArrays(doc.dump(indent));
  out += '\n';
  return out;
}

std::vector<Action> importActionsJson(const std::string& text, const std::string& source) {
  return importDocumentJson(text, source).actions;
}

ExchangeDocument importDocumentJson(const std::string& text, const std::string& source) {
  const Reader reader(source);
  Json doc;
  try {
    doc = Json::parse(text, DuplicateKeyCheck(reader));
  } catch (const Json::exception& e) {
    // parse_error, or out_of_range for a number no double can hold ("1e999").
    // what() is "[json.exception.parse_error.101] parse error at line 3, column 7: ...";
    // the bracketed id means nothing to a person.
    std::string what = e.what();
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    reader.error("", "invalid JSON: " + what);
  }
  if (!doc.is_object()) reader.error("", std::string("expected a JSON object, got ") + Reader::typeName(doc));
  if (!doc.contains("format")) reader.error("format", "missing required field (expected \"pbd-actions\")");
  const std::string format = reader.string(doc["format"], "format");
  if (format != kFormatName) reader.error("format", "expected \"pbd-actions\", got \"" + format + "\"");
  if (!doc.contains("version")) reader.error("version", "missing required field");
  const int version = reader.integer(doc["version"], "version");
  if (version != kJsonFormatVersion)
    reader.error("version", "unsupported version " + std::to_string(version) + " (this build reads version " +
                                std::to_string(kJsonFormatVersion) + ")");
  reader.checkFields(doc, "", {"format", "version", "actions"}, {"programs"});
  const Json& list = reader.array(doc["actions"], "actions");
  std::vector<Action> actions;
  std::map<std::string, std::size_t> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = Reader::index("actions", i);
    Action a = reader.action(list[i], path);
    const auto [it, added] = names.emplace(a.name, i);
    if (!added)
      reader.error(path + ".name", "duplicate action name '" + a.name + "' (also actions[" +
                                       std::to_string(it->second) + "])");
    actions.push_back(std::move(a));
  }
  ExchangeDocument out;
  if (doc.contains("programs")) out.programs = readPrograms(reader, doc["programs"], actions);
  out.actions = std::move(actions);
  return out;
}

}  // namespace pbd
