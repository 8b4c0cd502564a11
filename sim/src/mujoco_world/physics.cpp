#include "mujoco_world/physics.h"

#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>

#include "mujoco_world/model.h"

namespace pbd::sim::mujoco {
namespace {

// MuJoCo's default warning handler prints to stdout and appends to MUJOCO_LOG.TXT in the working
// directory; on stdout it corrupted `pbd benchmark tasks --json` (an unstable step's "Nan, Inf or
// huge value in QACC" in the middle of the JSON). Warnings go to stderr, beside the progress.
void warnOnStderr(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

// MuJoCo's box-box collider sometimes adds a phantom contact as deep as a box is wide
// for faces resting flush (seen here at creation: a 5 mm bottom plate on the table top
// reported at -0.296 m, flinging a bowl off the table; reported upstream as
// google-deepmind/mujoco#3476 for 3.x). Real penetrations stay below a few mm with our
// stiff contacts, so contacts deeper than kPhantomDepth are dropped. The collision table
// is process-wide: installed once, it applies to every MuJoCo model in the process.
constexpr mjtNum kPhantomDepth = 0.02;
mjfCollision g_box_box = nullptr;

int boxBoxWithoutPhantoms(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2, mjtNum margin) {
  const int n = g_box_box(m, d, con, g1, g2, margin);
  int kept = 0;
  for (int i = 0; i < n; ++i)
    if (con[i].dist > -kPhantomDepth) con[kept++] = con[i];
  return kept;
}

}  // namespace

Status compileModel(const std::string& scene, const std::string& text, mjModel** out) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "pbd_world.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(text.size())) != 0)
    return Status::Error("MuJoCo: cannot make the in-memory model file");
  const int idx = mj_findFileVFS(vfs.get(), file);
  std::memcpy(vfs->filedata[idx], text.data(), text.size());
  char error[1000] = "";
  mju_user_warning = warnOnStderr;
  *out = mj_loadXML(file, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!*out) return Status::Error("scene '" + scene + "': MuJoCo rejected the model: " + error);
  return Status::Ok();
}

void installPhantomFilter() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_box_box = mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_BOX];
    mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_BOX] = boxBoxWithoutPhantoms;
  });
}

Physics::~Physics() { freeModel(); }

void Physics::freeModel() {
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
  d = nullptr;
  m = nullptr;
}

Status Physics::load(const World& w, const std::string& model_xml) {
  mjModel* model = nullptr;
  if (Status s = compileModel(w.name, model_xml, &model); !s) return s;
  freeModel();
  m = model;
  d = mj_makeData(m);
  xml = model_xml;
  world = w;
  lookUpIds();
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    const auto& joint = w.objects[i].joint;
    if (joint && joint->type == ObjectJoint::Type::kHinge) d->qpos[objects[i].joint_qpos] = joint->at;
  }
  return Status::Ok();
}

