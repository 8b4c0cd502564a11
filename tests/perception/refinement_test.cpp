// ICP refinement: recovers a known motion of an asymmetric object from offset and
// half-turned starting guesses; reports fitness; never returns something worse.
#include <cmath>
#include <random>

#include "pbd/perception/refinement.h"
#include "util/test_util.h"

namespace pbd::perception {
namespace {

using ::testing::HasSubstr;

// Surface samples (all faces but the bottom) of a 0.20 x 0.10 x 0.08 box with a 5 cm
// cube on one end of its +y side: no symmetry about z. Frame: box centre, z up.
std::vector<Eigen::Vector3f> lShape(double step, double offset) {
  std::vector<Eigen::Vector3f> pts;
  auto box = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& s) {
    const Eigen::Vector3d h = s / 2;
    auto face = [&](int a, int b, int n, double sign) {
      for (double u = -h[a] + offset; u <= h[a]; u += step)
        for (double v = -h[b] + offset; v <= h[b]; v += step) {
          Eigen::Vector3d p;
          p[a] = u, p[b] = v, p[n] = sign * h[n];
          pts.push_back((c + p).cast<float>());
        }
    };
    face(0, 1, 2, 1);
    face(0, 2, 1, 1), face(0, 2, 1, -1);
    face(1, 2, 0, 1), face(1, 2, 0, -1);
  };
  box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.20, 0.10, 0.08));
  box(Eigen::Vector3d(0.075, 0.075, -0.015), Eigen::Vector3d(0.05, 0.05, 0.05));
  return pts;
}

// The refinement's own "not worse" (refinement.h): top-view agreement not lower, and
// without a gain in agreement a fitness not lower, beyond the documented tolerances.
bool notWorse(const RefinementResult& r, const RefinementOptions& o = {}) {
  if (r.agreement < r.initial_agreement - o.agreement_tolerance) return false;
  if (r.agreement <= r.initial_agreement) return r.fitness >= r.initial_fitness - o.reject_tolerance;
  return true;
}

struct Case {
  double dx, dy, dyaw;  // error of the starting guess
};

// The scene most tests share. Demonstration: the L-shape's landmark at its box centre,
// 0.04 m above a table at z = 0.75. Now: the object moved on the table (8 cm, -5 cm, 0.7
// rad about base z), seen as samples offset from the model's, with Kinect-like noise of
// `noise_sigma` (m, per axis; 0 = none).
struct MovedLShape {
  Landmark demo;
  Pose truth;
  std::vector<Eigen::Vector3f> target;
};

MovedLShape movedLShape(float noise_sigma) {
  const Pose demo_pose = makePose(0.7, 0.1, 0.79, 0, 0, 0.2);
  MovedLShape m{makeObjectLandmark("obj", demo_pose, Eigen::Vector3d(0.2, 0.15, 0.08), lShape(0.004, 0)),
                makePose(0.08, -0.05, 0, 0, 0, 0.7) * demo_pose,
                {}};
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.f, noise_sigma > 0 ? noise_sigma : 1.f);
  for (const auto& p : lShape(0.004, 0.002)) {
    Eigen::Vector3f q = (m.truth * p.cast<double>()).cast<float>();
    if (noise_sigma > 0) q += Eigen::Vector3f(n(rng), n(rng), n(rng));
    m.target.push_back(q);
  }
  return m;
}

// Refines the moved L-shape from the truth moved by `guess_error` (in the object's frame).
RefinementResult refineMoved(const MovedLShape& m, const Pose& guess_error, const RefinementOptions& o,
                             const Eigen::Vector3d* dimensions_now = nullptr) {
  return refineLandmark(m.demo, m.truth * guess_error, dimensions_now ? *dimensions_now : m.demo.dimensions,
                        m.target, Eigen::Vector3d::UnitZ(), -0.75, 0.04, o);
}

class RefineFrom : public ::testing::TestWithParam<Case> {};

