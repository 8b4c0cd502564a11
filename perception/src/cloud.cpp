// Cloud readers and writers: PCD (ascii / binary / binary_compressed) and PLY, written
// from the format descriptions (PCD v0.7: pointclouds.org "The PCD file format"; PLY:
// Greg Turk's format description), with every length checked before it is used so a
// truncated or corrupt file is an error message, never a crash.
#include "pbd/perception/cloud.h"
#include "pbd/perception/ply_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

namespace pbd::perception {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Status fileError(const std::string& path, const std::string& reason) {
  return Status::Error("cannot read point cloud '" + path + "': " + reason);
}

bool readWholeFile(const std::string& path, std::string* bytes, std::string* why) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *why = "file not found or not readable";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    *why = "read error";
    return false;
  }
  *bytes = ss.str();
  return true;
}

std::vector<std::string> splitWords(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream ss(line);
  std::string w;
  while (ss >> w) words.push_back(w);
  return words;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Reads one scalar of PCD type ('F', 'U', 'I') and size (1, 2, 4, 8), little-endian.
double readScalar(const std::uint8_t* p, char type, int size) {
  switch (type) {
    case 'F':
      if (size == 4) {
        float f;
        std::memcpy(&f, p, 4);
        return f;
      } else {
        double d;
        std::memcpy(&d, p, 8);
        return d;
      }
    case 'U':
      switch (size) {
        case 1: return *p;
        case 2: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::uint64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); }
      }
    default:
      switch (size) {
        case 1: return static_cast<std::int8_t>(*p);
        case 2: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::int64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); }
      }
  }
}

std::uint32_t readBits32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
};

}  // namespace

std::size_t PointCloud::countFinite() const {
  return static_cast<std::size_t>(std::count_if(points.begin(), points.end(), [](const Eigen::Vector3f& p) {
    return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
  }));
}

// ---------------------------------------------------------------------------- LZF
// LZF stream (Marc Lehmann's liblzf format, used by PCD binary_compressed): a control
// byte c < 32 starts a literal run of c + 1 bytes; otherwise the top 3 bits are a
// length (7 means "plus the next byte") and the low 5 bits with the next byte an
// offset back into the output; the match copies length + 2 bytes.
bool lzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out, std::size_t out_size) {
  std::size_t ip = 0, op = 0;
  while (ip < in_size) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (ip + len > in_size || op + len > out_size) return false;
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size) return false;
        len += in[ip++];
      }
      if (ip >= in_size) return false;
      const std::size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
      len += 2;
      if (back > op || op + len > out_size) return false;
      // Byte by byte: the source may overlap the destination (runs).
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];
    }
  }
  return op == out_size;
}

std::vector<std::uint8_t> lzfCompress(const std::uint8_t* in, std::size_t n) {
  std::vector<std::uint8_t> out;
  out.reserve(n / 2 + 64);
  constexpr int kHashBits = 14;
  std::vector<std::int64_t> table(std::size_t{1} << kHashBits, -1);
  constexpr std::size_t kMaxOffset = 8192, kMaxLen = 264;  // 2 + 7 + 255
  std::size_t lit_start = 0;
  auto flushLiterals = [&](std::size_t end) {
    while (lit_start < end) {
      const std::size_t len = std::min<std::size_t>(32, end - lit_start);
      out.push_back(static_cast<std::uint8_t>(len - 1));
      out.insert(out.end(), in + lit_start, in + lit_start + len);
      lit_start += len;
    }
  };
  std::size_t i = 0;
  while (i + 2 < n) {
    const std::uint32_t key = (std::uint32_t{in[i]} << 16) | (std::uint32_t{in[i + 1]} << 8) | in[i + 2];
    const std::size_t h = ((key * 2654435761u) >> (32 - kHashBits)) & ((1u << kHashBits) - 1);
    const std::int64_t cand = table[h];
    table[h] = static_cast<std::int64_t>(i);
    if (cand >= 0 && i - static_cast<std::size_t>(cand) <= kMaxOffset &&
        std::memcmp(in + cand, in + i, 3) == 0) {
      const std::size_t c = static_cast<std::size_t>(cand);
      std::size_t len = 3;
      while (i + len < n && len < kMaxLen && in[c + len] == in[i + len]) ++len;
      flushLiterals(i);
      const std::size_t off = i - c - 1;
      const std::size_t l = len - 2;
      if (l < 7) {
        out.push_back(static_cast<std::uint8_t>((l << 5) | (off >> 8)));
      } else {
        out.push_back(static_cast<std::uint8_t>((7 << 5) | (off >> 8)));
        out.push_back(static_cast<std::uint8_t>(l - 7));
      }
      out.push_back(static_cast<std::uint8_t>(off & 0xff));
      i += len;
      lit_start = i;
    } else {
      ++i;
    }
  }
  flushLiterals(n);
  return out;
}

