// Hand-made registration cases (DESIGN.md, Execution step 2).
#include <limits>
#include <set>

#include "pbd/registration/registration.h"
#include "pbd/registration/scene_generator.h"
#include "util/test_util.h"

namespace pbd::registration {
namespace {

using ::testing::HasSubstr;

Landmark object(const std::string& name, double x, double y, Eigen::Vector3d dims, double yaw = 0.0) {
  return makeObjectLandmark(name, makePose(x, y, 0.8, 0, 0, yaw), dims);
}
Eigen::Vector3d cube(double side) { return {side, side, side}; }

RegistrationResult run(const std::string& matcher, const std::vector<Landmark>& action,
                       const std::vector<Landmark>& seen) {
  MatcherOptions o;
  o.matcher = matcher;
  return registerLandmarks(action, seen, o);
}

std::string seenOf(const RegistrationResult& r, const std::string& action_name) {
  const LandmarkPair* p = r.pairFor(action_name);
  return p ? p->seen_name : "<unmatched>";
}

// The invariants every result must hold, whatever the matcher.
void expectOneToOneSameType(const RegistrationResult& r, const std::vector<Landmark>& action,
                            const std::vector<Landmark>& seen) {
  std::set<std::size_t> used;
  for (const auto& p : r.pairs) {
    if (p.seen_index == RegistrationResult::kImpliedBase) continue;
    EXPECT_TRUE(used.insert(p.seen_index).second) << r.matcher << ": '" << p.seen_name << "' shared";
    EXPECT_EQ(action[p.action_index].type, seen[p.seen_index].type) << r.matcher << ": types mixed";
    EXPECT_TRUE(p.similarity.compatible);
  }
}

TEST(MatcherFactory, KnowsTheThreeByName) {
  EXPECT_EQ(matcherNames(), (std::vector<std::string>{"greedy", "hungarian", "geometric"}));
  for (const auto& name : matcherNames()) {
    auto m = makeMatcher(name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(m->name(), name);
  }
  EXPECT_EQ(makeMatcher("nearest"), nullptr);
  EXPECT_EQ(MatcherOptions{}.matcher, std::string(kDefaultMatcher));
}

TEST(MatcherOptions, InvalidOptionsAreNamed) {
  MatcherOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.matcher = "nearest";
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("unknown matcher 'nearest'"));
  o = MatcherOptions{};
  o.geometric.inlier_tolerance = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("geometric.inlier_tolerance"));
  const RegistrationResult r = registerLandmarks({}, {}, o);
  EXPECT_THAT(r.status, IsErrorWith(HasSubstr("inlier_tolerance")));
  EXPECT_FALSE(r.complete());
}

TEST(RegisterLandmarks, RejectsDuplicateNamesAndInvalidLandmarks) {
  const std::vector<Landmark> two_cups = {object("cup", 0.6, 0, cube(0.08)), object("cup", 0.7, 0, cube(0.08))};
  EXPECT_THAT(registerLandmarks(two_cups, {}).status, IsErrorWith(HasSubstr("'cup' is used twice")));
  const std::vector<Landmark> bad = {object("flat", 0.6, 0, {0.1, 0.1, 0.0})};
  EXPECT_THAT(registerLandmarks({}, bad).status, IsErrorWith(HasSubstr("seen landmark 0")));
}

// Greedy takes A -> X (the most similar pair) and leaves B without a candidate; the
// optimal assignment pairs both, and so does the geometric matcher (the placement
// agrees with A -> Y, B -> X).
TEST(Matchers, GreedyStrandsALandmarkTheOthersPairBoth) {
  const std::vector<Landmark> action = {object("A", 0.6, -0.2, {0.10, 0.10, 0.10}),
                                        object("B", 0.6, 0.2, {0.16, 0.10, 0.10})};
  const std::vector<Landmark> seen = {object("X", 0.61, 0.21, {0.12, 0.10, 0.10}),
                                      object("Y", 0.59, -0.19, {0.05, 0.10, 0.10})};
  const RegistrationResult greedy = run("greedy", action, seen);
  EXPECT_EQ(seenOf(greedy, "A"), "X");
  ASSERT_EQ(greedy.unmatched.size(), 1u);
  EXPECT_EQ(greedy.unmatched[0].name, "B");
  EXPECT_EQ(greedy.unmatched[0].reason, UnmatchedReason::kTakenByBetterPair);
  EXPECT_THAT(greedy.unmatched[0].text, HasSubstr("'X' was paired with 'A'"));
  EXPECT_THAT(greedy.toStatus(), IsErrorWith(HasSubstr("landmark 'B'")));
  for (const char* m : {"hungarian", "geometric"}) {
    const RegistrationResult r = run(m, action, seen);
    EXPECT_TRUE(r.complete()) << r.briefReport();
    EXPECT_EQ(seenOf(r, "A"), "Y") << m;
    EXPECT_EQ(seenOf(r, "B"), "X") << m;
    expectOneToOneSameType(r, action, seen);
  }
  expectOneToOneSameType(greedy, action, seen);
}

// Both complete, but greedy's first choice forces a poor second pair: the total
// descriptor distance is lower the other way, which is also where the objects stand.
TEST(Matchers, GreedyPairsWrongWhereTheOptimumIsRight) {
  const std::vector<Landmark> action = {object("A", 0.6, -0.2, {0.10, 0.10, 0.10}),
                                        object("B", 0.6, 0.2, {0.12, 0.10, 0.10})};
  // A-X 0.008, B-X 0.012, A-Y 0.03, B-Y 0.05: greedy A->X then B->Y (0.058); optimum
  // A->Y, B->X (0.03 + 0.012 = 0.042).
  const std::vector<Landmark> seen = {object("X", 0.6, 0.21, {0.108, 0.10, 0.10}),
                                      object("Y", 0.6, -0.21, {0.07, 0.10, 0.10})};
  const RegistrationResult greedy = run("greedy", action, seen);
  EXPECT_TRUE(greedy.complete());
  EXPECT_EQ(seenOf(greedy, "A"), "X");
  EXPECT_EQ(seenOf(greedy, "B"), "Y");
  for (const char* m : {"hungarian", "geometric"}) {
    const RegistrationResult r = run(m, action, seen);
    EXPECT_EQ(seenOf(r, "A"), "Y") << m;
    EXPECT_EQ(seenOf(r, "B"), "X") << m;
    EXPECT_GT(r.total_score, greedy.total_score - 1e-12) << m;
  }
}

// Three identical cups in a row plus a plate: descriptors cannot tell the cups apart,
// their placement can. The seen list is in another order and each cup is a few cm off.
std::vector<Landmark> threeCupsAndAPlate() {
  return {object("cup left", 0.6, 0.3, cube(0.08)), object("cup middle", 0.6, 0.0, cube(0.08)),
          object("cup right", 0.6, -0.3, cube(0.08)), object("plate", 0.9, 0.1, {0.25, 0.25, 0.02})};
}

TEST(GeometricMatcher, TellsIdenticalObjectsApartByPlacement) {
  const auto action = threeCupsAndAPlate();
  const std::vector<Landmark> seen = {object("s0", 0.62, -0.31, cube(0.081), 1.0), object("s1", 0.91, 0.08, {0.25, 0.24, 0.02}),
                                      object("s2", 0.59, 0.32, cube(0.079)), object("s3", 0.61, 0.01, cube(0.08))};
  const RegistrationResult r = run("geometric", action, seen);
  ASSERT_TRUE(r.complete()) << r.briefReport();
  EXPECT_EQ(seenOf(r, "cup left"), "s2");
  EXPECT_EQ(seenOf(r, "cup middle"), "s3");
  EXPECT_EQ(seenOf(r, "cup right"), "s0");
  EXPECT_EQ(seenOf(r, "plate"), "s1");
  expectOneToOneSameType(r, action, seen);
  // The descriptor-only matchers pair the cups by noise: here s0 (0.081) and s2 (0.079)
  // are equally far from 0.080, so at least greedy cannot be right for all three.
  const RegistrationResult greedy = run("greedy", action, seen);
  EXPECT_FALSE(seenOf(greedy, "cup left") == "s2" && seenOf(greedy, "cup right") == "s0")
      << greedy.briefReport();
}

TEST(GeometricMatcher, RobustToOneLandmarkMovedFar) {
  auto action = threeCupsAndAPlate();
  action.push_back(object("box", 1.0, -0.3, {0.2, 0.1, 0.1}));
  // The right cup was carried 40 cm away; everything else is a few cm off.
  const std::vector<Landmark> seen = {object("s0", 1.0, 0.5, cube(0.08)), object("s1", 0.91, 0.11, {0.25, 0.25, 0.02}),
                                      object("s2", 0.61, 0.29, cube(0.08)), object("s3", 0.60, 0.02, cube(0.08)),
                                      object("s4", 0.98, -0.31, {0.1, 0.2, 0.1})};
  const RegistrationResult r = run("geometric", action, seen);
  ASSERT_TRUE(r.complete()) << r.briefReport();
  EXPECT_EQ(seenOf(r, "cup left"), "s2");
  EXPECT_EQ(seenOf(r, "cup middle"), "s3");
  EXPECT_EQ(seenOf(r, "cup right"), "s0");  // the one left, wherever it went
  EXPECT_EQ(seenOf(r, "plate"), "s1");
  EXPECT_EQ(seenOf(r, "box"), "s4");
  // 4 kept their place, plus the base relation.
  EXPECT_EQ(r.geometric_inliers, 5);
}

TEST(GeometricMatcher, FindsTheSceneWhenTheRobotStandsElsewhere) {
  const auto action = threeCupsAndAPlate();
  // The whole scene turned by 0.4 rad and shifted 25 cm relative to the robot.
  const Pose motion = makePose(0.25, -0.1, 0, 0, 0, 0.4);
  std::vector<Landmark> seen;
  const int order[] = {2, 0, 3, 1};
  for (int k : order) {
    Landmark l = action[static_cast<std::size_t>(k)];
    l.name = "seen " + action[static_cast<std::size_t>(k)].name;
    l.pose = motion * l.pose;
    seen.push_back(l);
  }
  const RegistrationResult r = run("geometric", action, seen);
  ASSERT_TRUE(r.complete()) << r.briefReport();
  for (const auto& a : action) EXPECT_EQ(seenOf(r, a.name), "seen " + a.name);
}

TEST(GeometricMatcher, MarkerRelationDisambiguates) {
  // Two identical cups and a marker; the whole scene moved (so the base relation does
  // not help) and only the marker's pose says which cup is which.
  const std::vector<Landmark> action = {object("cup a", 0.6, 0.2, cube(0.08)), object("cup b", 0.6, -0.2, cube(0.08)),
                                        makeMarkerLandmark("tag", makePose(0.8, 0.25, 0.75), 3)};
  const Pose motion = makePose(0.1, 0.3, 0, 0, 0, 3.0);
  std::vector<Landmark> seen;
  for (const auto& a : action) {
    Landmark l = a;
    l.name = "seen " + a.name;
    l.pose = motion * a.pose;
    seen.push_back(l);
  }
  std::swap(seen[0], seen[1]);
  const RegistrationResult r = run("geometric", action, seen);
  ASSERT_TRUE(r.complete()) << r.briefReport();
  EXPECT_EQ(seenOf(r, "cup a"), "seen cup a");
  EXPECT_EQ(seenOf(r, "cup b"), "seen cup b");
  EXPECT_EQ(seenOf(r, "tag"), "seen tag");
}

TEST(Matchers, MissingLandmarksAreReportedByNameAndReason) {
  const std::vector<Landmark> action = {object("cup", 0.6, 0.0, cube(0.08)), object("sponge", 0.6, 0.3, {0.2, 0.1, 0.02}),
                                        makeMarkerLandmark("tag 7", makePose(0.8, 0, 0.75), 7)};
  const std::vector<Landmark> seen = {object("seen cup", 0.61, 0.0, cube(0.08)),
                                      object("big box", 0.6, 0.3, {0.4, 0.3, 0.3})};
  for (const auto& m : matcherNames()) {
    const RegistrationResult r = run(m, action, seen);
    EXPECT_EQ(seenOf(r, "cup"), "seen cup") << m;
    ASSERT_EQ(r.unmatched.size(), 2u) << m;
    EXPECT_EQ(r.unmatched[0].name, "sponge");
    EXPECT_EQ(r.unmatched[0].reason, UnmatchedReason::kAllCandidatesRejected);
    EXPECT_THAT(r.unmatched[0].text, HasSubstr("no seen object is within 0.075 m"));
    EXPECT_THAT(r.unmatched[0].text, HasSubstr("nearest: 'seen cup', 0.136 m"));
    EXPECT_EQ(r.unmatched[1].name, "tag 7");
    EXPECT_EQ(r.unmatched[1].reason, UnmatchedReason::kNoCandidateOfType);
    EXPECT_THAT(r.unmatched[1].text, HasSubstr("no marker is seen"));
    EXPECT_THAT(r.toStatus(), IsErrorWith(HasSubstr("landmark 'sponge'")));
    EXPECT_THAT(r.toStatus(), IsErrorWith(HasSubstr("landmark 'tag 7'")));
    EXPECT_FALSE(r.complete());
  }
  // A marker with another id is a rejection, not "no marker".
  const RegistrationResult r = run("greedy", {action[2]}, {makeMarkerLandmark("tag 9", makePose(0.8, 0, 0.75), 9)});
  ASSERT_EQ(r.unmatched.size(), 1u);
  EXPECT_EQ(r.unmatched[0].reason, UnmatchedReason::kAllCandidatesRejected);
  EXPECT_THAT(r.unmatched[0].text, HasSubstr("no seen marker has id 7 (seen ids: 9)"));
}

TEST(Matchers, TypesNeverMix) {
  // A marker stands exactly where the object was and an object where the marker was.
  const std::vector<Landmark> action = {object("cup", 0.6, 0.0, cube(0.08)),
                                        makeMarkerLandmark("tag", makePose(0.9, 0, 0.75), 1)};
  const std::vector<Landmark> seen = {makeMarkerLandmark("m", makePose(0.6, 0, 0.8), 2),
                                      object("o", 0.9, 0.0, cube(0.08))};
  for (const auto& m : matcherNames()) {
    const RegistrationResult r = run(m, action, seen);
    EXPECT_EQ(seenOf(r, "cup"), "o") << m;  // the other object, never the marker
    ASSERT_EQ(r.unmatched.size(), 1u) << m;
    EXPECT_EQ(r.unmatched[0].name, "tag");
    EXPECT_EQ(r.unmatched[0].reason, UnmatchedReason::kAllCandidatesRejected);
    expectOneToOneSameType(r, action, seen);
  }
}

TEST(Matchers, NeverShareASeenLandmark) {
  // Two identical cups in the action, one seen: exactly one is paired.
  const std::vector<Landmark> action = {object("cup 1", 0.6, 0.1, cube(0.08)), object("cup 2", 0.6, -0.1, cube(0.08))};
  const std::vector<Landmark> seen = {object("only cup", 0.6, -0.1, cube(0.08))};
  for (const auto& m : matcherNames()) {
    const RegistrationResult r = run(m, action, seen);
    ASSERT_EQ(r.pairs.size(), 1u) << m;
    ASSERT_EQ(r.unmatched.size(), 1u) << m;
    EXPECT_EQ(r.unmatched[0].reason, UnmatchedReason::kTakenByBetterPair) << m;
    expectOneToOneSameType(r, action, seen);
  }
  // The geometric matcher gives the seen cup to the one standing there.
  EXPECT_EQ(seenOf(run("geometric", action, seen), "cup 2"), "only cup");
}

TEST(Matchers, BaseAlwaysMatchesBase) {
  const std::vector<Landmark> action = {baseLandmark(), object("cup", 0.6, 0.0, cube(0.08))};
  for (const auto& m : matcherNames()) {
    const RegistrationResult implied = run(m, action, {object("seen cup", 0.6, 0, cube(0.08))});
    ASSERT_TRUE(implied.complete()) << m;
    EXPECT_EQ(implied.pairFor("base")->seen_index, RegistrationResult::kImpliedBase);
    const RegistrationResult seen_base = run(m, action, {object("seen cup", 0.6, 0, cube(0.08)), baseLandmark()});
    ASSERT_TRUE(seen_base.complete()) << m;
    EXPECT_EQ(seen_base.pairFor("base")->seen_index, 1u);
  }
}

TEST(Matchers, EmptyInputs) {
  for (const auto& m : matcherNames()) {
    EXPECT_TRUE(run(m, {}, {object("x", 0.6, 0, cube(0.1))}).complete()) << m;
    const RegistrationResult r = run(m, {object("cup", 0.6, 0, cube(0.08))}, {});
    ASSERT_EQ(r.unmatched.size(), 1u) << m;
    EXPECT_EQ(r.unmatched[0].reason, UnmatchedReason::kNoCandidateOfType);
  }
}

TEST(RegisterAction, RegistersOnlyTheLandmarksStepsUse) {
  Action action;
  action.name = "stack";
  action.landmarks = {object("cup", 0.6, 0.0, cube(0.08)), object("unused plate", 0.9, 0, {0.25, 0.25, 0.02})};
  Step step;
  step.arm(Arm::kRight).frame = "cup";
  action.steps.push_back(step);
  const RegistrationResult r = registerAction(action, {object("seen cup", 0.6, 0.01, cube(0.08))});
  ASSERT_TRUE(r.complete()) << r.briefReport();
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_EQ(r.pairs[0].action_name, "cup");
  EXPECT_EQ(r.matcher, std::string(kDefaultMatcher));
  EXPECT_THAT(r.briefReport(), HasSubstr("'cup' -> 'seen cup'"));
}

}  // namespace
}  // namespace pbd::registration

