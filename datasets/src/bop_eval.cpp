#include "pbd/datasets/bop_eval.h"
#include "pbd/core/stopwatch.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cmath>
#include <ctime>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>

#include "pbd/core/option_check.h"
#include "pbd/datasets/ground_truth_box.h"

namespace pbd::datasets {
namespace {

using perception::ObjectCluster;
using perception::SegmentationResult;

// ---------------------------------------------------------------- visibility
// A model's surface as points about kSampleSpacing apart (a mesh: its vertices and points
// spread over each triangle; a model of points: its points), for splatting.
constexpr double kSampleSpacing = 0.002;

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  double spacing = kSampleSpacing;
};

SurfaceSamples surfaceSamples(const BopModel& m) {
  SurfaceSamples s;
  s.points = m.vertices;
  if (m.triangles.empty()) {
    // Points only: their spacing is the mean area per point of the bounding box's surface.
    Eigen::Vector3d lo = m.vertices[0], hi = m.vertices[0];
    for (const auto& p : m.vertices) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const Eigen::Vector3d e = hi - lo;
    const double area = 2 * (e.x() * e.y() + e.y() * e.z() + e.x() * e.z());
    s.spacing = std::max(kSampleSpacing, std::sqrt(area / static_cast<double>(m.vertices.size())));
    return s;
  }
  // Each edge at the spacing, and ceil(area / spacing^2) points inside by the 2-D Halton
  // sequence (bases 2, 3) mapped onto the triangle (sqrt warp: uniform by area).
  auto halton = [](int i, int base) {
    double f = 1, r = 0;
    for (; i > 0; i /= base) f /= base, r += f * (i % base);
    return r;
  };
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const int n = static_cast<int>(std::ceil((q - p).norm() / kSampleSpacing));
      for (int i = 1; i < n; ++i) s.points.push_back(p + (q - p) * (double(i) / n));
    }
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const int inside = static_cast<int>(std::ceil(area / (kSampleSpacing * kSampleSpacing)));
    for (int i = 1; i <= inside; ++i) {
      const double r1 = std::sqrt(halton(i, 2)), r2 = halton(i, 3);
      s.points.push_back((1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c);
    }
  }
  // A fine mesh (100k triangles) gives far more points than the spacing needs: keep one per
  // cell of the spacing.
  std::unordered_map<std::uint64_t, Eigen::Vector3d> cells;
  for (const auto& p : s.points) {
    const Eigen::Array3d q = (p / kSampleSpacing).array().floor() + 1048576.0;
    const auto key = (static_cast<std::uint64_t>(q.x()) << 42) | (static_cast<std::uint64_t>(q.y()) << 21) |
                     static_cast<std::uint64_t>(q.z());
    cells.emplace(key, p);
  }
  s.points.clear();
  for (const auto& [key, p] : cells) s.points.push_back(p);
  return s;
}

using SampleCache = std::map<int, SurfaceSamples>;

const SurfaceSamples& samplesOf(const BopDataset& d, int obj_id, SampleCache* cache) {
  auto it = cache->find(obj_id);
  if (it == cache->end()) it = cache->emplace(obj_id, surfaceSamples(d.models.at(obj_id))).first;
  return it->second;
}