// ---------------------------------------------------------------------------- PCD
// The header of a PCD file up to and including its DATA line, checked: one SIZE, TYPE
// and COUNT per field, float fields of 4 or 8 bytes, POINTS = WIDTH * HEIGHT.
namespace {

struct PcdHeader {
  std::vector<PcdField> fields;
  long long width = -1, height = 1, points = -1;
  std::string data;            // the DATA encoding, lower case
  std::size_t data_start = 0;  // offset of the first byte after the DATA line
};

Status parsePcdHeader(const std::string& bytes, const std::string& name, PcdHeader* h) {
  auto fail = [&](const std::string& reason) { return fileError(name, reason); };
  std::vector<PcdField>& fields = h->fields;
  long long& width = h->width;
  long long& height = h->height;
  long long& points = h->points;
  std::string& data = h->data;
  std::size_t& pos = h->data_start;
  bool have_sizes = false, have_types = false;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto words = splitWords(line);
    if (words.empty() || words[0][0] == '#') continue;
    const std::string key = lower(words[0]);
    try {
      if (key == "version") {
      } else if (key == "fields") {
        fields.clear();
        for (std::size_t k = 1; k < words.size(); ++k) fields.push_back({words[k], 4, 'F', 1});
      } else if (key == "size" || key == "type" || key == "count") {
        if (words.size() != fields.size() + 1) return fail("header line " + words[0] + " does not have one entry per field");
        for (std::size_t k = 0; k < fields.size(); ++k) {
          if (key == "size") {
            fields[k].size = std::stoi(words[k + 1]);
            if (fields[k].size != 1 && fields[k].size != 2 && fields[k].size != 4 && fields[k].size != 8)
              return fail("field '" + fields[k].name + "' has unsupported SIZE " + words[k + 1]);
            have_sizes = true;
          } else if (key == "type") {
            const char t = static_cast<char>(std::toupper(static_cast<unsigned char>(words[k + 1][0])));
            if (words[k + 1].size() != 1 || (t != 'F' && t != 'U' && t != 'I'))
              return fail("field '" + fields[k].name + "' has unknown TYPE " + words[k + 1]);
            fields[k].type = t;
            have_types = true;
          } else {
            fields[k].count = std::stoi(words[k + 1]);
            if (fields[k].count < 1 || fields[k].count > 4096)
              return fail("field '" + fields[k].name + "' has bad COUNT " + words[k + 1]);
          }
        }
      } else if (key == "width") {
        width = std::stoll(words.at(1));
      } else if (key == "height") {
        height = std::stoll(words.at(1));
      } else if (key == "viewpoint") {
      } else if (key == "points") {
        points = std::stoll(words.at(1));
      } else if (key == "data") {
        data = lower(words.at(1));
        break;
      } else {
        return fail("not a PCD file (unexpected header line '" + line.substr(0, 40) + "')");
      }
    } catch (const std::exception&) {
      return fail("malformed header line '" + line.substr(0, 60) + "'");
    }
  }
  if (data.empty()) return fail("not a PCD file or truncated header (no DATA line)");
  if (fields.empty()) return fail("header has no FIELDS");
  if (!have_sizes || !have_types) return fail("header lacks SIZE or TYPE");
  for (const auto& f : fields)
    if (f.type == 'F' && f.size != 4 && f.size != 8) return fail("float field '" + f.name + "' must have SIZE 4 or 8");
  if (width < 0 || height < 1) return fail("bad WIDTH/HEIGHT");
  // Bounded before the product: WIDTH 8888888888888888888 with HEIGHT 2 overflowed it
  // (libFuzzer, fuzz_pcd under UBSan).
  constexpr long long kMaxPoints = 200'000'000;
  if (width > kMaxPoints / height)
    return fail("implausible point count (WIDTH " + std::to_string(width) + " x HEIGHT " + std::to_string(height) + ")");
  if (points < 0) points = width * height;
  if (points != width * height) return fail("POINTS (" + std::to_string(points) + ") != WIDTH*HEIGHT");
  if (points > kMaxPoints) return fail("implausible point count " + std::to_string(points));
  return Status::Ok();
}

