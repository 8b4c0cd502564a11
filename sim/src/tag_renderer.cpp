// The simulated RGB-D camera for tags: ray casting by inverse mapping, supersampled.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "pbd/sim/tag_renderer.h"

namespace pbd::sim {
namespace {

// Separable Gaussian blur in place (edges clamped); returns the 1D kernel used.
std::vector<double> gaussianBlur(std::vector<double>* img, int w, int h, double sigma) {
  if (sigma <= 0.0) return {1.0};
  const int r = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  std::vector<double> k(2 * r + 1);
  double sum = 0.0;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : k) v /= sum;
  std::vector<double> tmp(img->size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0.0;
      for (int i = -r; i <= r; ++i) acc += k[i + r] * (*img)[static_cast<std::size_t>(y) * w + std::clamp(x + i, 0, w - 1)];
      tmp[static_cast<std::size_t>(y) * w + x] = acc;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0.0;
      for (int i = -r; i <= r; ++i) acc += k[i + r] * tmp[static_cast<std::size_t>(std::clamp(y + i, 0, h - 1)) * w + x];
      (*img)[static_cast<std::size_t>(y) * w + x] = acc;
    }
  return k;
}

struct PreparedTag {
  const SimTag* tag;
  TagPattern pattern;
  Eigen::Matrix3d R;  // camera_R_tag
  Eigen::Vector3d t;
  Eigen::Vector3d n;  // tag z in the camera frame
  double cell;        // cell edge, metres
  double half_pattern;
  double half_board;
};

}  // namespace

double kinectAxialSigma(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

std::vector<SimSurface> boxSurfaces(const Pose& camera_T_box, const Eigen::Vector3d& size, double level) {
  std::vector<SimSurface> faces;
  const Eigen::Vector3d half = 0.5 * size;
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {-1.0, 1.0}) {
      // Face frame: z along +-axis, x and y along the other two box axes.
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      Eigen::Matrix3d R;
      R.col(2) = sign * Eigen::Vector3d::Unit(axis);
      R.col(0) = Eigen::Vector3d::Unit(a1);
      R.col(1) = R.col(2).cross(R.col(0));
      Pose local = Pose::Identity();
      local.linear() = R;
      local.translation() = sign * half[axis] * Eigen::Vector3d::Unit(axis);
      SimSurface f;
      f.camera_T_surface = camera_T_box * local;
      f.half_x = half[a1];
      f.half_y = half[a2];
      f.level = level;
      faces.push_back(f);
    }
  return faces;
}

Status renderTags(const PinholeCamera& cam, const std::vector<SimTag>& tags, const TagRenderOptions& o,
                  std::uint64_t seed, RenderedFrame* frame) {
  SimScene scene;
  scene.tags = tags;
  return renderScene(cam, scene, o, seed, frame);
}

