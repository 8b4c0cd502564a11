#include "ik_bench.h"
#include "pbd/core/stopwatch.h"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>

#include <time.h>

#include <algorithm>
#include <fstream>
#include <thread>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <random>
#include <sstream>
#include <vector>

#include "pbd/core/format.h"
#include "pbd/core/statistics.h"
#include "pbd/planning/config.h"
#include "pbd/planning/ik.h"
#if PBD_WITH_COLLISION
#include "pbd/planning/collision.h"
#endif
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"

namespace pbd::bench {

using planning::ChainData;
using planning::ChainModel;
using planning::RobotModel;
using Clock = std::chrono::steady_clock;

namespace {

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

SolverStats summarize(const std::vector<double>& times_ms, const std::vector<double>& cpu_ms, int successes, int unverified) {
  SolverStats s;
  s.cpu_mean_ms = mean(cpu_ms);
  s.cpu_median_ms = median(cpu_ms);
  s.queries = static_cast<int>(times_ms.size());
  s.successes = successes;
  s.unverified = unverified;
  if (times_ms.empty()) return s;
  s.success_rate = 100.0 * successes / static_cast<double>(s.queries);
  s.mean_ms = mean(times_ms);
  s.median_ms = median(times_ms);
  s.p99_ms = percentile(times_ms, 0.99);
  return s;
}

// The KDL chain of the same ChainModel, built as kdl_parser would from the URDF: one
// segment per movable joint whose joint sits at the joint origin with its axis in the
// parent frame, and whose tip frame is the joint origin; then the fixed offset to the tip.
KDL::Frame toKdl(const Pose& p) {
  const Eigen::Matrix3d& R = p.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    KDL::Vector(p.translation().x(), p.translation().y(), p.translation().z()));
}

KDL::Chain toKdlChain(const ChainModel& chain) {
  KDL::Chain out;
  for (const auto& s : chain.segments()) {
    const Eigen::Vector3d axis = s.fixed.linear() * s.axis;
    const Eigen::Vector3d o = s.fixed.translation();
    const auto type = s.type == planning::JointType::kPrismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis;
    out.addSegment(KDL::Segment(KDL::Joint(s.joint_name, KDL::Vector(o.x(), o.y(), o.z()),
                                           KDL::Vector(axis.x(), axis.y(), axis.z()), type),
                                toKdl(s.fixed)));
  }
  out.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), toKdl(chain.tipOffset())));
  return out;
}

bool withinTolerance(const Pose& a, const Pose& b, double pos_tol, double rot_tol) {
  const PoseDistance d = poseDistance(a, b);
  return d.translation <= pos_tol && d.rotation <= rot_tol;
}

// Re-check of a reported success: the solver's tolerance per twist component, with a
// 0.01% margin for the rounding between the solver's FK and this one.
bool verified(const Pose& reached, const Pose& target, double eps) {
  return withinTwistTolerance(reached, target, 1.0001 * eps);
}

#if PBD_WITH_COLLISION

// ---- generated cluttered tabletop scenes

struct SceneBox {
  Pose pose;
  Eigen::Vector3d size;
};

