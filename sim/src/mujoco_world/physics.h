// The compiled MuJoCo model and its state: mjModel and mjData, the ids the model's names
// (model.h) resolve to, the world the model was built from, and what the physics says
// about poses and contacts. The pieces that act on it: the stepper (stepper.h), the grasp
// bookkeeping (grasps.h) and the threads (threads.h). Internal to pbd::sim; not
// thread-safe (MujocoWorld holds its mutex around every use).
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/sim/world.h"

namespace pbd::sim::mujoco {

// Ids of object i ("o<i>") in the current model.
struct ObjectIds {
  int body = -1;
  // The free joint's addresses; -1 for a hinged object (a body inside its parent's).
  int qpos = -1, dof = -1;
  std::vector<int> bottom_geoms;  // cups and bowls: the bottom disc ("inside" when resting on it)
  // Hinge: the hinge's addresses. Screw: the nut's turn (hinge) joint.
  int joint_qpos = -1, joint_dof = -1;
  // Screws: the nut's slide, the nut-lid weld, the parent's index, where the thread's
  // start is in the parent's frame (z along the axis, pointing out of the parent).
  int slide_qpos = -1, slide_dof = -1, weld = -1;
  std::size_t parent = 0;
  Pose thread_start = Pose::Identity();
  // The thread bookkeeping's (threads.h): the turn at the last step, the net turn since
  // the model was loaded.
  double last_turn = 0.0, turned = 0.0;
};

// Ids of a hand (arm tag t: "hand_t", "mocap_t", "lf_t", "rf_t") in the current model;
// the fingers indexed kLeftFinger, kRightFinger.
struct HandIds {
  int mocap = -1;  // mocap index
  int body = -1;
  int qpos = -1, dof = -1;
  std::array<int, 2> finger_body = {-1, -1};
  std::array<int, 2> finger_qpos = {-1, -1};
  std::array<int, 2> finger_dof = {-1, -1};
  std::array<int, 2> actuator = {-1, -1};
};

// Compiles MJCF `text` (MuJoCo reads it as an in-memory file; its warnings go to stderr).
// An error naming `scene` and MuJoCo's reason when MuJoCo rejects it; on success *out is
// the caller's to mj_deleteModel.
Status compileModel(const std::string& scene, const std::string& text, mjModel** out);

// Drops MuJoCo's phantom box-box contacts (physics.cpp) in every model of the process;
// idempotent.
void installPhantomFilter();

struct Physics {
  Physics() = default;
  ~Physics();
  Physics(const Physics&) = delete;
  Physics& operator=(const Physics&) = delete;

  // Compiles `model_xml` (built from `w` by buildModelXml); on success replaces the
  // model and data (the state is the model's initial one, a hinged object at the angle
  // `w` gives), looks the ids up and keeps `w` and the text. An error naming the scene
  // (nothing changed) when MuJoCo rejects the model.
  Status load(const World& w, const std::string& model_xml);

  // ---- poses (physics.cpp) ----
  // The pose in qpos at `qpos` (a free joint's position and quaternion).
  Pose freePose(int qpos) const;
  // Puts the free joint at `qpos`/`dof` at `p`, at rest.
  void setFreePose(int qpos, int dof, const Pose& p);
  // Object i's body frame (d->xpos, xquat: mj_kinematics after the last step).
  Pose bodyPose(std::size_t i) const;
  // Hand a's mocap body to `p`.
  void setMocap(std::size_t a, const Pose& p);
  // Arm link shape k's mocap body to `p`.
  void setArmLinkMocap(std::size_t k, const Pose& p);
  // The world's poses and joint states from the physics (runs mj_kinematics).
  void syncPoses();

  // ---- contacts and motion (contacts.cpp) ----
  // Which hand part a body is: {arm, part} with part 0 = palm, 1 = l finger, 2 = r finger.
  std::optional<std::pair<std::size_t, int>> handPart(int body) const;
  // The arm link whose shape's body `body` is: its arm and its URDF name
  // ("r_forearm_link").
  struct ArmLink {
    std::size_t arm = 0;
    std::string link;
  };
  std::optional<ArmLink> armLinkOf(int body) const;
  // The object whose body `body` is.
  std::optional<std::size_t> objectOf(int body) const;
  // The objects each finger of hand `a` touches (a contact each, so repeats).
  std::array<std::vector<std::size_t>, 2> fingerContacts(std::size_t a) const;
  // Body speed in base_link, m/s and rad/s. Free or hinged alike.
  double speed(std::size_t object) const;
  double angularSpeed(std::size_t object) const;
  // An object at rest: under 5 mm/s and 0.05 rad/s.
  bool rests(std::size_t object) const;
  // What `object` rests on: the contact partner (not a hand) with the largest normal
  // force: "table", "floor", an object's id, "inside <container id>", or "nothing
  // (still moving)".
  std::string restingOn(std::size_t object) const;

  mjModel* m = nullptr;
  mjData* d = nullptr;
  // The world the model was built from (poses as of the last syncPoses) and its text.
  World world;
  std::string xml;
  std::vector<ObjectIds> objects;  // parallel to world.objects
  std::map<int, std::size_t> object_of_body;
  int table_geom = -1, floor_geom = -1;
  std::array<HandIds, 2> hands;
  // Arm link shape k ("arm<k>", model.h): its mocap index; and each such body's link name.
  std::vector<int> arm_mocap;
  std::map<int, ArmLink> arm_link_of_body;

 private:
  void lookUpIds();
  void lookUpArmLinks();
  void freeModel();
};

}  // namespace pbd::sim::mujoco
