// Cloud readers and writers: every PCD encoding, PLY, depth PNG; clear errors on bad input.
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

#include "pbd/perception/cloud.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

PointCloud smallOrganized() {
  PointCloud c;
  c.width = 4, c.height = 3;
  for (int i = 0; i < 12; ++i) {
    c.points.emplace_back(0.1f * i, -0.2f * i, 1.0f + 0.01f * i);
    c.rgb.push_back(0x102030u + static_cast<std::uint32_t>(i));
    c.labels.push_back(static_cast<std::uint32_t>(i % 3));
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.points[5] = Eigen::Vector3f(nan, nan, nan);
  return c;
}

void expectSame(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a.points[i].x())) {
      EXPECT_FALSE(std::isfinite(b.points[i].x())) << i;
      continue;
    }
    EXPECT_NEAR((a.points[i] - b.points[i]).norm(), 0.0, 1e-6) << i;
  }
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.labels, b.labels);
}

class PcdRoundTrip : public ::testing::TestWithParam<PcdEncoding> {};

TEST_P(PcdRoundTrip, KeepsPointsColoursLabelsAndLayout) {
  test::TempDir dir;
  const PointCloud c = smallOrganized();
  ASSERT_THAT(writePcd(dir.file("c.pcd"), c, GetParam()), IsOk());
  PointCloud back;
  ASSERT_THAT(loadCloud(dir.file("c.pcd"), &back), IsOk());
  expectSame(c, back);
  EXPECT_TRUE(back.organized());
  EXPECT_EQ(back.countFinite(), 11u);
}
INSTANTIATE_TEST_SUITE_P(AllEncodings, PcdRoundTrip,
                         ::testing::Values(PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed));

TEST(Pcd, ReadsHandWrittenAsciiWithRgbFloatAndNoCount) {
  const std::string text =
      "# comment\nVERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 2\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 4.2108e+06\nnan nan nan 0\n";
  PointCloud c;
  ASSERT_THAT(parsePcd(text, "mem.pcd", &c), IsOk());
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_FALSE(std::isfinite(c.points[1].x()));
  EXPECT_EQ(c.rgb.size(), 2u);
}

