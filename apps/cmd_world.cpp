// `pbd demo-script`, `pbd execute`, `pbd trial`: demonstrate, execute and test actions
// in the simulated world. The simulation runs as fast as possible unless
// --real-time-factor says otherwise.
//
// Failures a user can cause (a bad scene or script, an unknown action) are exceptions
// caught by main(), printed as "pbd: error: ..." with exit code 1. An execution that is
// refused or fails is a result: `pbd execute` prints why and exits 1; `pbd trial`
// counts it and exits 0 (the trial ran).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "commands.h"
#include "generalization.h"
#include "pbd/core/format.h"
#include "pbd/core/action_library.h"
#include "pbd/core/program.h"
#include "pbd/core/session.h"
#include "shard.h"
#include "sim_pipeline.h"

namespace pbd::cli {
namespace {

using nlohmann::json;

struct WorldFlags {
  std::string db;
  std::string scene;
  std::string script;
  std::string action;
  std::string name;
  int variations = 10;
  std::uint64_t seed = 1;
  double real_time_factor = 0.0;
  bool no_noise = false;
  bool json = false;
  bool quiet = false;
  double grasp_align_deg = 20.0;
  bool no_grasp_centering = false;
  // Defaults as SimRigOptions' (ICP refinement on, collision checking on).
  bool refine = apps::SimRigOptions{}.refine_objects;
  bool collision_check = apps::SimRigOptions{}.executor.collision_aware;
  std::string physics = "kinematic";
  // execute, trial: repeat the action until done (core/repeat.h), at most max_repetitions.
  bool repeat = false;
  std::string program;  // execute, trial: a program of the library instead of --action
  int max_repetitions = RepeatOptions{}.max_repetitions;
  // The extensions beyond the paper's representation (ExecutorOptions' defaults).
  bool relax = apps::SimRigOptions{}.executor.relax_free_dimensions;
  bool motion = apps::SimRigOptions{}.executor.follow_recorded_motions;
  // Empty: not given, each action runs with its stored setting (Action::arm_switching).
  std::string arm_switching;
  // check-generalization: the situations' ranges and d_max (GeneralizationOptions' defaults).
  double max_shift = apps::GeneralizationOptions{}.max_shift;
  double max_turn_deg = apps::GeneralizationOptions{}.max_turn_deg;
  double d_max = FrameWarningOptions{}.d_max;
  std::string thumbnails;  // check-generalization: the folder the top views go to (empty: none)
  Shard shard;  // trial: run only part I of N of the variations (shard.h)
  nlohmann::json shard_config;  // the options a partial records (shardConfig)
};

std::string libraryPath(const WorldFlags& f) { return f.db.empty() ? defaultLibraryPath() : f.db; }

sim::World loadScene(const WorldFlags& f) {
  const std::string path = f.scene.empty() ? sim::defaultScenePath() : f.scene;
  sim::World w;
  if (Status s = sim::loadWorld(path, &w); !s) throw std::runtime_error(s.message());
  return w;
}

apps::SimRigOptions rigOptions(const WorldFlags& f) {
  apps::SimRigOptions o;
  o.robot.real_time_factor = f.real_time_factor;
  if (f.real_time_factor > 0.0) o.robot.gripper_motion_time = 0.5;
  o.camera_noise = !f.no_noise;
  o.world.max_align_deg = f.grasp_align_deg;
  o.world.center_on_grasp = !f.no_grasp_centering;
  o.refine_objects = f.refine;
  o.executor.collision_aware = f.collision_check;
  warnIfUnchecked(f.collision_check);
  o.executor.relax_free_dimensions = f.relax;
  o.executor.follow_recorded_motions = f.motion;
  if (!f.arm_switching.empty()) {
    // Given on the command line: it overrides every action's stored setting, so that a
    // trial can run a demonstration without (never) or with (always) the extension.
    const auto switching = armSwitchingFromString(f.arm_switching);
    if (!switching)
      throw std::runtime_error("--arm-switching '" + f.arm_switching + "': expected never, when-unreachable or always");
    o.executor.arm_switching_override = *switching;
  }
  o.camera_seed = f.seed;
  o.repeat.max_repetitions = f.max_repetitions;
  if (Status s = apps::parsePhysics(f.physics, &o.physics); !s) throw std::runtime_error("--physics: " + s.message());
  std::string why;
  if (!o.IsValid(&why)) throw std::runtime_error("simulation flags: " + why);
  return o;
}

bool allDigits(const std::string& s) {
  return !s.empty() && s.size() < 19 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

ActionLibrary openLibrary(const WorldFlags& f) {
  const std::string path = libraryPath(f);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw std::runtime_error("library " + path + " does not exist (record one with `pbd demo-script FILE --db " + path +
                             "`)");
  ActionLibrary::OpenOptions oo;
  oo.create_if_missing = false;
  oo.read_only = true;
  return ActionLibrary::open(path, oo);
}

Action loadAction(const WorldFlags& f) {
  const std::string path = libraryPath(f);
  ActionLibrary lib = openLibrary(f);
  if (allDigits(f.action))
    if (auto a = lib.load(std::stoll(f.action))) return *a;
  if (auto a = lib.findByName(f.action)) return *a;
  throw std::runtime_error("no action '" + f.action + "' in " + path + " (give an id or a name; see `pbd action list`)");
}

// What `pbd execute` and `pbd trial` run: the action, once or repeated (--repeat), or the
// program's actions (--program); `label` names it in the output.
std::vector<apps::SequenceItem> loadSequence(const WorldFlags& f, std::string* label) {
  if (f.program.empty() == f.action.empty()) throw std::runtime_error("give either --action or --program");
  if (f.program.empty()) {
    const Action action = loadAction(f);
    *label = action.name;
    return {apps::SequenceItem{action, f.repeat}};
  }
  if (f.repeat) throw std::runtime_error("--repeat is for --action; a program says per action whether it repeats");
  const ActionLibrary lib = openLibrary(f);
  std::optional<Program> program;
  if (allDigits(f.program)) program = lib.loadProgram(std::stoll(f.program));
  if (!program) program = lib.findProgramByName(f.program);
  if (!program) throw std::runtime_error("no program '" + f.program + "' in " + lib.path() + " (see `pbd program list`)");
  std::vector<apps::SequenceItem> items;
  for (const auto& item : program->items) {
    auto a = lib.load(item.action_id);
    if (!a) throw std::runtime_error("program '" + program->name + "': action " + std::to_string(item.action_id) + " is missing");
    items.push_back({*a, item.repeat});
  }
  *label = "program " + program->name;
  return items;
}

// Per item that started: its outcome and, when repeated, how many repetitions and why it ended.
json itemsJson(const apps::SimExecution& e) {
  json items = json::array();
  for (const auto& r : e.item_reports) {
    json one = {{"outcome", toString(r.outcome)}, {"message", r.message}};
    if (r.repeat)
      one["repeat"] = {{"outcome", toString(r.repeat->outcome)},
                       {"completed", r.repeat->completed},
                       {"reason", r.repeat->reason}};
    items.push_back(one);
  }
  return items;
}

double yawDeg(const Pose& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)) * 180.0 / M_PI; }

json objectsJson(const sim::World& w) {
  json out = json::array();
  for (const auto& o : w.objects) {
    const Eigen::Vector3d t = o.body.pose.translation();
    out.push_back({{"name", o.name()},
                   {"position", {t.x(), t.y(), t.z()}},
                   {"yaw_deg", yawDeg(o.body.pose)},
                   {"upright", o.body.pose.linear()(2, 2) > std::cos(10.0 * M_PI / 180.0)}});
  }
  return out;
}

json executionJson(const apps::SimExecution& e) {
  json j;
  j["outcome"] = e.reason == apps::FailureReason::kNone ? "completed" : "failed";
  j["reason"] = apps::toString(e.reason);
  j["execution_failure"] = toString(e.execution_failure);
  j["message"] = e.message;
  j["landmarks_seen"] = json::array();
  for (const auto& l : e.seen)
    j["landmarks_seen"].push_back({{"name", l.name},
                                   {"position", {l.pose.translation().x(), l.pose.translation().y(),
                                                 l.pose.translation().z()}},
                                   {"dimensions", {l.dimensions.x(), l.dimensions.y(), l.dimensions.z()}}});
  j["registration"] = json::array();
  if (e.plan && !e.seen.empty())
    for (const auto& p : e.plan->registration.pairs)
      j["registration"].push_back({{"landmark", p.action_name}, {"seen", e.seen.at(p.seen_index).name}});
  j["events"] = json::array();
  for (const auto& ev : e.events)
    j["events"].push_back(
        {{"kind", sim::toString(ev.kind)}, {"arm", toString(ev.arm)}, {"object", ev.object}, {"detail", ev.detail}});
  j["objects"] = objectsJson(e.final_world);
  j["robot_moved"] = e.robot_moved;
  j["items"] = itemsJson(e);
  j["sim_seconds"] = e.sim_seconds;
  j["wall_seconds"] = e.wall_seconds;
  return j;
}

void printExecution(std::ostream& out, const apps::SimExecution& e) {
  if (!e.seen.empty() || !e.plan)
    out << "perceived " << e.seen.size() << " object landmark" << (e.seen.size() == 1 ? "" : "s") << "\n";
  for (std::size_t i = 0; i < e.item_reports.size(); ++i)
    if (const auto& r = e.item_reports[i].repeat)
      out << "item " << i + 1 << " repeated: " << r->completed << " repetition" << (r->completed == 1 ? "" : "s")
          << " completed, ended " << toString(r->outcome) << (r->reason.empty() ? "" : ": " + r->reason) << "\n";
  if (e.plan && !e.seen.empty()) {
    for (const auto& p : e.plan->registration.pairs)
      out << "  " << p.action_name << " -> " << e.seen.at(p.seen_index).name << " at "
          << formatPose(e.seen.at(p.seen_index).pose) << "\n";
    out << "planned " << e.plan->configurations.size() << " steps\n";
  }
  for (const auto& ev : e.events)
    out << "  " << toString(ev.arm) << " hand: " << sim::toString(ev.kind) << (ev.object.empty() ? "" : " " + ev.object)
        << (ev.detail.empty() ? "" : ", comes to rest: " + ev.detail) << "\n";
  char buf[160];
  if (e.reason == apps::FailureReason::kNone) {
    std::snprintf(buf, sizeof buf, "completed in %.2f s simulated (%.2f s wall)\n", e.sim_seconds, e.wall_seconds);
    out << buf;
  } else {
    out << "FAILED (" << apps::toString(e.reason) << "): " << e.message << "\n";
    out << (e.robot_moved ? "the robot moved before failing\n" : "nothing moved\n");
  }
  out << "final object poses (base_link):\n";
  for (const auto& o : e.final_world.objects) {
    const Eigen::Vector3d t = o.body.pose.translation();
    std::snprintf(buf, sizeof buf, "  %-16s x %.3f  y %.3f  z %.3f  yaw %6.1f deg\n", o.name().c_str(), t.x(), t.y(),
                  t.z(), yawDeg(o.body.pose));
    out << buf;
  }
}

int runDemoScriptCommand(const WorldFlags& f) {
  std::ifstream in(f.script);
  if (!in) throw std::runtime_error("demo script '" + f.script + "': cannot be opened (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  const sim::World world = loadScene(f);
  std::unique_ptr<apps::SimRig> rig;
  if (Status s = apps::SimRig::create(world, rigOptions(f), &rig); !s) throw std::runtime_error(s.message());
  ActionLibrary lib = ActionLibrary::open(libraryPath(f));
  const std::size_t before = lib.list().size();
  Session session(rig->robot(), rig->landmarks(), rig->executor(), nullptr, lib);
  json lines = json::array();
  const std::string name = std::filesystem::path(f.script).filename().string();
  const Status s = apps::runDemoScript(text.str(), name, session, *rig, {}, [&](const apps::DemoScriptLine& l) {
    if (f.json) lines.push_back({{"line", l.line}, {"instruction", l.instruction}, {"answer", l.answer}});
    else if (!f.quiet) std::cout << name << ":" << l.line << ": " << l.instruction << "\n    " << l.answer << "\n";
  });
  if (!s) throw std::runtime_error(s.message() + " (actions saved before this line stay in " + lib.path() + ")");
  const auto snap = session.snapshot();
  if (!snap.current_action) throw std::runtime_error(name + ": the script recorded no action (no CREATE NEW ACTION)");
  Action action = *snap.current_action;
  if (!f.name.empty() && f.name != action.name) {
    lib.rename(action.id, f.name);
    action.name = f.name;
  }
  if (f.json) {
    json j = {{"action_id", action.id},         {"name", action.name},
              {"steps", action.steps.size()},   {"landmarks", action.landmarks.size()},
              {"library", lib.path()},          {"actions_created", lib.list().size() - before},
              {"lines", lines}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "recorded action " << action.id << " '" << action.name << "' (" << action.steps.size() << " steps, "
              << action.landmarks.size() << " landmarks) in " << lib.path() << "\n";
  }
  return kExitOk;
}

int runExecuteCommand(const WorldFlags& f) {
  const sim::World world = loadScene(f);
  std::string label;
  const auto items = loadSequence(f, &label);
  const sim::SuccessCriterion* goal = world.success ? &*world.success : nullptr;
  const apps::SimExecution e = apps::executeSequenceInSim(items, world, rigOptions(f), goal);
  if (f.json) {
    json j = executionJson(e);
    j["action"] = label;
    j["scene"] = world.name;
    j["success_criterion_met"] = goal ? json(e.reason == apps::FailureReason::kNone) : json(nullptr);
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "'" << label << "' in scene '" << world.name << "'\n";
    printExecution(std::cout, e);
    if (goal && e.reason == apps::FailureReason::kNone) std::cout << "success criterion met\n";
  }
  return e.reason == apps::FailureReason::kNone ? kExitOk : kExitFailure;
}

int runTrialCommand(const WorldFlags& f) {
  const sim::World world = loadScene(f);
  std::string label;
  const auto items = loadSequence(f, &label);
  apps::TrialSummary summary;
  // Trial i depends on seed + i alone, so a shard runs its block of trials as a smaller run.
  const UnitRange range = shardRange(f.variations, f.shard);
  const Status s = apps::runTrials(items, world, range.end - range.begin, f.seed + range.begin, rigOptions(f),
                                   [&](const apps::TrialOutcome& t) {
    if (f.quiet) return;
    std::cerr << "[" << range.begin + t.index + 1 << "/" << f.variations << "] seed " << t.seed << ": "
              << (t.execution.reason == apps::FailureReason::kNone ? "success"
                                                                    : std::string("failed (") +
                                                                          apps::toString(t.execution.reason) + ")")
              << "\n";
  }, &summary);
  if (!s) throw std::runtime_error(s.message());
  for (auto& t : summary.outcomes) t.index += range.begin;
  if (f.json || f.shard.sharded()) {
    json failures = json::array();
    for (const auto& t : summary.outcomes)
      if (t.execution.reason != apps::FailureReason::kNone)
        failures.push_back({{"trial", t.index + 1},
                            {"seed", t.seed},
                            {"reason", apps::toString(t.execution.reason)},
                            {"execution_failure", toString(t.execution.execution_failure)},
                            {"message", t.execution.message}});
    // Per trial: how far the criterion's object ended from a pose target.
    json per_trial = json::array();
    for (const auto& t : summary.outcomes) {
      json one = {{"trial", t.index + 1}, {"seed", t.seed}, {"success", t.execution.reason == apps::FailureReason::kNone}};
      if (f.repeat || !f.program.empty()) one["items"] = itemsJson(t.execution);
      const sim::SuccessCriterion& c = *world.success;
      const sim::WorldObject* o = t.execution.final_world.find(c.object);
      if (c.kind == sim::SuccessCriterion::Kind::kPose && o) {
        Pose target = c.target;
        if (!c.other.empty())
          if (const sim::WorldObject* other = t.execution.final_world.find(c.other)) target = other->body.pose * c.target;
        one["position_error"] = (o->body.pose.translation() - target.translation()).norm();
        one["yaw_error_deg"] = sim::yawDifference(o->body, o->body.pose, target) * 180.0 / M_PI;
      }
      per_trial.push_back(one);
    }
    double wall = 0.0;
    for (const auto& t : summary.outcomes) wall += t.execution.wall_seconds;
    json j = {{"action", label},          {"scene", world.name},       {"seed", f.seed},
              {"successes", summary.successes}, {"trials", summary.trials},  {"failures", failures},
              {"outcomes", per_trial},          {"physics", f.physics},      {"wall_seconds", wall}};
    if (f.shard.sharded()) j = partialJson("trial", f.shard, f.variations, f.shard_config, j);
    std::cout << j.dump(2) << "\n";
  } else {
    double wall = 0.0;
    for (const auto& t : summary.outcomes) wall += t.execution.wall_seconds;
    char took[64];
    std::snprintf(took, sizeof took, "%.1f s wall", wall);
    std::cout << summary.successes << "/" << summary.trials << " trials succeeded ('" << label
              << "', scene '" << world.name << "', seeds " << f.seed << ".." << f.seed + summary.trials - 1
              << ", physics " << f.physics << ", " << took << ")\n";
    for (const auto& t : summary.outcomes)
      if (t.execution.reason != apps::FailureReason::kNone)
        std::cout << "  trial " << t.index + 1 << " (seed " << t.seed << "): " << apps::toString(t.execution.reason)
                  << ": " << t.execution.message << "\n";
  }
  return kExitOk;
}

std::string situationLine(const apps::SituationResult& r, const std::vector<FrameWarning>& warnings) {
  std::string line = "situation " + std::to_string(r.index + 1) + " (seed " + std::to_string(r.seed) + "): ";
  if (r.success) return line + "success";
  line += std::string("FAILED (") + apps::toString(r.execution.reason) + ")";
  if (r.failing_step) line += " at step " + std::to_string(*r.failing_step + 1);
  line += ": " + r.execution.message;
  if (!r.related_warnings.empty()) {
    line += r.failing_step ? "; warned there:" : "; warned steps:";
    for (std::size_t i : r.related_warnings) line += " " + std::to_string(warnings[i].step + 1);
  }
  return line;
}

// Each situation's top view as DIR/situation_NN.svg (the folder made when missing).
void writeThumbnails(const apps::GeneralizationReport& report, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("--thumbnails " + dir + ": cannot make the folder: " + ec.message());
  for (const auto& r : report.situations) {
    const std::string n = std::to_string(r.index + 1);
    const std::string path = dir + "/situation_" + std::string(n.size() < 2 ? 2 - n.size() : 0, '0') + n + ".svg";
    std::ofstream out(path, std::ios::trunc);
    out << r.thumbnail_svg << "\n";
    if (!out.flush()) throw std::runtime_error("--thumbnails: cannot write " + path);
  }
}

int runCheckGeneralizationCommand(const WorldFlags& f) {
  const sim::World world = loadScene(f);
  const Action action = loadAction(f);
  apps::GeneralizationOptions o;
  o.situations = f.variations;
  o.seed = f.seed;
  o.max_shift = f.max_shift;
  o.max_turn_deg = f.max_turn_deg;
  o.warnings.d_max = f.d_max;
  o.rig = rigOptions(f);
  apps::GeneralizationReport report;
  const Status s = apps::checkGeneralization(action, world, o, [&](const apps::SituationResult& r) {
    if (!f.quiet) std::cerr << "[" << r.index + 1 << "/" << o.situations << "] " << (r.success ? "success" : "failed") << "\n";
  }, &report);
  if (!s) throw std::runtime_error(s.message());
  if (!f.thumbnails.empty()) writeThumbnails(report, f.thumbnails);
  if (f.json) {
    json j = json::parse(apps::reportJson(report, o));
    j["action"] = action.name;
    j["scene"] = world.name;
    j["physics"] = f.physics;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << "action '" << action.name << "' in scene '" << world.name << "': " << report.successes << "/"
            << report.situations.size() << " situations succeeded (objects moved up to " << fixed(o.max_shift, 3)
            << " m, turned up to " << fixed(o.max_turn_deg, 0) << " deg; seeds " << o.seed << ".."
            << o.seed + report.situations.size() - 1 << ", physics " << f.physics << ", "
            << fixed(report.wall_seconds, 1) << " s wall)\n";
  for (const auto& r : report.situations) std::cout << "  " << situationLine(r, report.warnings) << "\n";
  if (report.warnings.empty()) {
    std::cout << "no frame warnings\n";
  } else {
    std::cout << report.warnings.size() << " frame warning" << (report.warnings.size() == 1 ? "" : "s") << ":\n";
    for (std::size_t i = 0; i < report.warnings.size(); ++i)
      std::cout << "  [" << i << "] " << report.warnings[i].sentence << " Fix: " << report.warnings[i].fix_label
                << ".\n";
  }
  return kExitOk;
}

void addCommon(CLI::App* c, WorldFlags& f) {
  c->add_option("--db", f.db, "Action library (default: " + defaultLibraryPath() + ")");
  c->add_option("--scene", f.scene, "Scene file (default: " + sim::defaultScenePath() + ")");
  c->add_option("--real-time-factor", f.real_time_factor,
                "Simulated seconds per wall-clock second; 0 = as fast as possible (default 0)");
  c->add_flag("--no-noise", f.no_noise, "Render the Kinect without its noise model");
  c->add_option("--grasp-align-deg", f.grasp_align_deg,
                "Simulated squeeze: a grasped box within this angle turns flush with the fingers; 0 = never "
                "(default 20)");
  c->add_flag("--no-grasp-centering", f.no_grasp_centering,
              "Simulated squeeze: do not centre a grasped object between the fingers");
  c->add_flag("--refine,!--no-refine", f.refine,
              std::string("Refine the matched object landmarks with ICP; --no-refine uses the boxes seen now, the "
                          "paper's behaviour (default ") +
                  (f.refine ? "on" : "off") + ")");
  addCollisionCheckFlag(c, &f.collision_check);
  c->add_flag("--relax,!--no-relax", f.relax,
              std::string("Relaxed relativity: steps with free dimensions choose them by relaxed IK; --no-relax "
                          "executes every step at its demonstrated pose, the paper's representation (default ") +
                  (f.relax ? "on" : "off") + ")");
  c->add_flag("--motion,!--no-motion", f.motion,
              std::string("Recorded motions: steps recorded with RECORD MOTION follow their path; --no-motion "
                          "reaches every step by the straight move between keyframes, the paper's representation "
                          "(default ") +
                  (f.motion ? "on" : "off") + ")");
  c->add_option("--arm-switching", f.arm_switching,
                "Run the action mirrored, the arms' roles swapped: 'never' (the paper's behaviour), "
                "'when-unreachable' (when the demonstrated arm cannot reach and the other can) or 'always'. "
                "Given, it overrides the action's stored setting (auto, never or always; set in the GUI); "
                "not given, each action runs with its own (auto: when-unreachable)");
  c->add_option("--physics", f.physics,
                "World simulation: 'kinematic' (rules, the default) or 'mujoco' (contact physics: grasps hold by "
                "friction, released objects fall)");
}

// execute and trial: REPEAT ACTION UNTIL DONE.
void addRepeat(CLI::App* c, WorldFlags& f) {
  c->add_flag("--repeat", f.repeat,
              "REPEAT ACTION UNTIL DONE: perceive again after each run and run again until the action cannot run "
              "(objects it already put down are not taken again)");
  c->add_option("--max-repetitions", f.max_repetitions,
                "With --repeat: the most repetitions (default " + std::to_string(f.max_repetitions) + ")");
}

}  // namespace

void registerWorldCommands(CLI::App& app) {
  auto flags = std::make_shared<WorldFlags>();
  auto* demo = app.add_subcommand("demo-script",
                                  "Demonstrate an action in the simulated world from a script of dialog commands and "
                                  "arm moves (see datasets/examples/pick_place/demo.txt)");
  demo->add_option("FILE", flags->script, "The script: one dialog command or 'move ...' per line, # comments")
      ->required();
  addCommon(demo, *flags);
  demo->add_option("--name", flags->name, "Name of the recorded action (default: the session's 'Action N')");
  demo->add_option("--seed", flags->seed, "Seed of the simulated Kinect's noise (default 1)");
  demo->add_flag("--json", flags->json, "Print the result as JSON");
  demo->add_flag("--quiet", flags->quiet, "Do not print each line's answer");
  demo->callback([flags] { runDemoScriptCommand(*flags); });

  auto* exec = app.add_subcommand("execute",
                                  "Perceive the scene with the simulated head Kinect, register, plan and run an action "
                                  "in the simulator; print the report and the final object poses");
  addCommon(exec, *flags);
  exec->add_option("--action", flags->action, "Action name or id");
  exec->add_option("--program", flags->program, "A program's name or id instead of --action (`pbd program`)");
  addRepeat(exec, *flags);
  exec->add_option("--seed", flags->seed, "Seed of the simulated Kinect's noise (default 1)");
  exec->add_flag("--json", flags->json, "Print the report as JSON");
  exec->callback([flags] {
    // A refused or failed execution is reported above; exit 1 without a second message.
    if (runExecuteCommand(*flags) != kExitOk) {
      std::cout.flush();
      std::exit(kExitFailure);
    }
  });

  auto* trial = app.add_subcommand("trial",
                                   "The paper's test protocol: execute an action in N seeded variations of the scene "
                                   "(its variation ranges) and judge each by its success criterion");
  addCommon(trial, *flags);
  trial->add_option("--action", flags->action, "Action name or id");
  trial->add_option("--program", flags->program, "A program's name or id instead of --action (`pbd program`)");
  addRepeat(trial, *flags);
  trial->add_option("--variations", flags->variations, "Number of varied scenes (default 10)")
      ->check(CLI::Range(1, 100000));
  trial->add_option("--seed", flags->seed, "Seed of the first variation; trial i uses seed + i (default 1)");
  trial->add_flag("--json", flags->json, "Print successes, trials and failures (with reasons) as JSON");
  trial->add_flag("--quiet", flags->quiet, "No per-trial progress on stderr");
  addShardFlag(trial, &flags->shard, "variations (trial i uses seed + i)");
  trial->callback([flags, trial] {
    flags->shard_config = shardConfig(*trial);
    runTrialCommand(*flags);
  });

  auto* check = app.add_subcommand(
      "check-generalization",
      "Run an action in N situations made from the scene (every object moved and turned within ranges), judge each "
      "by the scene's success criterion, and list the action's frame warnings (steps whose reference frame is "
      "probably not the one meant)");
  addCommon(check, *flags);
  check->add_option("--action", flags->action, "Action name or id")->required();
  check->add_option("--situations", flags->variations, "Number of situations (default 10)")
      ->check(CLI::Range(1, 100000));
  check->add_option("--seed", flags->seed, "Seed of the first situation; situation i uses seed + i (default 1)");
  check->add_option("--max-shift", flags->max_shift,
                    "Each object moves by up to this along x and along y, m (default " +
                        fixed(apps::GeneralizationOptions{}.max_shift, 2) + ")");
  check->add_option("--max-turn-deg", flags->max_turn_deg,
                    "Each object turns about the vertical by up to this, degrees (default " +
                        fixed(apps::GeneralizationOptions{}.max_turn_deg, 0) + ")");
  check->add_option("--d-max", flags->d_max,
                    "Frame warnings: a landmark within this of the gripper is near it, m (default " +
                        fixed(FrameWarningOptions{}.d_max, 2) + ")");
  check->add_option("--thumbnails", flags->thumbnails,
                    "Write each situation's final state from above to DIR/situation_NN.svg (made when missing)");
  check->add_flag("--json", flags->json, "Print the situations and warnings as JSON");
  check->add_flag("--quiet", flags->quiet, "No per-situation progress on stderr");
  check->callback([flags] { runCheckGeneralizationCommand(*flags); });
}

}  // namespace pbd::cli