// Ray / oriented box intersection (slabs): distance along the unit ray, or +inf.
double rayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const SceneBox& b) {
  const Pose inv = b.pose.inverse();
  const Eigen::Vector3d lo = inv * o, ld = inv.linear() * d, h = 0.5 * b.size;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ld[i]) < 1e-12) {
      if (std::abs(lo[i]) > h[i]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (-h[i] - lo[i]) / ld[i], c = (h[i] - lo[i]) / ld[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

// A simulated 640x480 depth camera (Kinect-like intrinsics: f = 525 px) at `camera`
// (optical frame: z forward, x right, y down) seeing the boxes and the floor (z = 0).
std::vector<Eigen::Vector3f> renderCloud(const Pose& camera, const std::vector<SceneBox>& boxes) {
  std::vector<Eigen::Vector3f> cloud;
  cloud.reserve(640 * 480);
  const Eigen::Vector3d o = camera.translation();
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d d = (camera.linear() * Eigen::Vector3d((u - 319.5) / 525.0, (v - 239.5) / 525.0, 1.0)).normalized();
      double best = 4.0;  // max range (m)
      for (const auto& b : boxes) best = std::min(best, rayBox(o, d, b));
      if (d.z() < -1e-9) best = std::min(best, -o.z() / d.z());
      if (best < 4.0) cloud.push_back((o + best * d).cast<float>());
    }
  }
  return cloud;
}

Status runCollisionPart(const IkBenchOptions& options, const RobotModel& robot, const ChainModel& chain,
                        const Eigen::VectorXd& seed, IkBenchReport* report, std::ostream* progress) {
  planning::CollisionOptions copts;
  planning::CollisionWorld world(robot, copts);
  // Torso up 0.15 m, head looking down at the table, left arm raised out to its side.
  Status st = world.setJointPositions({{"torso_lift_joint", 0.15},
                                       {"head_tilt_joint", 0.75},
                                       {"l_shoulder_pan_joint", 1.4},
                                       {"l_shoulder_lift_joint", -0.3},
                                       {"l_upper_arm_roll_joint", 1.5},
                                       {"l_elbow_flex_joint", -1.8},
                                       {"l_wrist_flex_joint", -1.0}});
  if (!st.ok()) return st;
  planning::ArmCollisionChecker checker(world, chain);
  planning::IkOptions o;
  o.time_budget = options.timeout_s;
  if (options.cpu_budget) o.budget_clock = planning::IkOptions::BudgetClock::kThreadCpuTime;
  planning::IkSolver solver(chain, o);
  ChainData data(chain);
  const Pose root_base = world.linkPose(chain.baseLink());
  const Pose camera = world.linkPose("head_mount_kinect_rgb_optical_frame");

  std::mt19937_64 rng(options.seed + 1);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  const int per_scene = 20;
  const int scenes = std::max(1, (options.collision_queries + per_scene - 1) / per_scene);
  std::vector<double> times, cpu, build_ms, build_cpu_ms;
  int ok = 0, colliding = 0, unverified = 0, produced = 0;
  const double table_top = 0.72;
  for (int sc = 0; sc < scenes && produced < options.collision_queries; ++sc) {
    world.clearObjects();
    std::vector<SceneBox> boxes;
    // Table: top at 0.72 m, front edge 0.5 m in front of the base centre.
    const SceneBox table{makePose(0.85, 0.0, table_top - 0.02), Eigen::Vector3d(0.7, 1.3, 0.04)};
    boxes.push_back(table);
    st = world.addBox("table", table.pose, table.size);
    if (!st.ok()) return st;
    // Known objects (recognized: primitives) and unknown clutter (only in the cloud).
    const int known = 3 + static_cast<int>(rng() % 4), unknown = 2 + static_cast<int>(rng() % 3);
    for (int i = 0; i < known + unknown; ++i) {
      const Eigen::Vector3d size(uni(0.04, 0.12), uni(0.04, 0.12), uni(0.05, 0.25));
      const SceneBox b{makePose(uni(0.55, 1.15), uni(-0.55, 0.55), table_top + 0.5 * size.z(), 0, 0, uni(-M_PI, M_PI)),
                       size};
      boxes.push_back(b);
      if (i < known) {
        st = world.addBox("object " + std::to_string(i), b.pose, b.size);
        if (!st.ok()) return st;
      }
    }
    const std::vector<Eigen::Vector3f> cloud = renderCloud(camera, boxes);
    const double c0 = threadCpuMs();
    const auto t0 = Clock::now();
    world.setPointCloud(cloud);
    build_ms.push_back(msSince(t0));
    build_cpu_ms.push_back(threadCpuMs() - c0);
    if (sc == 0) report->octomap_points = static_cast<int>(cloud.size());

    // Reachable, collision-free targets over the table: random arm configurations whose
    // wrist is above the table and which are clear of everything by the margin.
    for (int k = 0; k < per_scene && produced < options.collision_queries; ++k) {
      Eigen::VectorXd q(chain.numJoints());
      bool found = false;
      for (int tries = 0; tries < 20000 && !found; ++tries) {
        for (int i = 0; i < chain.numJoints(); ++i)
          q[i] = chain.isContinuous(i) ? uni(-M_PI, M_PI) : uni(chain.lowerLimits()[i], chain.upperLimits()[i]);
        planning::forwardKinematics(chain, data, q);
        const Eigen::Vector3d w = root_base * data.tip.translation();
        if (w.x() < 0.5 || w.x() > 1.2 || std::abs(w.y()) > 0.65 || w.z() < table_top + 0.03 || w.z() > table_top + 0.35)
          continue;
        found = !checker.inCollision(q, /*with_margin=*/true);
      }
      if (!found) return Status::Error("bench ik: could not generate a collision-free target in scene " + std::to_string(sc));
      ++produced;
      const Pose target = data.tip;
      const double cc0 = threadCpuMs();
      const auto tt0 = Clock::now();
      planning::IkResult r = planning::solveCollisionFree(solver, checker, target, seed);
      times.push_back(msSince(tt0));
      cpu.push_back(threadCpuMs() - cc0);
      if (r.success) {
        ++ok;
        if (checker.inCollision(r.q, /*with_margin=*/false)) ++colliding;
        planning::forwardKinematics(chain, data, r.q);
        if (!withinTolerance(data.tip, target, 1.0001 * o.position_tolerance, 1.0001 * o.orientation_tolerance)) ++unverified;
      } else {
        ++report->collision.failures[planning::toString(r.reason)];
      }
    }
    if (progress && (sc + 1) % 10 == 0) *progress << "collision: scene " << sc + 1 << "/" << scenes << "\n";
  }
  auto failures = report->collision.failures;
  report->collision = summarize(times, cpu, ok, unverified);
  report->collision.failures = failures;
  report->colliding_solutions = colliding;
  report->scenes = scenes;
  report->octomap_build_ms = mean(build_ms);
  report->octomap_build_cpu_ms = mean(build_cpu_ms);
  report->octomap_resolution = copts.octomap_resolution;
  report->has_collision = true;
  return Status::Ok();
}

#endif  // PBD_WITH_COLLISION

}  // namespace

