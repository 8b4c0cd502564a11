// Marker landmarks: tag patterns, the simulated camera, detection, pose, depth
// refinement, quality checks, file formats and bad input.
#include <cmath>
#include <filesystem>
#include <map>
#include <fstream>
#include <random>
#include <sstream>

#include "pbd/perception/marker_dataset.h"
#include "pbd/perception/markers.h"
#include "pbd/sim/marker_views.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// A frame with one tag from the simulated camera (lower supersampling: fast tests).
struct SimFrame {
  Image image;
  DepthImage depth;
};
SimFrame render(const std::vector<sim::SimTag>& tags, std::uint64_t seed = 7) {
  sim::TagRenderOptions o;
  o.supersampling = 2;
  sim::RenderedFrame f;
  EXPECT_THAT(sim::renderTags(sim::PinholeCamera{}, tags, o, seed, &f), IsOk());
  return {Image{f.width, f.height, 1, f.grey}, DepthImage{f.width, f.height, f.depth_m}};
}

sim::SimTag facingTag(int id, const Pose& camera_T_tag) {
  sim::SimTag t;
  t.id = id;
  t.size_m = 0.10;
  t.camera_T_tag = camera_T_tag;
  return t;
}

// The tag faces the camera upright: tag z towards the camera (-z of the optical
// frame), tag y up (-y of the optical frame).
Pose uprightFacing(double x, double y, double z) {
  Pose p = Pose::Identity();
  p.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

std::unique_ptr<MarkerDetector> makeDetector(const MarkerDetectorOptions& o = {}) {
  std::unique_ptr<MarkerDetector> d;
  EXPECT_THAT(MarkerDetector::Create(o, &d), IsOk());
  return d;
}

// ---------------------------------------------------------------------------------------
TEST(TagPattern, HasTheBlackBorderAndQuietZoneOfTag36h11) {
  sim::TagPattern p;
  ASSERT_THAT(sim::makeTagPattern("tag36h11", 0, &p), IsOk());
  EXPECT_EQ(p.total_width, 10);
  EXPECT_EQ(p.border_width, 8);
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(p.isWhite(i, 0) && p.isWhite(i, 9) && p.isWhite(0, i) && p.isWhite(9, i));
    if (i >= 1 && i <= 8) {
      EXPECT_TRUE(!p.isWhite(i, 1) && !p.isWhite(i, 8) && !p.isWhite(1, i) && !p.isWhite(8, i));
    }
  }
  EXPECT_EQ(sim::tagFamilySize("tag36h11"), 587);
}

TEST(TagPattern, MatchesAprilTagsOwnImages) {
  PBD_REQUIRE_SHARED_DATA("apriltag_imgs/tag36h11");
  for (int id = 0; id < 10; ++id) {
    char name[64];
    std::snprintf(name, sizeof name, "/apriltag_imgs/tag36h11/tag36_11_%05d.png", id);
    Image img;
    ASSERT_THAT(readImage(test::sharedDataDir() + name, true, &img), IsOk());
    ASSERT_EQ(img.width, 10);
    sim::TagPattern p;
    ASSERT_THAT(sim::makeTagPattern("tag36h11", id, &p), IsOk());
    for (int r = 0; r < 10; ++r)
      for (int c = 0; c < 10; ++c) EXPECT_EQ(p.isWhite(c, r), img.at(c, r) > 127) << "id " << id << " cell " << c << "," << r;
  }
}

TEST(TagPattern, RefusesUnknownFamiliesAndIds) {
  sim::TagPattern p;
  EXPECT_THAT(sim::makeTagPattern("tag99h1", 0, &p), IsErrorWith(HasSubstr("tag99h1")));
  EXPECT_THAT(sim::makeTagPattern("tag36h11", 587, &p), IsErrorWith(HasSubstr("0..586")));
  EXPECT_THAT(sim::makeTagPattern("tag36h11", -1, &p), IsErrorWith(HasSubstr("not -1")));
}