// Where the values of one point are: the fields that are x, y, z, the colour and the
// label, each field's byte offset in a binary point and its first value in an ascii line.
struct PcdLayout {
  int ix = -1, iy = -1, iz = -1, irgb = -1, ilabel = -1;
  std::vector<std::size_t> offset;       // byte offset of each field in a binary point
  std::size_t point_bytes = 0;           // bytes of one binary point
  std::vector<std::size_t> first_value;  // index of each field's first value in an ascii point
  std::size_t values = 0;                // values of one ascii point (the sum of COUNT)
};

Status pcdLayout(const PcdHeader& h, const std::string& name, PcdLayout* l) {
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    const PcdField& f = h.fields[k];
    l->offset.push_back(l->point_bytes);
    l->point_bytes += static_cast<std::size_t>(f.size) * f.count;
    l->first_value.push_back(l->values);
    l->values += static_cast<std::size_t>(f.count);
    const std::string fname = lower(f.name);
    const int ki = static_cast<int>(k);
    if (fname == "x") l->ix = ki;
    if (fname == "y") l->iy = ki;
    if (fname == "z") l->iz = ki;
    if ((fname == "rgb" || fname == "rgba") && f.size == 4) l->irgb = ki;
    if (fname == "label") l->ilabel = ki;
  }
  if (l->ix < 0 || l->iy < 0 || l->iz < 0) return fileError(name, "cloud has no x y z fields");
  for (int k : {l->ix, l->iy, l->iz})
    if (h.fields[k].type != 'F') return fileError(name, "x/y/z must be float fields");
  return Status::Ok();
}

// Run before anything is allocated for the header's point count: data that cannot hold it
// is truncated or corrupt (a 100-byte ascii file saying 72 x 2033333 points made the
// reader take 2 GB; fuzz_pcd), and so is an encoding no reader knows.
Status checkPcdDataCanHoldPoints(const std::string& bytes, const PcdHeader& h, const PcdLayout& l,
                                 const std::string& name) {
  auto fail = [&](const std::string& reason) { return fileError(name, reason); };
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::size_t have = bytes.size() - std::min(h.data_start, bytes.size());
  // An ascii value takes a character and a separator at least.
  if (h.data == "ascii" && n > 0 && have < 2 * l.values * n - 1)
    return fail("truncated ascii data: the header says " + std::to_string(n) + " points of " + std::to_string(l.values) +
                " values, " + std::to_string(have) + " bytes cannot hold them");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    return fail("unsupported DATA encoding '" + h.data + "'");
  // LZF expands at most 88 times (its longest back-reference, 3 bytes, copies 264), so a
  // compressed size word too small for the points is corrupt whatever follows.
  if (h.data == "binary_compressed" && have >= 8 &&
      n * l.point_bytes >
          88 * static_cast<std::size_t>(readBits32(reinterpret_cast<const std::uint8_t*>(bytes.data()) + h.data_start)) +
              64)
    return fail("corrupt binary_compressed data: its compressed size cannot hold " + std::to_string(n) + " points");
  // A DATA line without its newline at the very end leaves data_start one past the bytes.
  if (h.data == "binary" && (h.data_start > bytes.size() || have < n * l.point_bytes))
    return fail("truncated binary data: " + std::to_string(have) + " bytes, " + std::to_string(n) + " points need " +
                std::to_string(n * l.point_bytes));
  return Status::Ok();
}

// A label (or an integer colour) must be a whole number in 0..2^32-1: converting a NaN,
// a negative or a larger value to uint32 is undefined behaviour (C++17 [conv.fpint]).
std::optional<std::uint32_t> wholeUint32(double v) {
  if (!(v >= 0.0 && v <= 4294967295.0) || v != std::floor(v)) return std::nullopt;
  return static_cast<std::uint32_t>(v);
}