std::vector<double> visibleFractions(const BopDataset& d, const BopView& v, SampleCache* cache) {
  const CameraIntrinsics& k = v.intrinsics;
  const std::size_t npix = static_cast<std::size_t>(k.width) * k.height;
  std::vector<float> zbuf(npix, std::numeric_limits<float>::infinity());
  std::vector<int> owner(npix, -1);
  std::vector<std::size_t> silhouette(v.instances.size(), 0);
  for (std::size_t i = 0; i < v.instances.size(); ++i) {
    const SurfaceSamples& s = samplesOf(d, v.instances[i].obj_id, cache);
    // Splats (pixel square of radius r around the point's pixel), in front of the camera.
    struct Splat {
      int u, v, r;
      float z;
    };
    std::vector<Splat> splats;
    splats.reserve(s.points.size());
    int ulo = INT_MAX, vlo = INT_MAX, uhi = INT_MIN, vhi = INT_MIN;
    for (const auto& p0 : s.points) {
      const Eigen::Vector3d p = v.instances[i].T_camera_model * p0;
      if (p.z() <= 1e-3) continue;
      const double u = k.fx * p.x() / p.z() + k.cx, w = k.fy * p.y() / p.z() + k.cy;
      if (std::abs(u) > 1e6 || std::abs(w) > 1e6) continue;
      const Splat sp{static_cast<int>(std::floor(u)), static_cast<int>(std::floor(w)),
                     std::max(0, static_cast<int>(std::ceil(0.5 * s.spacing * k.fx / p.z())) - 1),
                     static_cast<float>(p.z())};
      ulo = std::min(ulo, sp.u - sp.r), uhi = std::max(uhi, sp.u + sp.r);
      vlo = std::min(vlo, sp.v - sp.r), vhi = std::max(vhi, sp.v + sp.r);
      splats.push_back(sp);
    }
    if (splats.empty()) continue;
    // The silhouette, inside the image or not, on a canvas over its own bounding box
    // (clamped to 4x the image around it: farther is not on any sensor's image).
    ulo = std::max(ulo, -2 * k.width), uhi = std::min(uhi, 3 * k.width);
    vlo = std::max(vlo, -2 * k.height), vhi = std::min(vhi, 3 * k.height);
    if (ulo > uhi || vlo > vhi) continue;
    const int cw = uhi - ulo + 1, ch = vhi - vlo + 1;
    std::vector<std::uint8_t> covered(static_cast<std::size_t>(cw) * ch, 0);
    for (const Splat& sp : splats)
      for (int y = std::max(vlo, sp.v - sp.r); y <= std::min(vhi, sp.v + sp.r); ++y)
        for (int x = std::max(ulo, sp.u - sp.r); x <= std::min(uhi, sp.u + sp.r); ++x) {
          std::uint8_t& c = covered[static_cast<std::size_t>(y - vlo) * cw + (x - ulo)];
          silhouette[i] += c == 0;
          c = 1;
          if (x < 0 || y < 0 || x >= k.width || y >= k.height) continue;
          const std::size_t at = static_cast<std::size_t>(y) * k.width + x;
          if (sp.z < zbuf[at]) zbuf[at] = sp.z, owner[at] = static_cast<int>(i);
        }
  }
  std::vector<std::size_t> seen(v.instances.size(), 0);
  for (int o : owner)
    if (o >= 0) ++seen[o];
  std::vector<double> f(v.instances.size(), 0.0);
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = silhouette[i] ? double(seen[i]) / silhouette[i] : 0.0;
  return f;
}

// ---------------------------------------------------------------- detection
struct BoxOnTable {
  std::vector<Eigen::Vector2d> footprint;
  double zlo = 0, zhi = 0;
  double volume() const { return std::abs(polygonArea(footprint)) * (zhi - zlo); }
};

BoxOnTable onTable(const Pose& box, const Eigen::Vector3d& dims, const Pose& table_frame) {
  BoxOnTable b;
  b.footprint = boxFootprint(box, dims, table_frame);
  const double z = (table_frame.inverse() * box.translation()).z();
  b.zlo = z - 0.5 * dims.z(), b.zhi = z + 0.5 * dims.z();
  return b;
}

// Intersection of the two boxes over the smaller one's volume.
double boxOverlap(const BoxOnTable& a, const BoxOnTable& b) {
  const double dz = std::min(a.zhi, b.zhi) - std::max(a.zlo, b.zlo);
  const double small = std::min(a.volume(), b.volume());
  if (dz <= 0 || small <= 0) return 0.0;
  return convexOverlapArea(a.footprint, b.footprint) * dz / small;
}

// The landmark each instance goes to (-1 none): the one whose box holds most of it.
std::vector<int> assignInstances(const std::vector<GroundTruthBox>& gt, const SegmentationResult& seg,
                                 double min_overlap) {
  std::vector<int> of(gt.size(), -1);
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (!gt[i].valid) continue;
    const BoxOnTable g = onTable(gt[i].pose, gt[i].dimensions, seg.table.frame);
    double best = min_overlap;
    for (std::size_t l = 0; l < seg.objects.size(); ++l) {
      const auto& lm = seg.objects[l].landmark;
      const double o = boxOverlap(g, onTable(lm.pose, lm.dimensions, seg.table.frame));
      if (o >= best) best = o, of[i] = static_cast<int>(l);
    }
  }
  return of;
}

std::string instanceLabel(const BopInstance& i) { return std::to_string(i.obj_id) + "#" + std::to_string(i.copy); }

// ---------------------------------------------------------------- box-centre offset
struct Offset {
  double position = 0, along = 0, across = 0, vertical = 0, yaw_deg = -1;
};

