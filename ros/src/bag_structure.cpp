#include "bag_structure.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <vector>

namespace pbd::ros {

namespace {

// The record ops of format 2.0 (wiki.ros.org/Bags/Format/2.0, "Records").
constexpr int kOpMessageData = 0x02;
constexpr int kOpBagHeader = 0x03;
constexpr int kOpIndexData = 0x04;
constexpr int kOpChunk = 0x05;
constexpr int kOpChunkInfo = 0x06;
constexpr int kOpConnection = 0x07;

using Fields = std::map<std::string, std::string>;

std::uint64_t littleEndian(const char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

// Where the records are read from: the file (top level) or a chunk's bytes in memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual std::uint64_t size() const = 0;
  // Reads `n` bytes at `pos` (pos + n <= size() is checked by the caller).
  virtual void read(std::uint64_t pos, std::uint64_t n, std::string* out) = 0;
};

class FileSource : public ByteSource {
 public:
  FileSource(std::ifstream* in, std::uint64_t size) : in_(in), size_(size) {}
  std::uint64_t size() const override { return size_; }
  void read(std::uint64_t pos, std::uint64_t n, std::string* out) override {
    out->resize(n);
    in_->seekg(static_cast<std::streamoff>(pos));
    in_->read(out->data(), static_cast<std::streamsize>(n));
  }

 private:
  std::ifstream* in_;
  std::uint64_t size_;
};

class MemorySource : public ByteSource {
 public:
  explicit MemorySource(const std::string& bytes) : bytes_(bytes) {}
  std::uint64_t size() const override { return bytes_.size(); }
  void read(std::uint64_t pos, std::uint64_t n, std::string* out) override { *out = bytes_.substr(pos, n); }

 private:
  const std::string& bytes_;
};

// One record: where it starts, its header fields, its op and (except for message data,
// which only rosbag's deserializer reads, with its own bounds) its data.
struct Record {
  std::uint64_t pos = 0;
  Fields fields;
  int op = 0;
  std::string data;
};

// A header (and a connection record's data) is a run of <len u32><name=value> fields;
// ros::Header::parse reads each `len` bytes without looking where the header ends.
Status parseFields(const std::string& bytes, const std::string& where, Fields* fields) {
  fields->clear();
  std::size_t at = 0;
  while (at < bytes.size()) {
    const std::string field = "the field at byte " + std::to_string(at) + " of " + where;
    if (bytes.size() - at < 4) return Status::Error(field + " is cut short");
    const std::uint64_t len = littleEndian(bytes.data() + at, 4);
    at += 4;
    if (len > bytes.size() - at)
      return Status::Error(field + " declares " + std::to_string(len) + " bytes; " +
                           std::to_string(bytes.size() - at) + " are left");
    const std::string text = bytes.substr(at, len);
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos) return Status::Error(field + " has no '='");
    (*fields)[text.substr(0, eq)] = text.substr(eq + 1);
    at += len;
  }
  return Status::Ok();
}

// The unsigned integer field `name` of `bytes` bytes, or an error naming the record.
Status uintField(const Record& r, const std::string& name, int bytes, const std::string& where,
                 std::uint64_t* value) {
  const auto it = r.fields.find(name);
  if (it == r.fields.end() || it->second.size() != static_cast<std::size_t>(bytes))
    return Status::Error(where + " has no " + std::to_string(bytes) + "-byte '" + name + "' field");
  *value = littleEndian(it->second.data(), bytes);
  return Status::Ok();
}

std::string recordName(const std::string& in, std::uint64_t pos) {
  return "the record at byte " + std::to_string(pos) + in;
}

// Reads the length-prefixed part (header or data) at *pos, checking it fits in `src`.
Status readPart(ByteSource& src, const char* part, const std::string& where, bool keep, std::uint64_t* pos,
                std::string* out) {
  std::string len_bytes;
  if (src.size() - *pos < 4) return Status::Error(where + " is cut short before its " + part + " length");
  src.read(*pos, 4, &len_bytes);
  const std::uint64_t len = littleEndian(len_bytes.data(), 4);
  *pos += 4;
  if (len > src.size() - *pos)
    return Status::Error(where + " declares a " + part + " of " + std::to_string(len) + " bytes; " +
                         std::to_string(src.size() - *pos) + " are left");
  if (keep) src.read(*pos, len, out);
  *pos += len;
  return Status::Ok();
}

// Every record of `src` from `start` to its end, in order, to `visit`; `in` names the
// container in messages ("" for the file, " of the chunk at byte N").
Status walkRecords(ByteSource& src, std::uint64_t start, const std::string& in,
                   const std::function<Status(const Record&)>& visit) {
  std::uint64_t pos = start;
  while (pos < src.size()) {
    Record r;
    r.pos = pos;
    const std::string where = recordName(in, pos);
    std::string header;
    if (Status s = readPart(src, "header", where, true, &pos, &header); !s) return s;
    if (Status s = parseFields(header, "the header of " + where, &r.fields); !s) return s;
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1) return Status::Error(where + " has no 1-byte 'op' field");
    r.op = static_cast<unsigned char>(op->second[0]);
    if (Status s = readPart(src, "data", where, r.op != kOpMessageData, &pos, &r.data); !s) return s;
    if (r.op == kOpConnection) {
      Fields connection;
      if (Status s = parseFields(r.data, "the data of " + where, &connection); !s) return s;
    }
    if (Status s = visit(r); !s) return s;
  }
  return Status::Ok();
}

