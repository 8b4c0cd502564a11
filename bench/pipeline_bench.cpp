#include "pipeline_bench.h"

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <sstream>
#include <thread>

#include "pbd/core/action_library.h"
#include "pbd/core/commands.h"
#include "pbd/core/format.h"
#include "pbd/core/session.h"
#include "pbd/core/statistics.h"
#include "pbd/execution/icp_refiner.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/execution/refinement_reuse.h"
#include "pbd/perception/frame_landmark_source.h"
#include "pbd/planning/robot_model.h"
#include "pbd/sim/world.h"
#include "serve_api.h"
#include "serve_json.h"
#include "serve_sim_world.h"
#include "sim_pipeline.h"

#if PBD_PIPELINE_BENCH_WITH_PCL
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#endif

namespace pbd::bench {
namespace {

using nlohmann::json;

constexpr const char* kRecord = "record_object_poses";
constexpr const char* kReachAfterRecord = "reachability_after_record";
constexpr const char* kPreview = "preview_after_edit";
constexpr const char* kExecute = "execute_action";

std::array<double, 3> readLoadAverage() {
  std::array<double, 3> load{};
  std::ifstream in("/proc/loadavg");
  in >> load[0] >> load[1] >> load[2];
  return load;
}

StageTime minus(StageTime a, const StageTime& b) {
  a.wall_ms -= b.wall_ms;
  a.cpu_ms -= b.cpu_ms;
  return a;
}

// The head Kinect's frames, each render's time kept (the bench thread is the only caller).
perception::FrameProvider timedRenders(perception::FrameProvider render, std::vector<StageTime>* times) {
  return [render = std::move(render), times](perception::PointCloud* cloud, Pose* T_base_camera) {
    const Stopwatch watch;
    Status s = render(cloud, T_base_camera);
    times->push_back(watch.elapsed());
    return s;
  };
}

// The session's landmark source, each perception's time kept.
class TimedLandmarks : public LandmarkSource {
 public:
  explicit TimedLandmarks(LandmarkSource& inner) : inner_(inner) {}
  Status perceive(std::vector<Landmark>* landmarks) override {
    const Stopwatch watch;
    Status s = inner_.perceive(landmarks);
    times.push_back(watch.elapsed());
    return s;
  }
  std::vector<StageTime> times;

 private:
  LandmarkSource& inner_;
};

// The simulated PR2 as the executor drives it, noting when the first trajectory of an
// execution is handed over (EXECUTE ACTION's end point here).
class FirstPointRobot : public Robot {
 public:
  explicit FirstPointRobot(Robot& inner) : inner_(inner) {}
  void arm() {
    std::lock_guard<std::mutex> lock(mutex_);
    first_.reset();
  }
  // The time of the first followTrajectory since arm(), waiting up to `timeout`.
  std::optional<std::chrono::steady_clock::time_point> waitFirst(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return first_.has_value(); });
    return first_;
  }

  Pose endEffectorPose(Arm arm) const override { return inner_.endEffectorPose(arm); }
  std::vector<double> armJointPositions(Arm arm) const override { return inner_.armJointPositions(arm); }
  bool isArmStiff(Arm arm) const override { return inner_.isArmStiff(arm); }
  Status setArmStiff(Arm arm, bool stiff) override { return inner_.setArmStiff(arm, stiff); }
  GripperState gripperState(Arm arm) const override { return inner_.gripperState(arm); }
  Status setGripper(Arm arm, GripperState target) override { return inner_.setGripper(arm, target); }
  bool gripperIdle(Arm arm) const override { return inner_.gripperIdle(arm); }
  Status followTrajectory(const TwoArmTrajectory& trajectory) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!first_) first_ = std::chrono::steady_clock::now();
    }
    cv_.notify_all();
    return inner_.followTrajectory(trajectory);
  }
  void stopMotion() override { inner_.stopMotion(); }
  bool isMoving() const override { return inner_.isMoving(); }
  void gesture(GazeGesture gesture) override { inner_.gesture(gesture); }

 private:
  Robot& inner_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<std::chrono::steady_clock::time_point> first_;
};

