#include "mujoco_world/threads.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mujoco_world/model.h"

namespace pbd::sim::mujoco {
namespace {

// A free lid catches its thread only upright (its axis within this of the thread's).
constexpr double kThreadMaxTilt = 10.0 * M_PI / 180.0;

// Where object i's thread starts now, in base_link.
Pose threadStartNow(const Physics& p, std::size_t i) {
  return p.freePose(p.objects[p.objects[i].parent].qpos) * p.objects[i].thread_start;
}

}  // namespace

void catchThread(Physics& p, std::size_t i, double capture) {
  ObjectIds& ids = p.objects[i];
  const ObjectJoint& j = *p.world.objects[i].joint;
  const Pose local = threadStartNow(p, i).inverse() * p.freePose(ids.qpos);
  const double tilt = std::acos(std::clamp(local.linear()(2, 2), -1.0, 1.0));
  const double angle = 2.0 * M_PI * -local.translation().z() / j.pitch;
  if (local.translation().head<2>().norm() > capture || tilt > kThreadMaxTilt ||
      angle < j.range[0] || angle > j.range[1] + 2.0 * M_PI * capture / j.pitch)
    return;
  const double a = std::min(angle, j.range[1]);
  p.d->qpos[ids.joint_qpos] = a;
  p.d->qpos[ids.slide_qpos] = j.pitch * a / (2.0 * M_PI);
  p.d->qvel[ids.joint_dof] = 0.0;
  p.d->qvel[ids.slide_dof] = 0.0;
  // The nut's frame at `a` is the start moved in by the advance and turned by -a about z:
  // the lid's pose relative to it keeps only its turn about the axis.
  const Eigen::Vector3d x = local.linear().col(0);
  const double yaw = std::atan2(x.y(), x.x()) + a;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  mjtNum* e = p.m->eq_data + ids.weld * mjNEQDATA;
  for (int k = 0; k < 3; ++k) e[k] = 0.0;      // anchor
  for (int k = 3; k < 6; ++k) e[k] = 0.0;      // relpose: on the axis
  e[6] = q.w();
  e[7] = q.x();
  e[8] = q.y();
  e[9] = q.z();
  p.m->eq_active[ids.weld] = 1;
  ids.last_turn = a;
}

void updateThreads(Physics& p, double capture) {
  for (std::size_t i = 0; i < p.objects.size(); ++i) {
    ObjectIds& ids = p.objects[i];
    if (ids.weld < 0) continue;
    if (p.m->eq_active[ids.weld]) {
      const double a = p.d->qpos[ids.joint_qpos];
      ids.turned += a - ids.last_turn;
      ids.last_turn = a;
      if (a < p.world.objects[i].joint->range[0] - kThreadRelease) p.m->eq_active[ids.weld] = 0;
    } else {
      catchThread(p, i, capture);
    }
  }
}

void traceThreads(const Physics& p) {
  for (std::size_t i = 0; i < p.objects.size(); ++i) {
    const ObjectIds& ids = p.objects[i];
    if (ids.weld < 0) continue;
    const Pose start = threadStartNow(p, i);
    auto describe = [&](const Pose& pose) {
      const Pose l = start.inverse() * pose;
      const Eigen::Vector3d x = l.linear().col(0), z = l.linear().col(2);
      const double tilt = std::acos(std::clamp(z.z(), -1.0, 1.0)) * 180.0 / M_PI;
      char b[160];
      std::snprintf(b, sizeof(b), "(%.1f %.1f %.1f) yaw %.1f tilt %.1f", 1e3 * l.translation().x(),
                    1e3 * l.translation().y(), 1e3 * l.translation().z(), std::atan2(x.y(), x.x()) * 180.0 / M_PI,
                    tilt);
      return std::string(b);
    };
    Pose mocap = Pose::Identity();
    const int k = p.hands[0].mocap;
    mocap.translation() = Eigen::Vector3d(p.d->mocap_pos[3 * k], p.d->mocap_pos[3 * k + 1], p.d->mocap_pos[3 * k + 2]);
    mocap.linear() = Eigen::Quaterniond(p.d->mocap_quat[4 * k], p.d->mocap_quat[4 * k + 1], p.d->mocap_quat[4 * k + 2],
                                        p.d->mocap_quat[4 * k + 3])
                         .toRotationMatrix();
    // The tool's x points down the axis when turning a lid from above; its y (the
    // fingers' closing direction) gives the hand's yaw.
    auto handYaw = [&](const Pose& pose) {
      const Eigen::Vector3d y = (start.inverse() * pose).linear().col(1);
      return std::atan2(y.y(), y.x()) * 180.0 / M_PI;
    };
    const Pose hand = p.freePose(p.hands[0].qpos);
    const Pose parent = p.freePose(p.objects[ids.parent].qpos);
    const Eigen::Vector3d px = parent.linear().col(0);
    std::fprintf(stderr, "thread trace t %.2f %s: parent at (%.1f %.1f %.1f) mm yaw %.1f tilt %.1f\n", p.d->time,
                 p.world.objects[ids.parent].name().c_str(), 1e3 * parent.translation().x(),
                 1e3 * parent.translation().y(), 1e3 * parent.translation().z(),
                 std::atan2(px.y(), px.x()) * 180.0 / M_PI,
                 std::acos(std::clamp(parent.linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI);
    auto name = [&](mjtObj type, int id) {
      const char* n = mj_id2name(p.m, type, id);
      return n ? n : "unnamed";
    };
    for (int c = 0; c < p.d->ncon; ++c) {
      const mjContact& con = p.d->contact[c];
      const int b1 = p.m->geom_bodyid[con.geom1], b2 = p.m->geom_bodyid[con.geom2];
      const int pb = p.objects[ids.parent].body;
      if (b1 != pb && b2 != pb) continue;
      const int other = b1 == pb ? b2 : b1;
      mjtNum f[6];
      mj_contactForce(p.m, p.d, c, f);
      std::fprintf(stderr, "thread trace   %s contact with body %s (geom %s) depth %.2f mm normal %.2f N\n",
                   p.world.objects[ids.parent].name().c_str(), name(mjOBJ_BODY, other),
                   name(mjOBJ_GEOM, b1 == pb ? con.geom2 : con.geom1), -1e3 * con.dist, f[0]);
    }
    std::fprintf(stderr,
                 "thread trace t %.2f %s: %s turn %.1f deg turned %.1f | lid %s | r target %s hyaw %.1f | r hand %s "
                 "hyaw %.1f | opening %.1f mm\n",
                 p.d->time, p.world.objects[i].name().c_str(), p.m->eq_active[ids.weld] ? "on" : "off",
                 p.d->qpos[ids.joint_qpos] * 180.0 / M_PI, ids.turned * 180.0 / M_PI,
                 describe(p.freePose(ids.qpos)).c_str(), describe(mocap).c_str(), handYaw(mocap),
                 describe(hand).c_str(), handYaw(hand),
                 1e3 * (p.d->qpos[p.hands[0].finger_qpos[0]] + p.d->qpos[p.hands[0].finger_qpos[1]]));
  }
}

void moveFreeObject(Physics& p, std::size_t i, const Pose& pose) {
  mj_kinematics(p.m, p.d);
  const Pose change = pose * p.freePose(p.objects[i].qpos).inverse();
  p.setFreePose(p.objects[i].qpos, p.objects[i].dof, pose);
  for (std::size_t c = 0; c < p.objects.size(); ++c) {
    ObjectIds& ids = p.objects[c];
    if (ids.weld < 0) continue;
    if (c == i) p.m->eq_active[ids.weld] = 0;
    else if (ids.parent == i && p.m->eq_active[ids.weld])
      p.setFreePose(ids.qpos, ids.dof, change * p.freePose(ids.qpos));
  }
  mj_forward(p.m, p.d);
}

}  // namespace pbd::sim::mujoco
