// Tabletop segmentation on small synthetic clouds the test builds, and on the shared
// recorded clouds (what a person sees: the supporting plane, the objects on it).
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "pbd/perception/segmentation.h"
#include "pbd/perception/svg.h"
#include "pbd/sim/depth_camera.h"
#include "pbd/sim/object_scenes.h"
#include "pbd/sim/pr2_camera.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

using ::testing::HasSubstr;

// A 1.0 x 1.2 m table top at height h (base frame) sampled every 5 mm, with boxes on it
// (their top and four sides sampled every 4 mm), with a little noise.
struct BoxSpec {
  double x, y, yaw, sx, sy, sz;
};
PointCloud tableScene(const std::vector<BoxSpec>& boxes, double h = 0.75, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  PointCloud c;
  for (double x = 0.4; x <= 1.4; x += 0.005)
    for (double y = -0.6; y <= 0.6; y += 0.005) c.points.emplace_back(float(x), float(y), float(h) + noise(rng));
  for (const auto& b : boxes) {
    const Pose P = makePose(b.x, b.y, h + b.sz / 2, 0, 0, b.yaw);
    auto add = [&](double u, double v, double w) {
      const Eigen::Vector3d p = P * Eigen::Vector3d(u, v, w);
      c.points.emplace_back(float(p.x()) + noise(rng), float(p.y()) + noise(rng), float(p.z()) + noise(rng));
    };
    for (double u = -b.sx / 2; u <= b.sx / 2; u += 0.004)
      for (double v = -b.sy / 2; v <= b.sy / 2; v += 0.004) add(u, v, b.sz / 2);
    for (double w = -b.sz / 2; w <= b.sz / 2; w += 0.004) {
      for (double u = -b.sx / 2; u <= b.sx / 2; u += 0.004) add(u, -b.sy / 2, w), add(u, b.sy / 2, w);
      for (double v = -b.sy / 2; v <= b.sy / 2; v += 0.004) add(-b.sx / 2, v, w), add(b.sx / 2, v, w);
    }
  }
  c.width = static_cast<int>(c.points.size());
  return c;
}