Status notAWholeNumber(const std::string& name, const char* field, std::size_t point, double v) {
  return fileError(name, std::string("corrupt data: ") + field + " of point " + std::to_string(point) + " is " +
                             std::to_string(v) + ", not a whole number in 0..4294967295");
}

Status readPcdAscii(const std::string& bytes, const PcdHeader& h, const PcdLayout& l, const std::string& name,
                    PointCloud* cloud) {
  auto fail = [&](const std::string& reason) { return fileError(name, reason); };
  const std::size_t n = cloud->points.size();
  const char* p = bytes.data() + std::min(h.data_start, bytes.size());
  const char* end = bytes.data() + bytes.size();
  std::vector<double> values(l.values);
  std::string token;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t v = 0; v < l.values; ++v) {
      while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
      if (p >= end) return fail("truncated ascii data: point " + std::to_string(i) + " of " + std::to_string(n) + " is missing");
      const char* s = p;
      while (p < end && !std::isspace(static_cast<unsigned char>(*p))) ++p;
      token.assign(s, p);
      char* stop = nullptr;
      const double d = std::strtod(token.c_str(), &stop);
      if (stop == token.c_str() || *stop != '\0')
        return fail("corrupt ascii data: '" + token.substr(0, 20) + "' at point " + std::to_string(i) + " is not a number");
      values[v] = d;
    }
    auto value = [&](int field) { return values[l.first_value[field]]; };
    cloud->points[i] = Eigen::Vector3f(static_cast<float>(value(l.ix)), static_cast<float>(value(l.iy)),
                                       static_cast<float>(value(l.iz)));
    if (l.irgb >= 0) {
      const double v = value(l.irgb);
      std::uint32_t bits;
      if (h.fields[l.irgb].type == 'F') {
        const float f = static_cast<float>(v);
        std::memcpy(&bits, &f, 4);
      } else {
        const auto whole = wholeUint32(v);
        if (!whole) return notAWholeNumber(name, "rgb", i, v);
        bits = *whole;
      }
      cloud->rgb[i] = bits & 0x00ffffffu;
    }
    if (l.ilabel >= 0) {
      const auto label = wholeUint32(value(l.ilabel));
      if (!label) return notAWholeNumber(name, "label", i, value(l.ilabel));
      cloud->labels[i] = *label;
    }
  }
  return Status::Ok();
}

// The points of either binary layout, through address(point, field), the first byte of a
// field's value.
template <typename Address>
Status readPcdBinaryPoints(const PcdHeader& h, const PcdLayout& l, const std::string& name, const Address& address,
                           PointCloud* cloud) {
  auto scalar = [&](std::size_t i, int k) { return readScalar(address(i, k), h.fields[k].type, h.fields[k].size); };
  for (std::size_t i = 0; i < cloud->points.size(); ++i) {
    cloud->points[i] = Eigen::Vector3f(static_cast<float>(scalar(i, l.ix)), static_cast<float>(scalar(i, l.iy)),
                                       static_cast<float>(scalar(i, l.iz)));
    if (l.irgb >= 0) cloud->rgb[i] = readBits32(address(i, l.irgb)) & 0x00ffffffu;
    if (l.ilabel >= 0) {
      const double v = scalar(i, l.ilabel);
      const auto label = wholeUint32(v);
      if (!label) return notAWholeNumber(name, "label", i, v);
      cloud->labels[i] = *label;
    }
  }
  return Status::Ok();
}

// Point-major: each point's fields one after another (checkPcdDataCanHoldPoints has made
// sure the bytes hold them).
Status readPcdBinary(const std::string& bytes, const PcdHeader& h, const PcdLayout& l, const std::string& name,
                     PointCloud* cloud) {
  const auto* base = reinterpret_cast<const std::uint8_t*>(bytes.data()) + h.data_start;
  auto address = [&](std::size_t i, int k) { return base + i * l.point_bytes + l.offset[k]; };
  return readPcdBinaryPoints(h, l, name, address, cloud);
}

