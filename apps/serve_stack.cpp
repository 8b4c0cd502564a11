#include "serve_stack.h"

#include <cmath>
#include <exception>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/planning/robot_model.h"
#include "pbd/sim/sim_robot.h"
#include "serve_api.h"
#include "serve_temporary_world.h"

namespace pbd::serve {

bool ServeStackOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (library_path.empty()) return fail("no action library path given");
  if (!(real_time_factor >= 0.0) || !std::isfinite(real_time_factor)) return fail("real_time_factor must be >= 0");
  if (!(gripper_motion_time >= 0.0) || !std::isfinite(gripper_motion_time))
    return fail("gripper_motion_time must be >= 0");
  return true;
}

Status makeServeWorld(const std::string& scene, std::unique_ptr<WorldProvider>* out) {
  // TEMPORARY: until sim/world.h lands, the only world is the built-in tabletop.
  if (scene == "tabletop" || scene.empty()) {
    *out = std::make_unique<TemporaryTabletopWorld>();
    return Status::Ok();
  }
  return Status::Error("scene '" + scene +
                       "': this build has only the built-in scene 'tabletop' (scene files come with the simulated "
                       "world, sim/world.h)");
}

struct ServeStack::Impl {
  // Declaration order is destruction order reversed: the API goes first, the robot last.
  std::unique_ptr<sim::SimRobot> robot;
  planning::RobotModel model;
  std::unique_ptr<WorldProvider> world;
  std::unique_ptr<ActionLibrary> library;
  std::unique_ptr<KeyframeExecutor> executor;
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
}

ServeApi& ServeStack::api() { return *impl_->api; }
WorldProvider& ServeStack::world() { return *impl_->world; }

Status ServeStack::create(const ServeStackOptions& options, std::unique_ptr<ServeStack>* out) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error(why);
  auto impl = std::make_unique<Impl>();
  if (Status s = makeServeWorld(options.scene, &impl->world); !s) return s;
  sim::SimRobotOptions ro;
  ro.real_time_factor = options.real_time_factor;
  ro.gripper_motion_time = options.gripper_motion_time;
  if (Status s = sim::SimRobot::create(ro, &impl->robot); !s) return Status::Error("simulated PR2: " + s.message());
  if (Status s = planning::RobotModel::fromUrdfFile(ro.urdf_path, &impl->model); !s)
    return Status::Error("robot description " + ro.urdf_path + ": " + s.message());
  try {
    impl->library = std::make_unique<ActionLibrary>(ActionLibrary::open(options.library_path));
  } catch (const std::exception& e) {
    return Status::Error("action library " + options.library_path + ": " + e.what());
  }
  std::array<ArmKinematics, 2> arms;
  for (Arm arm : kArms) arms[static_cast<std::size_t>(arm)] = {&impl->robot->armChain(arm), impl->robot->torsoPose()};
  impl->executor = std::make_unique<KeyframeExecutor>(*impl->robot, arms, nullptr, ExecutorOptions{});
  impl->session = std::make_unique<Session>(*impl->robot, impl->world->landmarkSource(), *impl->executor, nullptr,
                                            *impl->library);
  impl->api = std::make_unique<ServeApi>(*impl->session, *impl->robot, *impl->executor, *impl->world, impl->model);
  out->reset(new ServeStack(std::move(impl)));
  return Status::Ok();
}

}  // namespace pbd::serve
