// pbd_perception_bench: segmentation per 640x480 frame, ICP per object (pbd's Ceres
// point-to-plane vs PCL's ICP and GICP), end to end per frame. CPU ms of one thread
// (one core), on a generated set (sim/, Kinect v1 noise). Not a test: it reports.
//   pbd_perception_bench [--views N] [--seed S] [--reps R]
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <string>

#include "pbd/datasets/localization_eval.h"
#include "pbd/datasets/object_views.h"
#include "pbd/perception/cloud.h"
#include "pbd/perception/refinement.h"
#include "pbd/perception/segmentation.h"

namespace {

double cpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Series {
  std::vector<double> ms, pos, yaw;
  void print(const char* name) const {
    using pbd::datasets::percentile;
    std::printf("%-26s %5zu %9.2f %9.2f %10.2f %10.2f %9.2f\n", name, ms.size(), percentile(ms, 0.5), percentile(ms, 0.9),
                1000 * percentile(pos, 0.5), 1000 * percentile(pos, 0.9), percentile(yaw, 0.5));
  }
};

pbd::Pose alignPcl(pcl::Registration<pcl::PointXYZ, pcl::PointXYZ>& reg, const std::vector<Eigen::Vector3f>& model,
                   const std::vector<Eigen::Vector3f>& target, const pbd::Pose& guess) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr src(new pcl::PointCloud<pcl::PointXYZ>), tgt(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : model) src->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  for (const auto& p : target) tgt->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  reg.setInputSource(src);
  reg.setInputTarget(tgt);
  reg.setMaxCorrespondenceDistance(0.03);
  reg.setMaximumIterations(30);
  reg.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> out;
  reg.align(out, guess.matrix().cast<float>());
  pbd::Pose P;
  P.matrix() = reg.getFinalTransformation().cast<double>();
  // Re-orthonormalize (float round-off).
  Eigen::Quaterniond q(P.linear());
  P.linear() = q.normalized().toRotationMatrix();
  return P;
}

}  // namespace