// ---------------------------------------------------------------------------------------
TEST(SimCamera, DepthFollowsTheKinectNoiseModel) {
  EXPECT_NEAR(sim::kinectAxialSigma(1.0), 0.0012 + 0.0019 * 0.36, 1e-12);
  const SimFrame f = render({});  // only the background wall at 3 m
  double sum = 0.0, sq = 0.0;
  int n = 0;
  for (float z : f.depth.depth_m) {
    ASSERT_GT(z, 0.0f);
    EXPECT_NEAR(std::round(z * 1000.0) / 1000.0, z, 1e-6);  // whole millimetres
    sum += z;
    sq += z * z;
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(mean, 3.0, 0.01);
  // sigma(3 m) = 14.0 mm; quantization (about 26 mm steps at 3 m) adds to it.
  EXPECT_GT(sd, 0.010);
  EXPECT_LT(sd, 0.025);
}

// ---------------------------------------------------------------------------------------
TEST(MarkerDetector, FindsAnUprightTagWithCornersInApriltagsOrder) {
  const Pose truth = uprightFacing(0.05, -0.03, 0.8);
  const SimFrame f = render({facingTag(42, truth)});
  auto det = makeDetector();
  MarkerDetectionResult res;
  ASSERT_THAT(det->detect(f.image, kinectV1Intrinsics(), nullptr, &res), IsOk());
  ASSERT_EQ(res.detections.size(), 1u);
  const MarkerDetection& d = res.detections[0];
  EXPECT_TRUE(d.kept) << d.drop_reason;
  EXPECT_EQ(d.id, 42);
  EXPECT_EQ(d.family, "tag36h11");
  // Corners: bottom-left, bottom-right, top-right, top-left (image y grows downwards).
  const double h = 0.05;
  const Eigen::Vector3d model[4] = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d expected = projectPinhole(kinectV1Intrinsics(), truth * model[i]);
    EXPECT_NEAR(d.corners[i].x(), expected.x(), 0.3) << "corner " << i;
    EXPECT_NEAR(d.corners[i].y(), expected.y(), 0.3) << "corner " << i;
  }
  EXPECT_LT(d.corners[0].x(), d.corners[1].x());
  EXPECT_GT(d.corners[0].y(), d.corners[3].y());
  EXPECT_POSE_NEAR(truth, d.camera_T_tag, 0.005, 2.0 * M_PI / 180.0);
  EXPECT_FALSE(d.depth_refined);
  EXPECT_EQ(d.depth_note, "no depth image");
  EXPECT_GT(d.decision_margin, 50.0);
  EXPECT_LT(d.reprojection_error_px, 0.3);

  const auto landmarks = markerLandmarks(res);
  ASSERT_EQ(landmarks.size(), 1u);
  EXPECT_EQ(landmarks[0].name, "marker 42");
  EXPECT_EQ(landmarks[0].type, LandmarkType::kMarker);
  EXPECT_EQ(landmarks[0].marker_id, 42);
  std::string why;
  EXPECT_TRUE(isValidLandmark(landmarks[0], &why)) << why;
}

TEST(MarkerDetector, TiltedTagsAtRandomPosesWithDepthRefinement) {
  sim::MarkerViewRanges ranges;  // 0.5-1.5 m, 0-60 deg
  std::mt19937_64 rng(11);
  auto det = makeDetector();
  for (int i = 0; i < 4; ++i) {
    const sim::MarkerView v = sim::sampleMarkerView(sim::PinholeCamera{}, ranges, rng);
    const SimFrame f = render({v.tag}, rng());
    MarkerDetectionResult res;
    ASSERT_THAT(det->detect(f.image, kinectV1Intrinsics(), &f.depth, &res), IsOk());
    const auto kept = res.kept();
    ASSERT_EQ(kept.size(), 1u) << "view " << i << " at " << v.distance_m << " m, " << v.tilt_deg << " deg";
    EXPECT_EQ(kept[0]->id, v.tag.id);
    EXPECT_TRUE(kept[0]->depth_refined) << kept[0]->depth_note;
    EXPECT_GT(kept[0]->depth_pixels, 100);
    // Loose bounds: this checks frames and conventions; accuracy is `pbd eval-markers`' job.
    EXPECT_POSE_NEAR(v.tag.camera_T_tag, kept[0]->camera_T_tag, 0.01, 3.0 * M_PI / 180.0);
    EXPECT_POSE_NEAR(v.tag.camera_T_tag, kept[0]->camera_T_tag_corners, 0.02, 3.0 * M_PI / 180.0);
  }
}