TEST_P(RefineFrom, RecoversTheObjectFixedLandmark) {
  const Case c = GetParam();
  const MovedLShape m = movedLShape(0.0015f);
  // The guesses are up to 22 mm off with the box's extent unchanged, which the default
  // max_offset guard treats as implausible for a real view (tested on its own below);
  // here ICP's convergence from them is tested.
  RefinementOptions o;
  o.max_offset = 0;
  const RefinementResult r = refineMoved(m, makePose(c.dx, c.dy, 0, 0, 0, c.dyaw), o);
  EXPECT_TRUE(r.refined) << r.message;
  EXPECT_POSE_NEAR(m.truth, r.pose, 0.0015, 0.5 * M_PI / 180);
  EXPECT_GT(r.fitness, 0.8);
  // Kept refinements are never worse than the start beyond the documented tolerance.
  EXPECT_TRUE(notWorse(r)) << "agreement " << r.initial_agreement << " -> " << r.agreement << ", fitness "
                           << r.initial_fitness << " -> " << r.fitness;
  EXPECT_EQ(r.hypotheses, 2);
}
INSTANTIATE_TEST_SUITE_P(Guesses, RefineFrom,
                         ::testing::Values(Case{0, 0, 0}, Case{0.015, -0.01, 0.08}, Case{-0.02, 0.01, -0.1},
                                           Case{0.01, 0.01, M_PI + 0.05}));

TEST(Refine, SixDofModeAlsoConverges) {
  const Pose demo_pose = makePose(0.7, 0.1, 0.79);
  Landmark demo = makeObjectLandmark("obj", demo_pose, Eigen::Vector3d(0.2, 0.15, 0.08), lShape(0.004, 0));
  const Pose truth = makePose(0.75, 0.05, 0.79, 0, 0, 0.3);
  std::vector<Eigen::Vector3f> target;
  for (const auto& p : lShape(0.004, 0.002)) target.push_back((truth * p.cast<double>()).cast<float>());
  RefinementOptions o;
  o.max_offset = 0;  // the guess is 11 mm off (see RefineFrom)
  o.planar = false;
  const RefinementResult r = refineLandmark(demo, truth * makePose(0.01, 0.005, 0.005, 0.02, -0.02, 0.05),
                                            demo.dimensions, target, Eigen::Vector3d::UnitZ(), -0.75, 0.04, o);
  EXPECT_TRUE(r.refined) << r.message;
  EXPECT_POSE_NEAR(truth, r.pose, 0.002, 1.0 * M_PI / 180);
}

TEST(Refine, NeverReturnsAWorseFitThanItsStart) {
  // The model does not match the target (a flat plate): whatever ICP does, the answer
  // is no worse than the best starting guess.
  Landmark demo = makeObjectLandmark("obj", makePose(0.7, 0, 0.79), Eigen::Vector3d(0.2, 0.15, 0.08), lShape(0.005, 0));
  std::vector<Eigen::Vector3f> plate;
  for (double x = -0.1; x <= 0.1; x += 0.005)
    for (double y = -0.12; y <= 0.12; y += 0.005) plate.emplace_back(float(0.7 + x), float(y), 0.77f);
  const RefinementResult r =
      refineLandmark(demo, makePose(0.7, 0, 0.79), demo.dimensions, plate, Eigen::Vector3d::UnitZ(), -0.75, 0.04);
  RefinementOptions o;
  EXPECT_TRUE(notWorse(r, o)) << "agreement " << r.initial_agreement << " -> " << r.agreement << ", fitness "
                              << r.initial_fitness << " -> " << r.fitness;
  if (!r.refined) {
    EXPECT_THAT(r.message, HasSubstr("rejected"));
  }
}

// A jar (radius 4 cm, 12 cm high) as a camera sees it: the half of its side facing -x
// (from `phase` rad on) and its top disc, 4 mm samples placed at `pose` (axis at mid
// height), with 1 mm noise per axis when `rng` is given.
std::vector<Eigen::Vector3f> seenCylinder(const Pose& pose, double phase, std::mt19937* rng) {
  const double radius = 0.04, height = 0.12;
  std::normal_distribution<float> n(0.f, rng ? 0.001f : 0.f);
  std::vector<Eigen::Vector3f> pts;
  for (double a = M_PI / 2 + phase; a < 1.5 * M_PI + phase; a += 0.004 / radius)
    for (double z = -height / 2; z <= height / 2; z += 0.004)
      pts.push_back((pose * Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), z)).cast<float>());
  for (double x = -radius; x <= radius; x += 0.004)
    for (double y = -radius; y <= radius; y += 0.004)
      if (x * x + y * y <= radius * radius) pts.push_back((pose * Eigen::Vector3d(x, y, height / 2)).cast<float>());
  if (rng)
    for (auto& p : pts) p += Eigen::Vector3f(n(*rng), n(*rng), n(*rng));
  return pts;
}

