// The turn cue (perception/turn_cue.h): between refined fits a half turn apart, the one whose
// fine top view agrees better with what is seen now, when it does so by more than the margin.
#include <cmath>
#include <random>

#include "pbd/perception/refinement.h"
#include "pbd/perception/turn_cue.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

TurnCueOptions on() {
  TurnCueOptions o;
  o.enabled = true;
  return o;
}

const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();

TEST(TurnCue, AHalfTurnedFitThatAgreesBetterReplacesTheBest) {
  const std::vector<TurnCandidate> c = {{makePose(0, 0, 0, 0, 0, 0.1), 0.40},
                                        {makePose(0.01, 0, 0, 0, 0, 0.1 + M_PI), 0.46}};
  EXPECT_EQ(preferByTurnCue(c, 0, kUp, on()), 1);
  // Within the margin (0.03) the best stays.
  const std::vector<TurnCandidate> close = {{c[0].pose, 0.40}, {c[1].pose, 0.42}};
  EXPECT_EQ(preferByTurnCue(close, 0, kUp, on()), 0);
  // Off: the best stays whatever the agreements.
  EXPECT_EQ(preferByTurnCue(c, 0, kUp, TurnCueOptions{}), 0);
}

TEST(TurnCue, OnlyFitsAboutAHalfTurnApartCompete) {
  // A quarter turn is not what the cue is for (a near-square footprint's turns are left to
  // the refinement's own rules).
  const std::vector<TurnCandidate> c = {{makePose(0, 0, 0, 0, 0, 0), 0.40},
                                        {makePose(0, 0, 0, 0, 0, M_PI / 2), 0.90},
                                        {makePose(0, 0, 0, 0, 0, M_PI - 0.2), 0.50},
                                        {makePose(0, 0, 0, 0, 0, -M_PI + 0.1), 0.60}};
  EXPECT_EQ(preferByTurnCue(c, 0, kUp, on()), 3);  // the best of the half-turned ones
  EXPECT_EQ(preferByTurnCue(c, 7, kUp, on()), 7);  // out of range: unchanged
}

TEST(TurnCue, YawIsMeasuredAboutTheTableNormal) {
  EXPECT_NEAR(yawBetweenDeg(makePose(0, 0, 0, 0, 0, 0.3), makePose(1, 2, 3, 0, 0, 0.3 + M_PI), kUp), 180.0, 1e-9);
  EXPECT_NEAR(yawBetweenDeg(makePose(0, 0, 0, 0, 0, 0), makePose(0, 0, 0, 0, 0, -0.5), kUp), 0.5 * 180 / M_PI, 1e-9);
  // The table normal along x: a turn about z is not a yaw about it.
  EXPECT_NEAR(yawBetweenDeg(makePose(0, 0, 0, 0, 0, 0), makePose(0, 0, 0, 0, 0, 0.4), Eigen::Vector3d::UnitX()), 0.0,
              1e-9);
}

TEST(TurnCue, OptionsAreChecked) {
  std::string why;
  EXPECT_TRUE(TurnCueOptions{}.IsValid(&why)) << why;
  TurnCueOptions o;
  o.height_tolerance = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("height_tolerance"), std::string::npos);
  o = {};
  o.margin = 1.5;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.min_turn_deg = 45;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.max_offset_factor = 0.5;
  EXPECT_FALSE(o.IsValid(&why));
  RefinementOptions r;
  r.turn_cue.margin = -1;
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_NE(why.find("turn_cue.margin"), std::string::npos);
}

// A tray-like plate, 0.14 x 0.055 x 0.013 m, whose last 0.03 m along +x is 4 mm higher: close
// to symmetric under a half turn. Frame: the plate's centre on the table, z up. The points a
// camera on the `side` (+1: +y, -1: -y) sees: the top and that long side face.
std::vector<Eigen::Vector3f> steppedPlate(int side, double step, double offset) {
  std::vector<Eigen::Vector3f> pts;
  const double hx = 0.07, hy = 0.0275;
  auto top = [](double x) { return x > 0.04 ? 0.017 : 0.013; };
  for (double x = -hx + offset; x <= hx; x += step) {
    for (double y = -hy + offset; y <= hy; y += step) pts.emplace_back(x, y, top(x));
    for (double z = 0.002 + offset; z < top(x); z += step) pts.emplace_back(x, side * hy, z);
  }
  return pts;
}

// Demonstration seen from -y; now from +y (the camera went round the table), the plate not
// moved. The fitness favours the half turn that puts the side seen at the demonstration where
// a side is seen now; the fine top view sees the 4 mm step at the wrong end.
TEST(TurnCue, PicksTheRightTurnOfANearlySymmetricPlateSeenFromTheOtherSide) {
  const Pose at = makePose(0.6, 0.1, 0.75 + 0.0085, 0, 0, 0.3);  // the plate's box centre
  std::vector<Eigen::Vector3f> model;
  for (const auto& p : steppedPlate(-1, 0.003, 0)) model.push_back((p - Eigen::Vector3f(0, 0, 0.0085f)));
  const Landmark demo = makeObjectLandmark("plate", at, Eigen::Vector3d(0.14, 0.055, 0.017), model);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 0.0007f);
  std::vector<Eigen::Vector3f> target;
  for (const auto& p : steppedPlate(+1, 0.003, 0.0015)) {
    const Eigen::Vector3d q = at * (p.cast<double>() - Eigen::Vector3d(0, 0, 0.0085));
    target.push_back(q.cast<float>() + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
  }
  // The box found now: the right place, its x axis a half turn off (a box cannot tell).
  const Pose box_now = at * makePose(0.002, 0, 0, 0, 0, M_PI);
  RefinementOptions without;
  RefinementOptions with;
  with.turn_cue.enabled = true;
  const auto refine = [&](const RefinementOptions& o) {
    return refineLandmark(demo, box_now, demo.dimensions, target, kUp, -0.75, 0.0085, o);
  };
  const RefinementResult a = refine(without), b = refine(with);
  const double yaw_without = yawBetweenDeg(a.pose, at, kUp), yaw_with = yawBetweenDeg(b.pose, at, kUp);
  EXPECT_GT(yaw_without, 150.0) << "the plate is meant to fool the fitness: " << a.message;
  EXPECT_LT(yaw_with, 5.0) << b.message;
  EXPECT_LT((b.pose.translation() - at.translation()).norm(), 0.003);
  EXPECT_EQ(b.solved_hypotheses, b.hypotheses);  // the cue refines every turn
}

}  // namespace
}  // namespace pbd::perception