void Physics::lookUpIds() {
  objects.assign(world.objects.size(), {});
  object_of_body.clear();
  for (std::size_t i = 0; i < world.objects.size(); ++i) {
    const std::string name = objectName(i);
    ObjectIds& ids = objects[i];
    ids.body = mj_name2id(m, mjOBJ_BODY, name.c_str());
    const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (m->jnt_type[j] == mjJNT_FREE) {
      ids.qpos = m->jnt_qposadr[j];
      ids.dof = m->jnt_dofadr[j];
    } else {
      ids.joint_qpos = m->jnt_qposadr[j];
      ids.joint_dof = m->jnt_dofadr[j];
    }
    if (const auto& joint = world.objects[i].joint; joint && joint->type == ObjectJoint::Type::kScrew) {
      const int turn = mj_name2id(m, mjOBJ_JOINT, (name + ":turn").c_str());
      const int slide = mj_name2id(m, mjOBJ_JOINT, (name + ":advance").c_str());
      ids.joint_qpos = m->jnt_qposadr[turn];
      ids.joint_dof = m->jnt_dofadr[turn];
      ids.slide_qpos = m->jnt_qposadr[slide];
      ids.slide_dof = m->jnt_dofadr[slide];
      ids.weld = mj_name2id(m, mjOBJ_EQUALITY, (name + ":on").c_str());
      ids.thread_start = threadStart(*joint);
      ids.parent = objectIndex(world, joint->parent);
    }
    for (int k = 0; k < 6; ++k) {
      const std::string g = name + ":bottom" + (k == 0 ? "" : "#" + std::to_string(k));
      const int id = mj_name2id(m, mjOBJ_GEOM, g.c_str());
      if (id >= 0) ids.bottom_geoms.push_back(id);
    }
    object_of_body[ids.body] = i;
  }
  table_geom = mj_name2id(m, mjOBJ_GEOM, "table");
  floor_geom = mj_name2id(m, mjOBJ_GEOM, "floor");
  for (std::size_t a = 0; a < 2; ++a) {
    const std::string t = kArmTag[a];
    HandIds& h = hands[a];
    h.mocap = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, ("mocap_" + t).c_str())];
    h.body = mj_name2id(m, mjOBJ_BODY, ("hand_" + t).c_str());
    const int hj = mj_name2id(m, mjOBJ_JOINT, ("hand_" + t).c_str());
    h.qpos = m->jnt_qposadr[hj];
    h.dof = m->jnt_dofadr[hj];
    for (std::size_t f = 0; f < 2; ++f) {
      const std::string fname = std::string(f == kLeftFinger ? "lf_" : "rf_") + t;
      h.finger_body[f] = mj_name2id(m, mjOBJ_BODY, fname.c_str());
      const int fj = mj_name2id(m, mjOBJ_JOINT, fname.c_str());
      h.finger_qpos[f] = m->jnt_qposadr[fj];
      h.finger_dof[f] = m->jnt_dofadr[fj];
      h.actuator[f] = mj_name2id(m, mjOBJ_ACTUATOR, fname.c_str());
    }
  }
  lookUpArmLinks();
}

void Physics::lookUpArmLinks() {
  arm_mocap.clear();
  arm_link_of_body.clear();
  for (std::size_t k = 0;; ++k) {
    const int body = mj_name2id(m, mjOBJ_BODY, armLinkName(k).c_str());
    if (body < 0) break;
    arm_mocap.push_back(m->body_mocapid[body]);
    // The geom "arm<k>:<arm tag>:<link>" (model.h).
    const std::string geom = mj_id2name(m, mjOBJ_GEOM, m->body_geomadr[body]);
    const std::size_t tag = geom.find(':') + 1, link = geom.find(':', tag) + 1;
    arm_link_of_body[body] = {geom.compare(tag, link - 1 - tag, kArmTag[0]) == 0 ? 0u : 1u, geom.substr(link)};
  }
}

namespace {

void setMocapPose(mjData* d, int k, const Pose& p) {
  const Eigen::Vector3d t = p.translation();
  const Eigen::Quaterniond q(p.linear());
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * k + i] = t[i];
  d->mocap_quat[4 * k + 0] = q.w();
  d->mocap_quat[4 * k + 1] = q.x();
  d->mocap_quat[4 * k + 2] = q.y();
  d->mocap_quat[4 * k + 3] = q.z();
}

}  // namespace

void Physics::setMocap(std::size_t a, const Pose& p) { setMocapPose(d, hands[a].mocap, p); }
void Physics::setArmLinkMocap(std::size_t k, const Pose& p) { setMocapPose(d, arm_mocap[k], p); }

Pose Physics::freePose(int qpos) const {
  const mjtNum* q = d->qpos + qpos;
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
  p.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  return p;
}

void Physics::setFreePose(int qpos, int dof, const Pose& p) {
  mjtNum* q = d->qpos + qpos;
  const Eigen::Quaterniond r(p.linear());
  for (int i = 0; i < 3; ++i) q[i] = p.translation()[i];
  q[3] = r.w();
  q[4] = r.x();
  q[5] = r.y();
  q[6] = r.z();
  for (int i = 0; i < 6; ++i) d->qvel[dof + i] = 0.0;
}

Pose Physics::bodyPose(std::size_t i) const {
  const int b = objects[i].body;
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  p.linear() = Eigen::Quaterniond(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3])
                   .normalized()
                   .toRotationMatrix();
  return p;
}

void Physics::syncPoses() {
  mj_kinematics(m, d);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    WorldObject& o = world.objects[i];
    o.body.pose = bodyPose(i);
    if (!o.joint) continue;
    JointState js;
    js.position = d->qpos[objects[i].joint_qpos];
    if (objects[i].weld >= 0) {
      js.engaged = m->eq_active[objects[i].weld] != 0;
      js.turned = objects[i].turned;
    }
    o.joint_state = js;
  }
}

}  // namespace pbd::sim::mujoco