// The ICP refiner, keeping the views it was given (for the GICP peer after the run).
class ViewKeepingRefiner : public ObjectRefiner {
 public:
  explicit ViewKeepingRefiner(ObjectRefiner& inner) : inner_(inner) {}
  Status refine(const Landmark& demonstrated, const Landmark& seen, Pose* refined) override {
    views.push_back({demonstrated, seen});
    return inner_.refine(demonstrated, seen, refined);
  }
  std::vector<std::pair<Landmark, Landmark>> views;

 private:
  ObjectRefiner& inner_;
};

// The world `pbd serve` shows, perceived through the timed source.
class BenchWorld : public serve::WorldProvider {
 public:
  BenchWorld(apps::SimRig& rig, LandmarkSource& landmarks) : inner_(rig), landmarks_(landmarks) {}
  std::string snapshotJson() const override { return inner_.snapshotJson(); }
  Status moveObject(const std::string& name, const Pose& pose) override { return inner_.moveObject(name, pose); }
  LandmarkSource& landmarkSource() override { return landmarks_; }

 private:
  serve::SimServeWorld inner_;
  LandmarkSource& landmarks_;
};

#if PBD_PIPELINE_BENCH_WITH_PCL
// PCL's GICP of the demonstration's model points (landmark frame) onto the points seen
// now (base frame), from the pose ICP started at; the thread CPU and wall time of the
// alignment only (the clouds are built before the clock starts).
StageTime gicpOnView(const Landmark& demonstrated, const Landmark& seen) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr target(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : demonstrated.points) source->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  for (const auto& p : seen.points) {
    const Eigen::Vector3f b = (seen.pose * p.cast<double>()).cast<float>();
    target->push_back(pcl::PointXYZ(b.x(), b.y(), b.z()));
  }
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  gicp.setMaxCorrespondenceDistance(0.03);
  gicp.setMaximumIterations(30);
  gicp.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  const Stopwatch watch;
  gicp.setInputSource(source);
  gicp.setInputTarget(target);
  gicp.align(aligned, seen.pose.matrix().cast<float>());
  return watch.elapsed();
}
#endif

// The series of (interaction, stage), created on first use, in first-use order.
StageSeries& series(PipelineBenchReport* report, const std::string& interaction, const std::string& stage,
                    bool part_of_total = true) {
  for (auto& s : report->stages)
    if (s.interaction == interaction && s.stage == stage) return s;
  report->stages.push_back({interaction, stage, part_of_total, {}});
  return report->stages.back();
}

PipelineBenchReport::RepSums& sumsOf(PipelineBenchReport* report, const std::string& interaction) {
  for (auto& s : report->sums)
    if (s.interaction == interaction) return s;
  report->sums.push_back({interaction, {}, {}});
  return report->sums.back();
}

// Adds one repetition of an interaction: its total and its stages (each stage one or
// more samples), and the sum of the stages beside the total.
void addRepetition(PipelineBenchReport* report, const std::string& interaction, const StageTime& total,
                   const std::vector<std::pair<std::string, std::vector<StageTime>>>& stages) {
  series(report, interaction, "total", false).samples.push_back(total);
  // What a real robot would wait for: the interaction without the simulated Kinect's render.
  auto& without_render = series(report, interaction, "total_without_render", false);
  without_render.samples.push_back(total);
  StageTime sum;
  for (const auto& [stage, samples] : stages) {
    auto& s = series(report, interaction, stage);
    for (const StageTime& t : samples) {
      s.samples.push_back(t);
      sum += t;
      if (stage == "render") without_render.samples.back() = minus(without_render.samples.back(), t);
    }
  }
  auto& sums = sumsOf(report, interaction);
  sums.totals.push_back(total);
  sums.stage_sums.push_back(sum);
}

// Perception's two parts in one perceive(): the render, and the rest (segmentation and
// the landmarks made of it).
void perceptionStages(const std::vector<StageTime>& renders, const std::vector<StageTime>& perceives,
                      std::vector<std::pair<std::string, std::vector<StageTime>>>* stages) {
  std::vector<StageTime> segmentation;
  for (std::size_t i = 0; i < perceives.size() && i < renders.size(); ++i)
    segmentation.push_back(minus(perceives[i], renders[i]));
  stages->push_back({"render", renders});
  stages->push_back({"segmentation", segmentation});
}

