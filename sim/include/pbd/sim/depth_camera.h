// pbd/sim/depth_camera.h -- a simulated Kinect v1 looking at primitive objects on a table.
//
// Ray casting is exact (analytic intersections with boxes, cylinders, cups, bowls and
// a table); the noise is a published model of the real sensor:
//   - axial (depth) noise, Nguyen, Izadi & Lovell, "Modeling Kinect Sensor Noise for
//     Improved 3D Reconstruction and Tracking", 3DIMPVT 2012, eq. 2-3:
//       sigma_z(z, theta) = 0.0012 + 0.0019 (z - 0.4)^2
//                         + 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2   [m]
//     (the last term only matters near grazing incidence theta -> 90 deg);
//   - lateral noise, same paper, eq. 1: sigma_L = 0.8 + 0.035 theta / (pi/2 - theta)
//     pixels: the depth a pixel reports is sampled at a Gaussian-shifted location;
//   - disparity quantization: Kinect v1 measures disparity in 1/8 pixel steps with an
//     IR focal length of ~580 px and a 7.5 cm baseline (Khoshelham & Elberink,
//     "Accuracy and Resolution of Kinect Depth Data", Sensors 2012), so
//     z = f b / d with d quantized to 1/8 px (a 2.9 mm step at 1 m);
//   - dropped returns: none beyond `max_incidence_deg`, and a linearly rising chance of
//     dropout from `dropout_start_deg` (speckle is not seen at grazing angles), and no
//     return outside the sensor's range [0.5, 4.5] m.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pbd/core/se3.h"

namespace pbd::sim {

// kBin: an open box (a floor and four walls of thickness `wall`), the box blocks drop into.
enum class Shape { kBox, kCylinder, kCup, kBowl, kBin };
const char* toString(Shape shape);

// One rigid object. Its frame: origin at the centre of its bounding box, z up (the
// object rests on its bottom face), x along `size.x()`.
struct SceneObject {
  std::string id;    // unique in a scene, stable across views of one arrangement set
  std::string kind;  // "sponge", "cup", ... (catalogue name)
  Shape shape = Shape::kBox;
  // Box / bin: extents x, y, z. Cylinder / cup / bowl: (2r, 2r, height).
  Eigen::Vector3d size = Eigen::Vector3d(0.1, 0.1, 0.1);
  // Wall thickness of cups, bowls and bins (m).
  double wall = 0.004;
  Pose pose = Pose::Identity();  // in base_link
  // An optional handle outside the body (a pan lid's knob): a box of `handle_size`
  // centred at `handle_offset` in the object's frame; zero size = none. The body alone
  // is the object's bounding box for resting and pushing; cameras see both, and a
  // gripper may grasp the object by either.
  Eigen::Vector3d handle_size = Eigen::Vector3d::Zero();
  Eigen::Vector3d handle_offset = Eigen::Vector3d::Zero();
  bool hasHandle() const { return handle_size.minCoeff() > 0.0; }
  // Rotational symmetry about z, as the number of equivalent yaws: 0 = continuous
  // (cylinders, cups, bowls), 2 = rectangular box or bin, 4 = square footprint.
  int yawSymmetry() const;
};

struct Table {
  Pose pose = Pose::Identity();  // centre of the top surface, z up, in base_link
  Eigen::Vector2d size = Eigen::Vector2d(0.8, 1.2);
  double thickness = 0.03;
};

struct Scene {
  Table table;
  std::vector<SceneObject> objects;
  // The floor plane z = floor_z in base_link (the PR2's base frame is on the floor).
  bool floor = true;
  double floor_z = 0.0;
};

struct SimCamera {
  int width = 640, height = 480;
  // Kinect v1 RGB-registered depth as published by the ROS openni driver.
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
};

struct KinectNoise {
  bool enabled = true;
  double axial_a = 0.0012, axial_b = 0.0019, axial_z0 = 0.4;  // Nguyen et al. 2012
  double lateral_px = 0.8, lateral_theta = 0.035;             // Nguyen et al. 2012
  double ir_focal_px = 580.0, baseline_m = 0.075, disparity_step_px = 0.125;  // Khoshelham 2012
  double dropout_start_deg = 70.0, max_incidence_deg = 82.0;
  double min_range = 0.5, max_range = 4.5;

  // Artifacts of the structured-light principle, off by default (every generated set and
  // measurement before them was made without; `pbd benchmark tasks` turns them on):
  //   - projector shadow: the IR projector sits 7.5 cm from the IR camera (Khoshelham &
  //     Elberink 2012), so surfaces the camera sees but the projector does not (behind
  //     an object's edge, on the projector's side) get no dots and no depth (Zhang,
  //     "Microsoft Kinect Sensor and Its Effect", IEEE MultiMedia 19(2), 2012: "in the
  //     cast shadow of the projector (there are no IR dots)"). projector_offset is the
  //     projector in the rendered (RGB-registered) optical frame: 7.5 cm right of the IR
  //     camera, which is 3 cm left of the RGB camera (pr2_camera.h), so x = +0.045 m.
  //   - mixed pixels: at a depth edge the matching window covers both surfaces and the
  //     depth reported lies between them, points "flying" off the object's silhouette
  //     (Sarbolandi, Lefloch & Kolb, "Kinect range sensing: Structured-light versus
  //     Time-of-Flight Kinect", CVIU 139, 2015, which names these at depth
  //     discontinuities for both Kinects). An edge pixel is one whose exact depth differs
  //     from a 4-neighbour's by more than mixed_pixel_jump; with probability
  //     mixed_pixel_probability it reports z + w (z_neighbour - z), w uniform in [0, 1].
  //     The jump and the probability are pbd's choice (not from the source).
  bool projector_shadow = false;
  Eigen::Vector3d projector_offset = Eigen::Vector3d(0.045, 0.0, 0.0);
  bool mixed_pixels = false;
  double mixed_pixel_jump = 0.02;        // m. Default 2 cm.
  double mixed_pixel_probability = 0.5;  // Default 0.5.
};

struct DepthFrame {
  int width = 0, height = 0;
  // Organized, row-major, camera optical frame; NaN where there is no return.
  std::vector<Eigen::Vector3f> points;
  // Index into scene.objects of the surface each pixel saw, -1 table, -2 floor, -3 none.
  std::vector<int> hit;
  // The surface the reported depth is of, coded like `hit` (-3 where no depth is
  // reported): with noise the depth is sampled along a jittered ray, which near an edge
  // may meet another surface than the pixel's own. A generated cloud's exact per-point
  // label (pbd dataset segmentation).
  std::vector<int> measured_hit;
  // Pixels each object covers (before dropouts), the ground truth of visibility.
  std::vector<int> visible_pixels;
};

// Renders `scene` from the camera at T_base_camera (optical frame). Same inputs and
// seed: same frame, bit for bit.
DepthFrame renderDepth(const Scene& scene, const Pose& T_base_camera, const SimCamera& camera,
                       const KinectNoise& noise, std::uint64_t seed);

// A small deterministic generator (splitmix64), so generated sets do not depend on the
// standard library's distribution implementations.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  double uniform(double lo = 0.0, double hi = 1.0);
  double normal(double mean = 0.0, double sigma = 1.0);
  int integer(int lo, int hi);  // inclusive

 private:
  std::uint64_t state_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace pbd::sim