bool withinTwistTolerance(const Pose& reached, const Pose& target, double eps) {
  const Eigen::Vector3d v = target.translation() - reached.translation();
  const Eigen::AngleAxisd w(target.linear() * reached.linear().transpose());
  const Eigen::Vector3d rotation = w.angle() * w.axis();
  return v.cwiseAbs().maxCoeff() <= eps && rotation.cwiseAbs().maxCoeff() <= eps;
}

Status runIkBench(const IkBenchOptions& options, IkBenchReport* report, std::ostream* progress) {
  if (options.queries < 1) return Status::Error("bench ik: --queries must be >= 1");
  RobotModel robot;
  Status st = RobotModel::fromUrdfFile(options.urdf_path, &robot);
  if (!st.ok()) return st;
  ChainModel chain;
  st = ChainModel::extract(robot, options.base_link, options.tip_link, &chain,
                           options.hard_limits ? ChainModel::Limits::kHard : ChainModel::Limits::kSoft);
  if (!st.ok()) return st;
  const int n = chain.numJoints();

  // Targets: uniform configurations within limits, fixed seed.
  std::mt19937_64 rng(options.seed);
  std::vector<Eigen::VectorXd> configs;
  std::vector<Pose, Eigen::aligned_allocator<Pose>> targets;
  ChainData data(chain);
  for (int k = 0; k < options.queries; ++k) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) {
      const double lo = chain.isContinuous(i) ? -M_PI : chain.lowerLimits()[i];
      const double hi = chain.isContinuous(i) ? M_PI : chain.upperLimits()[i];
      q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    planning::forwardKinematics(chain, data, q);
    configs.push_back(q);
    targets.push_back(data.tip);
  }
  Eigen::VectorXd seed(n);
  for (int i = 0; i < n; ++i)
    seed[i] = chain.isContinuous(i) ? 0.0 : 0.5 * (chain.lowerLimits()[i] + chain.upperLimits()[i]);

  // ---- pbd
  {
    planning::IkOptions o;
    o.position_tolerance = options.tolerance;
    o.orientation_tolerance = options.pbd_orientation_tolerance;
    o.time_budget = options.timeout_s;
    if (options.cpu_budget) o.budget_clock = planning::IkOptions::BudgetClock::kThreadCpuTime;
    planning::IkSolver solver(chain, o);
    std::vector<double> times, cpu;
    times.reserve(targets.size());
    int ok = 0, unverified = 0;
    double evaluations = 0;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const double c0 = threadCpuMs();
      const auto t0 = Clock::now();
      planning::IkResult r = solver.solve(targets[k], seed);
      times.push_back(msSince(t0));
      cpu.push_back(threadCpuMs() - c0);
      evaluations += r.iterations;
      if (!r.success) ++report->pbd.failures[planning::toString(r.reason)];
      if (r.success) {
        ++ok;
        planning::forwardKinematics(chain, data, r.q);
        if (!verified(data.tip, targets[k], options.tolerance) || !chain.withinLimits(r.q, 1e-9))
          ++unverified;
      }
      if (progress && (k + 1) % 2000 == 0) *progress << "pbd: " << k + 1 << "/" << targets.size() << "\n";
    }
    auto failures = report->pbd.failures;
    report->pbd = summarize(times, cpu, ok, unverified);
    report->pbd.failures = failures;
    report->pbd.mean_evaluations = evaluations / static_cast<double>(targets.size());
  }

  // ---- KDL ChainIkSolverPos_NR_JL, as TRAC-IK's benchmark drives it: one NR iteration per
  // call, called again from its last result until it converges or the timeout passes.
  if (options.run_kdl) {
    KDL::Chain kchain = toKdlChain(chain);
    KDL::JntArray lo(static_cast<unsigned>(n)), hi(static_cast<unsigned>(n));
    for (int i = 0; i < n; ++i) {
      // Continuous joints: effectively unlimited (TRAC-IK uses +-FLT_MAX for them).
      lo(static_cast<unsigned>(i)) = chain.isContinuous(i) ? -std::numeric_limits<float>::max() : chain.lowerLimits()[i];
      hi(static_cast<unsigned>(i)) = chain.isContinuous(i) ? std::numeric_limits<float>::max() : chain.upperLimits()[i];
    }
    KDL::ChainFkSolverPos_recursive fk(kchain);
    KDL::ChainIkSolverVel_pinv vik(kchain);
    KDL::ChainIkSolverPos_NR_JL ik(kchain, lo, hi, fk, vik, 1, options.tolerance);
    KDL::JntArray kseed(static_cast<unsigned>(n)), q(static_cast<unsigned>(n)), result(static_cast<unsigned>(n));
    for (int i = 0; i < n; ++i) kseed(static_cast<unsigned>(i)) = seed[i];
    std::vector<double> times, cpu;
    int ok = 0, unverified = 0;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const KDL::Frame goal = toKdl(targets[k]);
      const double c0 = threadCpuMs();
      const auto t0 = Clock::now();
      result = kseed;
      int rc = -1;
      do {
        q = result;
        rc = ik.CartToJnt(q, goal, result);
      } while (rc < 0 && (options.cpu_budget ? threadCpuMs() - c0 < options.timeout_s * 1e3
                                             : std::chrono::duration<double>(Clock::now() - t0).count() < options.timeout_s));
      times.push_back(msSince(t0));
      cpu.push_back(threadCpuMs() - c0);
      if (rc >= 0) {
        ++ok;
        Eigen::VectorXd qe(n);
        for (int i = 0; i < n; ++i) qe[i] = result(static_cast<unsigned>(i));
        planning::forwardKinematics(chain, data, qe);
        if (!verified(data.tip, targets[k], options.tolerance)) ++unverified;
      }
      if (progress && (k + 1) % 2000 == 0) *progress << "kdl: " << k + 1 << "/" << targets.size() << "\n";
    }
    report->kdl = summarize(times, cpu, ok, unverified);
  }

  report->has_collision = false;
