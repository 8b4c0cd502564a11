// pbd/sim/tag_renderer.h -- a simulated RGB-D camera that sees AprilTag fiducials.
//
// Tags are rendered from their family's code table as libapriltag ships it (the bit
// patterns are generated here, never read from image files), on a flat board at a
// known pose in front of a textured background, or printed on the flat surfaces of a
// scene (a table top, the faces of boxes standing on it: SimScene). The grey image is rendered by
// inverse mapping (one ray per sub-sample, `supersampling`^2 per pixel, box-filtered:
// anti-aliasing), then blurred (optics) and given additive Gaussian noise (sensor).
// The depth image follows Kinect v1: axial noise sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m
// (Nguyen, Izadi & Lovell, "Modeling Kinect Sensor Noise for Improved 3D
// Reconstruction and Tracking", 3DIMPVT 2012), spatially correlated over a few pixels
// (the sensor matches speckle patches, so neighbouring pixels share errors), then the
// disparity is quantized to 1/8 pixel with a 7.5 cm baseline and a 580 px IR focal
// length (Khoshelham & Elberink, Sensors 2012), and stored in whole millimetres.
// The two noise terms overlap somewhat (Nguyen's sigma was measured on quantized
// output): the model errs on the noisy side.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pbd/core/camera.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd::sim {

// The camera the renderer images through (core/camera.h; distortion is not rendered).
using PinholeCamera = ::pbd::CameraIntrinsics;

// The cells of one tag: total_width x total_width, row-major from the top-left of the
// upright tag, 1 = white. The black-bordered square spans border_width cells centred
// in the pattern (AprilTag's width_at_border; the tag "size" is that square's edge).
struct TagPattern {
  std::string family;
  int id = 0;
  int total_width = 0;
  int border_width = 0;
  std::vector<std::uint8_t> white;
  bool isWhite(int col, int row) const { return white[static_cast<std::size_t>(row) * total_width + col] != 0; }
};

// Builds the pattern from libapriltag's code table (codes, bit_x, bit_y of the
// family). Families with a white quiet border only (tag36h11, tag25h9, tag16h5);
// errors name unknown families and ids out of range.
Status makeTagPattern(const std::string& family, int id, TagPattern* pattern);
// Number of ids in a family (0 when unknown).
int tagFamilySize(const std::string& family);

struct SimTag {
  std::string family = "tag36h11";
  int id = 0;
  double size_m = 0.10;  // edge of the black border square
  // The tag frame (markers.h: origin at the centre, x right, y up, z out of the face)
  // in the camera's optical frame (x right, y down, z forward).
  Pose camera_T_tag = Pose::Identity();
  // The board the tag is stuck on extends this far beyond the tag's quiet zone.
  double board_margin_m = 0.05;
};

// A flat rectangle of the scene (a table top, one face of a box) that tags can be
// stuck on: origin at its centre, z its outward normal, extent +-half_x, +-half_y.
struct SimSurface {
  Pose camera_T_surface = Pose::Identity();
  double half_x = 0.5;
  double half_y = 0.5;
  double level = 150.0;   // grey level seen head-on
  double texture = 0.0;   // amplitude (grey levels) of a smooth grain, so a table is not a flat field
};

// The six faces of a box (outward normals), `camera_T_box` at the box's centre, box
// axes along its edges, `size` = edge lengths along x, y, z.
std::vector<SimSurface> boxSurfaces(const Pose& camera_T_box, const Eigen::Vector3d& size, double level);

// Tags and the surfaces they (may) lie on. A tag with board_margin_m = 0 has no board of
// its own: it is printed on whatever surface it lies on (a surface at the same depth
// within 0.1 mm behind the tag never hides it).
struct SimScene {
  std::vector<SimTag> tags;
  std::vector<SimSurface> surfaces;
  // Distance of the textured wall behind everything; <= 0: TagRenderOptions'.
  double background_distance_m = -1.0;
};

struct TagRenderOptions {
  int supersampling = 4;           // sub-samples per pixel and axis
  double black_level = 35.0;       // grey level of a black cell seen head-on
  double white_level = 220.0;      // grey level of a white cell seen head-on
  double board_level = 140.0;      // the board around the tag
  double background_distance_m = 3.0;  // a textured wall facing the camera
  // Light at the camera: brightness = level * (1 - shading + shading * cos(incidence)).
  double shading = 0.3;
  double blur_sigma_px = 0.8;      // Gaussian optical blur
  double image_noise_sigma = 2.5;  // grey levels, additive Gaussian
  bool render_depth = true;
  bool depth_noise = true;
  double depth_min_m = 0.4;   // no return nearer or farther than this (Kinect v1 range)
  double depth_max_m = 4.0;
  double depth_noise_correlation_px = 1.5;  // Gaussian correlation length of the depth noise
  double disparity_step_px = 0.125;         // 1/8 px disparity quantization
  double baseline_m = 0.075;
  double ir_focal_px = 580.0;
};

struct RenderedFrame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> grey;   // width * height
  std::vector<float> depth_m;       // width * height, 0 = no return; noisy
  std::vector<float> true_depth_m;  // noise-free z of the pixel-centre ray
};

// Renders the tags (each with its board) in front of the background. `seed` drives
// all noise: the same inputs give the same frame.
Status renderTags(const PinholeCamera& camera, const std::vector<SimTag>& tags, const TagRenderOptions& options,
                  std::uint64_t seed, RenderedFrame* frame);

// The same for a scene with surfaces (tags on a table or on objects).
Status renderScene(const PinholeCamera& camera, const SimScene& scene, const TagRenderOptions& options,
                   std::uint64_t seed, RenderedFrame* frame);

// The Kinect v1 axial noise standard deviation at depth z (Nguyen et al. 2012), metres.
double kinectAxialSigma(double z);

}  // namespace pbd::sim