double yawDiffModPi(double a, double b) {
  double d = std::fmod(std::abs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

TEST(MinAreaRectangle, FindsARotatedRectangle) {
  std::vector<Eigen::Vector2d> pts;
  const double yaw = 0.4;
  const Eigen::Rotation2Dd R(yaw);
  for (int i = -10; i <= 10; ++i)
    for (int j = -5; j <= 5; ++j) pts.push_back(Eigen::Vector2d(1, 2) + R * Eigen::Vector2d(0.01 * i, 0.01 * j));
  const Rectangle2d r = minAreaRectangle(pts);
  EXPECT_NEAR(r.extents.x(), 0.2, 1e-9);
  EXPECT_NEAR(r.extents.y(), 0.1, 1e-9);
  EXPECT_NEAR(yawDiffModPi(r.yaw, yaw), 0.0, 1e-9);
  EXPECT_NEAR((r.center - Eigen::Vector2d(1, 2)).norm(), 0.0, 1e-9);
  EXPECT_GT(r.yaw, -M_PI / 2);
  EXPECT_LE(r.yaw, M_PI / 2);
}

// The hull of point sets with many points on or near their hull (a disc's rim, a
// rectangle's sides with collinear points, duplicates): every point lies inside or on it,
// and it turns left at every vertex. A hull vertex wrongly dropped before the sort (the
// points inside the extreme octagon are) leaves some point outside.
TEST(ConvexHull, EveryPointIsInsideAndEveryVertexTurnsLeft) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::vector<Eigen::Vector2d>> sets;
  for (int n : {20, 200, 5000}) {
    std::vector<Eigen::Vector2d> disc;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      disc.emplace_back(0.3 + std::cos(a), -0.2 + 0.5 * std::sin(a));  // on the rim
      disc.emplace_back(0.3 + 0.9 * u(rng), -0.2 + 0.3 * u(rng));      // inside
    }
    sets.push_back(disc);
  }
  std::vector<Eigen::Vector2d> rect;
  for (int i = 0; i <= 100; ++i)
    for (int j = 0; j <= 40; ++j) rect.emplace_back(0.01 * i, 0.01 * j), rect.emplace_back(0.01 * i, 0.01 * j);
  sets.push_back(rect);
  for (const auto& pts : sets) {
    const std::vector<Eigen::Vector2d> h = convexHull(pts);
    ASSERT_GE(h.size(), 3u);
    for (std::size_t i = 0; i < h.size(); ++i) {
      const Eigen::Vector2d& a = h[i];
      const Eigen::Vector2d& b = h[(i + 1) % h.size()];
      const Eigen::Vector2d& c = h[(i + 2) % h.size()];
      const Eigen::Vector2d e = b - a;
      EXPECT_GT(e.x() * (c - b).y() - e.y() * (c - b).x(), 0.0) << "vertex " << (i + 1) % h.size();
      double worst = 0;
      for (const auto& p : pts) worst = std::min(worst, e.x() * (p - a).y() - e.y() * (p - a).x());
      EXPECT_GE(worst, -1e-12) << "a point outside edge " << i << " of " << h.size();
    }
  }
  // The rectangle's hull is its 4 corners, from the lowest-leftmost, counter-clockwise.
  const std::vector<Eigen::Vector2d> h = convexHull(rect);
  ASSERT_EQ(h.size(), 4u);
  EXPECT_NEAR((h[0] - Eigen::Vector2d(0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((h[1] - Eigen::Vector2d(1, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((h[2] - Eigen::Vector2d(1, 0.4)).norm(), 0, 1e-12);
  EXPECT_NEAR((h[3] - Eigen::Vector2d(0, 0.4)).norm(), 0, 1e-12);
}

TEST(Segmentation, BoxesOnATableBecomeLandmarksInADeterministicOrder) {
  const std::vector<BoxSpec> boxes = {{0.7, -0.3, 0.3, 0.20, 0.10, 0.08}, {0.9, 0.25, -1.0, 0.06, 0.06, 0.15}};
  const PointCloud cloud = tableScene(boxes);
  const SegmentationResult r = segmentTabletop(cloud, Pose::Identity());
  ASSERT_THAT(r.status, IsOk());
  EXPECT_EQ(r.frame, "base_link");
  EXPECT_NEAR(r.table.normal.z(), 1.0, 1e-3);
  EXPECT_NEAR(-r.table.offset, 0.75, 2e-3);
  EXPECT_GE(r.table.polygon.size(), 4u);
  ASSERT_EQ(r.objects.size(), 2u);
  // Left (larger y) first.
  const Landmark& a = r.objects[0].landmark;
  const Landmark& b = r.objects[1].landmark;
  // Named by their kind (object_kind.h), numbered per kind in this order.
  EXPECT_EQ(a.name, "box");
  EXPECT_EQ(b.name, "box 2");
  EXPECT_NEAR(a.pose.translation().x(), 0.9, 0.005);
  EXPECT_NEAR(b.pose.translation().y(), -0.3, 0.005);
  EXPECT_NEAR(b.dimensions.x(), 0.20, 0.01);
  EXPECT_NEAR(b.dimensions.y(), 0.10, 0.01);
  EXPECT_NEAR(b.dimensions.z(), 0.08 - 0.01, 0.01);  // points below 1 cm are table
  const double yaw_b = std::atan2(b.pose.linear()(1, 0), b.pose.linear()(0, 0));
  EXPECT_LT(yawDiffModPi(yaw_b, 0.3), 0.03);
  EXPECT_NEAR(b.pose.linear().col(2).z(), 1.0, 1e-3);  // z along the table normal
  std::string why;
  EXPECT_TRUE(isValidLandmark(a, &why)) << why;
  // Model points are in the landmark frame, inside its box.
  for (const auto& p : b.points) EXPECT_TRUE((p.cast<double>().cwiseAbs().array() <= 0.5 * b.dimensions.array() + 1e-3).all());
  // Same input, same output.
  const SegmentationResult again = segmentTabletop(cloud, Pose::Identity());
  ASSERT_EQ(again.objects.size(), 2u);
  EXPECT_POSE_NEAR(a.pose, again.objects[0].landmark.pose, 0, 0);
  EXPECT_EQ(again.point_class, r.point_class);
  EXPECT_THAT(topViewSvg(r), HasSubstr("box 2"));
}

// segmentTabletop keeps its large buffers from one call to the next on a thread: a call
// after another of a different cloud (more points, other objects) must give exactly what
// the first call on that cloud gave, and so must a call on a fresh thread.
TEST(Segmentation, ReusedBuffersDoNotLeakIntoTheNextCall) {
  const PointCloud small = tableScene({{0.7, -0.3, 0.3, 0.20, 0.10, 0.08}});
  const PointCloud big = tableScene({{0.6, 0.3, 0.0, 0.12, 0.12, 0.20},
                                     {0.9, -0.2, 0.8, 0.30, 0.15, 0.06},
                                     {1.2, 0.1, -0.4, 0.08, 0.05, 0.10}},
                                    0.70, 5);
  ASSERT_GT(big.size(), small.size());
  const SegmentationResult first = segmentTabletop(small, Pose::Identity());
  ASSERT_THAT(first.status, IsOk());
  const SegmentationResult other = segmentTabletop(big, Pose::Identity());
  ASSERT_THAT(other.status, IsOk());
  EXPECT_EQ(other.objects.size(), 3u);
  SegmentationResult on_thread;
  std::thread([&] { on_thread = segmentTabletop(small, Pose::Identity()); }).join();
  const SegmentationResult again = segmentTabletop(small, Pose::Identity());
  for (const SegmentationResult* r : {&again, static_cast<const SegmentationResult*>(&on_thread)}) {
    ASSERT_THAT(r->status, IsOk());
    EXPECT_EQ(r->point_class, first.point_class);
    EXPECT_EQ(r->object_points, first.object_points);
    EXPECT_EQ(r->near_table_points, first.near_table_points);
    ASSERT_EQ(r->objects.size(), first.objects.size());
    for (std::size_t k = 0; k < first.objects.size(); ++k) {
      EXPECT_TRUE(r->objects[k].landmark.pose.isApprox(first.objects[k].landmark.pose, 0.0));
      EXPECT_EQ(r->objects[k].points, first.objects[k].points);
      EXPECT_EQ(r->objects[k].source_points, first.objects[k].source_points);
    }
  }
}

// The buffers segmentTabletop keeps between calls must not grow with the number of threads
// that ever segmented: `pbd serve` runs each command on whichever of its HTTP workers took
// the request, and those threads live as long as the server (docs/reliability.md, "Memory
// during executions": kept per thread, they grew the server by a frame's buffers for each
// new worker that ran EXECUTE ACTION). Eight threads, all alive to the end, segment one
// after another; the heap in use after the eighth call is what it was after the first.
TEST(Segmentation, KeptBuffersDoNotGrowWithTheThreadsThatSegmented) {
  const auto heapInUse = [] { return static_cast<double>(mallinfo2().uordblks); };
  if (heapInUse() == 0) GTEST_SKIP() << "mallinfo2 reports no heap here (a sanitizer's allocator)";
  const PointCloud cloud = tableScene({{0.6, 0.3, 0.0, 0.12, 0.12, 0.20}, {0.9, -0.2, 0.8, 0.30, 0.15, 0.06}});
  ASSERT_THAT(segmentTabletop(cloud, Pose::Identity()).status, IsOk());  // the buffers of one call exist
  constexpr int kThreads = 8;
  std::mutex m;
  std::condition_variable cv;
  int turn = 0;  // the thread whose call is next; kThreads: all done
  bool release = false;
  std::vector<double> heap_after(kThreads, 0.0);
  std::vector<bool> ok(kThreads, false);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      std::unique_lock<std::mutex> lock(m);
      cv.wait(lock, [&] { return turn == t; });
      ok[t] = segmentTabletop(cloud, Pose::Identity()).status.ok();
      heap_after[t] = heapInUse();
      ++turn;
      cv.notify_all();
      cv.wait(lock, [&] { return release; });  // stays alive, as a server's worker does
    });
  {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return turn == kThreads; });
    release = true;
  }
  cv.notify_all();
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_TRUE(ok[t]) << "call on thread " << t;
  // The cloud has ~60,000 points: a call's buffers are megabytes (pts alone 12 bytes a point).
  const double one_call = 12.0 * static_cast<double>(cloud.size());
  EXPECT_LT(heap_after[kThreads - 1] - heap_after[0], one_call)
      << "heap in use after each thread's call (MB):" << [&] {
           std::string s;
           for (double h : heap_after) s += " " + std::to_string(h / 1e6);
           return s;
         }();
}

TEST(Segmentation, CameraFrameCloudUsesThePlaneNormalAsUp) {
  const std::vector<BoxSpec> boxes = {{0.7, -0.2, 0.3, 0.20, 0.10, 0.08}, {0.8, 0.2, 1.0, 0.08, 0.05, 0.12}};
  const PointCloud base_cloud = tableScene(boxes);
  // A camera 1.3 m up looking down at the table; the cloud as that camera sees it.
  const Pose T_base_camera = makePose(0.0, 0.0, 1.3, -M_PI / 2 - 0.9, 0, -M_PI / 2);
  const PointCloud cam = transformCloud(base_cloud, T_base_camera.inverse(), "camera");
  const SegmentationResult r = segmentTabletop(cam, std::nullopt);
  ASSERT_THAT(r.status, IsOk());
  EXPECT_EQ(r.frame, "camera");
  // Up = toward the camera.
  EXPECT_GT(r.table.offset, 0.0);
  EXPECT_NEAR((T_base_camera.linear() * r.table.normal).z(), 1.0, 1e-3);
  ASSERT_EQ(r.objects.size(), 2u);
  const SegmentationResult rb = segmentTabletop(base_cloud, Pose::Identity());
  ASSERT_EQ(rb.objects.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const Landmark& lc = r.objects[k].landmark;
    const Landmark& lb = rb.objects[k].landmark;
    EXPECT_NEAR((lc.dimensions - lb.dimensions).norm(), 0.0, 0.01);
    EXPECT_NEAR(((T_base_camera * lc.pose).translation() - lb.pose.translation()).norm(), 0.0, 0.005);
  }
  // The same cloud with the extrinsics gives base-frame landmarks.
  const SegmentationResult re = segmentTabletop(cam, T_base_camera);
  ASSERT_THAT(re.status, IsOk());
  ASSERT_EQ(re.objects.size(), 2u);
  EXPECT_NEAR((re.objects[1].landmark.pose.translation() - rb.objects[1].landmark.pose.translation()).norm(), 0.0, 0.003);
}

TEST(Segmentation, BadInputIsAClearErrorNotACrash) {
  PointCloud empty;
  EXPECT_THAT(segmentTabletop(empty, Pose::Identity(), {}, "e.pcd").status, IsErrorWith(HasSubstr("e.pcd")));
  PointCloud nan;
  const float n = std::numeric_limits<float>::quiet_NaN();
  nan.points.assign(100, Eigen::Vector3f(n, n, n));
  nan.width = 100;
  EXPECT_THAT(segmentTabletop(nan, Pose::Identity(), {}, "nan.pcd").status, IsErrorWith(HasSubstr("all NaN")));
  // Everything behind the robot: nothing in the workspace.
  PointCloud behind = tableScene({});
  for (auto& p : behind.points) p.x() -= 3.0f;
  EXPECT_THAT(segmentTabletop(behind, Pose::Identity(), {}, "b.pcd").status, IsErrorWith(HasSubstr("workspace")));
  // A blob of random points: no plane.
  PointCloud blob;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (int i = 0; i < 5000; ++i) blob.points.emplace_back(0.8f + u(rng), u(rng), 0.9f + u(rng));
  blob.width = 5000;
  EXPECT_THAT(segmentTabletop(blob, Pose::Identity(), {}, "blob.pcd").status, IsErrorWith(HasSubstr("no table plane")));
  // A wall (vertical plane) is not a table when the robot says where up is.
  PointCloud wall;
  for (double y = -0.5; y <= 0.5; y += 0.01)
    for (double z = 0.4; z <= 1.4; z += 0.01) wall.points.emplace_back(1.0f, float(y), float(z));
  wall.width = static_cast<int>(wall.points.size());
  EXPECT_THAT(segmentTabletop(wall, Pose::Identity(), {}, "wall.pcd").status, IsErrorWith(HasSubstr("no table plane")));
  SegmentationOptions bad;
  bad.voxel_size = -1;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_THAT(segmentTabletop(tableScene({}), Pose::Identity(), bad).status, IsErrorWith(HasSubstr("voxel_size")));
  // An empty table is fine: no objects.
  const SegmentationResult none = segmentTabletop(tableScene({}), Pose::Identity());
  ASSERT_THAT(none.status, IsOk());
  EXPECT_TRUE(none.objects.empty());
}

// What the PR2's head Kinect sees (simulated, Kinect v1 noise) of `objects` on a table,
// aimed at `look`, with the head panned by `pan` (rad); segmented with `options`.
SegmentationResult seeFromHead(const std::vector<sim::SceneObject>& objects, const Eigen::Vector3d& look,
                               double pan, std::uint64_t seed, const SegmentationOptions& options = {}) {
  sim::Scene scene;
  scene.table.pose = makePose(0.75, 0, 0.75);
  scene.objects = objects;
  sim::HeadState head = sim::aimHead(look, sim::kDefaultTorsoLift);
  head.pan += pan;
  const Pose T_base_camera = sim::pr2HeadKinectPose(head);
  const sim::DepthFrame f = sim::renderDepth(scene, T_base_camera, sim::SimCamera{}, sim::KinectNoise{}, seed);
  PointCloud cloud;
  cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
  SegmentationResult r = segmentTabletop(cloud, T_base_camera, options);
  EXPECT_THAT(r.status, IsOk());
  return r;
}

// An object resting on the table top (z = 0.75) or on another object, at (x, y, yaw).
sim::SceneObject object(const std::string& id, sim::Shape shape, const Eigen::Vector3d& size, double x, double y,
                        double yaw, double base_z = 0.75) {
  sim::SceneObject o;
  o.id = id, o.kind = id, o.shape = shape, o.size = size;
  o.pose = makePose(x, y, base_z + size.z() / 2, 0, 0, yaw);
  return o;
}

// Landmark heights, tallest first: which objects came out (the stacked pair must not be
// one 12 cm box).
std::vector<double> heights(const SegmentationResult& r) {
  std::vector<double> h;
  for (const auto& o : r.objects) h.push_back(o.landmark.dimensions.z());
  std::sort(h.rbegin(), h.rend());
  return h;
}

struct Arrangement {
  const char* name;
  std::vector<sim::SceneObject> objects;
};

std::vector<Arrangement> touchingArrangements() {
  using sim::Shape;
  return {
      // A block standing on a box (the OSD's "stacked boxes").
      {"stacked", {object("box", Shape::kBox, {0.20, 0.14, 0.07}, 0.70, 0.0, 0.3),
                   object("block", Shape::kBox, {0.06, 0.06, 0.06}, 0.70, 0.0, 0.8, 0.82)}},
      // A tall box and a low one side by side, touching.
      {"side by side", {object("tall", Shape::kBox, {0.08, 0.08, 0.16}, 0.70, 0.04, 0.0),
                        object("low", Shape::kBox, {0.16, 0.10, 0.06}, 0.70, -0.05, 0.0)}},
      // Two cylinders (a bottle and a tin) touching.
      {"cylinders", {object("bottle", Shape::kCylinder, {0.07, 0.07, 0.20}, 0.72, 0.035, 0.0),
                     object("tin", Shape::kCylinder, {0.08, 0.08, 0.10}, 0.72, -0.04, 0.0)}},
  };
}

TEST(Segmentation, ConvexFacesSplitTouchingAndStackedObjects) {
  for (const auto& a : touchingArrangements())
    for (double pan : {-0.15, 0.0, 0.15}) {
      SCOPED_TRACE(std::string(a.name) + ", pan " + std::to_string(pan));
      const SegmentationResult r = seeFromHead(a.objects, a.objects.front().pose.translation(), pan, 5);
      ASSERT_EQ(r.objects.size(), 2u) << "heights found: " << ::testing::PrintToString(heights(r));
      // Each landmark is one of the objects: its height is one object's visible height
      // (the bottom 1 cm is table; a stacked block's height is its own, not the pile's).
      std::vector<double> expected;
      for (const auto& o : a.objects) {
        const bool on_table = o.pose.translation().z() - o.size.z() / 2 < 0.76;
        expected.push_back(on_table ? o.size.z() - 0.01 : o.size.z());
      }
      std::sort(expected.rbegin(), expected.rend());
      const auto found = heights(r);
      // Voxels on the crease between two objects go to the nearer face (either side),
      // so a box can be up to ~2 voxels taller than its own top.
      for (int k = 0; k < 2; ++k) EXPECT_NEAR(found[k], expected[k], 0.02) << "object " << k;
    }
}

TEST(Segmentation, ConvexFacesKeepSingleObjectsWhole) {
  using sim::Shape;
  // Boxes seen across an edge, round objects, and hollow ones whose inside meets the
  // outside or the bottom at concave edges.
  const std::vector<sim::SceneObject> singles = {
      object("box", Shape::kBox, {0.20, 0.10, 0.08}, 0.70, 0.0, 0.5),
      object("block", Shape::kBox, {0.05, 0.05, 0.05}, 0.65, 0.1, 0.2),
      object("bottle", Shape::kCylinder, {0.07, 0.07, 0.22}, 0.70, 0.0, 0.0),
      object("cup", Shape::kCup, {0.08, 0.08, 0.10}, 0.70, 0.0, 0.0),
      object("bowl", Shape::kBowl, {0.16, 0.16, 0.07}, 0.70, 0.0, 0.0),
  };
  for (const auto& o : singles)
    for (double pan : {-0.2, 0.0, 0.2}) {
      SCOPED_TRACE(o.id + ", pan " + std::to_string(pan));
      const SegmentationResult r = seeFromHead({o}, o.pose.translation(), pan, 9);
      ASSERT_EQ(r.objects.size(), 1u) << "heights found: " << ::testing::PrintToString(heights(r));
      EXPECT_NEAR(r.objects[0].landmark.dimensions.z(), o.size.z() - 0.01, 0.015);
    }
}

// What a low, oblique sensor at `sensor` sees of a table top (z = 0.75) with an open
// cylindrical container (radius r, height h, thin walls, at (x, 0)) and boxes: the
// outer front wall, and the inside only where the ray passes over the near rim. Like a
// Kinect, no depth where the surface is seen at grazing incidence (cos < 0.35), so the
// rim's left and right ends, where the outer and inner walls meet, are missing (mOSD
// learn33's bowl). Points are in a frame at the sensor (T_base_cloud = translation).
PointCloud obliqueContainerScene(const Eigen::Vector3d& sensor, double x, double r, double h,
                                 const std::vector<BoxSpec>& boxes = {}) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  const double table = 0.75;
  const Eigen::Vector3d c(x, 0, table);
  PointCloud cloud;
  auto seen = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    const Eigen::Vector3d v = (sensor - p).normalized();
    return n.dot(v) > 0.35;
  };
  // The ray from the sensor to an inner point enters the cylinder above the rim.
  auto overRim = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d s2 = (sensor - c).head<2>(), d2 = (p - sensor).head<2>();
    const double A = d2.squaredNorm(), B = 2 * s2.dot(d2), C = s2.squaredNorm() - r * r;
    const double disc = B * B - 4 * A * C;
    if (disc < 0) return true;
    const double t = (-B - std::sqrt(disc)) / (2 * A);
    return t <= 0 || sensor.z() + t * (p.z() - sensor.z()) >= table + h - 1e-6;
  };
  auto add = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p - sensor;
    cloud.points.emplace_back(float(q.x()) + noise(rng), float(q.y()) + noise(rng), float(q.z()) + noise(rng));
  };
  auto hidden = [&](const Eigen::Vector3d& p) {  // behind a box (its top and sides, coarse)
    for (const auto& b : boxes) {
      const Eigen::Vector3d lo(b.x - b.sx / 2, b.y - b.sy / 2, table), hi(b.x + b.sx / 2, b.y + b.sy / 2, table + b.sz);
      // Slab test of the segment sensor -> p against the box.
      double t0 = 0, t1 = 0.999;
      const Eigen::Vector3d d = p - sensor;
      bool hit = true;
      for (int k = 0; k < 3 && hit; ++k) {
        if (std::abs(d[k]) < 1e-12) { hit = sensor[k] >= lo[k] && sensor[k] <= hi[k]; continue; }
        double ta = (lo[k] - sensor[k]) / d[k], tb = (hi[k] - sensor[k]) / d[k];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit) return true;
    }
    return false;
  };
  for (double px = 0.3; px <= 1.3; px += 0.004)
    for (double py = -0.5; py <= 0.5; py += 0.004) {
      const Eigen::Vector3d p(px, py, table);
      if ((p - c).head<2>().norm() <= r) {
        if (overRim(p) && !hidden(p)) add(p);  // the inner bottom, where seen
      } else if ((p - c).head<2>().norm() > r + 0.002 && overRim(p) && !hidden(p)) {
        add(p);  // the table, where the container does not hide it (coarsely: its shadow)
      }
    }
  for (double a = 0; a < 2 * M_PI; a += 0.002 / r)
    for (double z = table + 0.002; z <= table + h; z += 0.002) {
      const Eigen::Vector3d n(std::cos(a), std::sin(a), 0);
      const Eigen::Vector3d p = c + r * n + Eigen::Vector3d(0, 0, z - table);
      if (hidden(p)) continue;
      if (seen(p, n)) add(p);                          // outer wall
      else if (seen(p, -n) && overRim(p)) add(p);      // inner wall, over the near rim
    }
  for (const auto& b : boxes) {
    auto face = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                    const Eigen::Vector3d& n) {
      for (double s = 0; s <= u.norm(); s += 0.002)
        for (double t = 0; t <= v.norm(); t += 0.002) {
          const Eigen::Vector3d p = o + s * u.normalized() + t * v.normalized();
          if (seen(p, n)) add(p);
        }
    };
    const Eigen::Vector3d lo(b.x - b.sx / 2, b.y - b.sy / 2, table);
    face(lo + Eigen::Vector3d(0, 0, b.sz), {b.sx, 0, 0}, {0, b.sy, 0}, Eigen::Vector3d::UnitZ());
    face(lo, {0, b.sy, 0}, {0, 0, b.sz}, -Eigen::Vector3d::UnitX());
    face(lo, {b.sx, 0, 0}, {0, 0, b.sz}, -Eigen::Vector3d::UnitY());
    face(lo + Eigen::Vector3d(0, b.sy, 0), {b.sx, 0, 0}, {0, 0, b.sz}, Eigen::Vector3d::UnitY());
  }
  cloud.width = static_cast<int>(cloud.points.size());
  return cloud;
}

