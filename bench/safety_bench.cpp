// pbd_safety_bench: what collision checking adds to planning EXECUTE ACTION.
//
// Protocol. The simulated PR2 (sim::SimRobot, pbd's URDF) at a table (the top 0.6775 m
// above the floor, as tests/execution's fixture) with three boxes seen on it. A 10-step
// two-arm action, every step absolute: the right hand over the right half of the table,
// the left over the left half, tool points 8-25 cm above the top, gripper down. Each
// repetition plans it from the same start with planExecution (no IK cache: every step is
// solved each time) in three configurations, in turn, in one run:
//   off       collision_aware false (no checking)
//   ik_only   collision-aware IK per step, moves between keyframes not checked
//   checked   collision-aware IK and every move checked (the default of pbd's commands)
// Reported: median and p90 (core/statistics.h) of planExecution's total, wall and the
// planning thread's CPU time, and of its "paths" stage; the overhead of checking is the
// median of `checked` less the median of `off`.
//
// --tasks N: the 12 tasks of the paper (apps/benchmark_tasks.h, its default physics,
// box landmarks), N situations each from --seed (default 1), with checking on and then off, the
// same options otherwise, in one run: successes per task side by side.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <iostream>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>

#include "benchmark_tasks.h"
#include "pbd/core/format.h"
#include "pbd/core/statistics.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/sim/sim_robot.h"

