#include "serve_stack.h"

#include <cmath>
#include <exception>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/robot_model.h"
#include "pbd/ros/config.h"
#include "pbd/sim/world.h"
#include "generalization.h"
#include "serve_api.h"
#include "serve_sim_world.h"
#include "sim_pipeline.h"
#if PBD_HAVE_ROS
#include "pbd/ros/action_markers.h"
#include "pbd/ros/ros_cloud_source.h"
#include "pbd/ros/ros_robot.h"
#endif

namespace pbd::serve {

namespace {

// The world of a real robot: what its head Kinect sees (RECORD OBJECT POSES, EXECUTE
// ACTION, /api/reachability) and nothing the page could move. The snapshot has no table
// and no objects: the GUI draws the perceived landmarks (state "world_landmarks") only.
class PerceivedWorld : public WorldProvider {
 public:
  explicit PerceivedWorld(LandmarkSource& source) : source_(source) {}
  std::string snapshotJson() const override { return R"({"frame":"base_link","table":null,"objects":[]})"; }
  Status moveObject(const std::string& name, const Pose&) override {
    return Status::Error("cannot move '" + name + "': " + rearrangeRefusal());
  }
  LandmarkSource& landmarkSource() override { return source_; }
  std::string rearrangeRefusal() const override {
    return "no simulated world with --robot ros (move the real objects by hand)";
  }

 private:
  LandmarkSource& source_;
};

SessionOptions sessionOptions(const ServeStackOptions& options) {
  SessionOptions o;
  o.microphone = options.microphone;
  return o;
}

}  // namespace

bool ServeStackOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (library_path.empty()) return fail("no action library path given");
  if (!(real_time_factor >= 0.0) || !std::isfinite(real_time_factor)) return fail("real_time_factor must be >= 0");
  if (!(gripper_motion_time >= 0.0) || !std::isfinite(gripper_motion_time))
    return fail("gripper_motion_time must be >= 0");
  if (robot != "sim" && robot != "ros") return fail("robot '" + robot + "' is not 'sim' or 'ros'");
  if (robot == "ros" && !PBD_HAVE_ROS)
    return fail("robot 'ros': this pbd was built without the ROS 1 bridge (PBD_WITH_ROS, see README)");
  if (!(ros_connect_timeout > 0.0) || !std::isfinite(ros_connect_timeout))
    return fail("ros_connect_timeout must be positive");
  return true;
}

std::string serveScenePath(const std::string& scene) {
  return scene.empty() || scene == "tabletop" ? sim::defaultScenePath() : scene;
}

struct ServeStack::Impl {
  // Declaration order is destruction order reversed: the API goes first, the robot last.
  std::string robot_kind;
  std::unique_ptr<apps::SimRig> rig;
#if PBD_HAVE_ROS
  std::unique_ptr<ros::RosRobot> ros_robot;
  std::unique_ptr<ros::RosVoice> ros_voice;
  std::unique_ptr<ros::RosCloudSource> ros_cloud;
  std::unique_ptr<ros::ActionMarkerPublisher> ros_markers;
#endif
  planning::RobotModel model;
  // robot "ros": the executor's arm chains (sim's come from its SimRobot) and the executor.
  std::array<planning::ChainModel, 2> ros_chains;
  std::unique_ptr<KeyframeExecutor> ros_executor;
  KeyframeExecutor* executor = nullptr;
  std::string scene_name, scene_path;
  std::unique_ptr<WorldProvider> world;
  std::unique_ptr<ActionLibrary> library;
  std::unique_ptr<Session> session;
  std::unique_ptr<ServeApi> api;
};

