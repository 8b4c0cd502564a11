// bag_structure.h -- checks a rosbag file's structure before Debian's rosbag_storage reads it.
//
// rosbag_storage trusts the lengths a file declares: it allocates whatever a record declares
// (a 5 KB file declaring a 2.3 GB header made it allocate 2.3 GB), and ros::Header::parse and
// Bag::readHeaderFromBuffer read a header field, a record or an index entry wherever the file
// says it is, past the end of their buffer (heap overflows found by fuzz_rosbag). Every
// length, offset and position rosbag will follow is checked here first against the bytes that
// hold it (format: wiki.ros.org/Bags/Format/2.0).
#pragma once

#include <string>

#include "pbd/core/status.h"

namespace pbd::ros {

// Largest uncompressed chunk accepted, 1 GiB. rosbag allocates the size a chunk declares
// before decompressing it; `rosbag record` writes chunks of 768 KB by default
// (--chunksize), so a real bag stays far below.
inline constexpr unsigned kMaxBagChunkBytes = 1u << 30;

// Ok when `path` is a rosbag of format 2.0 in which:
// - every record (top level and inside each chunk, compressed with bz2 or lz4 or not) fits in
//   what holds it, and so does every header field of every record and connection;
// - every chunk decompresses to exactly the size it declares (at most kMaxBagChunkBytes);
// - the bag header's index position and every chunk info's chunk position are the start of a
//   record (a chunk for chunk infos), and every index entry names the start of a message
//   record inside the chunk before it.
// Otherwise an error "PATH: not a readable rosbag (...)" saying what and where (byte offset).
// Bags of format 1.2 (before ROS C Turtle, 2010) are refused too.
Status checkBagStructure(const std::string& path);

}  // namespace pbd::ros
