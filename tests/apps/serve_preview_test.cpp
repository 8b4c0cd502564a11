// apps/serve_preview.h: the previews' landmarks are kept while nothing changed, taken from a
// record of the unchanged world, perceived again when the world changed; a request overtaken
// by a newer one is known as such.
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

TEST(PreviewLandmarksTest, AMovedObjectIsPerceivedAgain) {
  CountingSource source;
  PreviewLandmarks preview;
  std::vector<Landmark> seen;
  ASSERT_TRUE(preview.landmarks("{world 1}", {recordedBox(0.6)}, source, &seen).ok());
  ASSERT_TRUE(preview.landmarks("{world 2}", {recordedBox(0.6)}, source, &seen).ok());  // an object moved
  EXPECT_EQ(source.calls, 2);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NEAR(seen[0].pose.translation().x(), 0.602, 1e-12);
  // Moved and recorded since: the record may be of the world before the move.
  ASSERT_TRUE(preview.landmarks("{world 3}", {recordedBox(0.7)}, source, &seen).ok());
  EXPECT_EQ(source.calls, 3);
  EXPECT_NEAR(seen[0].pose.translation().x(), 0.603, 1e-12);
  EXPECT_EQ(preview.perceptions(), 3);
  EXPECT_EQ(preview.fromRecord(), 0);
}

TEST(PreviewLandmarksTest, ARecordOfTheUnchangedWorldIsWhatThePreviewsUse) {
  CountingSource source;
  PreviewLandmarks preview;
  std::vector<Landmark> seen;
  ASSERT_TRUE(preview.landmarks("{world}", {recordedBox(0.6)}, source, &seen).ok());
  EXPECT_EQ(source.calls, 1);
  // RECORD OBJECT POSES (or EXECUTE ACTION) perceived the world as it still is.
  ASSERT_TRUE(preview.landmarks("{world}", {recordedBox(0.6005)}, source, &seen).ok());
  EXPECT_EQ(source.calls, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NEAR(seen[0].pose.translation().x(), 0.6005, 1e-12);
  ASSERT_TRUE(preview.landmarks("{world}", {recordedBox(0.6005)}, source, &seen).ok());  // an edit
  EXPECT_NEAR(seen[0].pose.translation().x(), 0.6005, 1e-12);
  EXPECT_EQ(preview.fromRecord(), 1);
  EXPECT_EQ(preview.reused(), 1);
  // No recorded landmarks any more: nothing to take, perceived.
  ASSERT_TRUE(preview.landmarks("{world}", {}, source, &seen).ok());
  EXPECT_EQ(source.calls, 2);
  ASSERT_TRUE(preview.landmarks("{world}", {}, source, &seen).ok());
  EXPECT_EQ(source.calls, 2);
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

TEST(SupersededRequestsTest, OnlyAPagesNewestRequestIsCurrent) {
  SupersededRequests requests;
  const std::uint64_t first = requests.arrive("page 1");
  EXPECT_FALSE(requests.superseded("page 1", first));
  const std::uint64_t other_page = requests.arrive("page 2");
  EXPECT_FALSE(requests.superseded("page 1", first));  // another page's request
  const std::uint64_t second = requests.arrive("page 1");
  EXPECT_TRUE(requests.superseded("page 1", first));
  EXPECT_FALSE(requests.superseded("page 1", second));
  EXPECT_FALSE(requests.superseded("page 2", other_page));
}

TEST(SupersededRequestsTest, RequestsWithoutAClientAreNeverSuperseded) {
  SupersededRequests requests;
  const std::uint64_t first = requests.arrive("");
  requests.arrive("");
  requests.arrive("page 1");
  EXPECT_FALSE(requests.superseded("", first));
}

TEST(SupersededRequestsTest, ForgottenClientsAreNotSuperseded) {
  SupersededRequests requests;
  const std::uint64_t oldest = requests.arrive("page 0");
  for (int i = 1; i <= 300; ++i) requests.arrive("page " + std::to_string(i));
  EXPECT_FALSE(requests.superseded("page 0", oldest));  // forgotten: computed, not refused
  const std::uint64_t again = requests.arrive("page 0");
  requests.arrive("page 0");
  EXPECT_TRUE(requests.superseded("page 0", again));
}

}  // namespace
}  // namespace pbd::serve
