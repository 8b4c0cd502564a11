// apps/serve_preview.h: the previews' landmarks are perceived again only when the world or
// the recorded landmarks changed; a request overtaken by a newer one is known as such.
#include "serve_preview.h"

#include <gtest/gtest.h>

namespace pbd::serve {
namespace {

// Each perception a landmark one millimetre further along x (a new noisy frame).
class CountingSource : public LandmarkSource {
 public:
  Status perceive(std::vector<Landmark>* landmarks) override {
    ++calls;
    if (fail) return Status::Error("no frame from the camera");
    Landmark l;
    l.name = "box";
    l.pose.translation().x() = 0.6 + 0.001 * calls;
    *landmarks = {l};
    return Status::Ok();
  }
  int calls = 0;
  bool fail = false;
};

Landmark recordedBox(double x) {
  Landmark l;
  l.name = "box";
  l.pose.translation().x() = x;
  return l;
}

TEST(PreviewLandmarksTest, AnUnchangedWorldAndRecordArePerceivedOnce) {
  CountingSource source;
  PreviewLandmarks preview;
  std::vector<Landmark> first, again;
  ASSERT_TRUE(preview.landmarks("{world}", {recordedBox(0.6)}, source, &first).ok());
  ASSERT_TRUE(preview.landmarks("{world}", {recordedBox(0.6)}, source, &again).ok());
  EXPECT_EQ(source.calls, 1);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_TRUE(again[0].pose.isApprox(first[0].pose));
  EXPECT_EQ(preview.perceptions(), 1);
  EXPECT_EQ(preview.reused(), 1);
}

TEST(PreviewLandmarksTest, AMovedObjectOrANewRecordIsPerceivedAgain) {
  CountingSource source;
  PreviewLandmarks preview;
  std::vector<Landmark> seen;
  ASSERT_TRUE(preview.landmarks("{world 1}", {recordedBox(0.6)}, source, &seen).ok());
  ASSERT_TRUE(preview.landmarks("{world 2}", {recordedBox(0.6)}, source, &seen).ok());  // an object moved
  EXPECT_EQ(source.calls, 2);
  EXPECT_NEAR(seen[0].pose.translation().x(), 0.602, 1e-12);
  ASSERT_TRUE(preview.landmarks("{world 2}", {recordedBox(0.6005)}, source, &seen).ok());  // RECORD OBJECT POSES
  EXPECT_EQ(source.calls, 3);
  ASSERT_TRUE(preview.landmarks("{world 2}", {}, source, &seen).ok());  // no recorded landmarks any more
  EXPECT_EQ(source.calls, 4);
  ASSERT_TRUE(preview.landmarks("{world 2}", {}, source, &seen).ok());
  EXPECT_EQ(source.calls, 4);
}

TEST(PreviewLandmarksTest, AFailedPerceptionIsNotKept) {
  CountingSource source;
  PreviewLandmarks preview;
  std::vector<Landmark> seen;
  ASSERT_TRUE(preview.landmarks("{world}", {}, source, &seen).ok());
  source.fail = true;
  const Status failed = preview.landmarks("{moved}", {}, source, &seen);
  EXPECT_FALSE(failed.ok());
  EXPECT_EQ(failed.message(), "no frame from the camera");
  source.fail = false;
  // Not the landmarks of before the move: perceived again.
  ASSERT_TRUE(preview.landmarks("{moved}", {}, source, &seen).ok());
  EXPECT_EQ(source.calls, 3);
}

TEST(SupersededRequestsTest, OnlyTheNewestRequestIsCurrent) {
  SupersededRequests requests;
  const std::uint64_t first = requests.arrive();
  EXPECT_FALSE(requests.superseded(first));
  const std::uint64_t second = requests.arrive();
  EXPECT_TRUE(requests.superseded(first));
  EXPECT_FALSE(requests.superseded(second));
}

}  // namespace
}  // namespace pbd::serve