bool yawScored(const GroundTruthBox& g, double square_tolerance) {
  return g.dimensions.x() > (1 + square_tolerance) * g.dimensions.y();
}

Offset boxOffset(const Pose& L, const GroundTruthBox& g, const Pose& table_frame, double square_tolerance) {
  Offset o;
  const Pose W_inv = table_frame.inverse();
  const Eigen::Vector3d d = W_inv * L.translation() - W_inv * g.pose.translation();
  o.position = d.norm();
  // The camera is the origin of the frame the table is given in.
  Eigen::Vector3d ray = W_inv * g.pose.translation() - W_inv.translation();
  ray.z() = 0;
  const Eigen::Vector2d r = ray.head<2>().norm() > 1e-9 ? Eigen::Vector2d(ray.head<2>().normalized()) : Eigen::Vector2d(1, 0);
  o.along = d.head<2>().dot(r);
  o.across = d.x() * -r.y() + d.y() * r.x();
  o.vertical = d.z();
  if (yawScored(g, square_tolerance)) {
    const Eigen::Vector3d a = W_inv.linear() * L.linear().col(0), b = W_inv.linear() * g.pose.linear().col(0);
    double y = std::atan2(a.y(), a.x()) - std::atan2(b.y(), b.x());
    y = std::remainder(y, M_PI);  // the box's x is defined up to a half turn
    o.yaw_deg = std::abs(y) * 180 / M_PI;
  }
  return o;
}

// ---------------------------------------------------------------- per view
// What a view leaves for the consistency score: per landmark group found, the landmark,
// its cluster and the pose of the group's first instance.
struct GroupSighting {
  int view = 0;  // index in dataset.views
  ObjectCluster cluster;
  Eigen::Vector3d normal;
  double table_offset = 0;
  Pose T_camera_object;
  bool yaw_scored = false;
};

struct ViewOutcome {
  std::vector<BopInstanceRecord> records;
  std::map<std::string, GroupSighting> sightings;
  int false_landmarks = 0;
  bool table = true;
};

ViewOutcome scoreView(const BopDataset& d, std::size_t vi, const SegmentationResult& seg, const BopEvalOptions& opt,
                      SampleCache* cache) {
  const BopView& v = d.views[vi];
  ViewOutcome out;
  const std::vector<double> visible = visibleFractions(d, v, cache);
  for (std::size_t i = 0; i < v.instances.size(); ++i) {
    BopInstanceRecord r;
    r.scene_id = v.scene_id, r.im_id = v.im_id, r.obj_id = v.instances[i].obj_id, r.copy = v.instances[i].copy;
    r.visible_fraction = visible[i];
    r.outcome = visible[i] >= opt.min_visible_fraction ? InstanceOutcome::kMissed : InstanceOutcome::kNotPresent;
    out.records.push_back(r);
  }
  if (!seg.status.ok()) {
    out.table = false;
    return out;
  }
  const Pose& W = seg.table.frame;
  std::vector<GroundTruthBox> gt;
  for (std::size_t i = 0; i < v.instances.size(); ++i) {
    const auto& inst = v.instances[i];
    gt.push_back(groundTruthBox({{&d.models.at(inst.obj_id), inst.T_camera_model}}, W, opt.segmentation));
    out.records[i].gt_height = gt.back().valid ? gt.back().dimensions.z() : 0.0;
  }
  const std::vector<int> of = assignInstances(gt, seg, opt.min_box_overlap);
  for (std::size_t l = 0; l < seg.objects.size(); ++l) {
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < of.size(); ++i)
      if (of[i] == static_cast<int>(l)) members.push_back(i);
    if (members.empty()) {
      ++out.false_landmarks;
      continue;
    }
    std::vector<PosedModel> posed;
    std::string group;
    for (std::size_t i : members) {
      posed.push_back({&d.models.at(v.instances[i].obj_id), v.instances[i].T_camera_model});
      group += (group.empty() ? "" : "+") + instanceLabel(v.instances[i]);
    }
    const GroundTruthBox g = groundTruthBox(posed, W, opt.segmentation);
    const ObjectCluster& c = seg.objects[l];
    const Offset off = boxOffset(c.landmark.pose, g, W, opt.square_tolerance);
    for (std::size_t i : members) {
      BopInstanceRecord& r = out.records[i];
      if (r.outcome != InstanceOutcome::kNotPresent)
        r.outcome = members.size() == 1 ? InstanceOutcome::kFoundAlone : InstanceOutcome::kFoundMerged;
      r.landmark = static_cast<int>(l), r.group = group;
      r.position_error = off.position, r.along_ray = off.along, r.across_ray = off.across, r.vertical = off.vertical;
      r.yaw_error_deg = off.yaw_deg;
    }
    out.sightings[group] = GroupSighting{static_cast<int>(vi), c, seg.table.normal, seg.table.offset,
                                         v.instances[members[0]].T_camera_model, yawScored(g, opt.square_tolerance)};
  }
  return out;
}