int main(int argc, char** argv) {
  int views = 24, reps = 5;
  std::uint64_t seed = 99;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--views") views = std::atoi(argv[i + 1]);
    else if (a == "--seed") seed = std::strtoull(argv[i + 1], nullptr, 10);
    else if (a == "--reps") reps = std::atoi(argv[i + 1]);
  }
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pbd-perception-bench-" + std::to_string(seed) + "-" + std::to_string(views));
  std::error_code ec;
  fs::remove_all(dir, ec);
  pbd::Status s = pbd::datasets::writeObjectViews(seed, views, dir.string());
  std::vector<pbd::datasets::GtView> gt;
  if (s.ok()) s = pbd::datasets::readGtViews(dir.string(), &gt);
  if (!s.ok()) {
    std::fprintf(stderr, "pbd_perception_bench: %s\n", s.message().c_str());
    return 1;
  }
  pbd::datasets::LocalizationEvalOptions opt;
  struct Demo {
    pbd::perception::ObjectCluster c;
    pbd::Pose X;
    double height;
  };
  std::map<std::string, std::map<std::string, Demo>> demos;
  Series seg, load, box, ours, icp, gicp, e2e;
  for (const auto& v : gt) {
    std::fprintf(stderr, "\r%s", v.name.c_str());
    double t0 = cpuMs();
    pbd::perception::PointCloud cloud;
    if (!pbd::perception::loadPcd(v.cloud_path, &cloud).ok()) return 1;
    const double load_ms = cpuMs() - t0;
    load.ms.push_back(load_ms);
    pbd::perception::SegmentationResult r;
    std::vector<double> seg_ms;
    for (int k = 0; k < reps; ++k) {
      t0 = cpuMs();
      r = pbd::perception::segmentTabletop(cloud, v.T_base_camera, opt.segmentation, v.name);
      seg_ms.push_back(cpuMs() - t0);
    }
    seg.ms.push_back(pbd::datasets::percentile(seg_ms, 0.5));
    if (!r.status.ok()) continue;
    double frame_ms = load_ms + seg.ms.back();
    const bool is_demo = v.name == v.demonstration_view;
    for (const auto& o : v.objects) {
      // Association as in eval-localization: the landmark whose centre is on the object.
      int best = -1;
      double bd = 1e9;
      for (std::size_t l = 0; l < r.objects.size(); ++l) {
        const Eigen::Vector3d p = o.pose.inverse() * r.objects[l].landmark.pose.translation();
        const double d = std::hypot(p.x(), p.y());
        if (d < bd && d < 0.5 * std::hypot(o.size.x(), o.size.y()) + 0.02) bd = d, best = static_cast<int>(l);
      }
      if (best < 0 || o.visible_pixels < opt.min_visible_pixels) continue;
      const auto& c = r.objects[best];
      const double height = r.table.normal.dot(c.landmark.pose.translation()) + r.table.offset;
      if (is_demo) {
        demos[v.name][o.id] = Demo{c, o.pose.inverse() * c.landmark.pose, height};
        continue;
      }
      auto g = demos.find(v.demonstration_view);
      if (g == demos.end() || !g->second.count(o.id)) continue;
      const Demo& d = g->second.at(o.id);
      double pos, yaw;
      pbd::datasets::landmarkError(c.landmark.pose, o, d.X, &pos, &yaw);
      box.ms.push_back(0), box.pos.push_back(pos);
      if (yaw >= 0) box.yaw.push_back(yaw);
      t0 = cpuMs();
      const auto ref = pbd::perception::refineLandmark(d.c.landmark, c.landmark.pose, c.landmark.dimensions, c.points,
                                                       r.table.normal, r.table.offset, d.height, opt.refinement);
      ours.ms.push_back(cpuMs() - t0);
      frame_ms += ours.ms.back();
      pbd::datasets::landmarkError(ref.pose, o, d.X, &pos, &yaw);
      ours.pos.push_back(pos);
      if (yaw >= 0) ours.yaw.push_back(yaw);
      // PCL, from the same starting guess (the box now at the demonstration height;
      // PCL has no yaw hypotheses).
      pbd::Pose guess = c.landmark.pose;
      guess.translation() += (d.height - (r.table.normal.dot(guess.translation()) + r.table.offset)) * r.table.normal;
      {
        pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> reg;
        t0 = cpuMs();
        const pbd::Pose P = alignPcl(reg, d.c.landmark.points, c.points, guess);
        icp.ms.push_back(cpuMs() - t0);
        pbd::datasets::landmarkError(P, o, d.X, &pos, &yaw);
        icp.pos.push_back(pos);
        if (yaw >= 0) icp.yaw.push_back(yaw);
      }
      {
        pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> reg;
        t0 = cpuMs();
        const pbd::Pose P = alignPcl(reg, d.c.landmark.points, c.points, guess);
        gicp.ms.push_back(cpuMs() - t0);
        pbd::datasets::landmarkError(P, o, d.X, &pos, &yaw);
        gicp.pos.push_back(pos);
        if (yaw >= 0) gicp.yaw.push_back(yaw);
      }
    }
    e2e.ms.push_back(frame_ms);
  }
  std::fprintf(stderr, "\n");
  fs::remove_all(dir, ec);
  std::printf("pbd perception benchmark: %zu generated 640x480 views (seed %llu), CPU ms on one core\n", gt.size(),
              static_cast<unsigned long long>(seed));
  std::printf("%-26s %5s %9s %9s %10s %10s %9s\n", "", "n", "median ms", "p90 ms", "med pos mm", "p90 pos mm", "med yaw");
  load.print("load PCD (compressed)");
  seg.print("segmentation / frame");
  box.print("box centre (paper)");
  ours.print("pbd ICP (Ceres, planar)");
  icp.print("PCL ICP (point-to-point)");
  gicp.print("PCL GICP");
  e2e.print("end to end / frame");
  return 0;
}
