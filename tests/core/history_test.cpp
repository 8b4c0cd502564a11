#include "pbd/core/history.h"

#include "pbd/core/edits.h"
#include "util/test_util.h"

namespace pbd {
namespace {

Action withSteps(int n) {
  Action a;
  a.name = "a";
  for (int i = 0; i < n; ++i) {
    Step s;
    s.arm(Arm::kRight).pose = makePose(0.1 * i, 0, 0);
    a.steps.push_back(s);
  }
  return a;
}

TEST(History, UndoRedoSequence) {
  Action a = withSteps(4);
  EditHistory h;
  EXPECT_FALSE(h.canUndo());
  EXPECT_FALSE(h.undo(a).has_value());
  ASSERT_THAT(h.apply(a, "delete 1", [](Action& x) { return deleteStep(x, 0); }), IsOk());
  ASSERT_THAT(h.apply(a, "delete last", [](Action& x) { return deleteStep(x, 2); }), IsOk());
  EXPECT_EQ(a.steps.size(), 2u);
  EXPECT_EQ(*h.undo(a), "delete last");
  EXPECT_EQ(a.steps.size(), 3u);
  EXPECT_EQ(*h.undo(a), "delete 1");
  EXPECT_EQ(a.steps.size(), 4u);
  EXPECT_POSE_NEAR(makePose(0, 0, 0), a.steps[0].arm(Arm::kRight).pose);
  EXPECT_FALSE(h.undo(a).has_value());
  EXPECT_EQ(*h.redo(a), "delete 1");
  EXPECT_EQ(*h.redo(a), "delete last");
  EXPECT_FALSE(h.redo(a).has_value());
  EXPECT_EQ(a.steps.size(), 2u);
  EXPECT_POSE_NEAR(makePose(0.1, 0, 0), a.steps[0].arm(Arm::kRight).pose);
  // A new change after undo drops the redo stack.
  h.undo(a);
  ASSERT_THAT(h.apply(a, "delete first", [](Action& x) { return deleteStep(x, 0); }), IsOk());
  EXPECT_FALSE(h.canRedo());
}

TEST(History, FailedChangeLeavesEverythingAlone) {
  Action a = withSteps(2);
  EditHistory h;
  EXPECT_THAT(h.apply(a, "bad", [](Action& x) { return deleteStep(x, 5); }), IsErrorWith(::testing::HasSubstr("step 6")));
  EXPECT_EQ(a.steps.size(), 2u);
  EXPECT_FALSE(h.canUndo());
  // A change that modifies its copy and then fails must not leak its modification.
  EXPECT_FALSE(h.apply(a, "half", [](Action& x) {
                  x.steps.clear();
                  return Status::Error("refused");
                }).ok());
  EXPECT_EQ(a.steps.size(), 2u);
}

TEST(History, DepthIsBounded) {
  Action a = withSteps(10);
  EditHistory h(3);
  for (int i = 0; i < 6; ++i) ASSERT_THAT(h.apply(a, "d", [](Action& x) { return deleteStep(x, 0); }), IsOk());
  EXPECT_EQ(h.undoDepth(), 3u);
  while (h.undo(a)) {
  }
  EXPECT_EQ(a.steps.size(), 7u);
}

}  // namespace
}  // namespace pbd