// ---------------------------------------------------------------- consistency
Eigen::Vector3d upInObject(const std::vector<GroupSighting>& s) {
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (const auto& g : s) up += g.T_camera_object.linear().transpose() * g.normal;
  return up.normalized();
}

// Box centres: every sighting's landmark in the object's frame.
SpreadStats boxSpread(const std::vector<GroupSighting>& s, double period) {
  std::vector<Pose> poses;
  for (const auto& g : s) poses.push_back(g.T_camera_object.inverse() * g.cluster.landmark.pose);
  std::vector<double> pos, yaw;
  appendSpread(poses, upInObject(s), period, &pos, &yaw);
  return spreadStats(pos, yaw);
}

// Yaw of `a` against `b` about `up` (deg, wrapped into a half turn when `half_turn`).
double yawAbout(const Pose& a, const Pose& b, const Eigen::Vector3d& up, bool half_turn) {
  const Eigen::Matrix3d r = b.linear().transpose() * a.linear();
  const Eigen::AngleAxisd aa(r);
  double y = aa.angle() * aa.axis().dot(b.linear().transpose() * up);
  y = half_turn ? std::remainder(y, M_PI) : std::remainder(y, 2 * M_PI);
  return std::abs(y) * 180 / M_PI;
}

// The angle about the table normal (the object's frame) between the two cameras' directions
// from the object's origin, deg.
double viewAzimuth(const GroupSighting& a, const GroupSighting& b) {
  const Eigen::Vector3d up = (a.T_camera_object.linear().transpose() * a.normal).normalized();
  auto flat = [&](const GroupSighting& s) {
    const Eigen::Vector3d c = s.T_camera_object.inverse().translation();  // the camera in the object's frame
    return Eigen::Vector3d(c - c.dot(up) * up);
  };
  const Eigen::Vector3d u = flat(a), v = flat(b);
  if (u.norm() < 1e-9 || v.norm() < 1e-9) return 0.0;
  return std::atan2(u.cross(v).norm(), u.dot(v)) * 180 / M_PI;
}

// The alignment's error against the demonstration's landmark carried by the ground truth,
// and the box found now against the same.
BopIcpPairRecord pairRecord(const GroupSighting& demo, const GroupSighting& now, const perception::RefinementResult& ref,
                            const BopGroupSummary& sum, bool yaw, const std::vector<BopView>& views) {
  BopIcpPairRecord r;
  r.scene_id = sum.scene_id, r.group = sum.group;
  r.demo_im_id = views[demo.view].im_id, r.im_id = views[now.view].im_id;
  r.refined = ref.refined, r.rejected_far = ref.rejected_far;
  r.fitness = ref.fitness, r.agreement = ref.agreement, r.rmse = ref.rmse;
  r.demo_dimensions = demo.cluster.landmark.dimensions, r.dimensions = now.cluster.landmark.dimensions;
  r.demo_points = static_cast<int>(demo.cluster.points.size()), r.points = static_cast<int>(now.cluster.points.size());
  const Pose truth = demo.T_camera_object.inverse() * demo.cluster.landmark.pose;  // in the object's frame
  const Pose icp = now.T_camera_object.inverse() * ref.pose;
  const Pose box = now.T_camera_object.inverse() * now.cluster.landmark.pose;
  r.icp_error = icp.translation() - truth.translation();
  r.box_error = box.translation() - truth.translation();
  if (yaw) {
    const Eigen::Vector3d up = now.T_camera_object.linear().transpose() * now.normal;
    r.icp_yaw_deg = yawAbout(icp, truth, up, true);
    r.box_yaw_deg = yawAbout(box, truth, up, true);
  }
  r.icp_turn_deg = yawAbout(icp, truth, now.T_camera_object.linear().transpose() * now.normal, false);
  r.hypotheses = ref.hypotheses, r.best_hypothesis = ref.best_hypothesis;
  r.view_azimuth_deg = viewAzimuth(demo, now);
  return r;
}