Status renderScene(const PinholeCamera& cam, const SimScene& scene, const TagRenderOptions& o, std::uint64_t seed,
                   RenderedFrame* frame) {
  const std::vector<SimTag>& tags = scene.tags;
  for (const auto& s : scene.surfaces)
    if (!(s.half_x > 0) || !(s.half_y > 0) || !isRigidTransform(s.camera_T_surface))
      return Status::Error("simulated surface: extents must be positive and its pose rigid");
  if (cam.width <= 0 || cam.height <= 0 || !(cam.fx > 0) || !(cam.fy > 0))
    return Status::Error("simulated camera: size and focal lengths must be positive");
  if (o.supersampling < 1 || o.supersampling > 16) return Status::Error("simulated camera: supersampling must be in [1, 16]");
  std::vector<PreparedTag> prepared;
  for (const auto& tag : tags) {
    PreparedTag p;
    p.tag = &tag;
    if (Status s = makeTagPattern(tag.family, tag.id, &p.pattern); !s) return s;
    if (!(tag.size_m > 0)) return Status::Error("simulated tag " + std::to_string(tag.id) + ": size must be positive");
    p.R = tag.camera_T_tag.linear();
    p.t = tag.camera_T_tag.translation();
    p.n = p.R.col(2);
    p.cell = tag.size_m / p.pattern.border_width;
    p.half_pattern = 0.5 * p.cell * p.pattern.total_width;
    p.half_board = p.half_pattern + std::max(0.0, tag.board_margin_m);
    prepared.push_back(std::move(p));
  }
  const int W = cam.width, H = cam.height, S = o.supersampling;
  const double background = scene.background_distance_m > 0.0 ? scene.background_distance_m : o.background_distance_m;
  RenderedFrame out;
  out.width = W;
  out.height = H;
  std::vector<double> lum(static_cast<std::size_t>(W) * H, 0.0);
  out.true_depth_m.assign(lum.size(), 0.0f);

  // Radiance along one ray and the z of its hit.
  auto shade = [&](const Eigen::Vector3d& d, double* z_hit) {
    double best_t = std::numeric_limits<double>::infinity();
    double value = 0.0;
    for (const auto& s : scene.surfaces) {
      const Eigen::Vector3d n = s.camera_T_surface.linear().col(2), c = s.camera_T_surface.translation();
      const double den = n.dot(d);
      if (std::abs(den) < 1e-12) continue;
      const double t = n.dot(c) / den;
      if (t <= 0.0 || t >= best_t) continue;
      const Eigen::Vector3d local = s.camera_T_surface.linear().transpose() * (d * t - c);
      if (std::abs(local.x()) > s.half_x || std::abs(local.y()) > s.half_y) continue;
      best_t = t;
      const double grain = s.texture * (0.6 * std::sin(40.0 * local.x() + 3.0 * std::sin(9.0 * local.y())) +
                                        0.4 * std::sin(17.0 * local.y() + 5.0 * local.x()));
      value = (s.level + grain) * (1.0 - o.shading + o.shading * std::abs(den) / d.norm());
    }
    // A tag printed on a surface lies in the surface's plane: it wins ties up to 0.1 mm
    // of depth along the ray (about the thickness of the paper it is printed on).
    const double surface_t = best_t;
    for (const auto& p : prepared) {
      const double den = p.n.dot(d);
      if (std::abs(den) < 1e-12) continue;
      const double t = p.n.dot(p.t) / den;
      const double limit = (best_t == surface_t) ? best_t + 1e-4 / d.norm() : best_t;
      if (t <= 0.0 || t >= limit) continue;
      const Eigen::Vector3d local = p.R.transpose() * (d * t - p.t);
      if (std::abs(local.x()) > p.half_board || std::abs(local.y()) > p.half_board) continue;
      best_t = t;
      double level = o.board_level;
      if (std::abs(local.x()) < p.half_pattern && std::abs(local.y()) < p.half_pattern) {
        // Cell column from the left, row from the top of the upright tag (tag y is up).
        const int col = std::clamp(static_cast<int>(std::floor((local.x() + p.half_pattern) / p.cell)), 0,
                                   p.pattern.total_width - 1);
        const int row = std::clamp(static_cast<int>(std::floor((p.half_pattern - local.y()) / p.cell)), 0,
                                   p.pattern.total_width - 1);
        level = p.pattern.isWhite(col, row) ? o.white_level : o.black_level;
      }
      const double cos_inc = std::abs(den) / d.norm();
      value = level * (1.0 - o.shading + o.shading * cos_inc);
    }
    if (!std::isfinite(best_t)) {
      // Background wall: a smooth low-contrast texture, so the detector sees more
      // than a uniform field (and no tag-like edges).
      best_t = background / d.z();
      const Eigen::Vector3d P = d * best_t;
      value = 105.0 + 20.0 * std::sin(7.0 * P.x()) * std::cos(5.0 * P.y()) + 10.0 * std::sin(23.0 * P.x() + 11.0 * P.y());
    }
    *z_hit = best_t * d.z();
    return value;
  };

  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double acc = 0.0, z = 0.0;
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          // Pixel (x, y) covers [x - 0.5, x + 0.5]: integer coordinates are pixel centres
          // (OpenCV's convention, the one the intrinsics use).
          const double u = x - 0.5 + (sx + 0.5) / S, v = y - 0.5 + (sy + 0.5) / S;
          acc += shade(Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0), &z);
        }
      lum[static_cast<std::size_t>(y) * W + x] = acc / (S * S);
      shade(Eigen::Vector3d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0), &z);
      out.true_depth_m[static_cast<std::size_t>(y) * W + x] = static_cast<float>(z);
    }

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  gaussianBlur(&lum, W, H, o.blur_sigma_px);
  out.grey.resize(lum.size());
  for (std::size_t i = 0; i < lum.size(); ++i)
    out.grey[i] = static_cast<std::uint8_t>(std::clamp(std::round(lum[i] + o.image_noise_sigma * normal(rng)), 0.0, 255.0));

  if (o.render_depth) {
    std::vector<double> noise(lum.size(), 0.0);
    if (o.depth_noise) {
      for (double& v : noise) v = normal(rng);
      const auto k = gaussianBlur(&noise, W, H, o.depth_noise_correlation_px);
      // Blurring white noise lowers its variance by (sum k_i^2)^2 in 2D: undo that so
      // each pixel keeps sigma(z) while neighbours become correlated.
      double k2 = 0.0;
      for (double v : k) k2 += v * v;
      for (double& v : noise) v /= k2;
    }
    const double fb = o.ir_focal_px * o.baseline_m;
    out.depth_m.resize(lum.size());
    for (std::size_t i = 0; i < lum.size(); ++i) {
      const double z0 = out.true_depth_m[i];
      if (z0 < o.depth_min_m || z0 > o.depth_max_m) {
        out.depth_m[i] = 0.0f;
        continue;
      }
      double z = z0 + (o.depth_noise ? kinectAxialSigma(z0) * noise[i] : 0.0);
      if (o.disparity_step_px > 0.0 && z > 0.0) {
        const double disparity = std::round(fb / z / o.disparity_step_px) * o.disparity_step_px;
        z = disparity > 0.0 ? fb / disparity : 0.0;
      }
      out.depth_m[i] = static_cast<float>(std::round(z * 1000.0) / 1000.0);  // whole millimetres, like the driver
    }
  }
  *frame = std::move(out);
  return Status::Ok();
}

}  // namespace pbd::sim