namespace pbd {
namespace {

constexpr double kTableTop = 0.6775;

Action tenStepTwoArmAction() {
  Action a;
  a.name = "ten steps";
  for (int k = 0; k < 10; ++k) {
    Step s;
    const double h = 0.08 + 0.017 * k;
    const double x = 0.50 + 0.02 * (k % 5);
    s.arm(Arm::kRight).pose = makePose(x, -0.20 - 0.02 * (k % 3), kTableTop + h + 0.18, 0, M_PI / 2, 0);
    s.arm(Arm::kLeft).pose = makePose(x, 0.20 + 0.02 * (k % 4), kTableTop + h + 0.18, 0, M_PI / 2, 0);
    a.steps.push_back(s);
  }
  return a;
}

std::vector<Landmark> seenBoxes() {
  return {makeObjectLandmark("box a", makePose(0.75, -0.45, kTableTop + 0.05), {0.08, 0.12, 0.10}),
          makeObjectLandmark("box b", makePose(0.78, 0.0, kTableTop + 0.04), {0.10, 0.10, 0.08}),
          makeObjectLandmark("box c", makePose(0.75, 0.45, kTableTop + 0.06), {0.06, 0.06, 0.12})};
}

struct Series {
  std::string name;
  std::vector<double> total_wall, total_cpu, paths_wall, paths_cpu;
  int failures = 0;
  std::string last_error;
};

int run(int reps, bool json_out) {
  sim::SimRobotOptions so;
  so.real_time_factor = 0.0;
  std::unique_ptr<sim::SimRobot> robot;
  if (Status s = sim::SimRobot::create(so, &robot); !s) {
    std::cerr << "pbd_safety_bench: error: " << s.message() << "\n";
    return 1;
  }
  planning::RobotModel model;
  if (Status s = planning::RobotModel::fromUrdfFile(so.urdf_path, &model); !s) {
    std::cerr << "pbd_safety_bench: error: " << s.message() << "\n";
    return 1;
  }
  ExecutionWorld world;
  world.robot = &model;
  world.joint_positions = {{"torso_lift_joint", so.torso_height}};
  world.obstacles = {{"table", makePose(0.75, 0, kTableTop - 0.015), Eigen::Vector3d(0.6, 1.2, 0.03)}};
  std::array<ArmKinematics, 2> arms;
  std::array<Eigen::VectorXd, 2> start;
  for (Arm arm : kArms) {
    arms[static_cast<std::size_t>(arm)] = {&robot->armChain(arm), robot->torsoPose()};
    const auto q = robot->armJointPositions(arm);
    start[static_cast<std::size_t>(arm)] = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
  }
  const Action action = tenStepTwoArmAction();
  const std::vector<Landmark> seen = seenBoxes();
  std::vector<Series> series(3);
  series[0].name = "off", series[1].name = "ik_only", series[2].name = "checked";
  for (int rep = 0; rep < reps; ++rep)
    for (std::size_t c = 0; c < series.size(); ++c) {
      ExecutorOptions o;
      o.collision_aware = c > 0;
      o.check_paths = c == 2;
      ExecutionPlan plan;
      const Status s = planExecution(action, seen, start, arms, nullptr, o, PlanningContext{nullptr, &world}, &plan);
      if (!s.ok()) {
        ++series[c].failures;
        series[c].last_error = s.message();
        continue;
      }
      series[c].total_wall.push_back(plan.timings.total.wall_ms);
      series[c].total_cpu.push_back(plan.timings.total.cpu_ms);
      series[c].paths_wall.push_back(plan.timings.paths.wall_ms);
      series[c].paths_cpu.push_back(plan.timings.paths.cpu_ms);
    }
  auto med = [](const std::vector<double>& v) { return v.empty() ? 0.0 : median(v); };
  auto p90 = [](const std::vector<double>& v) { return v.empty() ? 0.0 : percentile(v, 0.9); };
  if (json_out) {
    nlohmann::json j;
    j["reps"] = reps;
    j["steps"] = action.steps.size();
    for (const auto& s : series)
      j["configs"][s.name] = {{"planned", s.total_wall.size()},       {"failures", s.failures},
                              {"total_wall_ms_median", med(s.total_wall)}, {"total_wall_ms_p90", p90(s.total_wall)},
                              {"total_cpu_ms_median", med(s.total_cpu)},   {"paths_wall_ms_median", med(s.paths_wall)},
                              {"paths_cpu_ms_median", med(s.paths_cpu)},   {"last_error", s.last_error}};
    j["overhead_wall_ms_median"] = med(series[2].total_wall) - med(series[0].total_wall);
    j["overhead_cpu_ms_median"] = med(series[2].total_cpu) - med(series[0].total_cpu);
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "planExecution of a 10-step two-arm action, " << reps << " repetitions per configuration\n"
            << "config    planned  total wall ms (median / p90)  total CPU ms (median)  paths wall ms  paths CPU ms\n";
  for (const auto& s : series)
    std::cout << s.name << std::string(10 - s.name.size(), ' ') << s.total_wall.size() << "/" << reps << "    "
              << fixed(med(s.total_wall), 1) << " / " << fixed(p90(s.total_wall), 1) << "                "
              << fixed(med(s.total_cpu), 1) << "                  " << fixed(med(s.paths_wall), 1) << "          "
              << fixed(med(s.paths_cpu), 1) << (s.failures ? "  (failed: " + s.last_error + ")" : "") << "\n";
  std::cout << "checking adds (median, checked - off): " << fixed(med(series[2].total_wall) - med(series[0].total_wall), 1)
            << " ms wall, " << fixed(med(series[2].total_cpu) - med(series[0].total_cpu), 1) << " ms CPU\n";
  return 0;
}

// IK of the task runs, both configurations alike: the executor's budget unless given
// (`budget` > 0, s), on the wall clock unless `cpu_clock`.
struct TaskIk {
  double budget = 0.0;
  bool cpu_clock = false;
  std::vector<std::string> only;  // --task: the tasks run (all when empty)
};

int runTasks(int situations, std::uint64_t seed, const TaskIk& task_ik, bool json_out) {
  std::array<apps::TaskBenchmarkResult, 2> results;  // 0: checking on, 1: off
  for (int c = 0; c < 2; ++c) {
    apps::TaskBenchmarkOptions o;
    o.situations = situations;
    o.seed = seed;
    o.modes = {apps::LandmarkMode::kBox};
    o.tasks = task_ik.only;
    o.rig.physics = apps::contactPhysicsIfBuilt();
    o.rig.executor.collision_aware = c == 0;
    if (task_ik.budget > 0.0) o.rig.executor.ik.time_budget = task_ik.budget;
    if (task_ik.cpu_clock) o.rig.executor.ik.budget_clock = planning::IkOptions::BudgetClock::kThreadCpuTime;
    if (Status s = apps::runTaskBenchmark(o, {}, &results[static_cast<std::size_t>(c)]); !s) {
      std::cerr << "pbd_safety_bench: error: " << s.message() << "\n";
      return 1;
    }
  }
  const auto& on = results[0].modes.at(0);
  const auto& off = results[1].modes.at(0);
  if (json_out) {
    nlohmann::json j;
    j["situations"] = situations;
    j["seed"] = seed;
    j["physics"] = results[0].physics;
    j["checked_successes"] = on.total_successes;
    j["unchecked_successes"] = off.total_successes;
    j["trials"] = on.total_trials;
    int arms_on = 0, arms_off = 0, clean_on = 0, clean_off = 0;
    for (std::size_t t = 0; t < on.tasks.size(); ++t)
      arms_on += on.tasks[t].arms_intersect_trials, clean_on += on.tasks[t].clean_successes;
    for (std::size_t t = 0; t < off.tasks.size(); ++t)
      arms_off += off.tasks[t].arms_intersect_trials, clean_off += off.tasks[t].clean_successes;
    j["checked_clean_successes"] = clean_on;
    j["unchecked_clean_successes"] = clean_off;
    j["checked_arms_intersect_trials"] = arms_on;
    j["unchecked_arms_intersect_trials"] = arms_off;
    for (std::size_t t = 0; t < on.tasks.size(); ++t) {
      nlohmann::json failures = nlohmann::json::array();
      for (const auto& f : on.tasks[t].failures) failures.push_back(std::string(apps::toString(f.cause)) + ": " + f.message);
      j["tasks"].push_back({{"name", on.tasks[t].name}, {"checked", on.tasks[t].successes},
                            {"unchecked", off.tasks[t].successes}, {"trials", on.tasks[t].trials},
                            {"checked_failures", failures},
                            {"checked_arm_contact_trials", on.tasks[t].arm_contact_trials},
                            {"checked_arm_contacts", on.tasks[t].arm_contacts},
                            {"unchecked_arm_contact_trials", off.tasks[t].arm_contact_trials},
                            {"unchecked_arm_contacts", off.tasks[t].arm_contacts},
                            {"checked_clean", on.tasks[t].clean_successes},
                            {"unchecked_clean", off.tasks[t].clean_successes},
                            {"checked_arms_intersect_trials", on.tasks[t].arms_intersect_trials},
                            {"unchecked_arms_intersect_trials", off.tasks[t].arms_intersect_trials},
                            {"unchecked_arms_intersections", off.tasks[t].arms_intersections}});
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "task                      checked  unchecked  (of " << situations << ", physics " << results[0].physics
            << ", box landmarks)\n";
  for (std::size_t t = 0; t < on.tasks.size(); ++t)
    std::cout << on.tasks[t].name << std::string(26 > on.tasks[t].name.size() ? 26 - on.tasks[t].name.size() : 1, ' ')
              << on.tasks[t].successes << "        " << off.tasks[t].successes << "\n";
  std::cout << "total                     " << on.total_successes << "/" << on.total_trials << "    "
            << off.total_successes << "/" << off.total_trials << "\n";
  return 0;
}

}  // namespace
}  // namespace pbd

int main(int argc, char** argv) {
  CLI::App app{"What collision checking adds to planning EXECUTE ACTION (bench/safety_bench.cpp)"};
  int reps = 20;
  int tasks = 0;
  bool json = false;
  app.add_option("--reps", reps, "Repetitions per configuration (default 20)")->check(CLI::Range(1, 10000));
  app.add_option("--tasks", tasks, "Instead: the 12 tasks with checking on and off, this many situations each");
  app.add_flag("--json", json, "JSON report");
  std::uint64_t seed = 1;
  app.add_option("--seed", seed, "With --tasks: the variation seed of the first situation (default 1, development)");
  pbd::TaskIk task_ik;
  app.add_option("--ik-budget", task_ik.budget, "With --tasks: the executor's IK budget per solve, s (default its own)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--ik-cpu-clock", task_ik.cpu_clock, "With --tasks: the IK budget on the planning thread's CPU time");
  app.add_option("--task", task_ik.only,
                 "With --tasks: run only this task (a number, \"4\", or a directory name); repeatable");
  CLI11_PARSE(app, argc, argv);
  return tasks > 0 ? pbd::runTasks(tasks, seed, task_ik, json) : pbd::run(reps, json);
}
