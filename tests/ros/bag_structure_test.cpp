// The rosbag structure check (ros/src/bag_structure.h) before rosbag_storage reads a bag:
// inputs found by fuzz_rosbag are refused with the reason, bags rosbag writes (plain, bz2,
// lz4) still read, and each position rosbag follows blindly is refused when it is wrong.
#include <gtest/gtest.h>
#include <rosbag/bag.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "bag_structure.h"
#include "pbd/perception/cloud.h"
#include "pbd/ros/bag.h"
#include "pointcloud2.h"
#include "ros/fake_scene.h"
#include "util/test_util.h"

namespace {

using pbd::perception::PointCloud;

const char* kTopic = "/head_mount_kinect/depth_registered/points";

std::string fixture(const std::string& name) { return std::string(PBD_SOURCE_DIR) + "/tests/ros/fixtures/" + name; }

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void writeAll(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::uint32_t u32(const std::string& b, std::size_t at) {
  return static_cast<unsigned char>(b[at]) | static_cast<unsigned char>(b[at + 1]) << 8 |
         static_cast<unsigned char>(b[at + 2]) << 16 | static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3])) << 24;
}

// Where the first top-level record with op `op` starts and where its data starts, walking
// the file as the format lays it out (the test's own reading, not the checker's).
bool findRecord(const std::string& bag, char op, std::size_t* record, std::size_t* data) {
  std::size_t pos = std::string("#ROSBAG V2.0\n").size();
  while (pos + 4 <= bag.size()) {
    const std::uint32_t header_len = u32(bag, pos);
    const std::string header = bag.substr(pos + 4, header_len);
    const std::size_t data_at = pos + 4 + header_len + 4;
    if (header.find(std::string("op=") + op) != std::string::npos) {
      *record = pos;
      *data = data_at;
      return true;
    }
    pos = data_at + u32(bag, data_at - 4);
  }
  return false;
}