#if PBD_WITH_COLLISION
  if (options.run_collision) {
    st = runCollisionPart(options, robot, chain, seed, report, progress);
    if (!st.ok()) return st;
  }
#endif
  std::ifstream loadavg("/proc/loadavg");
  loadavg >> report->load_average;
  report->cpus = static_cast<int>(std::thread::hardware_concurrency());
  return Status::Ok();
}

std::string formatTable(const IkBenchOptions& options, const IkBenchReport& r) {
  std::ostringstream os;
  os << "IK benchmark: " << options.base_link << " -> " << options.tip_link << ", " << r.pbd.queries
     << " random targets, seed midway, timeout " << options.timeout_s * 1e3 << " ms ("
     << (options.cpu_budget ? "thread CPU time" : "wall clock") << "), " << (options.hard_limits ? "hard" : "soft")
     << " joint limits\n";
  os << "tolerance: pbd |translation| <= " << options.tolerance << " m and rotation angle <= "
     << options.pbd_orientation_tolerance << " rad; KDL every twist component <= " << options.tolerance
     << "; every success re-checked per twist component <= " << options.tolerance << " (pbd's FK)\n";
  os << std::left << std::setw(22) << "solver" << std::right << std::setw(10) << "success" << std::setw(11)
     << "mean ms" << std::setw(11) << "median ms" << std::setw(10) << "p99 ms" << std::setw(14) << "cpu mean ms" << "\n";
  auto row = [&](const std::string& name, const SolverStats& s) {
    os << std::left << std::setw(22) << name << std::right << std::setw(9) << fixed(s.success_rate, 2) << "%"
       << std::setw(11) << fixed(s.mean_ms, 3) << std::setw(11) << fixed(s.median_ms, 3) << std::setw(10)
       << fixed(s.p99_ms, 3) << std::setw(14) << fixed(s.cpu_mean_ms, 3) << "\n";
  };
  row("pbd (NLopt L-BFGS)", r.pbd);
  if (options.run_kdl) row("KDL NR_JL", r.kdl);
  os << "published (TRAC-IK README, PR2 arm): KDL 83.2% 1.37 ms mean, TRAC-IK 99.95% 0.38 ms mean\n";
  os << "targets: pbd >= 99.95% with mean <= 0.2 ms\n";
  for (const auto& [reason, count] : r.pbd.failures) os << "pbd failures, " << reason << ": " << count << "\n";
  os << "pbd mean objective evaluations per query: " << fixed(r.pbd.mean_evaluations, 1) << "\n";
  os << "load average " << fixed(r.load_average, 2) << " on " << r.cpus << " cpus (wall-clock times include waiting for a core)\n";
  if (r.pbd.unverified || r.kdl.unverified)
    os << "WARNING: successes not within tolerance by pbd's FK: pbd " << r.pbd.unverified << ", kdl " << r.kdl.unverified
       << "\n";
  if (!PBD_WITH_COLLISION) os << "\ncollision-aware part: not built (configured with PBD_WITH_COLLISION=OFF)\n";
  if (r.has_collision) {
    os << "\ncollision-aware IK: " << r.collision.queries << " reachable collision-free targets in " << r.scenes
       << " cluttered tabletop scenes\n";
    row("pbd collision-aware", r.collision);
    for (const auto& [reason, count] : r.collision.failures) os << "collision-aware failures, " << reason << ": " << count << "\n";
    os << "colliding solutions: " << r.colliding_solutions << " (must be 0)\n";
    os << "targets: success >= 99% with median <= 3 ms, no colliding solution\n";
    os << "OctoMap of one 640x480 cloud, mean over the scenes (" << r.octomap_points << " points, " << r.octomap_resolution * 100
       << " cm): " << fixed(r.octomap_build_ms, 2) << " ms wall, " << fixed(r.octomap_build_cpu_ms, 2)
       << " ms CPU (target <= 50 ms)\n";
  }
  return os.str();
}