// ICP: every demonstration_every-th sighting is a demonstration; every other sighting is
// aligned to one of them, taken in turn (the j-th other sighting to demonstration j mod M),
// so each demonstration meets viewpoints from all over the scene and the cost is one
// alignment per view. The spread is taken per demonstration and pooled.
SpreadStats icpSpread(const std::vector<GroupSighting>& s, double period, const BopEvalOptions& opt,
                      const std::vector<BopView>& views, BopGroupSummary* sum, std::vector<double>* icp_ms,
                      std::vector<BopIcpPairRecord>* pairs) {
  const std::size_t every = static_cast<std::size_t>(opt.demonstration_every);
  std::vector<std::size_t> demos;
  for (std::size_t i = 0; i < s.size(); i += every) demos.push_back(i);
  std::vector<std::vector<Pose>> poses(demos.size());
  std::size_t j = 0;
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (e % every == 0) continue;
    const std::size_t di = (j++) % demos.size();
    const GroupSighting& demo = s[demos[di]];
    const GroupSighting& now = s[e];
    const double demo_height = demo.normal.dot(demo.cluster.landmark.pose.translation()) + demo.table_offset;
    const double t0 = threadCpuMs();
    const perception::RefinementResult ref =
        perception::refineLandmark(demo.cluster.landmark, now.cluster.landmark.pose, now.cluster.landmark.dimensions,
                                   now.cluster.points, now.normal, now.table_offset, demo_height, opt.refinement);
    icp_ms->push_back(threadCpuMs() - t0);
    ++sum->icp_pairs;
    if (!ref.refined) ++sum->icp_rejected;
    poses[di].push_back(now.T_camera_object.inverse() * ref.pose);
    pairs->push_back(pairRecord(demo, now, ref, *sum, period > 0, views));
    if (period > 0 && pairs->back().icp_turn_deg > 90) ++sum->icp_half_turned;
  }
  sum->demonstration_views = static_cast<int>(demos.size());
  std::vector<double> pos, yaw;
  const Eigen::Vector3d up = upInObject(s);
  for (const auto& p : poses) appendSpread(p, up, period, &pos, &yaw);
  return spreadStats(pos, yaw);
}

void summarizeGroups(const BopDataset& d, const std::vector<BopInstanceRecord>& records,
                     const std::map<std::pair<int, std::string>, std::vector<GroupSighting>>& sightings,
                     const BopEvalOptions& opt, BopEvalReport* rep, std::vector<double>* icp_ms) {
  for (const auto& [key, s] : sightings) {
    BopGroupSummary g;
    g.scene_id = key.first, g.group = key.second;
    g.views_found = static_cast<int>(s.size());
    std::vector<double> pos, yaw, along, across, vert;
    for (const auto& r : records) {
      if (r.scene_id != g.scene_id || r.group != g.group) continue;
      if (r.group.rfind(std::to_string(r.obj_id) + "#" + std::to_string(r.copy), 0) != 0) continue;  // once per landmark
      pos.push_back(r.position_error), along.push_back(r.along_ray), across.push_back(r.across_ray);
      vert.push_back(r.vertical);
      if (r.yaw_error_deg >= 0) yaw.push_back(r.yaw_error_deg);
    }
    g.box_offset.count = static_cast<int>(pos.size()), g.box_offset.yaw_count = static_cast<int>(yaw.size());
    g.box_offset.median_position = percentile(pos, 0.5), g.box_offset.p90_position = percentile(pos, 0.9);
    g.box_offset.max_position = percentile(pos, 1.0);
    g.box_offset.median_yaw_deg = percentile(yaw, 0.5), g.box_offset.p90_yaw_deg = percentile(yaw, 0.9);
    g.box_offset.max_yaw_deg = percentile(yaw, 1.0);
    g.median_along_ray = percentile(along, 0.5), g.median_across_ray = percentile(across, 0.5);
    g.median_vertical = percentile(vert, 0.5);
    g.yaw_scored = std::count_if(s.begin(), s.end(), [](const GroupSighting& x) { return x.yaw_scored; }) * 2 >
                   static_cast<long>(s.size());
    const bool posed = std::all_of(s.begin(), s.end(), [&](const GroupSighting& x) {
      return d.views[x.view].T_camera_world.has_value();
    });
    if (posed && s.size() >= 2) {
      const double period = g.yaw_scored ? M_PI : 0.0;
      g.box_spread = boxSpread(s, period);
      if (opt.refine) g.icp_spread = icpSpread(s, period, opt, d.views, &g, icp_ms, &rep->icp_pairs);
    }
    rep->groups.push_back(g);
  }
}

}  // namespace