// Two size words (compressed, uncompressed), then LZF of the field-major data: all values
// of field 0, then of field 1, ...
Status readPcdBinaryCompressed(const std::string& bytes, const PcdHeader& h, const PcdLayout& l,
                               const std::string& name, PointCloud* cloud) {
  auto fail = [&](const std::string& reason) { return fileError(name, reason); };
  const std::size_t n = cloud->points.size();
  if (bytes.size() < h.data_start || bytes.size() - h.data_start < 8)
    return fail("truncated binary_compressed data (no size words)");
  const auto* base = reinterpret_cast<const std::uint8_t*>(bytes.data()) + h.data_start;
  const std::uint32_t csize = readBits32(base), usize = readBits32(base + 4);
  if (usize != n * l.point_bytes)
    return fail("corrupt binary_compressed data: uncompressed size " + std::to_string(usize) + " != " +
                std::to_string(n * l.point_bytes) + " expected from the header");
  if (bytes.size() - h.data_start - 8 < csize)
    return fail("truncated binary_compressed data: " + std::to_string(bytes.size() - h.data_start - 8) + " of " +
                std::to_string(csize) + " compressed bytes present");
  std::vector<std::uint8_t> raw(usize);
  if (n > 0 && !lzfDecompress(base + 8, csize, raw.data(), raw.size()))
    return fail("corrupt binary_compressed data (LZF stream does not decode)");
  auto address = [&](std::size_t i, int k) {
    return raw.data() + l.offset[k] * n + i * static_cast<std::size_t>(h.fields[k].size) * h.fields[k].count;
  };
  return readPcdBinaryPoints(h, l, name, address, cloud);
}

}  // namespace

Status parsePcd(const std::string& bytes, const std::string& name, PointCloud* cloud) {
  *cloud = PointCloud();
  PcdHeader header;
  if (Status s = parsePcdHeader(bytes, name, &header); !s) return s;
  PcdLayout layout;
  if (Status s = pcdLayout(header, name, &layout); !s) return s;
  if (Status s = checkPcdDataCanHoldPoints(bytes, header, layout, name); !s) return s;

  const std::size_t n = static_cast<std::size_t>(header.points);
  cloud->width = static_cast<int>(header.width);
  cloud->height = static_cast<int>(header.height);
  cloud->points.assign(n, Eigen::Vector3f(kNaN, kNaN, kNaN));
  if (layout.irgb >= 0) cloud->rgb.assign(n, 0);
  if (layout.ilabel >= 0) cloud->labels.assign(n, 0);
  if (header.data == "ascii") return readPcdAscii(bytes, header, layout, name, cloud);
  if (header.data == "binary") return readPcdBinary(bytes, header, layout, name, cloud);
  return readPcdBinaryCompressed(bytes, header, layout, name, cloud);
}

Status loadPcd(const std::string& path, PointCloud* cloud) {
  *cloud = PointCloud();
  std::string bytes, why;
  if (!readWholeFile(path, &bytes, &why)) return fileError(path, why);
  if (bytes.empty()) return fileError(path, "file is empty");
  PointCloud tmp;
  Status s = parsePcd(bytes, path, &tmp);
  if (!s.ok()) return s;
  *cloud = std::move(tmp);
  return Status::Ok();
}

// ---------------------------------------------------------------------------- PLY
namespace {
// The face element of a mesh PLY (the element right after the vertices): its count and
// its one list property's count and index types.
struct PlyFaces {
  long long count = -1;
  std::string count_type, index_type;
  bool other_properties = false;
};
}  // namespace

Status loadPly(const std::string& path, PointCloud* cloud) { return loadPlyMesh(path, cloud, nullptr); }