// Found by tests/fuzz/fuzz_pcd (UBSan: a NaN label converted to uint32): a label or an
// integer colour that is not a whole number in 0..2^32-1 is refused, naming the point.
TEST(Pcd, RefusesLabelsAndColoursThatAreNotWholeNumbers) {
  const std::string head = "VERSION .7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n";
  PointCloud c;
  for (const char* label : {"nan", "-1", "1e10", "2.5"})
    EXPECT_THAT(parsePcd(head + "DATA ascii\n1 2 3 " + label + "\n", "mem.pcd", &c),
                IsErrorWith(HasSubstr("label of point 0 is"))) << label;
  const float nan = std::numeric_limits<float>::quiet_NaN(), xyz[3] = {1, 2, 3};
  std::string binary = head + "DATA binary\n";
  binary.append(reinterpret_cast<const char*>(xyz), 12).append(reinterpret_cast<const char*>(&nan), 4);
  EXPECT_THAT(parsePcd(binary, "mem.pcd", &c), IsErrorWith(HasSubstr("not a whole number in 0..4294967295")));
  EXPECT_THAT(parsePcd("VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n"
                       "DATA ascii\n1 2 3 -7\n", "mem.pcd", &c),
              IsErrorWith(HasSubstr("rgb of point 0 is")));
  EXPECT_THAT(parsePcd(head + "DATA ascii\n1 2 3 7\n", "mem.pcd", &c), IsOk());
  EXPECT_EQ(c.labels.at(0), 7u);
  // The fuzzer's own input (binary, a float label field holding NaN).
  std::ifstream in(std::string(PBD_SOURCE_DIR) + "/tests/perception/fixtures/fuzz_pcd_nan_label.pcd", std::ios::binary);
  const std::string found((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(found.empty());
  EXPECT_FALSE(parsePcd(found, "fuzz_pcd_nan_label.pcd", &c).ok());
}

TEST(Pcd, AWidthTimesHeightBeyondAnyCloudIsRefusedBeforeItIsMultiplied) {
  // From fuzz_pcd (UBSan: signed overflow of WIDTH * HEIGHT in the header check).
  PointCloud c;
  const std::string head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 8888888888888888888\nHEIGHT 2\n";
  EXPECT_THAT(parsePcd(head + "DATA ascii\n", "huge.pcd", &c),
              IsErrorWith(AllOf(HasSubstr("huge.pcd"), HasSubstr("implausible point count (WIDTH 8888888888888888888"))));
  EXPECT_THAT(parsePcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 20000\nHEIGHT 20000\nDATA ascii\n", "big.pcd", &c),
              IsErrorWith(HasSubstr("implausible point count")));
  EXPECT_TRUE(c.empty());
}

TEST(Pcd, DataThatCannotHoldTheHeadersPointsIsRefusedBeforeTheyAreAllocated) {
  // From fuzz_pcd (out of memory: 100 bytes saying 72 x 2033333 points took 2 GB).
  PointCloud c;
  const std::string head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 72\nHEIGHT 2033333\n";
  EXPECT_THAT(parsePcd(head + "DATA ascii\n1\n", "tall.pcd", &c),
              IsErrorWith(AllOf(HasSubstr("tall.pcd"), HasSubstr("truncated ascii data: the header says 146399976 points"))));
  EXPECT_THAT(parsePcd(head + "DATA binary\n0123", "tall.pcd", &c),
              IsErrorWith(HasSubstr("truncated binary data: 4 bytes, 146399976 points need 1756799712")));
  EXPECT_THAT(parsePcd(head + "DATA DS\n y V 4", "tall.pcd", &c), IsErrorWith(HasSubstr("unsupported DATA encoding 'ds'")));
  EXPECT_THAT(parsePcd(head + "DATA binary_compressed\n" + std::string("\x10\0\0\0\0\0\0\0", 8), "tall.pcd", &c),
              IsErrorWith(HasSubstr("its compressed size cannot hold 146399976 points")));
  EXPECT_TRUE(c.empty());
  // The smallest ascii data that holds the points is read.
  EXPECT_THAT(parsePcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n4 5 6", "min.pcd", &c),
              IsOk());
  EXPECT_EQ(c.size(), 2u);
}

TEST(Lzf, RoundTripsRepetitiveAndRandomData) {
  std::vector<std::uint8_t> data;
  for (int i = 0; i < 5000; ++i) data.push_back(static_cast<std::uint8_t>(i % 7 == 0 ? i : 42));
  std::uint32_t x = 12345;
  for (int i = 0; i < 5000; ++i) data.push_back(static_cast<std::uint8_t>((x = x * 1103515245u + 12345u) >> 24));
  const auto c = lzfCompress(data.data(), data.size());
  std::vector<std::uint8_t> out(data.size());
  ASSERT_TRUE(lzfDecompress(c.data(), c.size(), out.data(), out.size()));
  EXPECT_EQ(out, data);
  EXPECT_LT(c.size(), data.size());
  // A stream that refers before its start is corrupt, not a crash.
  const std::uint8_t bad[] = {0xe0, 0xff, 0x10};
  EXPECT_FALSE(lzfDecompress(bad, sizeof bad, out.data(), out.size()));
}

TEST(Pcd, BadInputIsAClearErrorNamingTheFile) {
  test::TempDir dir;
  PointCloud c;
  EXPECT_THAT(loadCloud(dir.file("missing.pcd"), &c), IsErrorWith(AllOf(HasSubstr("missing.pcd"), HasSubstr("not found"))));
  EXPECT_TRUE(c.empty());

  const PointCloud good = smallOrganized();
  for (PcdEncoding e : {PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed, PcdEncoding::kAscii}) {
    ASSERT_THAT(writePcd(dir.file("t.pcd"), good, e), IsOk());
    std::string bytes = test::readFile(dir.file("t.pcd"));
    test::writeFile(dir.file("trunc.pcd"), bytes.substr(0, bytes.size() - 20));
    EXPECT_THAT(loadPcd(dir.file("trunc.pcd"), &c), IsErrorWith(AllOf(HasSubstr("trunc.pcd"), HasSubstr("truncated"))));
  }
  // Corrupt compressed payload.
  ASSERT_THAT(writePcd(dir.file("t.pcd"), good, PcdEncoding::kBinaryCompressed), IsOk());
  std::string bytes = test::readFile(dir.file("t.pcd"));
  const auto data_at = bytes.find("DATA binary_compressed\n") + 23;
  for (std::size_t i = data_at + 8; i < bytes.size(); ++i) bytes[i] = static_cast<char>(0xff);
  test::writeFile(dir.file("corrupt.pcd"), bytes);
  EXPECT_THAT(loadPcd(dir.file("corrupt.pcd"), &c), IsErrorWith(AllOf(HasSubstr("corrupt.pcd"), HasSubstr("corrupt"))));
  test::writeFile(dir.file("junk.pcd"), "hello world\n");
  EXPECT_THAT(loadPcd(dir.file("junk.pcd"), &c), IsErrorWith(HasSubstr("junk.pcd")));
  test::writeFile(dir.file("noxyz.pcd"), "FIELDS a\nSIZE 4\nTYPE F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1\n");
  EXPECT_THAT(loadPcd(dir.file("noxyz.pcd"), &c), IsErrorWith(HasSubstr("no x y z")));
  test::writeFile(dir.file("bad.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 two 3\n");
  EXPECT_THAT(loadPcd(dir.file("bad.pcd"), &c), IsErrorWith(HasSubstr("not a number")));
  test::writeFile(dir.file("empty.pcd"), "");
  EXPECT_THAT(loadPcd(dir.file("empty.pcd"), &c), IsErrorWith(HasSubstr("empty")));
  EXPECT_THAT(loadCloud(dir.file("c.xyz"), &c), IsErrorWith(HasSubstr("unknown file type")));
}

TEST(Ply, ReadsAsciiAndBinaryWithColour) {
  test::TempDir dir;
  test::writeFile(dir.file("a.ply"),
                  "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                  "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 0\n"
                  "property list uchar int vertex_indices\nend_header\n1 2 3 255 0 0\n4 5 6 0 0 255\n");
  PointCloud c;
  ASSERT_THAT(loadCloud(dir.file("a.ply"), &c), IsOk());
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(c.rgb[0], 0xff0000u);
  std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
                    "property double z\nend_header\n";
  const double xyz[3] = {0.5, -1.5, 2.0};
  bin.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  test::writeFile(dir.file("b.ply"), bin);
  ASSERT_THAT(loadPly(dir.file("b.ply"), &c), IsOk());
  EXPECT_EQ(c.points[0], Eigen::Vector3f(0.5f, -1.5f, 2.0f));
  test::writeFile(dir.file("t.ply"), bin.substr(0, bin.size() - 4));
  EXPECT_THAT(loadPly(dir.file("t.ply"), &c), IsErrorWith(AllOf(HasSubstr("t.ply"), HasSubstr("truncated"))));
}

TEST(DepthImage, RoundTripsThroughA16BitPng) {
  test::TempDir dir;
  CameraIntrinsics k;
  k.width = 8, k.height = 6, k.fx = k.fy = 10, k.cx = 3.5, k.cy = 2.5;
  PointCloud c;
  c.width = 8, c.height = 6;
  for (int v = 0; v < 6; ++v)
    for (int u = 0; u < 8; ++u) {
      const float z = 1.0f + 0.001f * (u + v);
      c.points.emplace_back(static_cast<float>((u - k.cx) * z / k.fx), static_cast<float>((v - k.cy) * z / k.fy), z);
    }
  ASSERT_THAT(writeDepthImage(dir.file("d.png"), c, k), IsOk());
  PointCloud back;
  ASSERT_THAT(loadCloud(dir.file("d.png"), &back, k), IsOk());
  ASSERT_EQ(back.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_NEAR((back.points[i] - c.points[i]).norm(), 0.0, 1e-3);
  CameraIntrinsics wrong = k;
  wrong.width = 9;
  EXPECT_THAT(loadDepthImage(dir.file("d.png"), wrong, &back), IsErrorWith(HasSubstr("intrinsics")));
  test::writeFile(dir.file("x.png"), "not a png");
  EXPECT_THAT(loadDepthImage(dir.file("x.png"), k, &back), IsErrorWith(HasSubstr("x.png")));
}

// The shared recorded clouds: every one loads, with the sizes their SOURCE.md gives.
TEST(RealClouds, LoadWithTheDocumentedSizes) {
  PBD_REQUIRE_SHARED_DATA("pcl_test");
  const std::string d = test::sharedDataDir() + "/pcl_test/";
  struct Case {
    const char* file;
    std::size_t points, finite;
  };
  for (const Case& k : {Case{"milk_cartoon_all_small_clorox.pcd", 307200, 241407},
                        Case{"table_scene_mug_stereo_textured.pcd", 307200, 209280}, Case{"milk.pcd", 13704, 13704},
                        Case{"grabber_sequences/pcd/frame_20121214T142255.814212.pcd", 307200, 271575}}) {
    PointCloud c;
    ASSERT_THAT(loadCloud(d + k.file, &c), IsOk());
    EXPECT_EQ(c.size(), k.points) << k.file;
    EXPECT_EQ(c.countFinite(), k.finite) << k.file;
  }
}

TEST(RealClouds, MosdLabelsAreRead) {
  PBD_REQUIRE_SHARED_DATA("pcl_data/segmentation/mOSD/test/test0.pcd");
  PointCloud c;
  ASSERT_THAT(loadCloud(test::sharedDataDir() + "/pcl_data/segmentation/mOSD/test/test0.pcd", &c), IsOk());
  ASSERT_EQ(c.labels.size(), c.size());
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  std::set<std::uint32_t> objects;
  for (auto l : c.labels)
    if (l >= 20) objects.insert(l / 10);
  EXPECT_EQ(objects.size(), 2u);  // SOURCE.md: test0 has 2 objects
}

}  // namespace
}  // namespace pbd::perception
