// Analytic ray casting of the primitive scene + the Kinect v1 noise model (depth_camera.h).
#include "pbd/sim/depth_camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pbd::sim {
namespace {

constexpr double kEps = 1e-9;

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  // local-frame surface normal (any orientation)
  bool valid() const { return std::isfinite(t); }
  void offer(double tt, const Eigen::Vector3d& nn) {
    if (tt > kEps && tt < t) t = tt, n = nn;
  }
};

// Plane z = h, accepted where `inside(x, y)`.
template <class F>
void hitZPlane(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double h, F inside, Hit* hit) {
  if (std::abs(d.z()) < kEps) return;
  const double t = (h - o.z()) / d.z();
  if (t <= kEps || t >= hit->t) return;
  const Eigen::Vector3d p = o + t * d;
  if (inside(p.x(), p.y())) hit->offer(t, Eigen::Vector3d::UnitZ());
}

void hitBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& half, Hit* hit) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  int axis0 = 0, axis1 = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < kEps) {
      if (o[a] < -half[a] || o[a] > half[a]) return;
      continue;
    }
    double ta = (-half[a] - o[a]) / d[a], tb = (half[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, axis0 = a;
    if (tb < t1) t1 = tb, axis1 = a;
  }
  if (t0 > t1) return;
  if (t0 > kEps) hit->offer(t0, Eigen::Vector3d::Unit(axis0));
  else if (t1 > kEps) hit->offer(t1, Eigen::Vector3d::Unit(axis1));
}

// Infinite cylinder x^2 + y^2 = r^2, hits with z in [zlo, zhi].
void hitCylinderSide(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double zlo, double zhi, Hit* hit) {
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a < kEps) return;
  const double b = 2 * (o.x() * d.x() + o.y() * d.y());
  const double c = o.x() * o.x() + o.y() * o.y() - r * r;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return;
  const double s = std::sqrt(disc);
  for (double t : {(-b - s) / (2 * a), (-b + s) / (2 * a)}) {
    const double z = o.z() + t * d.z();
    if (t > kEps && z >= zlo && z <= zhi) {
      const Eigen::Vector3d p = o + t * d;
      hit->offer(t, Eigen::Vector3d(p.x(), p.y(), 0).normalized());
    }
  }
}

// Sphere of radius r centred at (0, 0, cz), hits with z in [zlo, zhi].
void hitSphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double cz, double zlo, double zhi,
               Hit* hit) {
  const Eigen::Vector3d oc = o - Eigen::Vector3d(0, 0, cz);
  const double a = d.squaredNorm(), b = 2 * oc.dot(d), c = oc.squaredNorm() - r * r;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return;
  const double s = std::sqrt(disc);
  for (double t : {(-b - s) / (2 * a), (-b + s) / (2 * a)}) {
    const Eigen::Vector3d p = o + t * d;
    if (t > kEps && p.z() >= zlo && p.z() <= zhi) hit->offer(t, (p - Eigen::Vector3d(0, 0, cz)).normalized());
  }
}

