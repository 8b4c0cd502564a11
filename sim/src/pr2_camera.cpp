#include "pbd/sim/pr2_camera.h"

#include <cmath>

namespace pbd::sim {

Pose pr2HeadKinectPose(const HeadState& h) {
  // Constants: see pr2_camera.h (pr2_kinect1.urdf).
  Pose T = makePose(-0.05, 0, 0.739675 + h.torso_lift);
  T = T * makePose(-0.01707, 0, 0.38145, 0, 0, h.pan);
  T = T * makePose(0.068, 0, 0, 0, h.tilt, 0);
  T = T * makePose(0.0232, 0, 0.0645);
  T = T * makePose(-0.138, 0, 0.091);
  T = T * makePose(-0.032267, 0.0125, 0.136453);
  T = T * makePose(0, -0.03, 0);
  T = T * makePose(0, 0, 0, -M_PI / 2, 0, -M_PI / 2);
  return T;
}

}  // namespace pbd::sim