// The planning stages of one plan (execution's PlanTimings).
void planningStages(const PlanTimings& t, bool with_trajectory,
                    std::vector<std::pair<std::string, std::vector<StageTime>>>* stages) {
  stages->push_back({"registration", {t.registration}});
  stages->push_back({"icp", t.refinement});
  std::vector<StageTime> ik;
  for (const auto& step : t.ik) {
    StageTime both = step[0];
    both += step[1];
    ik.push_back(both);
  }
  stages->push_back({"ik", ik});
  if (with_trajectory) stages->push_back({"trajectory_timing", {t.trajectory}});
  stages->push_back({"paths", {t.paths}});
}

void countIk(PipelineBenchReport* report, const std::string& interaction, const PlanTimings& t) {
  auto& counts = report->ik_solved_cached[interaction];
  counts[0] += t.ik_solved;
  counts[1] += t.ik_cached;
}

// The refinements of one interaction: those ICP ran (the views the view keeper saw since
// `views_before`) and those answered from a kept refinement.
struct RefinementCount {
  std::size_t views_before = 0;
  int reused_before = 0;
};

std::string readText(const std::string& path, const std::string& what, Status* status) {
  std::ifstream in(path);
  if (!in) {
    *status = Status::Error(what + " '" + path + "': cannot be opened (missing or unreadable)");
    return {};
  }
  std::ostringstream text;
  text << in.rdbuf();
  *status = Status::Ok();
  return text.str();
}

// Everything one run needs, wired as `pbd serve` wires it, with the timing seams above.
struct Bench {
  std::unique_ptr<apps::SimRig> rig;
  std::vector<StageTime> renders;
  std::unique_ptr<perception::FrameLandmarkSource> frames;
  std::unique_ptr<TimedLandmarks> landmarks;
  std::unique_ptr<FirstPointRobot> robot;
  std::unique_ptr<IcpObjectRefiner> icp;
  std::unique_ptr<ViewKeepingRefiner> refiner;
  std::unique_ptr<ReusingRefiner> reuse;  // over `refiner` (reuse_refinements only)
  std::unique_ptr<KeyframeExecutor> executor;
  std::string library_path;
  std::unique_ptr<ActionLibrary> library;
  std::unique_ptr<Session> session;
  planning::RobotModel model;
  std::unique_ptr<BenchWorld> world;
  std::unique_ptr<serve::ServeApi> api;
  std::array<Eigen::VectorXd, 2> start_joints;

  ~Bench() {
    api.reset();
    session.reset();
    executor.reset();
    library.reset();
    if (!library_path.empty()) std::filesystem::remove(library_path);
  }
};

RefinementCount refinementsSoFar(const Bench& b) {
  return {b.refiner->views.size(), b.reuse ? b.reuse->stats().reused : 0};
}

void countRefinements(const Bench& b, const RefinementCount& before, PipelineBenchReport* report,
                      const std::string& interaction) {
  const RefinementCount now = refinementsSoFar(b);
  auto& counts = report->icp_refined_reused[interaction];
  counts[0] += static_cast<int>(now.views_before - before.views_before);
  counts[1] += now.reused_before - before.reused_before;
}