// Tags printed on a table top and on the faces of a box standing on a table: the
// surfaces are where the view says (noise-free depth of a surface point outside the
// tag), the tag is found and its depth-refined pose matches the truth.
TEST(MarkerDetector, TagsOnTablesAndObjectsAtKnownPoses) {
  const sim::PinholeCamera cam;
  auto det = makeDetector();
  std::map<std::string, int> seen;
  for (const std::string placement : {"table", "object"}) {
    sim::MarkerViewRanges ranges;
    ranges.placement = placement;
    std::mt19937_64 rng(placement == "table" ? 21 : 22);
    for (int i = 0; i < 3; ++i) {
      const sim::MarkerView v = sim::sampleMarkerView(cam, ranges, rng);
      ++seen[v.placement];
      ASSERT_FALSE(v.surfaces.empty());
      if (placement == "table") {
        EXPECT_EQ(v.placement, "table");
      } else {
        EXPECT_TRUE(v.placement == "object_top" || v.placement == "object_side") << v.placement;
        EXPECT_EQ(v.surfaces.size(), 7u);  // six box faces and the table
        // The tag's centre is on the box's surface: inside the box's slab along each axis.
        const Eigen::Vector3d c = v.camera_T_box.inverse() * v.tag.camera_T_tag.translation();
        EXPECT_NEAR((c.cwiseAbs() - 0.5 * v.box_size).maxCoeff(), 0.0, 1e-9);
      }
      sim::TagRenderOptions o;
      o.supersampling = 2;
      sim::RenderedFrame f;
      ASSERT_THAT(sim::renderScene(cam, sim::markerViewScene(v), o, rng(), &f), IsOk());
      // A point of the tag's plane just outside its quiet zone, inside the face: the
      // rendered (noise-free) depth there is that point's z, so the surface is rendered
      // around the tag. The face holds the tag's quiet zone turned any way (+5 mm).
      {
        sim::TagPattern pat;
        ASSERT_THAT(sim::makeTagPattern(v.tag.family, v.tag.id, &pat), IsOk());
        const double half = 0.5 * v.tag.size_m * pat.total_width / pat.border_width;
        const Eigen::Vector3d p = v.tag.camera_T_tag * Eigen::Vector3d(half + 0.003, 0.0, 0.0);
        const Eigen::Vector2d uv = projectPinhole(cam, p);
        const int u = static_cast<int>(std::lround(uv.x())), w = static_cast<int>(std::lround(uv.y()));
        if (u >= 0 && w >= 0 && u < f.width && w < f.height) {
          const Eigen::Vector3d ray = backprojectPinhole(cam, u, w, 1.0);
          const Eigen::Vector3d n = v.tag.camera_T_tag.linear().col(2);
          const double z_plane = n.dot(v.tag.camera_T_tag.translation()) / n.dot(ray);
          EXPECT_NEAR(f.true_depth_m[static_cast<std::size_t>(w) * f.width + u], z_plane, 2e-4) << v.placement;
        }
      }
      const Image image{f.width, f.height, 1, f.grey};
      const DepthImage depth{f.width, f.height, f.depth_m};
      MarkerDetectionResult res;
      ASSERT_THAT(det->detect(image, kinectV1Intrinsics(), &depth, &res), IsOk());
      const auto kept = res.kept();
      ASSERT_EQ(kept.size(), 1u) << v.placement << " view " << i << " at " << v.distance_m << " m, " << v.tilt_deg
                                 << " deg";
      EXPECT_EQ(kept[0]->id, v.tag.id);
      EXPECT_TRUE(kept[0]->depth_refined) << v.placement << ": " << kept[0]->depth_note;
      EXPECT_POSE_NEAR(v.tag.camera_T_tag, kept[0]->camera_T_tag, 0.01, 3.0 * M_PI / 180.0);
    }
  }
  EXPECT_EQ(seen["table"], 3);
  EXPECT_EQ(seen["object_top"] + seen["object_side"], 3);
}

TEST(MarkerViews, PlacementIsCheckedAndMixedUsesAllThree) {
  sim::MarkerViewRanges r;
  r.placement = "wall";
  EXPECT_THAT(sim::checkRanges(r), IsErrorWith(HasSubstr("placement 'wall'")));
  r.placement = "mixed";
  EXPECT_THAT(sim::checkRanges(r), IsOk());
  std::mt19937_64 rng(5);
  std::map<std::string, int> n;
  for (int i = 0; i < 60; ++i) ++n[sim::sampleMarkerView(sim::PinholeCamera{}, r, rng).placement];
  EXPECT_GT(n["board"], 5);
  EXPECT_GT(n["table"], 5);
  EXPECT_GT(n["object_top"] + n["object_side"], 5);
}

TEST(MarkerDetector, ReportsPosesInTheBaseFrame) {
  const Pose truth = uprightFacing(0.0, 0.0, 0.7);
  const SimFrame f = render({facingTag(3, truth)});
  MarkerDetectorOptions o;
  o.base_T_camera = makePose(0.1, 0.0, 1.2, -M_PI / 2, 0.0, -M_PI / 2);  // optical frame of a forward camera
  auto det = makeDetector(o);
  MarkerDetectionResult res;
  ASSERT_THAT(det->detect(f.image, kinectV1Intrinsics(), &f.depth, &res), IsOk());
  ASSERT_EQ(res.kept().size(), 1u);
  EXPECT_POSE_NEAR(o.base_T_camera * truth, res.kept()[0]->base_T_tag, 0.005, 0.03);
  EXPECT_POSE_NEAR(o.base_T_camera * res.kept()[0]->camera_T_tag, markerLandmarks(res)[0].pose, 1e-12, 1e-12);
}