// A bowl seen obliquely over its rim (mOSD learn33, test43, test55): the outer front wall
// and the far inner wall do not touch; the inside is concave and lies right behind the
// rim as seen, at the rim's height, so it joins the outer wall (join_occluded_insides).
TEST(Segmentation, ConcaveInsideSeenOverTheRimJoinsTheOuterWall) {
  const Eigen::Vector3d sensor(0.2, 0.0, 1.10);
  const Pose T = makePose(sensor.x(), sensor.y(), sensor.z(), 0, 0, 0);
  SegmentationOptions off;
  off.join_occluded_insides = false;
  for (double x : {0.75, 0.85}) {
    SCOPED_TRACE("bowl at x = " + std::to_string(x));
    const PointCloud cloud = obliqueContainerScene(sensor, x, 0.08, 0.09);
    const SegmentationResult without = segmentTabletop(cloud, T, off);
    const SegmentationResult with = segmentTabletop(cloud, T);
    ASSERT_THAT(without.status, IsOk());
    ASSERT_THAT(with.status, IsOk());
    // Without the rule the outer wall and the inside are two landmarks.
    EXPECT_EQ(without.objects.size(), 2u) << ::testing::PrintToString(heights(without));
    ASSERT_EQ(with.objects.size(), 1u) << ::testing::PrintToString(heights(with));
    EXPECT_NEAR(with.objects[0].landmark.dimensions.x(), 0.16, 0.015);
    EXPECT_NEAR(with.objects[0].landmark.dimensions.y(), 0.16, 0.015);
  }
  // Two boxes of one height, one behind the other: the far one is seen behind the near
  // one's top edge, at its height, but its faces are flat, not a concave inside.
  const PointCloud boxes = obliqueContainerScene(sensor, 2.0, 0.01, 0.01,
                                                 {{0.70, 0.0, 0, 0.08, 0.16, 0.09}, {0.85, 0.0, 0, 0.08, 0.16, 0.09}});
  const SegmentationResult two = segmentTabletop(boxes, T);
  ASSERT_THAT(two.status, IsOk());
  EXPECT_EQ(two.objects.size(), 2u) << ::testing::PrintToString(heights(two));
  // A lower box in front of the bowl hides its outer wall's lower part; the box's top is
  // 4 cm below the rim, so the inside seen behind the box is not the box's.
  const PointCloud front = obliqueContainerScene(sensor, 0.85, 0.08, 0.09, {{0.70, 0.0, 0, 0.08, 0.20, 0.05}});
  const SegmentationResult box_and_bowl = segmentTabletop(front, T);
  ASSERT_THAT(box_and_bowl.status, IsOk());
  EXPECT_EQ(box_and_bowl.objects.size(), 2u) << ::testing::PrintToString(heights(box_and_bowl));
}

