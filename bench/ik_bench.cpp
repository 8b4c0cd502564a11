#include "ik_bench.h"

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

#include "pbd/planning/ik.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"

namespace pbd::bench {

using planning::ChainData;
using planning::ChainModel;
using planning::RobotModel;
using Clock = std::chrono::steady_clock;

namespace {

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

SolverStats summarize(std::vector<double> times_ms, const std::vector<double>& cpu_ms, int successes, int unverified) {
  SolverStats s;
  s.cpu_mean_ms = mean(cpu_ms);
  s.cpu_median_ms = median(cpu_ms);
  s.queries = static_cast<int>(times_ms.size());
  s.successes = successes;
  s.unverified = unverified;
  if (times_ms.empty()) return s;
  s.success_rate = 100.0 * successes / static_cast<double>(s.queries);
  double sum = 0;
  for (double t : times_ms) sum += t;
  s.mean_ms = sum / static_cast<double>(times_ms.size());
  std::sort(times_ms.begin(), times_ms.end());
  auto at = [&](double f) {
    const auto i = static_cast<std::size_t>(std::min<double>(static_cast<double>(times_ms.size()) - 1,
                                                              std::floor(f * static_cast<double>(times_ms.size()))));
    return times_ms[i];
  };
  const std::size_t m = times_ms.size() / 2;
  s.median_ms = times_ms.size() % 2 ? times_ms[m] : 0.5 * (times_ms[m - 1] + times_ms[m]);
  s.p99_ms = at(0.99);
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

}  // namespace

Status runIkBench(const IkBenchOptions& options, IkBenchReport* report, std::ostream* progress) {
  if (options.queries < 1) return Status::Error("bench ik: --queries must be >= 1");
  RobotModel robot;
  Status st = RobotModel::fromUrdfFile(options.urdf_path, &robot);
  if (!st.ok()) return st;
  ChainModel chain;
  st = ChainModel::extract(robot, options.base_link, options.tip_link, &chain);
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
        if (!withinTolerance(data.tip, targets[k], o.position_tolerance * 1.0001, o.orientation_tolerance * 1.0001) ||
            !chain.withinLimits(r.q, 1e-9))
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
        // KDL's own test is per twist component (|v_i|, |w_i| < eps): check at sqrt(3) eps.
        if (!withinTolerance(data.tip, targets[k], 1.8 * options.tolerance, 1.8 * options.tolerance)) ++unverified;
      }
      if (progress && (k + 1) % 2000 == 0) *progress << "kdl: " << k + 1 << "/" << targets.size() << "\n";
    }
    report->kdl = summarize(times, cpu, ok, unverified);
  }

  report->has_collision = false;
  std::ifstream loadavg("/proc/loadavg");
  loadavg >> report->load_average;
  report->cpus = static_cast<int>(std::thread::hardware_concurrency());
  return Status::Ok();
}

namespace {
std::string fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}
}  // namespace

std::string formatTable(const IkBenchOptions& options, const IkBenchReport& r) {
  std::ostringstream os;
  os << "IK benchmark: " << options.base_link << " -> " << options.tip_link << ", " << r.pbd.queries
     << " random targets, seed midway, tolerance " << options.tolerance << ", timeout " << options.timeout_s * 1e3
     << " ms (" << (options.cpu_budget ? "thread CPU time" : "wall clock") << ")\n";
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
  if (r.has_collision) {
    os << "\ncollision-aware IK: " << r.collision.queries << " reachable collision-free targets in " << r.scenes
       << " cluttered tabletop scenes\n";
    row("pbd collision-aware", r.collision);
    os << "colliding solutions: " << r.colliding_solutions << " (must be 0)\n";
    os << "targets: success >= 99% with median <= 3 ms, no colliding solution\n";
    os << "OctoMap of one 640x480 cloud (" << r.octomap_points << " points, " << r.octomap_resolution * 100
       << " cm): " << fixed(r.octomap_build_ms, 2) << " ms (target <= 50 ms)\n";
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
                   {"timeout_ms", options.timeout_s * 1e3},
                   {"timeout_clock", options.cpu_budget ? "thread cpu time" : "wall clock"},
                   {"seed", "midway between joint limits"},
                   {"success_rate_unit", "percent"}};
  j["pbd"] = stats(r.pbd);
  j["pbd"]["failures"] = r.pbd.failures;
  j["pbd"]["mean_evaluations"] = r.pbd.mean_evaluations;
  j["machine"] = {{"load_average_1min", r.load_average}, {"cpus", r.cpus}};
  if (options.run_kdl) j["kdl"] = stats(r.kdl);
  if (r.has_collision) {
    j["collision"] = stats(r.collision);
    j["collision"]["colliding_solutions"] = r.colliding_solutions;
    j["collision"]["scenes"] = r.scenes;
    j["octomap"] = {{"build_ms", r.octomap_build_ms},
                    {"points", r.octomap_points},
                    {"resolution_m", r.octomap_resolution}};
  }
  return j.dump(2);
}

}  // namespace pbd::bench