TEST(MarkerDetector, DropsTagsBelowTheQualityThresholdsAndSaysWhy) {
  const SimFrame f = render({facingTag(5, uprightFacing(0, 0, 0.8))});
  MarkerDetectorOptions o;
  o.min_decision_margin = 1000.0;
  MarkerDetectionResult res;
  ASSERT_THAT(makeDetector(o)->detect(f.image, kinectV1Intrinsics(), nullptr, &res), IsOk());
  ASSERT_EQ(res.detections.size(), 1u);
  EXPECT_FALSE(res.detections[0].kept);
  EXPECT_THAT(res.detections[0].drop_reason, HasSubstr("decision margin"));
  EXPECT_TRUE(markerLandmarks(res).empty());

  o = MarkerDetectorOptions{};
  o.max_reprojection_error_px = 1e-6;
  ASSERT_THAT(makeDetector(o)->detect(f.image, kinectV1Intrinsics(), nullptr, &res), IsOk());
  ASSERT_EQ(res.detections.size(), 1u);
  EXPECT_FALSE(res.detections[0].kept);
  EXPECT_THAT(res.detections[0].drop_reason, HasSubstr("reprojection error"));
}

TEST(MarkerDetector, KeepsOneLandmarkPerId) {
  const SimFrame f = render({facingTag(9, uprightFacing(-0.15, 0, 0.8)), facingTag(9, uprightFacing(0.15, 0, 0.8))});
  MarkerDetectionResult res;
  ASSERT_THAT(makeDetector()->detect(f.image, kinectV1Intrinsics(), nullptr, &res), IsOk());
  ASSERT_EQ(res.detections.size(), 2u);
  EXPECT_EQ(res.kept().size(), 1u);
  int dropped = 0;
  for (const auto& d : res.detections)
    if (!d.kept) dropped += d.drop_reason.find("seen twice") != std::string::npos;
  EXPECT_EQ(dropped, 1);
}

TEST(MarkerDetector, RefusesDepthThatDisagreesWithTheCorners) {
  const Pose truth = uprightFacing(0, 0, 0.8);
  SimFrame f = render({facingTag(1, truth)});
  for (float& z : f.depth.depth_m) z += 0.10f;  // depth not registered: 10 cm off
  MarkerDetectionResult res;
  ASSERT_THAT(makeDetector()->detect(f.image, kinectV1Intrinsics(), &f.depth, &res), IsOk());
  ASSERT_EQ(res.kept().size(), 1u);
  EXPECT_FALSE(res.kept()[0]->depth_refined);
  EXPECT_THAT(res.kept()[0]->depth_note, HasSubstr("would move the tag"));
  EXPECT_POSE_NEAR(truth, res.kept()[0]->camera_T_tag, 0.005, 0.03);

  std::fill(f.depth.depth_m.begin(), f.depth.depth_m.end(), 0.0f);  // no returns
  ASSERT_THAT(makeDetector()->detect(f.image, kinectV1Intrinsics(), &f.depth, &res), IsOk());
  ASSERT_EQ(res.kept().size(), 1u);
  EXPECT_THAT(res.kept()[0]->depth_note, HasSubstr("valid depth pixels"));
}

TEST(MarkerDetector, RefusesBadInputWithAClearMessage) {
  const SimFrame f = render({facingTag(1, uprightFacing(0, 0, 0.8))});
  auto det = makeDetector();
  MarkerDetectionResult res;
  EXPECT_THAT(det->detect(Image{}, kinectV1Intrinsics(), nullptr, &res), IsErrorWith(HasSubstr("empty")));
  DepthImage small{320, 240, std::vector<float>(320 * 240, 1.0f)};
  EXPECT_THAT(det->detect(f.image, kinectV1Intrinsics(), &small, &res),
              IsErrorWith(HasSubstr("depth image is 320x240 but the image is 640x480")));
  CameraIntrinsics k = kinectV1Intrinsics();
  k.width = 1280;
  EXPECT_THAT(det->detect(f.image, k, nullptr, &res), IsErrorWith(HasSubstr("intrinsics are for 1280x480")));
  k = kinectV1Intrinsics();
  k.fx = -1;
  EXPECT_THAT(det->detect(f.image, k, nullptr, &res), IsErrorWith(HasSubstr("focal")));
}

TEST(MarkerDetectorOptions, IsValidNamesTheField) {
  std::string why;
  EXPECT_TRUE(MarkerDetectorOptions{}.IsValid(&why)) << why;
  MarkerDetectorOptions o;
  o.families = {"tag36h11", "tagNope"};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("tagNope"));
  o = {};
  o.default_tag_size_m = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("default_tag_size_m"));
  o = {};
  o.tag_sizes_m[4] = -0.1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("id 4"));
  o = {};
  o.quad_decimate = 0.5;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("quad_decimate"));
  o = {};
  o.base_T_camera.linear() *= 2.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("base_T_camera"));
  std::unique_ptr<MarkerDetector> d;
  EXPECT_THAT(MarkerDetector::Create(o, &d), IsErrorWith(HasSubstr("base_T_camera")));
  o = {};
  o.tag_sizes_m[7] = 0.2;
  EXPECT_DOUBLE_EQ(o.tagSize(7), 0.2);
  EXPECT_DOUBLE_EQ(o.tagSize(8), 0.10);
}