// A camera optical frame (z forward, x right, y down) at `eye` looking at `target`.
Pose lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Pose P = Pose::Identity();
  P.linear().col(0) = x, P.linear().col(1) = y, P.linear().col(2) = z;
  P.translation() = eye;
  return P;
}

// A large box in the image's lower right corner, cut off by both borders, on a table
// seen along the whole lower and right borders (mOSD test58): its near part stands where
// the visible table's hull does not reach, and the rays through it meet the plane under
// itself. With table_under_corners the table goes on under the corner and the box is
// kept whole; without, its corner part is dropped.
TEST(Segmentation, TableGoesOnUnderAnImageCornerItReachesOnBothSides) {
  const Pose T_base_camera = lookAt({0.0, 0.0, 1.35}, {1.0, 0.0, 0.75});
  const sim::SimCamera camera;
  // Where the lower right corner's ray meets the table top.
  const Eigen::Vector3d ray =
      T_base_camera.linear() * Eigen::Vector3d((camera.width - 1 - camera.cx) / camera.fx,
                                               (camera.height - 1 - camera.cy) / camera.fy, 1.0);
  const Eigen::Vector3d corner = T_base_camera.translation() + (0.75 - T_base_camera.translation().z()) / ray.z() * ray;
  sim::Scene scene;
  scene.table.pose = makePose(1.0, 0, 0.75);
  scene.table.size = Eigen::Vector2d(2.0, 3.0);
  scene.objects = {object("box", sim::Shape::kBox, {0.30, 0.30, 0.10}, corner.x(), corner.y(), 0.3)};
  const sim::DepthFrame f = sim::renderDepth(scene, T_base_camera, camera, sim::KinectNoise{}, 4);
  PointCloud cloud;
  cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
  SegmentationOptions off;
  off.table_under_corners = false;
  const SegmentationResult with = segmentTabletop(cloud, T_base_camera);
  const SegmentationResult without = segmentTabletop(cloud, T_base_camera, off);
  ASSERT_THAT(with.status, IsOk());
  ASSERT_THAT(without.status, IsOk());
  // The box's pixels at least 1.5 cm above the table (below, some are table inliers).
  int box = 0, kept_with = 0, kept_without = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (f.hit[i] != 0 || !std::isfinite(cloud.points[i].z())) continue;
    if ((T_base_camera * cloud.points[i].cast<double>()).z() < 0.75 + 0.015) continue;
    ++box;
    kept_with += with.point_class[i] >= 0;
    kept_without += without.point_class[i] >= 0;
  }
  ASSERT_GT(box, 2000);
  EXPECT_LT(kept_without, 0.9 * box);
  EXPECT_GE(kept_with, 0.98 * box);
  EXPECT_EQ(with.objects.size(), 1u);
}