Status buildBench(const sim::World& scene, const PipelineBenchOptions& options, Bench* b) {
  apps::SimRigOptions ro;
  // Real time, so that the motion stopped after its first point has hardly begun.
  ro.robot.real_time_factor = 1.0;
  ro.robot.gripper_motion_time = 0.0;
  // The executor below is the bench's own, without a collision scene (the checked planning's
  // cost is bench/safety_bench.cpp's to measure): unchecked.
  ro.executor.collision_aware = false;
  if (Status s = apps::SimRig::create(scene, ro, &b->rig); !s) return Status::Error("simulated PR2: " + s.message());
  apps::SimRig& rig = *b->rig;
  perception::FrameLandmarkSourceOptions lo;
  lo.segmentation = ro.segmentation;
  lo.camera_name = "head kinect";
  b->frames = std::make_unique<perception::FrameLandmarkSource>(
      timedRenders(apps::simHeadKinect(rig.world(), rig.robot(), ro.camera_noise, ro.camera_seed), &b->renders), lo);
  b->landmarks = std::make_unique<TimedLandmarks>(*b->frames);
  b->robot = std::make_unique<FirstPointRobot>(rig.robot());
  b->icp = std::make_unique<IcpObjectRefiner>(ro.refiner);
  b->refiner = std::make_unique<ViewKeepingRefiner>(*b->icp);
  ObjectRefiner* refiner = b->refiner.get();
  if (options.reuse_refinements) {
    b->reuse = std::make_unique<ReusingRefiner>(*b->refiner, options.reuse);
    refiner = b->reuse.get();
  }
  std::array<ArmKinematics, 2> arms;
  for (Arm arm : kArms) arms[static_cast<std::size_t>(arm)] = {&rig.robot().armChain(arm), rig.robot().torsoPose()};
  b->executor = std::make_unique<KeyframeExecutor>(*b->robot, arms, refiner, ro.executor);
  b->library_path =
      (std::filesystem::temp_directory_path() / ("pbd-bench-pipeline-" + std::to_string(::getpid()) + ".db")).string();
  std::filesystem::remove(b->library_path);
  try {
    b->library = std::make_unique<ActionLibrary>(ActionLibrary::open(b->library_path));
  } catch (const std::exception& e) {
    return Status::Error("action library " + b->library_path + ": " + e.what());
  }
  b->session = std::make_unique<Session>(*b->robot, *b->landmarks, *b->executor, nullptr, *b->library);
  if (Status s = planning::RobotModel::fromUrdfFile(ro.robot.urdf_path, &b->model); !s)
    return Status::Error("robot description " + ro.robot.urdf_path + ": " + s.message());
  b->world = std::make_unique<BenchWorld>(rig, *b->landmarks);
  serve::ServeRobot sr;
  sim::SimRobot* sim_robot = &rig.robot();
  sr.robot = b->robot.get();
  sr.torso_height = [sim_robot] { return sim_robot->options().torso_height; };
  sr.move_arm_by_hand = [sim_robot](Arm arm, const Eigen::VectorXd& q) { return sim_robot->moveArmByHand(arm, q); };
  b->api = std::make_unique<serve::ServeApi>(*b->session, std::move(sr), *b->executor, *b->world, b->model);
  return Status::Ok();
}

// API requests `calls` answered in turn (each must answer 200; the last one is GET
// /api/reachability), timed together as one repetition of `interaction` with the
// perception and the executor's planning stages they caused.
Status timedApiCalls(Bench& b, const std::vector<serve::ApiRequest>& calls, const std::string& interaction,
                     PipelineBenchReport* report) {
  b.renders.clear();
  b.landmarks->times.clear();
  const RefinementCount before = refinementsSoFar(b);
  std::vector<serve::ApiReply> replies;
  const Stopwatch watch;
  for (const serve::ApiRequest& call : calls) replies.push_back(b.api->handle(call));
  const StageTime total = watch.elapsed();
  for (std::size_t i = 0; i < calls.size(); ++i)
    if (replies[i].status != 200)
      return Status::Error(interaction + ": " + calls[i].method + " " + calls[i].path + " answered " +
                           std::to_string(replies[i].status) + ": " + replies[i].body);
  const std::optional<PlanTimings> t = b.executor->lastPlanTimings();
  if (!t) return Status::Error(interaction + ": the executor planned nothing");
  std::vector<std::pair<std::string, std::vector<StageTime>>> stages;
  perceptionStages(b.renders, b.landmarks->times, &stages);
  planningStages(*t, true, &stages);
  addRepetition(report, interaction, total, stages);
  countIk(report, interaction, *t);
  countRefinements(b, before, report, interaction);
  return Status::Ok();
}