Hit castObject(const SceneObject& obj, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  Hit hit;
  const double hz = 0.5 * obj.size.z();
  const double r = 0.5 * obj.size.x();
  switch (obj.shape) {
    case Shape::kBox: hitBox(o, d, 0.5 * obj.size, &hit); break;
    case Shape::kCylinder:
      hitCylinderSide(o, d, r, -hz, hz, &hit);
      for (double z : {-hz, hz}) hitZPlane(o, d, z, [&](double x, double y) { return x * x + y * y <= r * r; }, &hit);
      break;
    case Shape::kCup: {
      const double ri = r - obj.wall, zb = -hz + obj.wall;
      hitCylinderSide(o, d, r, -hz, hz, &hit);
      hitCylinderSide(o, d, ri, zb, hz, &hit);
      hitZPlane(o, d, hz, [&](double x, double y) { const double q = x * x + y * y; return q <= r * r && q >= ri * ri; }, &hit);
      hitZPlane(o, d, zb, [&](double x, double y) { return x * x + y * y <= ri * ri; }, &hit);
      hitZPlane(o, d, -hz, [&](double x, double y) { return x * x + y * y <= r * r; }, &hit);
      break;
    }
    case Shape::kBowl: {
      // A spherical cap: the sphere through the bottom point and the rim circle.
      const double h = obj.size.z();
      const double R = (r * r + h * h) / (2 * h);
      const double cz = -hz + R;
      const double Ri = R - obj.wall;
      hitSphere(o, d, R, cz, -hz, hz, &hit);
      hitSphere(o, d, Ri, cz, -hz + obj.wall, hz, &hit);
      const double rim_in2 = Ri * Ri - (hz - cz) * (hz - cz);
      hitZPlane(o, d, hz, [&](double x, double y) { const double q = x * x + y * y; return q <= r * r && q >= rim_in2; }, &hit);
      break;
    }
    case Shape::kBin: {
      // The union of five boxes: the floor and the four walls.
      const Eigen::Vector3d h = 0.5 * obj.size;
      const double w = std::min(obj.wall, std::min(h.x(), h.y()));
      hitBox(o - Eigen::Vector3d(0, 0, -hz + 0.5 * w), d, Eigen::Vector3d(h.x(), h.y(), 0.5 * w), &hit);
      for (double s : {-1.0, 1.0}) {
        hitBox(o - Eigen::Vector3d(s * (h.x() - 0.5 * w), 0, 0), d, Eigen::Vector3d(0.5 * w, h.y(), hz), &hit);
        hitBox(o - Eigen::Vector3d(0, s * (h.y() - 0.5 * w), 0), d, Eigen::Vector3d(h.x(), 0.5 * w, hz), &hit);
      }
      break;
    }
  }
  if (obj.hasHandle()) hitBox(o - obj.handle_offset, d, 0.5 * obj.handle_size, &hit);
  return hit;
}

struct Prepared {
  Pose T_obj_cam;  // camera -> object
  Eigen::Vector3d center_cam;
  double radius = 0;
};

}  // namespace

const char* toString(Shape s) {
  switch (s) {
    case Shape::kBox: return "box";
    case Shape::kCylinder: return "cylinder";
    case Shape::kCup: return "cup";
    case Shape::kBowl: return "bowl";
    case Shape::kBin: return "bin";
  }
  return "unknown";
}

int SceneObject::yawSymmetry() const {
  if (shape != Shape::kBox && shape != Shape::kBin) return 0;
  return std::abs(size.x() - size.y()) < 1e-3 ? 4 : 2;
}

std::uint64_t Rng::next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double Rng::uniform(double lo, double hi) { return lo + (hi - lo) * ((next() >> 11) * 0x1.0p-53); }
double Rng::normal(double mean, double sigma) {
  if (have_spare_) {
    have_spare_ = false;
    return mean + sigma * spare_;
  }
  // Box-Muller.
  double u1 = uniform();
  while (u1 <= 1e-300) u1 = uniform();
  const double u2 = uniform();
  const double m = std::sqrt(-2.0 * std::log(u1));
  spare_ = m * std::sin(2 * M_PI * u2);
  have_spare_ = true;
  return mean + sigma * m * std::cos(2 * M_PI * u2);
}
int Rng::integer(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1)); }

namespace {

// The scene prepared in the camera frame once per frame, for casting many rays.
class RayCaster {
 public:
  RayCaster(const Scene& scene, const Pose& T_base_camera) : scene_(scene) {
    const Pose T_cam_base = T_base_camera.inverse();
    for (const auto& o : scene.objects) {
      Prepared p;
      p.T_obj_cam = o.pose.inverse() * T_base_camera;
      p.center_cam = T_cam_base * o.pose.translation();
      p.radius = 0.5 * o.size.norm() + 1e-3;
      if (o.hasHandle()) p.radius = std::max(p.radius, o.handle_offset.norm() + 0.5 * o.handle_size.norm() + 1e-3);
      prep_.push_back(p);
    }
    const Pose T_table_cam = scene.table.pose.inverse() * T_base_camera;
    table_half_ = Eigen::Vector3d(0.5 * scene.table.size.x(), 0.5 * scene.table.size.y(), 0.5 * scene.table.thickness);
    T_tablebox_cam_ = makePose(0, 0, -0.5 * scene.table.thickness).inverse() * T_table_cam;
    // Floor in camera frame: n . p = c.
    floor_n_ = T_cam_base.linear() * Eigen::Vector3d::UnitZ();
    floor_c_ = floor_n_.dot(T_cam_base * Eigen::Vector3d(0, 0, scene.floor_z));
  }