// The chunk's records as rosbag will see them: its data decompressed to the size it declares.
Status chunkContents(const Record& chunk, const std::string& where, std::string* contents) {
  std::uint64_t size = 0;
  if (Status s = uintField(chunk, "size", 4, where, &size); !s) return s;
  const auto compression = chunk.fields.find("compression");
  if (compression == chunk.fields.end()) return Status::Error(where + " (a chunk) names no compression");
  if (size > kMaxBagChunkBytes)
    return Status::Error(where + " declares a chunk of " + std::to_string(size) + " bytes; at most " +
                         std::to_string(kMaxBagChunkBytes) + " are read");
  const std::string& kind = compression->second;
  if (kind == "none") {
    if (chunk.data.size() != size)
      return Status::Error(where + " declares " + std::to_string(size) + " bytes and holds " +
                           std::to_string(chunk.data.size()));
    *contents = chunk.data;
    return Status::Ok();
  }
  contents->assign(size, '\0');
  std::string input = chunk.data;  // both decompressors take a non-const pointer
  unsigned int out_size = static_cast<unsigned int>(size);
  bool ok = false;
  if (kind == "bz2") {
    ok = BZ2_bzBuffToBuffDecompress(contents->data(), &out_size, input.data(), static_cast<unsigned>(input.size()),
                                    0, 0) == BZ_OK;
  } else if (kind == "lz4") {
    ok = roslz4_buffToBuffDecompress(input.data(), static_cast<unsigned>(input.size()), contents->data(),
                                     &out_size) == ROSLZ4_OK;
  } else {
    return Status::Error(where + " uses an unknown compression '" + kind + "' (none, bz2, lz4)");
  }
  if (!ok || out_size != size)
    return Status::Error(where + " does not decompress (" + kind + ") to the " + std::to_string(size) +
                         " bytes it declares");
  return Status::Ok();
}

// What the top-level walk collects, checked against each other at the end.
class BagChecker {
 public:
  Status visit(const Record& r) {
    record_starts_.insert(r.pos);
    const std::string where = recordName("", r.pos);
    switch (r.op) {
      case kOpBagHeader: return uintField(r, "index_pos", 8, where, &index_pos_);
      case kOpChunk: return visitChunk(r, where);
      case kOpIndexData: return visitIndex(r, where);
      case kOpChunkInfo: {
        std::uint64_t chunk_pos = 0;
        if (Status s = uintField(r, "chunk_pos", 8, where, &chunk_pos); !s) return s;
        chunk_info_targets_.push_back({r.pos, chunk_pos});
        return Status::Ok();
      }
      default: return Status::Ok();
    }
  }

  // The positions rosbag seeks to: the index (bag header) and each chunk (chunk infos).
  Status checkPositions() const {
    if (index_pos_ != 0 && record_starts_.count(index_pos_) == 0)
      return Status::Error("the bag header's index_pos " + std::to_string(index_pos_) + " is not a record's start");
    for (const auto& [info, chunk_pos] : chunk_info_targets_)
      if (chunks_.count(chunk_pos) == 0)
        return Status::Error(recordName("", info) + " names chunk_pos " + std::to_string(chunk_pos) +
                             ", which is not a chunk's start");
    return Status::Ok();
  }

 private:
  Status visitChunk(const Record& r, const std::string& where) {
    std::string contents;
    if (Status s = chunkContents(r, where, &contents); !s) return s;
    std::set<std::uint64_t>& messages = chunks_[r.pos];
    MemorySource src(contents);
    last_chunk_ = r.pos;
    return walkRecords(src, 0, " of the chunk at byte " + std::to_string(r.pos), [&](const Record& inner) {
      if (inner.op == kOpMessageData) messages.insert(inner.pos);
      return Status::Ok();
    });
  }

  // An index record lists <time u64><offset u32> entries into the chunk before it; rosbag
  // reads a message record at each offset without checking it.
  Status visitIndex(const Record& r, const std::string& where) {
    std::uint64_t count = 0;
    if (Status s = uintField(r, "count", 4, where, &count); !s) return s;
    if (r.data.size() != count * 12)
      return Status::Error(where + " (an index) declares " + std::to_string(count) + " entries in " +
                           std::to_string(r.data.size()) + " bytes");
    if (count == 0) return Status::Ok();
    const auto chunk = chunks_.find(last_chunk_);
    if (chunk == chunks_.end()) return Status::Error(where + " (an index) follows no chunk");
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::uint64_t offset = littleEndian(r.data.data() + i * 12 + 8, 4);
      if (chunk->second.count(offset) == 0)
        return Status::Error(where + " (an index) points at byte " + std::to_string(offset) + " of the chunk at byte " +
                             std::to_string(last_chunk_) + ", which is not a message's start");
    }
    return Status::Ok();
  }

  std::set<std::uint64_t> record_starts_;
  std::map<std::uint64_t, std::set<std::uint64_t>> chunks_;  // chunk start -> where its messages start
  std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_info_targets_;  // chunk info start, chunk_pos
  std::uint64_t index_pos_ = 0;
  std::uint64_t last_chunk_ = 0;
};

}  // namespace

Status checkBagStructure(const std::string& path) {
  const std::string refused = path + ": not a readable rosbag (";
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot be opened");
  in.seekg(0, std::ios::end);
  const std::uint64_t size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  const std::string magic = "#ROSBAG V2.0\n";
  std::string first(magic.size(), '\0');
  in.read(first.data(), static_cast<std::streamsize>(first.size()));
  if (!in || first != magic) return Status::Error(refused + "it does not start with the line '#ROSBAG V2.0')");
  FileSource src(&in, size);
  BagChecker checker;
  Status s = walkRecords(src, magic.size(), "", [&](const Record& r) { return checker.visit(r); });
  if (s) s = checker.checkPositions();
  if (!s) return Status::Error(refused + s.message() + ")");
  return Status::Ok();
}

}  // namespace pbd::ros