namespace {

// A vertex property of a PLY header.
struct PlyProperty {
  std::string name, type;
  bool list = false;
};

// A PLY header up to end_header, checked: the vertex element first, its count plausible.
struct PlyHeader {
  std::string format;  // ascii, binary_little_endian, binary_big_endian
  long long nvertex = -1;
  std::vector<PlyProperty> props;  // of the vertex element
  PlyFaces faces;                  // the face element right after the vertices, if any
  std::size_t data_start = 0;      // offset of the first byte after end_header
};

Status parsePlyHeader(const std::string& bytes, const std::string& path, PlyHeader* h) {
  auto fail = [&](const std::string& reason) { return fileError(path, reason); };
  std::string& format = h->format;
  long long& nvertex = h->nvertex;
  std::vector<PlyProperty>& props = h->props;
  PlyFaces& faces = h->faces;
  std::size_t& pos = h->data_start;
  bool in_vertex = false, vertex_first = true, seen_element = false, in_face = false;
  int elements = 0;
  bool header_done = false;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) break;
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto w = splitWords(line);
    if (w.empty()) continue;
    if (w[0] == "format" && w.size() >= 2) format = w[1];
    else if (w[0] == "element" && w.size() >= 3) {
      in_vertex = w[1] == "vertex";
      // Only a face element right after the vertices is read (BOP models, meshlab's output).
      in_face = w[1] == "face" && elements == 1;
      ++elements;
      if (in_face) {
        try { faces.count = std::stoll(w[2]); } catch (const std::exception&) { return fail("bad face count"); }
      }
      if (in_vertex) {
        if (seen_element) vertex_first = false;
        try { nvertex = std::stoll(w[2]); } catch (const std::exception&) { return fail("bad vertex count"); }
      }
      seen_element = true;
    } else if (w[0] == "property" && in_vertex) {
      if (w.size() >= 5 && w[1] == "list") props.push_back({w[4], w[3], true});
      else if (w.size() >= 3) props.push_back({w[2], w[1], false});
    } else if (w[0] == "property" && in_face) {
      if (w.size() >= 5 && w[1] == "list" && faces.index_type.empty()) faces.count_type = w[2], faces.index_type = w[3];
      else faces.other_properties = true;
    } else if (w[0] == "end_header") {
      header_done = true;
      break;
    }
  }
  if (!header_done) return fail("truncated PLY header (no end_header)");
  if (nvertex < 0) return fail("PLY has no vertex element");
  if (!vertex_first) return fail("unsupported PLY layout: the vertex element must come first");
  if (nvertex > 200'000'000) return fail("implausible vertex count");
  return Status::Ok();
}

}  // namespace