// A long low box with another lying across it (mOSD test24), seen from in front and above:
// the lower box's top shows in front of and behind the upper box, two pieces at one
// height with the gap between them hidden, which join (join_occluded_pieces).
TEST(Segmentation, PiecesOfOneTopSeenAroundAnOccluderJoin) {
  const Pose T_base_camera = lookAt({0.25, 0.0, 1.45}, {0.85, 0.0, 0.75});
  sim::Scene scene;
  scene.table.pose = makePose(0.9, 0, 0.75);
  scene.table.size = Eigen::Vector2d(1.2, 1.4);
  scene.objects = {object("long", sim::Shape::kBox, {0.30, 0.12, 0.06}, 0.85, 0.0, 0.0),
                   object("across", sim::Shape::kBox, {0.08, 0.26, 0.05}, 0.85, 0.0, 0.0, 0.81)};
  SegmentationOptions off;
  off.join_occluded_pieces = false;
  for (std::uint64_t seed : {4, 5}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const sim::DepthFrame f = sim::renderDepth(scene, T_base_camera, sim::SimCamera{}, sim::KinectNoise{}, seed);
    PointCloud cloud;
    cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
    const SegmentationResult with = segmentTabletop(cloud, T_base_camera);
    const SegmentationResult without = segmentTabletop(cloud, T_base_camera, off);
    ASSERT_THAT(with.status, IsOk());
    ASSERT_THAT(without.status, IsOk());
    EXPECT_EQ(without.objects.size(), 3u) << ::testing::PrintToString(heights(without));
    ASSERT_EQ(with.objects.size(), 2u) << ::testing::PrintToString(heights(with));
    // The long box's landmark spans its whole length (the pieces' outer ends).
    double longest = 0;
    for (const auto& o : with.objects) longest = std::max(longest, o.landmark.dimensions.x());
    EXPECT_NEAR(longest, 0.30, 0.02);
  }
  // Two boxes of one height in a row with a visible gap between them stay two.
  sim::Scene row = scene;
  row.objects = {object("near", sim::Shape::kBox, {0.10, 0.12, 0.06}, 0.75, 0.0, 0.0),
                 object("far", sim::Shape::kBox, {0.10, 0.12, 0.06}, 0.95, 0.0, 0.0)};
  const sim::DepthFrame g = sim::renderDepth(row, T_base_camera, sim::SimCamera{}, sim::KinectNoise{}, 4);
  PointCloud apart;
  apart.width = g.width, apart.height = g.height, apart.points = g.points;
  const SegmentationResult two = segmentTabletop(apart, T_base_camera);
  ASSERT_THAT(two.status, IsOk());
  EXPECT_EQ(two.objects.size(), 2u) << ::testing::PrintToString(heights(two));
}