TEST(MarkerDetector, OtherFamiliesAndColourImages) {
  sim::SimTag tag = facingTag(12, uprightFacing(0.0, 0.0, 0.7));
  tag.family = "tag25h9";
  const SimFrame f = render({tag});
  Image rgb{f.image.width, f.image.height, 3, {}};
  for (std::uint8_t v : f.image.data) rgb.data.insert(rgb.data.end(), {v, v, v});
  MarkerDetectorOptions o;
  o.families = {"tag36h11", "tag25h9"};
  MarkerDetectionResult res;
  ASSERT_THAT(makeDetector(o)->detect(rgb, kinectV1Intrinsics(), nullptr, &res), IsOk());
  ASSERT_EQ(res.kept().size(), 1u);
  EXPECT_EQ(res.kept()[0]->family, "tag25h9");
  EXPECT_EQ(res.kept()[0]->id, 12);
  // The default (tag36h11 only) does not report it.
  ASSERT_THAT(makeDetector()->detect(rgb, kinectV1Intrinsics(), nullptr, &res), IsOk());
  EXPECT_TRUE(res.kept().empty());
}

TEST(MarkerDetector, DistortionCoefficientsGoThroughOpenCvsModel) {
  const Pose truth = uprightFacing(0.1, 0.05, 0.9);
  const SimFrame f = render({facingTag(8, truth)});
  CameraIntrinsics k = kinectV1Intrinsics();
  MarkerDetectionResult plain, distorted;
  ASSERT_THAT(makeDetector()->detect(f.image, k, &f.depth, &plain), IsOk());
  // Negligible but non-zero distortion: the undistortion path runs and agrees.
  k.distortion = {1e-9, 0.0, 0.0, 0.0, 0.0};
  ASSERT_TRUE(k.hasDistortion());
  ASSERT_THAT(makeDetector()->detect(f.image, k, &f.depth, &distorted), IsOk());
  ASSERT_EQ(plain.kept().size(), 1u);
  ASSERT_EQ(distorted.kept().size(), 1u);
  EXPECT_TRUE(distorted.kept()[0]->depth_refined);
  EXPECT_POSE_NEAR(plain.kept()[0]->camera_T_tag, distorted.kept()[0]->camera_T_tag, 1e-5, 1e-5);
  // Strong barrel distortion the image does not have: the pose moves, the tag is still found.
  k.distortion = {-0.3, 0.1, 0.0, 0.0, 0.0};
  ASSERT_THAT(makeDetector()->detect(f.image, k, nullptr, &distorted), IsOk());
  ASSERT_EQ(distorted.detections.size(), 1u);
  EXPECT_GT(poseDistance(truth, distorted.detections[0].camera_T_tag).translation, 0.001);
}

// ---------------------------------------------------------------------------------------
TEST(Intrinsics, JsonRoundTripAndErrors) {
  test::TempDir dir;
  CameraIntrinsics k = kinectV1Intrinsics();
  k.distortion = {0.1, -0.2, 0.001, 0.002, 0.05};
  ASSERT_THAT(saveIntrinsicsJson(dir.file("k.json"), k), IsOk());
  CameraIntrinsics back;
  ASSERT_THAT(loadIntrinsics(dir.file("k.json"), &back), IsOk());
  EXPECT_EQ(back.width, 640);
  EXPECT_DOUBLE_EQ(back.cx, 319.5);
  EXPECT_EQ(back.distortion, k.distortion);

  test::writeFile(dir.file("missing.json"), R"({"width": 640, "height": 480, "fx": 525, "fy": 525, "cx": 319.5})");
  EXPECT_THAT(loadIntrinsics(dir.file("missing.json"), &back), IsErrorWith(HasSubstr("\"cy\"")));
  test::writeFile(dir.file("broken.json"), "{\"width\": 640,");
  EXPECT_THAT(loadIntrinsics(dir.file("broken.json"), &back), IsErrorWith(HasSubstr("not valid JSON")));
  test::writeFile(dir.file("bad_dist.json"),
                  R"({"width": 640, "height": 480, "fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5, "distortion": [1, 2, 3]})");
  EXPECT_THAT(loadIntrinsics(dir.file("bad_dist.json"), &back), IsErrorWith(HasSubstr("got 3")));
  test::writeFile(dir.file("neg.json"), R"({"width": 640, "height": 480, "fx": 0, "fy": 525, "cx": 319.5, "cy": 239.5})");
  EXPECT_THAT(loadIntrinsics(dir.file("neg.json"), &back), IsErrorWith(HasSubstr("neg.json")));
  EXPECT_THAT(loadIntrinsics(dir.file("nope.json"), &back), IsErrorWith(HasSubstr("cannot be opened")));
  test::writeFile(dir.file("k.txt"), "525 525");
  EXPECT_THAT(loadIntrinsics(dir.file("k.txt"), &back), IsErrorWith(HasSubstr("unknown format")));
}