Status loadPlyMesh(const std::string& path, PointCloud* cloud, std::vector<Eigen::Vector3i>* triangles) {
  *cloud = PointCloud();
  if (triangles) triangles->clear();
  std::string bytes, why;
  if (!readWholeFile(path, &bytes, &why)) return fileError(path, why);
  auto fail = [&](const std::string& reason) { return fileError(path, reason); };
  if (bytes.compare(0, 3, "ply") != 0) return fail("not a PLY file (no 'ply' magic)");
  PlyHeader header;
  if (Status s = parsePlyHeader(bytes, path, &header); !s) return s;
  const std::string& format = header.format;
  const long long nvertex = header.nvertex;
  const std::vector<PlyProperty>& props = header.props;
  const PlyFaces& faces = header.faces;
  const std::size_t pos = header.data_start;
  auto typeSize = [](const std::string& t) -> int {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
  std::vector<std::size_t> off(props.size());
  std::size_t step = 0;
  for (std::size_t k = 0; k < props.size(); ++k) {
    if (props[k].list) return fail("unsupported PLY: list property in the vertex element");
    const int sz = typeSize(props[k].type);
    if (sz == 0) return fail("unknown PLY property type '" + props[k].type + "'");
    off[k] = step;
    step += sz;
    const int ki = static_cast<int>(k);
    const std::string& nm = props[k].name;
    if (nm == "x") ix = ki;
    if (nm == "y") iy = ki;
    if (nm == "z") iz = ki;
    if (nm == "red" || nm == "r") ir = ki;
    if (nm == "green" || nm == "g") ig = ki;
    if (nm == "blue" || nm == "b") ib = ki;
  }
  if (ix < 0 || iy < 0 || iz < 0) return fail("PLY vertices have no x y z");
  const bool color = ir >= 0 && ig >= 0 && ib >= 0;
  const std::size_t n = static_cast<std::size_t>(nvertex);
  PointCloud out;
  out.width = static_cast<int>(n);
  out.points.resize(n);
  if (color) out.rgb.resize(n);
  auto scalarOf = [&](const std::string& t) -> char {
    if (t == "float" || t == "double" || t == "float32" || t == "float64") return 'F';
    if (t[0] == 'u') return 'U';
    return 'I';
  };
  std::vector<double> v(props.size());
  const bool read_faces = triangles && faces.count > 0;
  if (read_faces && (faces.index_type.empty() || faces.other_properties))
    return fail("unsupported PLY faces: expected one list property (vertex_indices) and nothing else");
  if (read_faces && faces.count > 200'000'000) return fail("implausible face count");
  // Face polygons as fans of triangles; every index must name a vertex.
  auto addPolygon = [&](const std::vector<long long>& idx, long long f) -> Status {
    for (long long i : idx)
      if (i < 0 || i >= nvertex)
        return fail("face " + std::to_string(f) + " names vertex " + std::to_string(i) + " of " + std::to_string(nvertex));
    for (std::size_t k = 2; k < idx.size(); ++k)
      triangles->emplace_back(static_cast<int>(idx[0]), static_cast<int>(idx[k - 1]), static_cast<int>(idx[k]));
    return Status::Ok();
  };
  std::vector<long long> polygon;
  if (format == "ascii") {
    std::istringstream ss(bytes.substr(pos));
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < props.size(); ++k)
        if (!(ss >> v[k])) return fail("truncated or corrupt ascii vertex data at vertex " + std::to_string(i));
      out.points[i] = Eigen::Vector3f(float(v[ix]), float(v[iy]), float(v[iz]));
      if (color) out.rgb[i] = (std::uint32_t(v[ir]) << 16) | (std::uint32_t(v[ig]) << 8) | std::uint32_t(v[ib]);
    }
    for (long long f = 0; read_faces && f < faces.count; ++f) {
      long long m = 0;
      if (!(ss >> m) || m < 0 || m > 64) return fail("truncated or corrupt ascii face data at face " + std::to_string(f));
      polygon.resize(static_cast<std::size_t>(m));
      for (auto& i : polygon)
        if (!(ss >> i)) return fail("truncated or corrupt ascii face data at face " + std::to_string(f));
      if (Status st = addPolygon(polygon, f); !st.ok()) return st;
    }
  } else if (format == "binary_little_endian" || format == "binary_big_endian") {
    const bool swap = format == "binary_big_endian";
    if (bytes.size() - pos < n * step)
      return fail("truncated binary vertex data (" + std::to_string(bytes.size() - pos) + " of " +
                  std::to_string(n * step) + " bytes)");
    const auto* base = reinterpret_cast<const std::uint8_t*>(bytes.data()) + pos;
    std::uint8_t tmp[8];
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < props.size(); ++k) {
        const int sz = typeSize(props[k].type);
        const std::uint8_t* p = base + i * step + off[k];
        if (swap) {
          for (int b = 0; b < sz; ++b) tmp[b] = p[sz - 1 - b];
          p = tmp;
        }
        v[k] = readScalar(p, scalarOf(props[k].type), sz);
      }
      out.points[i] = Eigen::Vector3f(float(v[ix]), float(v[iy]), float(v[iz]));
      if (color) out.rgb[i] = (std::uint32_t(v[ir]) << 16) | (std::uint32_t(v[ig]) << 8) | std::uint32_t(v[ib]);
    }
    const int csz = read_faces ? typeSize(faces.count_type) : 0, isz = read_faces ? typeSize(faces.index_type) : 0;
    if (read_faces && (csz == 0 || isz == 0)) return fail("unknown PLY face property type");
    std::size_t at = pos + n * step;
    auto scalarAt = [&](std::size_t o, const std::string& t, int sz) {
      const std::uint8_t* p = reinterpret_cast<const std::uint8_t*>(bytes.data()) + o;
      if (swap) {
        for (int b = 0; b < sz; ++b) tmp[b] = p[sz - 1 - b];
        p = tmp;
      }
      return static_cast<long long>(readScalar(p, scalarOf(t), sz));
    };
    for (long long f = 0; read_faces && f < faces.count; ++f) {
      if (bytes.size() < at + csz) return fail("truncated binary face data at face " + std::to_string(f));
      const long long m = scalarAt(at, faces.count_type, csz);
      at += csz;
      if (m < 0 || m > 64 || bytes.size() < at + m * isz) return fail("truncated or corrupt binary face data at face " + std::to_string(f));
      polygon.resize(static_cast<std::size_t>(m));
      for (auto& i : polygon) i = scalarAt(at, faces.index_type, isz), at += isz;
      if (Status st = addPolygon(polygon, f); !st.ok()) return st;
    }
  } else {
    return fail("unsupported PLY format '" + format + "'");
  }
  *cloud = std::move(out);
  return Status::Ok();
}