// The jar's demonstration landmark (at its axis, mid height, 6 cm above the table).
Landmark demoJar() {
  return makeObjectLandmark("jar", makePose(0.7, 0.0, 0.81), Eigen::Vector3d(0.08, 0.08, 0.12),
                            seenCylinder(Pose::Identity(), 0, nullptr));
}

// A round object (an upright cylinder's side and top, as a head camera sees them) leaves
// the turn about its axis free: the point-displacement convergence test must still end
// ICP before the iteration cap (the turn-only test crept on for all 60 iterations on
// every round object of the generated sets) and find the axis.
TEST(Refine, RoundObjectConvergesBeforeTheIterationCap) {
  const Landmark demo = demoJar();
  const Pose truth = makePose(0.75, 0.06, 0.81, 0, 0, 0.4);
  std::mt19937 rng(3);
  // Seen now from a direction turned by 0.4 rad with the object: the same half.
  const auto target = seenCylinder(truth, 0.0, &rng);
  RefinementOptions o;
  o.max_offset = 0;  // the guess is 10 mm off (see RefineFrom)
  o.convergence_displacement = 1e-4;
  const RefinementResult r = refineLandmark(demo, truth * makePose(0.008, -0.006, 0, 0, 0, 0.1),
                                            demo.dimensions, target, Eigen::Vector3d::UnitZ(), -0.75, 0.06, o);
  EXPECT_TRUE(r.refined) << r.message;
  EXPECT_LT(r.iterations, o.max_iterations);
  const Eigen::Vector3d axis_error = r.pose.translation() - truth.translation();
  EXPECT_LT(std::hypot(axis_error.x(), axis_error.y()), 0.0015);
  EXPECT_NEAR(r.pose.translation().z(), truth.translation().z(), 1e-6);  // planar: the demo height
}

// A round model's yaw hypotheses are one: the jar's model is round and the L-shape's and a
// cube's are not (RefinementModel::round); the jar, seen now from another side (the
// visible half turned by 1 rad against the demonstration's), is refined from its best
// start alone and its axis found as well as with all four hypotheses solved.
TEST(Refine, RoundModelSolvesOneOfItsEquivalentHypotheses) {
  RefinementOptions o;
  o.max_offset = 0;  // the guess is 10 mm off (see RefineFrom)
  const Landmark demo = demoJar();
  EXPECT_TRUE(RefinementModel::prepare(demo, o).round());
  const MovedLShape l = movedLShape(0.0005f);
  EXPECT_FALSE(RefinementModel::prepare(l.demo, o).round());
  std::vector<Eigen::Vector3f> cube;
  for (const auto& p : lShape(0.004, 0))
    if (p.x() > 0.05 && p.y() > 0.05) cube.push_back(p);  // the 5 cm cube alone
  EXPECT_FALSE(RefinementModel::prepare(makeObjectLandmark("cube", makePose(0.7, 0, 0.8),
                                                           Eigen::Vector3d(0.05, 0.05, 0.05), cube),
                                        o)
                   .round());

  const Pose truth = makePose(0.72, -0.03, 0.81, 0, 0, 0.3);
  std::mt19937 rng(11);
  const auto target = seenCylinder(truth, 1.0, &rng);
  const Pose guess = truth * makePose(0.006, 0.008, 0, 0, 0, 0.2);
  const RefinementResult one =
      refineLandmark(demo, guess, demo.dimensions, target, Eigen::Vector3d::UnitZ(), -0.75, 0.06, o);
  RefinementOptions all = o;
  all.round_axis_tolerance = 0;
  const RefinementResult four =
      refineLandmark(demo, guess, demo.dimensions, target, Eigen::Vector3d::UnitZ(), -0.75, 0.06, all);
  EXPECT_TRUE(one.round_model);
  EXPECT_FALSE(four.round_model);
  EXPECT_EQ(one.hypotheses, 4);
  EXPECT_EQ(one.solved_hypotheses, 1);
  EXPECT_GT(four.solved_hypotheses, 1);
  ASSERT_TRUE(one.refined) << one.message;
  ASSERT_TRUE(four.refined) << four.message;
  const auto axisError = [&](const RefinementResult& r) {
    return (r.pose.translation() - truth.translation()).head<2>().norm();
  };
  EXPECT_LT(axisError(one), 0.0015);
  EXPECT_LT(axisError(one), axisError(four) + 0.0005);
  EXPECT_LT(one.iterations, o.max_iterations);
}