// fuzz_intrinsics (UBSan): its input, an image_height of 4e84, was converted to int before
// any check. Every side must be a whole number of pixels in 1..32768 in either format.
TEST(Intrinsics, AnImageSideThatIsNotAWholeNumberOfPixelsIsRefusedBeforeItIsConverted) {
  test::TempDir dir;
  CameraIntrinsics k;
  test::writeFile(dir.file("fuzz.yaml"),
                  "image_width: 109\nimage_height: 4e84\ncamera_namead\ncamera_matrix:\n  rows: ima\n"
                  "  data: [1, 0, 0,, 5\t\t\t[0, 0, 0, 0, 0]\n");
  EXPECT_THAT(loadIntrinsics(dir.file("fuzz.yaml"), &k),
              IsErrorWith(AllOf(HasSubstr("fuzz.yaml"), HasSubstr("image_height 4e+84 is not a whole number of pixels"))));
  const std::string matrix = "camera_matrix:\n  data: [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]\n";
  test::writeFile(dir.file("half.yaml"), "image_width: 640.5\nimage_height: 480\n" + matrix);
  EXPECT_THAT(loadIntrinsics(dir.file("half.yaml"), &k), IsErrorWith(HasSubstr("image_width 640.5")));
  test::writeFile(dir.file("edge.yaml"), "image_width: 32768\nimage_height: 1\n" + matrix);
  ASSERT_THAT(loadIntrinsics(dir.file("edge.yaml"), &k), IsOk());
  EXPECT_EQ(k.width, 32768);
  EXPECT_EQ(k.height, 1);
  // 2^32 + 1 would wrap to a width of 1 in an int.
  test::writeFile(dir.file("wide.json"),
                  R"({"width": 4294967297, "height": 480, "fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5})");
  EXPECT_THAT(loadIntrinsics(dir.file("wide.json"), &k),
              IsErrorWith(AllOf(HasSubstr("wide.json"), HasSubstr("width 4.29497e+09 is not a whole number"))));
  test::writeFile(dir.file("zero.json"), R"({"width": 640, "height": 0, "fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5})");
  EXPECT_THAT(loadIntrinsics(dir.file("zero.json"), &k), IsErrorWith(HasSubstr("height 0 is not")));
}

TEST(Intrinsics, ReadsRosCameraInfoYaml) {
  test::TempDir dir;
  test::writeFile(dir.file("cam.yaml"), R"(image_width: 640
image_height: 480
camera_name: head_camera   # from camera_calibration
camera_matrix:
  rows: 3
  cols: 3
  data: [ 520.5, 0, 321.25,
          0, 521.5, 240.75,
          0, 0, 1 ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.01, -0.02, 0, 0, 0.003]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
)");
  CameraIntrinsics k;
  ASSERT_THAT(loadIntrinsics(dir.file("cam.yaml"), &k), IsOk());
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 520.5);
  EXPECT_DOUBLE_EQ(k.fy, 521.5);
  EXPECT_DOUBLE_EQ(k.cx, 321.25);
  EXPECT_DOUBLE_EQ(k.cy, 240.75);
  EXPECT_EQ(k.distortion, (std::vector<double>{0.01, -0.02, 0, 0, 0.003}));
  test::writeFile(dir.file("bad.yaml"), "image_width: 640\nimage_height: 480\ncamera_matrix:\n  data: [1, 2]\n");
  EXPECT_THAT(loadIntrinsics(dir.file("bad.yaml"), &k), IsErrorWith(HasSubstr("9 numbers")));
}

TEST(ImageIo, ClearErrorsForUnreadableFiles) {
  test::TempDir dir;
  Image img;
  EXPECT_THAT(readImage(dir.file("none.png"), true, &img), IsErrorWith(HasSubstr("no such file")));
  test::writeFile(dir.file("text.png"), "this is not a PNG");
  EXPECT_THAT(readImage(dir.file("text.png"), true, &img), IsErrorWith(HasSubstr("cannot be decoded")));
  EXPECT_THAT(readImage(dir.path().string(), true, &img), IsErrorWith(HasSubstr("directory")));
  // An 8-bit image is not a depth image.
  ASSERT_THAT(writeImage(dir.file("grey.png"), Image{4, 3, 1, std::vector<std::uint8_t>(12, 9)}), IsOk());
  DepthImage depth;
  EXPECT_THAT(readDepthPng(dir.file("grey.png"), &depth), IsErrorWith(HasSubstr("16-bit")));
}