// Writes the simulated Kinect cloud with rosbag itself, chunks compressed as asked.
bool writeCompressed(const std::string& path, rosbag::compression::CompressionType compression) {
  try {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    bag.setCompression(compression);
    const sensor_msgs::PointCloud2 msg = pbd::ros::messageFromPointCloud(pbd::rostest::fakeKinectCloud(), ::ros::Time(1.0));
    bag.write(kTopic, msg.header.stamp, msg);
    bag.close();
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

// A message header inside a chunk declaring a field longer than the header (fuzz_rosbag):
// ros::Header::parse read 3323 bytes past a 482-byte buffer (an ASan report before the check).
TEST(RosBagStructure, ChunkMessageHeaderOverrunIsRefused) {
  PointCloud cloud;
  const pbd::Status s = pbd::ros::readBagCloud(fixture("fuzz_bag_chunk_overflow.bag"), {}, &cloud);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a readable rosbag"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("of the chunk at byte"), std::string::npos) << s.message();
  EXPECT_TRUE(cloud.empty());
}

// A bag whose structure passes but which rosbag refuses while opening (found by
// fuzz_rosbag): the opening constructor leaked the connections read before it threw
// (LeakSanitizer); the bag is now constructed, then opened. Refused with rosbag's reason.
TEST(RosBagStructure, BagRosbagRefusesWhileOpeningIsAClearError) {
  PointCloud cloud;
  const pbd::Status s = pbd::ros::readBagCloud(fixture("fuzz_bag_open_throws_leak.bag"), {}, &cloud);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("fuzz_bag_open_throws_leak.bag: "), std::string::npos) << s.message();
  EXPECT_TRUE(cloud.empty());
}

TEST(RosBagStructure, BagsRosbagWritesPass) {
  pbd::test::TempDir tmp;
  const PointCloud want = pbd::rostest::fakeKinectCloud();
  int read = 0;
  for (const auto& [name, compression] :
       {std::pair{"none", rosbag::compression::Uncompressed}, std::pair{"bz2", rosbag::compression::BZ2},
        std::pair{"lz4", rosbag::compression::LZ4}}) {
    const std::string bag = (tmp.path() / (std::string(name) + ".bag")).string();
    if (!writeCompressed(bag, compression)) continue;  // this rosbag cannot write that compression
    EXPECT_TRUE(readAll(bag).find(std::string("compression=") + name) != std::string::npos) << name;
    const pbd::Status checked = pbd::ros::checkBagStructure(bag);
    EXPECT_TRUE(checked.ok()) << name << ": " << checked.message();
    PointCloud back;
    const pbd::Status s = pbd::ros::readBagCloud(bag, {}, &back);
    ASSERT_TRUE(s.ok()) << name << ": " << s.message();
    EXPECT_EQ(back.size(), want.size()) << name;
    ++read;
  }
  std::printf("bags written and read: %d of 3\n", read);
  EXPECT_GE(read, 1);  // at least the uncompressed bag
}

// Each position rosbag follows without checking, moved by one byte: refused, naming it.
TEST(RosBagStructure, PositionsRosbagFollowsMustBeRecordStarts) {
  pbd::test::TempDir tmp;
  const std::string good = (tmp.path() / "good.bag").string();
  ASSERT_TRUE(pbd::ros::writeBagCloud(good, kTopic, pbd::rostest::fakeKinectCloud()).ok());
  const std::string bytes = readAll(good);
  ASSERT_TRUE(pbd::ros::checkBagStructure(good).ok());
  struct Case {
    char op;
    std::string field;  // the 8- or 4-byte field whose value is moved; empty: the data's first offset
    std::string refusal;
  };
  for (const Case& c : {Case{'\x04', "", "which is not a message's start"},
                        Case{'\x06', "chunk_pos=", "which is not a chunk's start"},
                        Case{'\x03', "index_pos=", "is not a record's start"}}) {
    std::size_t record = 0, data = 0;
    ASSERT_TRUE(findRecord(bytes, c.op, &record, &data)) << int(c.op);
    std::string bad = bytes;
    const std::size_t at =
        c.field.empty() ? data + 8 : bytes.find(c.field, record) + c.field.size();  // offset u32 after time u64
    ASSERT_LT(at, c.field.empty() ? bytes.size() : data);
    bad[at] = static_cast<char>(bad[at] + 1);
    const std::string path = (tmp.path() / "bad.bag").string();
    writeAll(path, bad);
    const pbd::Status s = pbd::ros::checkBagStructure(path);
    ASSERT_FALSE(s.ok()) << int(c.op);
    EXPECT_NE(s.message().find(c.refusal), std::string::npos) << s.message();
    PointCloud cloud;
    EXPECT_FALSE(pbd::ros::readBagCloud(path, {}, &cloud).ok());
  }
}

TEST(RosBagStructure, HeaderFieldLongerThanItsHeaderIsRefused) {
  pbd::test::TempDir tmp;
  const std::string good = (tmp.path() / "good.bag").string();
  ASSERT_TRUE(pbd::ros::writeBagCloud(good, kTopic, pbd::rostest::fakeKinectCloud()).ok());
  std::string bad = readAll(good);
  const std::size_t first_field = std::string("#ROSBAG V2.0\n").size() + 4;  // the bag header's first field
  bad[first_field + 1] = '\x10';                                               // its length + 4096
  const std::string path = (tmp.path() / "bad.bag").string();
  writeAll(path, bad);
  const pbd::Status s = pbd::ros::checkBagStructure(path);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("the field at byte 0 of the header of the record at byte 13 declares"), std::string::npos)
      << s.message();
}

TEST(RosBagStructure, OtherFormatsAreRefused) {
  pbd::test::TempDir tmp;
  const std::string old = (tmp.path() / "old.bag").string();
  writeAll(old, "#ROSBAG V1.2\n" + std::string(64, '\0'));
  const pbd::Status s = pbd::ros::checkBagStructure(old);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("does not start with the line '#ROSBAG V2.0'"), std::string::npos) << s.message();
}

}  // namespace