const char* toString(InstanceOutcome o) {
  switch (o) {
    case InstanceOutcome::kNotPresent: return "not_present";
    case InstanceOutcome::kFoundAlone: return "found_alone";
    case InstanceOutcome::kFoundMerged: return "found_merged";
    case InstanceOutcome::kMissed: return "missed";
  }
  return "?";
}

perception::SegmentationOptions recordedViewSegmentation() {
  perception::SegmentationOptions o;
  o.fine_model_grid = 0;
  return o;
}

bool BopEvalOptions::IsValid(std::string* error) const {
  if (!(min_visible_fraction >= 0 && min_visible_fraction <= 1))
    return optionInvalid(error, "min_visible_fraction must be in [0, 1]");
  if (!(min_box_overlap > 0 && min_box_overlap <= 1)) return optionInvalid(error, "min_box_overlap must be in (0, 1]");
  if (!(tall_height >= 0)) return optionInvalid(error, "tall_height must be >= 0");
  if (!(square_tolerance >= 0)) return optionInvalid(error, "square_tolerance must be >= 0");
  if (demonstration_every < 1) return optionInvalid(error, "demonstration_every must be >= 1");
  std::string why;
  if (!segmentation.IsValid(&why)) return optionInvalid(error, "segmentation: " + why);
  if (!refinement.IsValid(&why)) return optionInvalid(error, "refinement: " + why);
  return true;
}

std::vector<double> visibleFractions(const BopDataset& dataset, const BopView& view) {
  SampleCache cache;
  return visibleFractions(dataset, view, &cache);
}

Status evaluateBop(const BopDataset& d, const BopEvalOptions& opt, BopEvalReport* rep, const Progress& progress) {
  *rep = BopEvalReport();
  if (std::string why; !opt.IsValid(&why)) return Status::Error("BOP localization evaluation: " + why);
  const double cpu0 = threadCpuMs();
  SampleCache cache;
  std::vector<double> seg_ms, icp_ms;
  std::map<std::pair<int, std::string>, std::vector<GroupSighting>> sightings;
  for (std::size_t vi = 0; vi < d.views.size(); ++vi) {
    const BopView& v = d.views[vi];
    if (progress)
      progress(static_cast<int>(vi), static_cast<int>(d.views.size()),
               "scene " + std::to_string(v.scene_id) + " image " + std::to_string(v.im_id));
    perception::PointCloud cloud;
    if (Status s = opt.load_cloud ? opt.load_cloud(v, &cloud) : loadBopDepth(v, &cloud); !s.ok()) return s;
    const SegmentationResult seg = perception::segmentTabletop(cloud, std::nullopt, opt.segmentation, v.depth_path);
    if (seg.status.ok()) seg_ms.push_back(seg.timings.total_ms);
    ViewOutcome out = scoreView(d, vi, seg, opt, &cache);
    ++rep->views;
    if (!out.table) ++rep->views_without_table;
    rep->false_landmarks += out.false_landmarks;
    for (auto& [group, s] : out.sightings) sightings[{v.scene_id, group}].push_back(std::move(s));
    for (auto& r : out.records) {
      if (r.outcome != InstanceOutcome::kNotPresent) {
        ++rep->present;
        rep->found_alone += r.outcome == InstanceOutcome::kFoundAlone;
        rep->found_merged += r.outcome == InstanceOutcome::kFoundMerged;
        const bool tall = r.gt_height >= opt.tall_height;
        rep->tall_present += tall;
        rep->tall_found += tall && r.outcome != InstanceOutcome::kMissed;
      }
      rep->records.push_back(std::move(r));
    }
  }
  if (progress) progress(static_cast<int>(d.views.size()), static_cast<int>(d.views.size()), "consistency (ICP)");
  summarizeGroups(d, rep->records, sightings, opt, rep, &icp_ms);
  rep->median_segmentation_ms = percentile(seg_ms, 0.5);
  rep->median_icp_ms = percentile(icp_ms, 0.5);
  rep->cpu_seconds = (threadCpuMs() - cpu0) / 1000.0;
  return Status::Ok();
}

}  // namespace pbd::datasets