TEST(Segmentation, SplitMethodOptionsAreChecked) {
  using test::expectOptionChecked;
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.smooth_angle_deg = 0; }, "smooth_angle_deg");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.flat_curvature = 0.5; }, "flat_curvature");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.convex_patch_radius = 0.001; },
                      "convex_patch_radius");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.convex_fraction = 1.5; }, "convex_fraction");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.concave_angle_deg = -1; }, "concave_angle_deg");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.near_table_radius = -0.001; },
                      "near_table_radius");
}

// The bottom centimetre of an object (below min_object_height) is cut with the table; the
// near-table recovery gives the points of that band that are clearly above the table's
// noise back to the object, and no table point, without changing the landmark.
TEST(Segmentation, NearTableRecoveryGivesTheObjectItsBottomBand) {
  const double h = 0.75;
  const BoxSpec box{0.9, 0.05, 0.3, 0.10, 0.08, 0.10};
  const PointCloud cloud = tableScene({box}, h);
  // tableScene writes the table's points first, then the box's.
  std::size_t table_points = 0;
  for (double x = 0.4; x <= 1.4; x += 0.005)
    for (double y = -0.6; y <= 0.6; y += 0.005) ++table_points;
  SegmentationOptions off;
  off.recover_near_table = false;
  const SegmentationResult without = segmentTabletop(cloud, Pose::Identity(), off);
  const SegmentationResult with = segmentTabletop(cloud, Pose::Identity());
  ASSERT_THAT(without.status, IsOk());
  ASSERT_THAT(with.status, IsOk());
  ASSERT_EQ(without.objects.size(), 1u);
  ASSERT_EQ(with.objects.size(), 1u);
  // The box's points 6-9.5 mm above the table: above 2 sigma of the noise model at this
  // range (~5 mm) and below the 1 cm cut.
  int band = 0, band_without = 0, band_with = 0;
  for (std::size_t i = table_points; i < cloud.size(); ++i) {
    const double z = cloud.points[i].z() - h;
    if (z < 0.006 || z > 0.0095) continue;
    ++band;
    band_without += without.point_class[i] == 0;
    band_with += with.point_class[i] == 0;
  }
  ASSERT_GT(band, 50);
  EXPECT_EQ(band_without, 0);
  EXPECT_GE(band_with, 0.9 * band);
  EXPECT_GE(with.near_table_points, static_cast<std::size_t>(band_with));
  EXPECT_EQ(with.objects[0].source_points, without.objects[0].source_points + with.near_table_points);
  // No table point joins the object.
  for (std::size_t i = 0; i < table_points; ++i) ASSERT_LT(with.point_class[i], 0) << "table point " << i;
  // The landmark (box and model) is the same.
  EXPECT_POSE_NEAR(with.objects[0].landmark.pose, without.objects[0].landmark.pose, 1e-12, 1e-12);
  EXPECT_TRUE(with.objects[0].landmark.dimensions.isApprox(without.objects[0].landmark.dimensions));
}

}  // namespace
}  // namespace pbd::perception