// RECORD OBJECT POSES, then the reachability the page asks for when the new state
// arrives (timed apart).
Status recordObjectPoses(Bench& b, PipelineBenchReport* report) {
  b.renders.clear();
  b.landmarks->times.clear();
  const Stopwatch watch;
  const Response r = b.session->handle(Command::kRecordObjectPoses);
  const StageTime total = watch.elapsed();
  if (!r.accepted() || r.sentence != "Object poses recorded.")
    return Status::Error("RECORD OBJECT POSES: " + r.sentence);
  std::vector<std::pair<std::string, std::vector<StageTime>>> stages;
  perceptionStages(b.renders, b.landmarks->times, &stages);
  addRepetition(report, kRecord, total, stages);
  return timedApiCalls(b, {{"GET", "/api/reachability", ""}}, kReachAfterRecord, report);
}

// Moves the right arm's pose of step 1 by `dz` (m) in its frame, as a drag in the page
// does, then asks for the reachability the page redraws from.
Status previewAfterEdit(Bench& b, double dz, PipelineBenchReport* report) {
  const SessionSnapshot s = b.session->snapshot();
  if (!s.current_action || s.current_action->steps.empty()) return Status::Error("preview: no demonstrated step");
  Pose pose = s.current_action->steps[0].arm(Arm::kRight).pose;
  pose.translation().z() += dz;
  const json edit = {{"kind", "set_relative_pose"}, {"step", 0}, {"arm", "right"}, {"pose", serve::poseToJson(pose)}};
  return timedApiCalls(b, {{"POST", "/api/edit", edit.dump()}, {"GET", "/api/reachability", ""}}, kPreview, report);
}

// Stops the motion and puts both arms back at their start (released, moved, held).
Status stopAndReturn(Bench& b) {
  if (b.session->executing()) (void)b.session->handle(Command::kStopExecution);
  b.executor->wait();
  for (Arm arm : kArms) {
    sim::SimRobot& robot = b.rig->robot();
    if (Status s = robot.setArmStiff(arm, false); !s) return s;
    if (Status s = robot.moveArmByHand(arm, b.start_joints[static_cast<std::size_t>(arm)]); !s)
      return Status::Error(std::string("putting the ") + toString(arm) + " arm back: " + s.message());
    if (Status s = robot.setArmStiff(arm, true); !s) return s;
  }
  return Status::Ok();
}

Status executeAction(Bench& b, const PipelineBenchOptions& options, PipelineBenchReport* report) {
  b.renders.clear();
  b.landmarks->times.clear();
  b.refiner->views.clear();
  const RefinementCount before = refinementsSoFar(b);
  b.robot->arm();
  const auto wall_start = std::chrono::steady_clock::now();
  const Stopwatch watch;
  const Response r = b.session->handle(Command::kExecuteAction);
  const StageTime command_time = watch.elapsed();
  if (!r.accepted()) return Status::Error("EXECUTE ACTION: " + r.sentence);
  const auto first = b.robot->waitFirst(std::chrono::seconds(30));
  if (!first) {
    (void)stopAndReturn(b);
    return Status::Error("EXECUTE ACTION: no trajectory reached the robot within 30 s");
  }
  StageTime total;
  total.wall_ms = std::chrono::duration<double, std::milli>(*first - wall_start).count();
  total.cpu_ms = command_time.cpu_ms;
  if (Status s = stopAndReturn(b); !s) return s;
  const std::optional<ExecutionPlan> plan = b.executor->lastPlan();
  if (!plan) return Status::Error("EXECUTE ACTION: the executor kept no plan");
  std::vector<std::pair<std::string, std::vector<StageTime>>> stages;
  perceptionStages(b.renders, b.landmarks->times, &stages);
  planningStages(plan->timings, true, &stages);
  addRepetition(report, kExecute, total, stages);
  series(report, kExecute, "command", false).samples.push_back(command_time);
  countIk(report, kExecute, plan->timings);
  countRefinements(b, before, report, kExecute);
#if PBD_PIPELINE_BENCH_WITH_PCL
  if (options.run_gicp) {
    auto& peer = series(report, kExecute, "gicp_peer", false);
    for (const auto& [demonstrated, seen] : b.refiner->views) peer.samples.push_back(gicpOnView(demonstrated, seen));
  }
#else
  (void)options;
#endif
  return Status::Ok();
}

}  // namespace