TEST(ImageIo, DepthPngIsMillimetres) {
  test::TempDir dir;
  DepthImage d{3, 2, {0.0f, 0.5f, 1.2345f, 2.0f, 70.0f, -1.0f}};
  ASSERT_THAT(writeDepthPng(dir.file("d.png"), d), IsOk());
  DepthImage back;
  ASSERT_THAT(readDepthPng(dir.file("d.png"), &back), IsOk());
  ASSERT_EQ(back.width, 3);
  const std::vector<float> expected = {0.0f, 0.5f, 1.235f, 2.0f, 0.0f, 0.0f};  // out of range -> 0
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(back.depth_m[i], expected[i], 1e-6) << i;
}

// ---------------------------------------------------------------------------------------
// AprilTag's own regression photos: pbd must find the same detections as the
// reference files (recorded by apriltag with quad_decimate 1, refine_edges off).
struct RefDetection {
  int id;
  std::array<Eigen::Vector2d, 4> corners;
};
std::vector<RefDetection> readReference(const std::string& path) {
  std::vector<RefDetection> out;
  std::istringstream in(test::readFile(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    for (char& c : line)
      if (c == ',' || c == '(' || c == ')') c = ' ';
    std::istringstream ls(line);
    RefDetection r;
    ls >> r.id;
    for (auto& c : r.corners) ls >> c.x() >> c.y();
    EXPECT_FALSE(ls.fail()) << "bad reference line in " << path << ": " << line;
    out.push_back(r);
  }
  return out;
}

TEST(RealImages, SameDetectionsAsAprilTagsReferenceFiles) {
  PBD_REQUIRE_SHARED_DATA("apriltag_test/data");
  MarkerDetectorOptions o;
  o.quad_decimate = 1.0;
  o.refine_edges = false;
  o.min_decision_margin = 0.0;
  auto det = makeDetector(o);
  int total = 0;
  for (const char* stem : {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c", "34139872896_defdb2f8d9_c"}) {
    const std::string base = test::sharedDataDir() + "/apriltag_test/data/" + stem;
    const auto ref = readReference(base + ".txt");
    Image img;
    ASSERT_THAT(readImage(base + ".jpg", true, &img), IsOk());
    // Poses are not compared (the photos have no calibration): any plausible camera.
    CameraIntrinsics k;
    k.width = img.width;
    k.height = img.height;
    k.fx = k.fy = 800.0;
    k.cx = (img.width - 1) / 2.0;
    k.cy = (img.height - 1) / 2.0;
    MarkerDetectionResult res;
    ASSERT_THAT(det->detect(img, k, nullptr, &res), IsOk());
    EXPECT_EQ(res.detections.size(), ref.size()) << stem;
    // Each reference detection has a detection with its id and all four corners (in
    // apriltag's pixel convention, the reference's) within 1 px, in the same order.
    std::vector<bool> used(res.detections.size(), false);
    double worst = 0.0;
    for (const auto& r : ref) {
      int match = -1;
      double match_err = 1e9;
      for (std::size_t i = 0; i < res.detections.size(); ++i) {
        const auto& d = res.detections[i];
        if (used[i] || d.id != r.id) continue;
        double err = 0.0;
        for (int c = 0; c < 4; ++c) {
          const Eigen::Vector2d apriltag_px = d.corners[c] + Eigen::Vector2d::Constant(o.apriltag_pixel_offset_px);
          err = std::max(err, (apriltag_px - r.corners[c]).norm());
        }
        if (err < match_err) match_err = err, match = static_cast<int>(i);
      }
      ASSERT_GE(match, 0) << stem << ": no detection of id " << r.id << " left";
      EXPECT_LE(match_err, 1.0) << stem << ": reference tag at (" << r.corners[0].transpose() << ")";
      if (match_err <= 1.0) used[match] = true;
      worst = std::max(worst, match_err);
      ++total;
    }
    RecordProperty(std::string("worst_corner_error_px_") + stem, std::to_string(worst));
  }
  EXPECT_EQ(total, 47);
}

// ---------------------------------------------------------------------------------------
TEST(MarkerDataset, WriteLoadEvaluate) {
  test::TempDir dir;
  MarkerDataset set;
  set.directory = dir.path().string();
  set.intrinsics = kinectV1Intrinsics();
  set.generator_json = R"({"tool": "test"})";
  std::mt19937_64 rng(3);
  for (int i = 0; i < 3; ++i) {
    const sim::MarkerView v = sim::sampleMarkerView(sim::PinholeCamera{}, sim::MarkerViewRanges{}, rng);
    const SimFrame f = render({v.tag}, rng());
    MarkerTruthFrame tf;
    tf.image = "f" + std::to_string(i) + ".png";
    tf.depth = "d" + std::to_string(i) + ".png";
    ASSERT_THAT(writeImage(dir.file(tf.image), f.image), IsOk());
    ASSERT_THAT(writeDepthPng(dir.file(tf.depth), f.depth), IsOk());
    tf.tags.push_back({v.tag.family, v.tag.id, v.tag.size_m, v.tag.camera_T_tag, v.distance_m, v.tilt_deg});
    if (i == 1) tf.tags.back().placement = "object_side";
    set.frames.push_back(tf);
  }
  ASSERT_THAT(writeMarkerDatasetIndex(set), IsOk());
  MarkerDataset back;
  ASSERT_THAT(loadMarkerDataset(set.directory, &back), IsOk());
  ASSERT_EQ(back.frames.size(), 3u);
  EXPECT_EQ(back.frames[1].tags[0].id, set.frames[1].tags[0].id);
  EXPECT_EQ(back.frames[1].tags[0].placement, "object_side");
  EXPECT_EQ(back.frames[0].tags[0].placement, "board");
  EXPECT_POSE_NEAR(set.frames[2].tags[0].camera_T_tag, back.frames[2].tags[0].camera_T_tag, 1e-9, 1e-9);
  int calls = 0;
  MarkerEvalReport report;
  auto det = makeDetector();
  ASSERT_THAT(evaluateMarkerDataset(back, det.get(), true, &report, [&](int, int) { ++calls; }), IsOk());
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(report.tags, 3);
  ASSERT_EQ(report.by_placement.size(), 2u);
  EXPECT_EQ(report.by_placement.at("object_side").tags, 1);
  EXPECT_EQ(report.by_placement.at("board").tags, 2);
  EXPECT_EQ(report.detected, 3);
  EXPECT_EQ(report.false_positives, 0);
  EXPECT_DOUBLE_EQ(report.detection_rate, 1.0);
  EXPECT_LT(report.median_position_error_m, 0.01);
  EXPECT_THAT(markerEvalReportJson(report), HasSubstr("\"median_position_error_m\""));
  EXPECT_THAT(markerEvalReportJson(report), HasSubstr("\"detection_rate\""));
  EXPECT_THAT(markerEvalReportJson(report), HasSubstr("\"median_rotation_error_deg\""));

  EXPECT_THAT(loadMarkerDataset(dir.file("nothing"), &back), IsErrorWith(HasSubstr("not a directory")));
  test::writeFile(dir.file("truth.json"), R"({"format": "other"})");
  EXPECT_THAT(loadMarkerDataset(set.directory, &back), IsErrorWith(HasSubstr("pbd-markers-1")));
}

TEST(MarkerEvaluator, BinsMissesAndFalsePositives) {
  MarkerEvaluator eval({0.5, 1.0, 1.5}, {0.0, 30.0, 60.0});
  MarkerTruthTag near{"tag36h11", 1, 0.1, uprightFacing(0, 0, 0.6), 0.6, 10.0};
  MarkerTruthTag far{"tag36h11", 2, 0.1, uprightFacing(0, 0, 1.4), 1.4, 50.0};
  MarkerDetectionResult r;
  MarkerDetection d;
  d.family = "tag36h11";
  d.id = 1;
  d.kept = true;
  d.camera_T_tag = uprightFacing(0.003, 0, 0.6);
  d.camera_T_tag_corners = uprightFacing(0.006, 0, 0.6);
  r.detections.push_back(d);
  d.id = 77;  // not in the truth
  r.detections.push_back(d);
  eval.addFrame({near, far}, r);
  const MarkerEvalReport rep = eval.report();
  EXPECT_EQ(rep.tags, 2);
  EXPECT_EQ(rep.detected, 1);
  EXPECT_EQ(rep.false_positives, 1);
  EXPECT_DOUBLE_EQ(rep.detection_rate, 0.5);
  EXPECT_NEAR(rep.median_position_error_m, 0.003, 1e-12);
  EXPECT_NEAR(rep.corners_median_position_error_m, 0.006, 1e-12);
  ASSERT_EQ(rep.by_distance.size(), 2u);
  EXPECT_EQ(rep.by_distance[0].detected, 1);
  EXPECT_EQ(rep.by_distance[1].tags, 1);
  EXPECT_EQ(rep.by_distance[1].detected, 0);
  EXPECT_EQ(rep.by_tilt[1].tags, 1);
}

}  // namespace
}  // namespace pbd::perception