ServeStack::ServeStack(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ServeStack::~ServeStack() {
  if (!impl_) return;
  // A running execution ends first: its end is reported through the session to the
  // API's listener, which must still be there.
  if (impl_->executor) {
    impl_->executor->stop();
    impl_->executor->wait();
  }
  impl_->api.reset();
  impl_->session.reset();
}

ServeApi& ServeStack::api() { return *impl_->api; }
Session& ServeStack::session() { return *impl_->session; }
WorldProvider& ServeStack::world() { return *impl_->world; }
const std::string& ServeStack::robotKind() const { return impl_->robot_kind; }
const std::string& ServeStack::sceneName() const { return impl_->scene_name; }
const std::string& ServeStack::scenePath() const { return impl_->scene_path; }

Status ServeStack::createRos(const ServeStackOptions& options, Impl* impl) {
#if PBD_HAVE_ROS
  ros::RosRobotOptions ro;
  ro.master_uri = options.ros_master;
  ro.connect_timeout = options.ros_connect_timeout;
  // connect()'s messages name what did not answer (no master, a missing action server).
  if (Status s = ros::RosRobot::connect(ro, &impl->ros_robot); !s) return Status::Error("ROS robot: " + s.message());
  ros::RosCloudSourceOptions co;
  if (!options.ros_cloud_topic.empty()) co.topic = options.ros_cloud_topic;
  if (Status s = ros::RosCloudSource::create(co, &impl->ros_cloud); !s) return Status::Error("ROS head camera: " + s.message());
  impl->ros_voice = std::make_unique<ros::RosVoice>(impl->ros_robot.get());
  if (Status s = planning::RobotModel::fromUrdfFile(ro.urdf_path, &impl->model); !s)
    return Status::Error("robot description " + ro.urdf_path + ": " + s.message());
  // The executor's kinematics as sim's SimRig gives them (apps/sim_pipeline.cpp): each arm
  // from torso_lift_link to its wrist roll link, the torso where /joint_states has it at start-up
  // (pbd never moves the torso; a torso moved while serving would need a restart).
  planning::ChainModel torso;
  if (Status s = planning::ChainModel::extract(impl->model, "base_link", "torso_lift_link", &torso); !s)
    return Status::Error("robot description " + ro.urdf_path + ": " + s.message());
  planning::ChainData torso_data(torso);
  planning::forwardKinematics(torso, torso_data,
                              Eigen::VectorXd::Constant(torso.numJoints(), impl->ros_robot->torsoHeight()));
  std::array<ArmKinematics, 2> arms;
  for (Arm arm : kArms) {
    auto& chain = impl->ros_chains[static_cast<std::size_t>(arm)];
    const std::string tip = std::string(arm == Arm::kRight ? "r" : "l") + "_wrist_roll_link";
    if (Status s = planning::ChainModel::extract(impl->model, "torso_lift_link", tip, &chain); !s)
      return Status::Error("robot description " + ro.urdf_path + ": " + s.message());
    arms[static_cast<std::size_t>(arm)] = {&chain, torso_data.tip};
  }
  ExecutorOptions eo;
  eo.collision_aware = options.collision_check;
  impl->ros_executor = std::make_unique<KeyframeExecutor>(*impl->ros_robot, arms, nullptr, eo);
  impl->executor = impl->ros_executor.get();
  if (options.collision_check) {
    ExecutionWorld scene;
    scene.robot = &impl->model;
    scene.joint_positions = {{"torso_lift_joint", impl->ros_robot->torsoHeight()}};
    if (Status s = impl->ros_executor->setWorld(std::move(scene)); !s) return Status::Error("collision scene: " + s.message());
  }
  impl->world = std::make_unique<PerceivedWorld>(*impl->ros_cloud);
  try {
    impl->library = std::make_unique<ActionLibrary>(ActionLibrary::open(options.library_path));
  } catch (const std::exception& e) {
    return Status::Error("action library " + options.library_path + ": " + e.what());
  }
  impl->session = std::make_unique<Session>(*impl->ros_robot, impl->world->landmarkSource(), *impl->executor,
                                            impl->ros_voice.get(), *impl->library, sessionOptions(options));
  // For RViz users: the action visualization as a MarkerArray and the landmarks on tf,
  // refreshed after every answer of the session (as the GUI's "state" event).
  if (Status s = ros::ActionMarkerPublisher::create({}, &impl->ros_markers); !s)
    return Status::Error("ROS action markers: " + s.message());
  {
    ros::ActionMarkerPublisher* markers = impl->ros_markers.get();
    Session* session = impl->session.get();
    auto show = [markers, session] {
      const SessionSnapshot snap = session->snapshot();
      markers->publish(snap.current_action ? &*snap.current_action : nullptr, snap.world_landmarks);
    };
    show();
    impl->session->addListener([show](const SessionEvent&) { show(); });
  }
  ServeRobot robot;
  ros::RosRobot* ros_robot = impl->ros_robot.get();
  robot.robot = ros_robot;
  robot.torso_height = [ros_robot] { return ros_robot->torsoHeight(); };
  robot.no_move_by_hand_reason =
      "the arms of the real PR2 are moved by hand: say release the arm and move it (--robot ros)";
  impl->api = std::make_unique<ServeApi>(*impl->session, std::move(robot), *impl->executor, *impl->world, impl->model);
  return Status::Ok();
#else
  (void)impl;
  return Status::Error("robot '" + options.robot + "': this pbd was built without the ROS 1 bridge");
#endif
}

Status ServeStack::create(const ServeStackOptions& options, std::unique_ptr<ServeStack>* out) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error(why);
  auto impl = std::make_unique<Impl>();
  impl->robot_kind = options.robot;
  if (options.robot == "ros") {
    if (Status s = createRos(options, impl.get()); !s) return s;
    out->reset(new ServeStack(std::move(impl)));
    return Status::Ok();
  }
  impl->scene_path = serveScenePath(options.scene);
  sim::World world;
  // loadWorld's messages name the file and the field.
  if (Status s = sim::loadWorld(impl->scene_path, &world); !s) return Status::Error("scene: " + s.message());
  impl->scene_name = world.name;
  apps::SimRigOptions ro;
  ro.robot.real_time_factor = options.real_time_factor;
  ro.robot.gripper_motion_time = options.gripper_motion_time;
  ro.camera_noise = options.camera_noise;
  ro.executor.collision_aware = options.collision_check;
  // The previews after each edit refine the same views again (apps/serve_preview.h): they
  // are answered from the kept refinements (execution/refinement_reuse.h).
  ro.reuse_refinements = true;
  if (Status s = apps::SimRig::create(world, ro, &impl->rig); !s) return Status::Error("simulated PR2: " + s.message());
  if (Status s = planning::RobotModel::fromUrdfFile(ro.robot.urdf_path, &impl->model); !s)
    return Status::Error("robot description " + ro.robot.urdf_path + ": " + s.message());
  impl->world = std::make_unique<SimServeWorld>(*impl->rig);
  impl->executor = &impl->rig->executor();
  try {
    impl->library = std::make_unique<ActionLibrary>(ActionLibrary::open(options.library_path));
  } catch (const std::exception& e) {
    return Status::Error("action library " + options.library_path + ": " + e.what());
  }
  impl->session = std::make_unique<Session>(impl->rig->robot(), impl->world->landmarkSource(), impl->rig->executor(),
                                            options.voice, *impl->library, sessionOptions(options));
  ServeRobot robot;
  sim::SimRobot* sim_robot = &impl->rig->robot();
  robot.robot = sim_robot;
  robot.torso_height = [sim_robot] { return sim_robot->options().torso_height; };
  robot.move_arm_by_hand = [sim_robot](Arm arm, const Eigen::VectorXd& q) { return sim_robot->moveArmByHand(arm, q); };
  impl->api = std::make_unique<ServeApi>(*impl->session, std::move(robot), impl->rig->executor(), *impl->world,
                                         impl->model);
  // The check runs in rigs of its own, as fast as they go, from the world as it is now.
  apps::SimRig* rig = impl->rig.get();
  impl->api->setGeneralizationRunner([rig, ro](const Action& action, int situations,
                                               const std::function<void(const std::string&)>& on_situation,
                                               std::string* report) {
    apps::GeneralizationOptions o;
    o.situations = situations;
    o.rig = ro;
    o.rig.robot.real_time_factor = 0.0;
    o.rig.robot.gripper_motion_time = 0.0;
    apps::GeneralizationReport r;
    const Status s = apps::checkGeneralization(action, rig->world().world(), o, [&](const apps::SituationResult& one) {
      on_situation(apps::situationJson(one));
    }, &r);
    if (s) *report = apps::reportJson(r, o);
    return s;
  });
  out->reset(new ServeStack(std::move(impl)));
  return Status::Ok();
}

}  // namespace pbd::serve