  // Casts the ray o + t d (camera frame) and returns the nearest t (for a camera ray
  // through a pixel, o = 0 and d.z() = 1, so t is the depth z), the incidence angle and
  // what it hit (object index, -1 table, -2 floor, -3 nothing).
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* theta, int* what) const {
    double best = std::numeric_limits<double>::infinity();
    double cosang = 1.0;
    *what = -3;
    for (std::size_t k = 0; k < prep_.size(); ++k) {
      // Bounding-sphere rejection.
      const Eigen::Vector3d c = prep_[k].center_cam - o;
      const double tc = c.dot(d) / d.squaredNorm();
      if ((c - tc * d).squaredNorm() > prep_[k].radius * prep_[k].radius) continue;
      const Eigen::Vector3d ol = prep_[k].T_obj_cam * o;
      const Eigen::Vector3d dl = prep_[k].T_obj_cam.linear() * d;
      const Hit h = castObject(scene_.objects[k], ol, dl);
      if (h.valid() && h.t < best) {
        best = h.t, *what = static_cast<int>(k);
        cosang = std::abs(h.n.dot(dl)) / dl.norm();
      }
    }
    {
      Hit h;
      hitBox(T_tablebox_cam_ * o, T_tablebox_cam_.linear() * d, table_half_, &h);
      if (h.valid() && h.t < best) {
        best = h.t, *what = -1;
        cosang = std::abs(h.n.dot(T_tablebox_cam_.linear() * d)) / d.norm();
      }
    }
    if (scene_.floor) {
      const double dn = floor_n_.dot(d);
      if (std::abs(dn) > kEps) {
        const double t = (floor_c_ - floor_n_.dot(o)) / dn;
        if (t > kEps && t < best) best = t, *what = -2, cosang = std::abs(dn) / d.norm();
      }
    }
    *theta = std::acos(std::min(1.0, cosang));
    return best;
  }

  // The camera ray through pixel (u, v), not necessarily a pixel centre.
  double castPixel(const SimCamera& cam, double u, double v, double* theta, int* what) const {
    return cast(Eigen::Vector3d::Zero(), pixelRay(cam, u, v), theta, what);
  }
  static Eigen::Vector3d pixelRay(const SimCamera& cam, double u, double v) {
    return Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  }

 private:
  const Scene& scene_;
  std::vector<Prepared> prep_;
  Eigen::Vector3d table_half_;
  Pose T_tablebox_cam_;
  Eigen::Vector3d floor_n_;
  double floor_c_ = 0;
};

// Pass 1 of renderDepth, no randomness: the exact depth at each pixel centre, its
// incidence angle, what it hit (into frame->hit, frame->visible_pixels), and whether the
// projector lights that surface point (KinectNoise::projector_shadow).
struct ExactView {
  std::vector<double> depth, incidence;
  std::vector<char> shadowed;
};
ExactView castExactView(const RayCaster& caster, const SimCamera& cam, const KinectNoise& noise, DepthFrame* frame) {
  const std::size_t n = static_cast<std::size_t>(cam.width) * cam.height;
  ExactView view;
  view.depth.assign(n, std::numeric_limits<double>::infinity());
  view.incidence.assign(n, 0.0);
  view.shadowed.assign(n, 0);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * cam.width + u;
      double theta;
      int what;
      view.depth[i] = caster.castPixel(cam, u, v, &theta, &what);
      view.incidence[i] = theta;
      frame->hit[i] = what;
      if (what >= 0) ++frame->visible_pixels[what];
      if (noise.projector_shadow && std::isfinite(view.depth[i])) {
        const Eigen::Vector3d q = view.depth[i] * RayCaster::pixelRay(cam, u, v);
        const Eigen::Vector3d to_q = q - noise.projector_offset;
        int blocker;
        double unused;
        // Something between the projector and the point (short of the point by 2 mm):
        // no IR dots fall there, the camera sees no pattern and reports no depth.
        const double t = caster.cast(noise.projector_offset, to_q, &unused, &blocker);
        if (t < 1.0 - 0.002 / to_q.norm()) view.shadowed[i] = 1;
      }
    }
  }
  return view;
}