bool PipelineBenchOptions::IsValid(std::string* error) const {
  if (reps < 1) {
    if (error) *error = "reps must be at least 1 (got " + std::to_string(reps) + ")";
    return false;
  }
  std::string why;
  if (!reuse.IsValid(&why)) {
    if (error) *error = "reuse: " + why;
    return false;
  }
  return true;
}

Status runPipelineBench(const PipelineBenchOptions& options_in, PipelineBenchReport* report, std::ostream* progress) {
  std::string why;
  if (!options_in.IsValid(&why)) return Status::Error("pipeline bench options: " + why);
  PipelineBenchOptions options = options_in;
  if (options.scene_path.empty()) options.scene_path = sim::defaultScenePath();
  if (options.demo_path.empty())
    options.demo_path = (std::filesystem::path(sim::defaultScenePath()).parent_path() / "tabletop_demo.txt").string();
  *report = PipelineBenchReport{};
  report->scene_path = options.scene_path;
  report->demo_path = options.demo_path;
  report->reps = options.reps;
  report->cpus = static_cast<int>(std::thread::hardware_concurrency());
#if PBD_PIPELINE_BENCH_WITH_PCL
  report->has_gicp = options.run_gicp;
#endif
  report->reuse_refinements = options.reuse_refinements;
  report->reuse_new_views = options.reuse_refinements && options.reuse.reuse_new_views;
  Status read = Status::Ok();
  const std::string demo = readText(options.demo_path, "demo script", &read);
  if (!read) return read;
  sim::World scene;
  if (Status s = sim::loadWorld(options.scene_path, &scene); !s) return Status::Error("scene: " + s.message());

  Bench b;
  if (Status s = buildBench(scene, options, &b); !s) return s;
  if (progress) *progress << "pipeline bench: demonstrating " << options.demo_path << "\n";
  const std::string name = std::filesystem::path(options.demo_path).filename().string();
  if (Status s = apps::runDemoScript(demo, name, *b.session, *b.rig); !s) return Status::Error("demo script: " + s.message());
  const SessionSnapshot demonstrated = b.session->snapshot();
  if (!demonstrated.current_action || demonstrated.current_action->steps.empty())
    return Status::Error("demo script " + options.demo_path + ": it demonstrated no step");
  report->steps = static_cast<int>(demonstrated.current_action->steps.size());
  report->landmarks_seen = static_cast<int>(demonstrated.world_landmarks.size());
  // The demonstration left the arms where it ended: start every repetition from there.
  for (Arm arm : kArms) {
    const auto q = b.rig->robot().armJointPositions(arm);
    b.start_joints[static_cast<std::size_t>(arm)] = Eigen::Map<const Eigen::VectorXd>(q.data(), q.size());
  }

  report->load_before = readLoadAverage();
  for (int r = 0; r < options.reps; ++r) {
    if (progress) *progress << "pipeline bench: repetition " << (r + 1) << "/" << options.reps << "\n";
    if (Status s = recordObjectPoses(b, report); !s) return s;
    // Up, then back down: the action is the demonstrated one after every second edit.
    if (Status s = previewAfterEdit(b, r % 2 == 0 ? 0.01 : -0.01, report); !s) return s;
    if (Status s = executeAction(b, options, report); !s) return s;
  }
  report->load_after = readLoadAverage();
  return Status::Ok();
}

namespace {

json timeJson(const std::vector<StageTime>& samples) {
  std::vector<double> wall, cpu;
  for (const auto& t : samples) {
    wall.push_back(t.wall_ms);
    cpu.push_back(t.cpu_ms);
  }
  return {{"count", samples.size()},
          {"wall_median_ms", median(wall)},
          {"wall_p90_ms", percentile(wall, 0.9)},
          {"wall_max_ms", maxValue(wall)},
          {"cpu_median_ms", median(cpu)},
          {"cpu_p90_ms", percentile(cpu, 0.9)},
          {"cpu_max_ms", maxValue(cpu)}};
}

std::string loadText(const std::array<double, 3>& load) {
  return fixed(load[0], 2) + " " + fixed(load[1], 2) + " " + fixed(load[2], 2);
}

}  // namespace