// The optional objectives recover the same motion from an offset, turned start: the
// border-only in-plane residual (edge_in_plane), and the symmetric objective (normals of
// both views summed) with and without an in-plane-free fine pass.
TEST(Refine, OptionalObjectivesAlsoRecoverTheObjectFixedLandmark) {
  const MovedLShape m = movedLShape(0.0015f);
  struct Variant {
    const char* name;
    void (*set)(RefinementOptions&);
  };
  const Variant variants[] = {
      {"edge_in_plane", [](RefinementOptions& o) { o.edge_in_plane = true; }},
      {"symmetric_normals, fine pass -1",
       [](RefinementOptions& o) { o.symmetric_normals = true, o.final_point_to_point_weight = -1.0; }},
      {"symmetric_normals, fine pass 0",
       [](RefinementOptions& o) { o.symmetric_normals = true, o.final_point_to_point_weight = 0.0; }},
  };
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    RefinementOptions o;
    o.max_offset = 0;  // the guess is 18 mm off (see RefineFrom)
    v.set(o);
    const RefinementResult r = refineMoved(m, makePose(0.015, -0.01, 0, 0, 0, 0.08), o);
    EXPECT_TRUE(r.refined) << r.message;
    EXPECT_POSE_NEAR(m.truth, r.pose, 0.0015, 0.5 * M_PI / 180);
  }
}

// max_offset: a refinement that has to move the landmark farther from the box found now
// than the guard allows is not kept (the box is), and says why; a looser guard keeps it.
TEST(Refine, MaxOffsetRejectsARefinementThatMovesTooFar) {
  const MovedLShape m = movedLShape(0);
  const Pose guess_error = makePose(0.02, -0.01, 0, 0, 0, 0.03);  // 22 mm off
  const Pose guess = m.truth * guess_error;
  RefinementOptions tight;
  tight.max_offset = 0.01;
  const RefinementResult r = refineMoved(m, guess_error, tight);
  EXPECT_FALSE(r.refined);
  EXPECT_TRUE(r.rejected_far);
  EXPECT_EQ(r.far_hypotheses, r.hypotheses);
  EXPECT_THAT(r.message, HasSubstr("max_offset"));
  EXPECT_LT((r.pose.translation() - guess.translation()).norm(), 1e-6);
  RefinementOptions loose;
  loose.max_offset = 0.04;
  const RefinementResult k = refineMoved(m, guess_error, loose);
  EXPECT_TRUE(k.refined) << k.message;
  EXPECT_FALSE(k.rejected_far);
  EXPECT_POSE_NEAR(m.truth, k.pose, 0.0015, 0.5 * M_PI / 180);
  EXPECT_NEAR(k.offset, std::hypot(0.02, 0.01), 0.002);
}

// keep_constraining_points: with a model subsample (max_model_points below the model's
// size) ICP also uses every side-face and border point; it still recovers the motion.
TEST(Refine, KeepConstrainingPointsRecoversFromASubsampledModel) {
  const MovedLShape m = movedLShape(0.0015f);
  RefinementOptions o;
  o.max_offset = 0;  // the guess is 18 mm off (see RefineFrom)
  o.max_model_points = 300;
  ASSERT_GT(m.demo.points.size(), 2u * 300u);  // so the subsample is a stride > 1
  o.keep_constraining_points = true;
  const RefinementResult r = refineMoved(m, makePose(0.015, -0.01, 0, 0, 0, 0.08), o);
  EXPECT_TRUE(r.refined) << r.message;
  EXPECT_POSE_NEAR(m.truth, r.pose, 0.0015, 0.5 * M_PI / 180);
  EXPECT_GT(r.correspondences, 300);  // more than the subsample alone
  // max_constraining_points: a stride over the kept points; fewer used, still recovered.
  o.max_constraining_points = 100;
  const RefinementResult c = refineMoved(m, makePose(0.015, -0.01, 0, 0, 0, 0.08), o);
  EXPECT_TRUE(c.refined) << c.message;
  EXPECT_POSE_NEAR(m.truth, c.pose, 0.0015, 0.5 * M_PI / 180);
  const std::size_t n = m.demo.points.size(), stride = n / 300, subsample = (n + stride - 1) / stride;
  EXPECT_LE(c.correspondences, static_cast<int>(subsample + 100));  // the stride subsample and the limit
  EXPECT_LT(c.correspondences, r.correspondences);
}