// ---------------------------------------------------------------------------- writers
Status writePcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding) {
  const std::size_t n = cloud.points.size();
  if (static_cast<std::size_t>(cloud.width) * static_cast<std::size_t>(cloud.height) != n)
    return Status::Error("cannot write '" + path + "': width*height != number of points");
  const bool rgb = cloud.rgb.size() == n && n > 0;
  const bool label = cloud.labels.size() == n && n > 0;
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format (written by pbd)\nVERSION 0.7\nFIELDS x y z" << (rgb ? " rgb" : "")
    << (label ? " label" : "") << "\nSIZE 4 4 4" << (rgb ? " 4" : "") << (label ? " 4" : "") << "\nTYPE F F F"
    << (rgb ? " U" : "") << (label ? " U" : "") << "\nCOUNT 1 1 1" << (rgb ? " 1" : "") << (label ? " 1" : "")
    << "\nWIDTH " << cloud.width << "\nHEIGHT " << cloud.height << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n
    << "\nDATA "
    << (encoding == PcdEncoding::kAscii ? "ascii" : encoding == PcdEncoding::kBinary ? "binary" : "binary_compressed")
    << "\n";
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error("cannot write '" + path + "': cannot open for writing");
  out << h.str();
  const std::size_t nf = 3 + (rgb ? 1 : 0) + (label ? 1 : 0);
  if (encoding == PcdEncoding::kAscii) {
    out.precision(9);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = cloud.points[i];
      auto put = [&](float f) {
        if (std::isfinite(f)) out << f; else out << "nan";
      };
      put(p.x()); out << ' '; put(p.y()); out << ' '; put(p.z());
      if (rgb) out << ' ' << cloud.rgb[i];
      if (label) out << ' ' << cloud.labels[i];
      out << '\n';
    }
  } else {
    std::vector<std::uint8_t> buf(n * nf * 4);
    auto put = [&](std::size_t i, std::size_t f, const void* v) {
      const std::size_t at = encoding == PcdEncoding::kBinary ? (i * nf + f) * 4 : (f * n + i) * 4;
      std::memcpy(buf.data() + at, v, 4);
    };
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = cloud.points[i];
      for (int k = 0; k < 3; ++k) put(i, k, &p[k]);
      std::size_t f = 3;
      if (rgb) put(i, f++, &cloud.rgb[i]);
      if (label) put(i, f++, &cloud.labels[i]);
    }
    if (encoding == PcdEncoding::kBinary) {
      out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
    } else {
      const auto c = lzfCompress(buf.data(), buf.size());
      const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(c.size()), static_cast<std::uint32_t>(buf.size())};
      out.write(reinterpret_cast<const char*>(sizes), 8);
      out.write(reinterpret_cast<const char*>(c.data()), static_cast<std::streamsize>(c.size()));
    }
  }
  if (!out) return Status::Error("cannot write '" + path + "': write failed");
  return Status::Ok();
}

PointCloud transformCloud(const PointCloud& cloud, const Pose& transform, const std::string& new_frame) {
  PointCloud out = cloud;
  const Eigen::Matrix3f r = transform.linear().cast<float>();
  const Eigen::Vector3f t = transform.translation().cast<float>();
  for (auto& p : out.points)
    if (std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z())) p = r * p + t;
  out.frame = new_frame;
  return out;
}

Status loadCloud(const std::string& path, PointCloud* cloud, const std::optional<CameraIntrinsics>& intrinsics) {
  std::string ext;
  const auto dot = path.find_last_of('.');
  if (dot != std::string::npos) ext = lower(path.substr(dot + 1));
  if (ext == "pcd") return loadPcd(path, cloud);
  if (ext == "ply") return loadPly(path, cloud);
  if (ext == "png") return loadDepthImage(path, intrinsics.value_or(CameraIntrinsics{}), cloud);
  *cloud = PointCloud();
  return fileError(path, "unknown file type '." + ext + "' (expected .pcd, .ply or a 16-bit depth .png)");
}

}  // namespace pbd::perception