std::string formatJson(const PipelineBenchReport& report) {
  json j;
  j["scene"] = report.scene_path;
  j["demo_script"] = report.demo_path;
  j["reps"] = report.reps;
  j["steps"] = report.steps;
  j["landmarks_seen"] = report.landmarks_seen;
  j["cpus"] = report.cpus;
  j["load_average_before"] = report.load_before;
  j["load_average_after"] = report.load_after;
  j["has_gicp_peer"] = report.has_gicp;
  j["reuse_refinements"] = report.reuse_refinements;
  j["reuse_new_views"] = report.reuse_new_views;
  j["interactions"] = json::object();
  for (const auto& s : report.stages) {
    json stage = timeJson(s.samples);
    stage["part_of_total"] = s.part_of_total;
    j["interactions"][s.interaction]["stages"][s.stage] = stage;
  }
  for (const auto& s : report.sums) {
    json reps = json::array();
    for (std::size_t i = 0; i < s.totals.size(); ++i)
      reps.push_back({{"total_wall_ms", s.totals[i].wall_ms},
                      {"total_cpu_ms", s.totals[i].cpu_ms},
                      {"stages_wall_ms", s.stage_sums[i].wall_ms},
                      {"stages_cpu_ms", s.stage_sums[i].cpu_ms}});
    j["interactions"][s.interaction]["repetitions"] = reps;
  }
  for (const auto& [interaction, counts] : report.ik_solved_cached)
    j["interactions"][interaction]["ik_arms"] = {{"solved", counts[0]}, {"from_cache", counts[1]}};
  for (const auto& [interaction, counts] : report.icp_refined_reused)
    j["interactions"][interaction]["refinements"] = {{"icp_ran", counts[0]}, {"reused", counts[1]}};
  return j.dump(2);
}

std::string formatTable(const PipelineBenchReport& report) {
  std::ostringstream out;
  out << "pbd bench pipeline: " << report.scene_path << ", action of " << report.demo_path << " (" << report.steps
      << " steps), " << report.reps << " repetitions, " << report.cpus << " cpus\n";
  out << "load average (1, 5, 15 min): " << loadText(report.load_before) << " before, " << loadText(report.load_after)
      << " after\n";
  out << "refinements reused: " << (!report.reuse_refinements ? "no" : report.reuse_new_views ? "same views and new views of unmoved objects" : "same views") << "\n";
  out << "times in ms; wall clock and CPU time of the working thread; render is the simulated Kinect (simulation only)\n\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-20s %-18s %6s %10s %10s %10s %10s\n", "interaction", "stage", "n", "wall med",
                "wall p90", "cpu med", "cpu p90");
  out << line;
  for (const auto& s : report.stages) {
    std::vector<double> wall, cpu;
    for (const auto& t : s.samples) {
      wall.push_back(t.wall_ms);
      cpu.push_back(t.cpu_ms);
    }
    const std::string& stage = s.stage;
    std::snprintf(line, sizeof line, "%-20s %-18s %6zu %10s %10s %10s %10s\n", s.interaction.c_str(), stage.c_str(),
                  s.samples.size(), fixed(median(wall), 2).c_str(), fixed(percentile(wall, 0.9), 2).c_str(),
                  fixed(median(cpu), 2).c_str(), fixed(percentile(cpu, 0.9), 2).c_str());
    out << line;
  }
  for (const auto& [interaction, counts] : report.ik_solved_cached)
    out << interaction << ": IK arms solved " << counts[0] << ", from the IK cache " << counts[1] << "\n";
  for (const auto& [interaction, counts] : report.icp_refined_reused)
    out << interaction << ": refinements ICP ran " << counts[0] << ", answered from a kept one " << counts[1] << "\n";
  return out.str();
}

}  // namespace pbd::bench