// The guard allows half the change of the box's extent on top of max_offset: a box seen
// now 50 mm shorter than at demonstration may move 25 mm more.
TEST(Refine, MaxOffsetAllowsHalfTheChangeOfTheBoxExtent) {
  const MovedLShape m = movedLShape(0);
  const Pose guess_error = makePose(0.02, -0.01, 0, 0, 0, 0.03);  // 22 mm off
  RefinementOptions o;
  o.max_offset = 0.01;
  const Eigen::Vector3d shorter = m.demo.dimensions - Eigen::Vector3d(0.05, 0, 0);
  const RefinementResult r = refineMoved(m, guess_error, o, &shorter);
  EXPECT_TRUE(r.refined) << r.message;
  EXPECT_FALSE(r.rejected_far);
  EXPECT_POSE_NEAR(m.truth, r.pose, 0.0015, 0.5 * M_PI / 180);
}

TEST(Refine, NewOptionsAreChecked) {
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.max_offset = -0.01; }, "max_offset");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.point_to_point_weight = -1; },
                            "point_to_point_weight");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.edge_threshold = 1.5; },
                            "edge_threshold");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.convergence_displacement = -1; },
                            "convergence_displacement");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.max_constraining_points = -1; },
                            "max_constraining_points");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.solver_iterations = 0; },
                            "solver_iterations");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.solver_step_tolerance = -1e-6; },
                            "solver_step_tolerance");
  test::expectOptionChecked(RefinementOptions{},
                            [](RefinementOptions& o) { o.solver_step_tolerance = std::nan(""); },
                            "solver_step_tolerance");
  test::expectOptionChecked(RefinementOptions{},
                            [](RefinementOptions& o) { o.screen_fitness_margin = std::nan(""); },
                            "screen_fitness_margin");
  test::expectOptionChecked(RefinementOptions{},
                            [](RefinementOptions& o) { o.prune_fitness_margin = std::nan(""); },
                            "prune_fitness_margin");
  test::expectOptionChecked(RefinementOptions{}, [](RefinementOptions& o) { o.coarse_max_iterations = -1; },
                            "coarse_max_iterations");
  test::expectOptionChecked(RefinementOptions{},
                            [](RefinementOptions& o) { o.coarse_convergence_displacement = INFINITY; },
                            "coarse_convergence_displacement");
}

// A model prepared beforehand gives the pose the call that prepares its own gives; one
// prepared with other shaping options is prepared anew (same result as without it).
TEST(Refine, PreparedModelGivesTheSamePose) {
  const MovedLShape m = movedLShape(0.0015f);
  RefinementOptions o;
  o.max_offset = 0;
  const Pose guess = m.truth * makePose(0.015, -0.01, 0, 0, 0, 0.08);
  const RefinementResult own = refineMoved(m, makePose(0.015, -0.01, 0, 0, 0, 0.08), o);
  const RefinementModel model = RefinementModel::prepare(m.demo, o);
  ASSERT_FALSE(model.empty());
  EXPECT_EQ(model.points(), m.demo.points.size());
  EXPECT_TRUE(model.preparedFor(o));
  const RefinementResult pre =
      refineLandmark(model, m.demo, guess, m.demo.dimensions, m.target, Eigen::Vector3d::UnitZ(), -0.75, 0.04, o);
  EXPECT_TRUE(pre.pose.isApprox(own.pose, 1e-12));
  RefinementOptions other = o;
  other.max_model_points = 100;
  EXPECT_FALSE(model.preparedFor(other));
  const RefinementResult mismatched =
      refineLandmark(model, m.demo, guess, m.demo.dimensions, m.target, Eigen::Vector3d::UnitZ(), -0.75, 0.04, other);
  const RefinementResult fresh = refineMoved(m, makePose(0.015, -0.01, 0, 0, 0, 0.08), other);
  EXPECT_TRUE(mismatched.pose.isApprox(fresh.pose, 1e-12));
  std::string why;
  EXPECT_TRUE(RefinementModel::prepare(Landmark{}, o, &why).empty());
  EXPECT_THAT(why, HasSubstr("too few points"));
}