// The exact depth of the 4-neighbour of (u, v) across the largest depth jump, when it
// exceeds mixed_pixel_jump (a depth edge); infinity otherwise.
double edgeNeighbour(const std::vector<double>& exact, const SimCamera& cam, const KinectNoise& noise, int u, int v) {
  const double z = exact[static_cast<std::size_t>(v) * cam.width + u];
  double best = std::numeric_limits<double>::infinity(), jump = noise.mixed_pixel_jump;
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int uu = u + du[k], vv = v + dv[k];
    if (uu < 0 || vv < 0 || uu >= cam.width || vv >= cam.height) continue;
    const double zn = exact[static_cast<std::size_t>(vv) * cam.width + uu];
    if (!std::isfinite(zn)) continue;
    if (std::abs(zn - z) > jump) jump = std::abs(zn - z), best = zn;
  }
  return best;
}

// The Kinect's measurement of the surface at pixel (u, v) whose exact incidence is
// `incidence`: lateral jitter of the ray, dropout at grazing angles, axial noise and
// disparity quantization (KinectNoise). False when the pixel reports no depth. `what`:
// the surface the jittered ray met (the one the reported depth is of).
bool measureDepth(const RayCaster& caster, const SimCamera& cam, const KinectNoise& noise, int u, int v,
                  double incidence, Rng* rng, double* z, int* what) {
  const double max_inc = noise.max_incidence_deg * M_PI / 180, drop0 = noise.dropout_start_deg * M_PI / 180;
  const double th0 = std::min(incidence, 89.0 * M_PI / 180);
  const double sl = noise.lateral_px + noise.lateral_theta * th0 / (M_PI / 2 - th0);
  const double du = rng->normal(0, sl), dv = rng->normal(0, sl);
  double theta;
  *z = caster.castPixel(cam, u + du, v + dv, &theta, what);
  if (!std::isfinite(*z)) return false;
  if (theta > max_inc) return false;
  const double pdrop = theta > drop0 ? (theta - drop0) / (max_inc - drop0) : 0.0;
  if (rng->uniform() < pdrop) return false;
  const double t2 = std::min(theta, 89.0 * M_PI / 180);
  const double sz = noise.axial_a + noise.axial_b * (*z - noise.axial_z0) * (*z - noise.axial_z0) +
                    0.0001 / std::sqrt(*z) * t2 * t2 / ((M_PI / 2 - t2) * (M_PI / 2 - t2));
  *z += rng->normal(0, sz);
  if (*z <= 0) return false;
  const double fb = noise.ir_focal_px * noise.baseline_m;
  const double disparity = std::round(fb / *z / noise.disparity_step_px) * noise.disparity_step_px;
  if (disparity <= 0) return false;
  *z = fb / disparity;
  return *z >= noise.min_range && *z <= noise.max_range;
}

}  // namespace

DepthFrame renderDepth(const Scene& scene, const Pose& T_base_camera, const SimCamera& cam, const KinectNoise& noise,
                       std::uint64_t seed) {
  DepthFrame f;
  f.width = cam.width, f.height = cam.height;
  const std::size_t n = static_cast<std::size_t>(cam.width) * cam.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  f.points.assign(n, Eigen::Vector3f(nan, nan, nan));
  f.hit.assign(n, -3);
  f.measured_hit.assign(n, -3);
  f.visible_pixels.assign(scene.objects.size(), 0);
  const RayCaster caster(scene, T_base_camera);
  const ExactView exact = castExactView(caster, cam, noise, &f);

  // Pass 2: what the sensor reports at each pixel (the random draws in pixel order).
  Rng rng(seed);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * cam.width + u;
      double z = exact.depth[i];
      if (!std::isfinite(z)) continue;
      int what = f.hit[i];
      if (noise.enabled && !measureDepth(caster, cam, noise, u, v, exact.incidence[i], &rng, &z, &what)) continue;
      if (exact.shadowed[i]) continue;
      f.measured_hit[i] = what;
      if (noise.mixed_pixels) {
        const double other = edgeNeighbour(exact.depth, cam, noise, u, v);
        // A correlation window across a depth edge matches part of each surface: the
        // pixel reports a depth between them (a "flying" point in the cloud).
        if (std::isfinite(other) && rng.uniform() < noise.mixed_pixel_probability) z += rng.uniform() * (other - z);
      }
      f.points[i] = Eigen::Vector3f(static_cast<float>((u - cam.cx) / cam.fx * z),
                                    static_cast<float>((v - cam.cy) / cam.fy * z), static_cast<float>(z));
    }
  }
  return f;
}

}  // namespace pbd::sim