std::string formatJson(const IkBenchOptions& options, const IkBenchReport& r) {
  auto stats = [](const SolverStats& s) {
    return nlohmann::json{{"queries", s.queries},       {"successes", s.successes}, {"success_rate", s.success_rate},
                          {"mean_ms", s.mean_ms},       {"median_ms", s.median_ms}, {"p99_ms", s.p99_ms},
                          {"unverified_successes", s.unverified}, {"cpu_mean_ms", s.cpu_mean_ms},
                          {"cpu_median_ms", s.cpu_median_ms}};
  };
  nlohmann::json j;
  j["protocol"] = {{"chain", options.base_link + " -> " + options.tip_link},
                   {"queries", r.pbd.queries},
                   {"tolerance", options.tolerance},
                   {"pbd_check", "translation norm <= tolerance, rotation angle <= pbd_orientation_tolerance"},
                   {"pbd_orientation_tolerance", options.pbd_orientation_tolerance},
                   {"kdl_check", "every twist component <= tolerance"},
                   {"verification", "every success re-checked with pbd's FK: every twist component <= tolerance"},
                   {"timeout_ms", options.timeout_s * 1e3},
                   {"joint_limits", options.hard_limits ? "hard" : "soft (safety controller), as TRAC-IK"},
                   {"timeout_clock", options.cpu_budget ? "thread cpu time" : "wall clock"},
                   {"seed", "midway between joint limits"},
                   {"success_rate_unit", "percent"}};
  j["pbd"] = stats(r.pbd);
  j["pbd"]["failures"] = r.pbd.failures;
  j["pbd"]["mean_evaluations"] = r.pbd.mean_evaluations;
  j["machine"] = {{"load_average_1min", r.load_average}, {"cpus", r.cpus}};
  if (options.run_kdl) j["kdl"] = stats(r.kdl);
  j["collision_built"] = static_cast<bool>(PBD_WITH_COLLISION);
  if (r.has_collision) {
    j["collision"] = stats(r.collision);
    j["collision"]["colliding_solutions"] = r.colliding_solutions;
    j["collision"]["scenes"] = r.scenes;
    j["collision"]["failures"] = r.collision.failures;
    j["octomap"] = {{"build_ms", r.octomap_build_ms},
                    {"build_cpu_ms", r.octomap_build_cpu_ms},
                    {"points", r.octomap_points},
                    {"resolution_m", r.octomap_resolution}};
  }
  return j.dump(2);
}

}  // namespace pbd::bench
