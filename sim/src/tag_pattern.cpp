// Tag bit patterns from libapriltag's own code tables (no image files needed).
#include <cstring>
#include <memory>

extern "C" {
#include <apriltag.h>
#include <tag16h5.h>
#include <tag25h9.h>
#include <tag36h11.h>
}

#include "pbd/sim/tag_renderer.h"

namespace pbd::sim {
namespace {

struct Factory {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};
// Classic families: a black border square inside a one-cell white quiet border.
const Factory kFactories[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
};

const Factory* find(const std::string& name) {
  for (const auto& f : kFactories)
    if (name == f.name) return &f;
  return nullptr;
}

}  // namespace

int tagFamilySize(const std::string& family) {
  const Factory* f = find(family);
  if (!f) return 0;
  apriltag_family_t* fam = f->create();
  const int n = static_cast<int>(fam->ncodes);
  f->destroy(fam);
  return n;
}

Status makeTagPattern(const std::string& family, int id, TagPattern* pattern) {
  const Factory* f = find(family);
  if (!f) return Status::Error("tag family '" + family + "': cannot be rendered (supported: tag36h11, tag25h9, tag16h5)");
  std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> fam(f->create(), f->destroy);
  if (id < 0 || static_cast<std::uint32_t>(id) >= fam->ncodes)
    return Status::Error("tag family '" + family + "' has ids 0.." + std::to_string(fam->ncodes - 1) + ", not " +
                         std::to_string(id));
  TagPattern p;
  p.family = family;
  p.id = id;
  p.total_width = fam->total_width;
  p.border_width = fam->width_at_border;
  p.white.assign(static_cast<std::size_t>(p.total_width) * p.total_width, 0);
  // Outside the black border square: white quiet zone. Inside: black, then the data
  // bits set white. apriltag's bit i is bit (nbits - 1 - i) of the code, at cell
  // (bit_x[i], bit_y[i]) of the border square, whose top-left cell is `start`.
  const int start = (p.total_width - p.border_width) / 2;
  for (int r = 0; r < p.total_width; ++r)
    for (int c = 0; c < p.total_width; ++c) {
      const bool inside = r >= start && r < start + p.border_width && c >= start && c < start + p.border_width;
      p.white[static_cast<std::size_t>(r) * p.total_width + c] = inside ? 0 : 1;
    }
  const std::uint64_t code = fam->codes[id];
  for (std::uint32_t i = 0; i < fam->nbits; ++i) {
    if (code & (std::uint64_t{1} << (fam->nbits - 1 - i))) {
      const int c = start + static_cast<int>(fam->bit_x[i]);
      const int r = start + static_cast<int>(fam->bit_y[i]);
      p.white[static_cast<std::size_t>(r) * p.total_width + c] = 1;
    }
  }
  *pattern = std::move(p);
  return Status::Ok();
}

}  // namespace pbd::sim