namespace pbd::perception {
namespace {

// Objects up to fine_model_max_length long keep their own input points (on the fine grid)
// as the model ICP aligns; longer ones, and every object with fine_model_grid 0, keep the
// voxel centroids. The landmark's box is the voxels' either way.
TEST(Segmentation, ShortObjectsKeepAFineModel) {
  const double h = 0.75;
  const BoxSpec small{0.8, 0.25, 0.3, 0.10, 0.06, 0.08}, large{1.0, -0.2, -0.2, 0.30, 0.20, 0.05};
  const PointCloud cloud = tableScene({small, large}, h);
  SegmentationOptions voxels_only;
  voxels_only.fine_model_grid = 0;
  const SegmentationResult fine = segmentTabletop(cloud, Pose::Identity());
  const SegmentationResult coarse = segmentTabletop(cloud, Pose::Identity(), voxels_only);
  ASSERT_THAT(fine.status, IsOk());
  ASSERT_THAT(coarse.status, IsOk());
  ASSERT_EQ(fine.objects.size(), 2u);
  ASSERT_EQ(coarse.objects.size(), 2u);
  // Objects are ordered by descending y: the small box first.
  const ObjectCluster &s = fine.objects[0], &l = fine.objects[1];
  ASSERT_LE(s.landmark.dimensions.x(), SegmentationOptions().fine_model_max_length);
  ASSERT_GT(l.landmark.dimensions.x(), SegmentationOptions().fine_model_max_length);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_POSE_NEAR(fine.objects[k].landmark.pose, coarse.objects[k].landmark.pose, 1e-12, 1e-12);
    EXPECT_TRUE(fine.objects[k].landmark.dimensions.isApprox(coarse.objects[k].landmark.dimensions));
    ASSERT_EQ(fine.objects[k].points.size(), fine.objects[k].landmark.points.size());
    for (std::size_t i = 0; i < fine.objects[k].points.size(); ++i)
      ASSERT_LT((fine.objects[k].landmark.pose * fine.objects[k].landmark.points[i].cast<double>() -
                 fine.objects[k].points[i].cast<double>())
                    .norm(),
                1e-5);
  }
  // The small box: its points are 4 mm apart with 1 mm noise, so nearly every one of those
  // above the table cut (the near-table recovery's are left out) is a 1 mm cell of its
  // own; each is within the box (up to ~3 sigma of noise outside it) and above the cut.
  std::size_t own = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    own += fine.point_class[i] == 0 && cloud.points[i].z() - h >= SegmentationOptions().min_object_height;
  EXPECT_LE(s.points.size(), own);
  EXPECT_GE(s.points.size(), 0.95 * own);
  EXPECT_GT(s.points.size(), coarse.objects[0].points.size());
  const Eigen::Vector3d half = 0.5 * s.landmark.dimensions + Eigen::Vector3d::Constant(0.005);
  for (const auto& p : s.landmark.points) ASSERT_TRUE((p.cast<double>().cwiseAbs().array() <= half.array()).all());
  for (const auto& p : s.points) ASSERT_GE(p.z() - h, SegmentationOptions().min_object_height - 1e-6);
  // The large box keeps the voxel centroids, as does everything without fine models.
  ASSERT_EQ(l.points.size(), coarse.objects[1].points.size());
  for (std::size_t i = 0; i < l.points.size(); ++i) ASSERT_EQ(l.points[i], coarse.objects[1].points[i]);
  // Same input, same model, point for point.
  const SegmentationResult again = segmentTabletop(cloud, Pose::Identity());
  ASSERT_EQ(again.objects[0].landmark.points, s.landmark.points);
}

TEST(Segmentation, FineModelOptionsAreChecked) {
  using test::expectOptionChecked;
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.fine_model_grid = -0.001; },
                      "fine_model_grid");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.fine_model_grid = 0.005; },
                      "fine_model_grid");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.fine_model_grid = 0.00005; },
                      "fine_model_grid");
  expectOptionChecked(SegmentationOptions{}, [](SegmentationOptions& o) { o.fine_model_max_length = -1; },
                      "fine_model_max_length");
}

}  // namespace
}  // namespace pbd::perception