// Screening: the half turn of the L-shape starts with a far lower fitness than the right
// yaw and gets no ICP; the pose is the one ICP of every hypothesis finds.
TEST(Refine, ScreeningSkipsAHypothesisThatStartsFarWorse) {
  const MovedLShape m = movedLShape(0.0015f);
  RefinementOptions all;
  all.max_offset = 0;
  all.screen_fitness_margin = 0;
  RefinementOptions screened = all;
  screened.screen_fitness_margin = RefinementOptions{}.screen_fitness_margin;
  const Pose guess = makePose(0.003, -0.002, 0, 0, 0, 0.03);
  const RefinementResult a = refineMoved(m, guess, all), b = refineMoved(m, guess, screened);
  EXPECT_EQ(a.solved_hypotheses, 2);
  EXPECT_EQ(b.solved_hypotheses, 1);
  EXPECT_TRUE(b.refined) << b.message;
  EXPECT_EQ(a.best_hypothesis, b.best_hypothesis);
  EXPECT_TRUE(a.pose.isApprox(b.pose, 1e-12));
}

// Pruning after the coarse distances: both turns of the L-shape are refined there (no
// screening); the right turn goes on from where it was, to the pose (and iteration count)
// ICP of both turns to the end finds.
TEST(Refine, PruningKeepsTheRightTurnsPose) {
  const MovedLShape m = movedLShape(0.0015f);
  RefinementOptions all;
  all.max_offset = 0;
  all.screen_fitness_margin = 0;
  all.prune_fitness_margin = 0;
  RefinementOptions pruned = all;
  pruned.prune_fitness_margin = 0.05;
  const Pose guess = makePose(0.003, -0.002, 0, 0, 0, 0.03);
  const RefinementResult a = refineMoved(m, guess, all), b = refineMoved(m, guess, pruned);
  EXPECT_EQ(a.solved_hypotheses, 2);
  EXPECT_EQ(b.solved_hypotheses, 2);
  EXPECT_TRUE(b.refined) << b.message;
  EXPECT_EQ(a.best_hypothesis, b.best_hypothesis);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_LT((a.pose.translation() - b.pose.translation()).norm(), 1e-9);
}

// The closed-form Gauss-Newton step minimizes the same Huber cost as Ceres' solver: from
// the same guesses both land on the same pose (to well under the Kinect's noise), for the
// point-to-point and the edge in-plane residuals alike.
TEST(Refine, GaussNewtonStepsAgreeWithCeres) {
  const MovedLShape m = movedLShape(0.0015f);
  for (bool edge : {false, true})
    for (const Case& c : {Case{0.015, -0.01, 0.08}, Case{-0.02, 0.01, -0.1}}) {
      RefinementOptions gn;
      gn.max_offset = 0;  // the guesses are far off (see RefineFrom)
      gn.edge_in_plane = edge;
      RefinementOptions ceres = gn;
      ceres.solver = RefinementOptions::Solver::kCeres;
      const Pose guess = makePose(c.dx, c.dy, 0, 0, 0, c.dyaw);
      const RefinementResult a = refineMoved(m, guess, gn), b = refineMoved(m, guess, ceres);
      EXPECT_TRUE(a.refined) << a.message;
      EXPECT_TRUE(b.refined) << b.message;
      EXPECT_POSE_NEAR(b.pose, a.pose, 1e-4, 0.01 * M_PI / 180) << "edge_in_plane " << edge;
      EXPECT_POSE_NEAR(m.truth, a.pose, 0.0015, 0.5 * M_PI / 180);
    }
}

TEST(Refine, TooFewPointsIsReported) {
  Landmark demo = makeObjectLandmark("cup", makePose(0.7, 0, 0.8), Eigen::Vector3d(0.1, 0.1, 0.1), {});
  const RefinementResult r = refineLandmark(demo, makePose(0.7, 0, 0.8), demo.dimensions, {}, Eigen::Vector3d::UnitZ(),
                                            -0.75, 0.05);
  EXPECT_FALSE(r.refined);
  EXPECT_THAT(r.message, HasSubstr("cup"));
  EXPECT_POSE_NEAR(makePose(0.7, 0, 0.8), r.pose);
}

}  // namespace
}  // namespace pbd::perception