namespace pbd::registration {
namespace {

TEST(Matchers, LongCandidateListsAreShortenedInMessages) {
  // Seven identical cups, six seen: one cup is left, its six candidates all taken.
  std::vector<Landmark> action, seen;
  for (int k = 0; k < 7; ++k)
    action.push_back(makeObjectLandmark("cup " + std::to_string(k), makePose(0.5 + 0.12 * k, 0, 0.8), {0.08, 0.08, 0.1}));
  for (int k = 0; k < 6; ++k)
    seen.push_back(makeObjectLandmark("s" + std::to_string(k), makePose(0.5 + 0.12 * k, 0, 0.8), {0.08, 0.08, 0.1}));
  MatcherOptions o;
  o.matcher = "hungarian";
  const RegistrationResult r = registerLandmarks(action, seen, o);
  ASSERT_EQ(r.unmatched.size(), 1u);
  EXPECT_THAT(r.unmatched[0].text, ::testing::HasSubstr("and 2 more were paired with"));
}

}  // namespace
}  // namespace pbd::registration

namespace pbd::registration {
namespace {

TEST(GeometricMatcher, HypothesisCountStaysWithinTheDocumentedBound) {
  SceneOptions so;
  so.action_landmarks = 300;
  so.distractors = 60;
  so.lookalikes = true;
  const Scene scene = generateScene(so, 9);
  MatcherOptions o;
  const RegistrationResult r = registerLandmarks(scene.action, scene.seen, o);
  ASSERT_TRUE(r.complete()) << r.toStatus().message();
  const int a = o.geometric.max_anchors, k = o.geometric.max_candidates_per_anchor;
  EXPECT_LE(r.hypotheses_scored, 1 + a * (a - 1) / 2 * k * k);
  EXPECT_EQ(scoreAssignment(scene, r).correct, 300);
}

TEST(GeometricMatcher, WithoutTheBaseRelationStillFollowsTheScene) {
  auto action = threeCupsAndAPlate();
  std::vector<Landmark> seen;
  const Pose motion = makePose(-0.05, 0.2, 0, 0, 0, -0.3);
  for (const auto& a : action) {
    Landmark l = a;
    l.name = "seen " + a.name;
    l.pose = motion * a.pose;
    seen.insert(seen.begin(), l);
  }
  MatcherOptions o;
  o.geometric.use_base_relation = false;
  const RegistrationResult r = registerLandmarks(action, seen, o);
  ASSERT_TRUE(r.complete());
  for (const auto& a : action) EXPECT_EQ(seenOf(r, a.name), "seen " + a.name);
}

// The sponge moved far. Where it stood there is now a box 4 cm longer (beyond what two
// measurements of one box disagree by: a different object); the right-size box stands
// elsewhere. The two cups that stayed fix the scene, the size decides the sponge.
TEST(GeometricMatcher, AMovedLandmarkIsTheRightSizeBoxNotTheWrongSizeBoxAtItsOldSpot) {
  const Eigen::Vector3d sponge(0.10, 0.07, 0.04);
  const std::vector<Landmark> action = {object("cup a", 0.60, -0.20, cube(0.08)), object("cup b", 0.60, 0.20, cube(0.08)),
                                        object("sponge", 0.80, 0.00, sponge)};
  const std::vector<Landmark> seen = {object("cup a now", 0.61, -0.19, cube(0.08)),
                                      object("cup b now", 0.59, 0.21, cube(0.08)),
                                      object("longer box at the old spot", 0.80, 0.01, Eigen::Vector3d(0.14, 0.07, 0.04)),
                                      // measured again: a few mm off, as perception's sizes are
                                      object("sponge now", 0.95, -0.35, Eigen::Vector3d(0.107, 0.065, 0.044))};
  const RegistrationResult r = run("geometric", action, seen);
  ASSERT_TRUE(r.complete()) << r.status.message();
  expectOneToOneSameType(r, action, seen);
  EXPECT_EQ(seenOf(r, "cup a"), "cup a now");
  EXPECT_EQ(seenOf(r, "cup b"), "cup b now");
  EXPECT_EQ(seenOf(r, "sponge"), "sponge now");
}

// Three nesting cups (9, 7.5 and 6 cm wide), each moved on its own across the table, and
// a look-alike of the small one: the arrangement of the benchmark's task 6 (variation seed
// 5). A half turn of the whole scene puts every demonstrated cup within a few cm of a seen
// cup, but each on a cup of another size (1.5 to 3 cm off in width); that is no evidence
// that the scene turned, and each cup is paired with the one of its size.
TEST(GeometricMatcher, CupsOfOtherSizesWhereATurnedSceneWouldPutThemAreNotPlacementEvidence) {
  const Eigen::Vector3d big(0.09, 0.09, 0.10), middle(0.075, 0.075, 0.095), small(0.06, 0.06, 0.09);
  const std::vector<Landmark> action = {object("cup", 0.655, -0.169, big), object("cup 2", 0.729, 0.031, middle),
                                        object("cup 3", 0.650, 0.252, small)};
  const std::vector<Landmark> seen = {object("big now", 0.660, -0.228, big), object("middle now", 0.791, -0.128, middle),
                                      object("small now", 0.801, 0.247, small),
                                      object("look-alike small", 1.078, 0.020, small)};
  const RegistrationResult r = run("geometric", action, seen);
  ASSERT_TRUE(r.complete()) << r.status.message();
  expectOneToOneSameType(r, action, seen);
  EXPECT_EQ(seenOf(r, "cup"), "big now");
  EXPECT_EQ(seenOf(r, "cup 2"), "middle now");
  EXPECT_EQ(seenOf(r, "cup 3"), "small now");
}

RegistrationResult runGeometric(const std::vector<Landmark>& action, const std::vector<Landmark>& seen,
                                double displacement_scale) {
  MatcherOptions o;
  o.matcher = "geometric";
  o.geometric.displacement_scale = displacement_scale;
  return registerLandmarks(action, seen, o);
}

// Three identical 5 cm blocks, each put back by hand 6-11 cm from where it stood, in
// directions of their own (no one motion of the scene keeps two of them within the
// inlier tolerance), so placement gives no consensus and every size agrees within
// perception's noise. Each block is paired with the block nearest where it stood; the
// sizes alone (a millimetre nearer the demonstrated size for the wrong block) would swap
// them. The arrangement of the task benchmark's task 7 (blocks into a box).
TEST(GeometricMatcher, IdenticalBlocksEachMovedOnItsOwnArePairedWithTheNearest) {
  const std::vector<Landmark> action = {object("block 1", 0.56, 0.02, cube(0.05)), object("block 2", 0.66, 0.10, cube(0.05)),
                                        object("block 3", 0.56, 0.20, cube(0.05))};
  const std::vector<Landmark> seen = {object("near 1", 0.50, -0.06, cube(0.053), 0.4),
                                      object("near 2", 0.77, 0.13, cube(0.052), -0.3),
                                      object("near 3", 0.52, 0.29, cube(0.051), 0.7)};
  const RegistrationResult r = runGeometric(action, seen, GeometricOptions{}.displacement_scale);
  ASSERT_TRUE(r.complete()) << r.status.message();
  expectOneToOneSameType(r, action, seen);
  EXPECT_EQ(seenOf(r, "block 1"), "near 1");
  EXPECT_EQ(seenOf(r, "block 2"), "near 2");
  EXPECT_EQ(seenOf(r, "block 3"), "near 3");
  // Without the displacement term the millimetres of size decide, and they swap blocks.
  const RegistrationResult sizes_only = runGeometric(action, seen, std::numeric_limits<double>::infinity());
  ASSERT_TRUE(sizes_only.complete());
  EXPECT_NE(seenOf(sizes_only, "block 1"), "near 1");
}

// A cup moved 12 cm, and a look-alike a person left at the far end of the table whose
// measured size happens to be a millimetre nearer the demonstrated one: the nearer cup is
// paired (the benchmark's clutter look-alikes of tasks 6, 8 and 12).
TEST(GeometricMatcher, ALookAlikeFarAwayLosesToTheObjectMovedNearby) {
  const std::vector<Landmark> action = {object("cup", 0.60, -0.10, {0.08, 0.08, 0.10})};
  const std::vector<Landmark> seen = {object("cup moved", 0.68, -0.19, {0.083, 0.082, 0.102}),
                                      object("look-alike", 0.95, 0.35, {0.081, 0.081, 0.100})};
  const RegistrationResult r = runGeometric(action, seen, GeometricOptions{}.displacement_scale);
  ASSERT_TRUE(r.complete()) << r.status.message();
  EXPECT_EQ(seenOf(r, "cup"), "cup moved");
  const RegistrationResult sizes_only = runGeometric(action, seen, std::numeric_limits<double>::infinity());
  ASSERT_TRUE(sizes_only.complete());
  EXPECT_EQ(seenOf(sizes_only, "cup"), "look-alike");
}

TEST(GeometricMatcher, ANonPositiveDisplacementScaleIsRefusedByName) {
  MatcherOptions o;
  o.geometric.displacement_scale = 0.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("displacement_scale"));
}

}  // namespace
}  // namespace pbd::registration
