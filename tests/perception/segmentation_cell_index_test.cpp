// The segmentation's flat map of cell keys (perception/src/segmentation/common.h): the
// same answers as std::map for keys of negative and positive cells, across growth of its
// table and across clear(), as the voxel filter and the neighbour grids use it.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "segmentation/common.h"

namespace pbd::perception::segmentation {
namespace {

TEST(SegmentationCellIndex, AnswersAsAnOrderedMapAcrossGrowthAndClear) {
  CellIndex index;
  EXPECT_EQ(index.find(cellKey(0, 0, 0)), CellIndex::kAbsent);  // never cleared: empty
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> coord(-300, 300);
  for (int frame = 0; frame < 3; ++frame) {
    // The first frame expects far fewer keys than it gets (the table must grow); the
    // later ones start from the table the first left.
    index.clear(frame == 0 ? 4 : 1000);
    std::map<std::uint64_t, int> reference;
    for (int k = 0; k < 20000; ++k) {
      const std::uint64_t key = cellKey(coord(rng), coord(rng), coord(rng) / 10);
      bool inserted = false;
      const int next = static_cast<int>(reference.size());
      const int got = index.findOrInsert(key, next, &inserted);
      const auto [it, ref_inserted] = reference.try_emplace(key, next);
      ASSERT_EQ(inserted, ref_inserted) << "frame " << frame << ", key " << k;
      ASSERT_EQ(got, it->second) << "frame " << frame << ", key " << k;
    }
    for (const auto& [key, value] : reference) ASSERT_EQ(index.find(key), value);
    // Keys of this frame's neighbouring cells that were never inserted are absent.
    int absent = 0;
    for (int k = 0; k < 2000; ++k) {
      const std::uint64_t key = cellKey(coord(rng) + 1000, coord(rng), coord(rng));
      if (reference.count(key) == 0) {
        ASSERT_EQ(index.find(key), CellIndex::kAbsent);
        ++absent;
      }
    }
    EXPECT_GT(absent, 0);
  }
  index.clear();
  EXPECT_EQ(index.find(cellKey(-1, -1, -1)), CellIndex::kAbsent);
}

}  // namespace
}  // namespace pbd::perception::segmentation
