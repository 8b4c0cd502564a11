// IK: solutions within tolerance and limits, seed preference, failure reasons, constraints.
#include "pbd/planning/ik.h"

#include <random>

#include "util/test_util.h"

namespace pbd::planning {
namespace {

using ::testing::HasSubstr;

class IkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_THAT(RobotModel::fromUrdfFile(PBD_SOURCE_DIR "/robots/pr2/pr2.urdf", &robot_), IsOk());
    ASSERT_THAT(ChainModel::extract(robot_, "torso_lift_link", "r_wrist_roll_link", &chain_), IsOk());
  }
  Eigen::VectorXd random(std::mt19937& rng) const {
    Eigen::VectorXd q(chain_.numJoints());
    for (int i = 0; i < chain_.numJoints(); ++i) {
      const double lo = chain_.isContinuous(i) ? -M_PI : chain_.lowerLimits()[i];
      const double hi = chain_.isContinuous(i) ? M_PI : chain_.upperLimits()[i];
      q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    return q;
  }
  Eigen::VectorXd midway() const {
    Eigen::VectorXd q(chain_.numJoints());
    for (int i = 0; i < chain_.numJoints(); ++i)
      q[i] = chain_.isContinuous(i) ? 0.0 : 0.5 * (chain_.lowerLimits()[i] + chain_.upperLimits()[i]);
    return q;
  }
  Pose fk(const Eigen::VectorXd& q) const {
    ChainData d(chain_);
    forwardKinematics(chain_, d, q);
    return d.tip;
  }
  // Generous budget: unit tests check correctness, not speed (machines are shared).
  static IkOptions options() {
    IkOptions o;
    o.time_budget = 0.5;
    return o;
  }
  RobotModel robot_;
  ChainModel chain_;
};

TEST_F(IkTest, DefaultOptionsAreValidAndBadOnesNamed) {
  std::string why;
  EXPECT_TRUE(IkOptions().IsValid(&why)) << why;
  IkOptions o;
  o.position_tolerance = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("position_tolerance"));
  o = IkOptions();
  o.time_budget = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("time_budget"));
  EXPECT_DOUBLE_EQ(IkOptions().position_tolerance, 1e-5);
  EXPECT_DOUBLE_EQ(IkOptions().orientation_tolerance, 1e-4);
  EXPECT_DOUBLE_EQ(IkOptions().time_budget, 0.005);
}

TEST_F(IkTest, SolvesRandomReachableTargetsWithinToleranceAndLimits) {
  IkSolver solver(chain_, options());
  std::mt19937 rng(3);
  for (int k = 0; k < 200; ++k) {
    const Pose target = fk(random(rng));
    IkResult r = solver.solve(target, midway());
    ASSERT_TRUE(r.success) << k << ": " << r.message;
    EXPECT_EQ(r.outcome, IkOutcome::kSolved);
    EXPECT_EQ(r.reason, IkFailure::kNone);
    EXPECT_TRUE(chain_.withinLimits(r.q));
    const PoseDistance d = poseDistance(target, fk(r.q));
    EXPECT_LE(d.translation, 1e-5);
    EXPECT_LE(d.rotation, 1e-4);
    EXPECT_NEAR(d.translation, r.position_error, 1e-9);
    EXPECT_NEAR(d.rotation, r.orientation_error, 1e-9);
    EXPECT_GT(r.iterations, 0);
  }
}

TEST_F(IkTest, SeedAtASolutionStaysThere) {
  IkSolver solver(chain_, options());
  std::mt19937 rng(5);
  const Eigen::VectorXd q = random(rng);
  IkResult r = solver.solve(fk(q), q);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_LT((r.q - q).norm(), 1e-6);
  EXPECT_EQ(r.restarts, 0);
}

TEST_F(IkTest, NearbySeedGivesNearbySolution) {
  // Consecutive keyframes: a small move of the target from a known configuration.
  IkSolver solver(chain_, options());
  std::mt19937 rng(8);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random(rng);
    Eigen::VectorXd q2 = q + 0.02 * Eigen::VectorXd::Ones(7);
    q2 = q2.cwiseMin(chain_.upperLimits());
    IkResult r = solver.solve(fk(q2), q);
    ASSERT_TRUE(r.success) << r.message;
    EXPECT_LT((r.q - q).norm(), 0.2) << k;
  }
}

TEST_F(IkTest, ContinuousJointsAreWrappedTowardsTheSeed) {
  IkSolver solver(chain_, options());
  Eigen::VectorXd q = midway();
  q[6] = -3.0;  // wrist roll
  Eigen::VectorXd seed = q;
  seed[6] = 3.0;  // 2 pi - 6 = 0.28 rad away the short way round
  IkResult r = solver.solve(fk(q), seed);
  ASSERT_TRUE(r.success) << r.message;
  // The arm is redundant, so the roll may differ a little, but it is expressed near the seed
  // (about 3.28), not near -3.0 where the target configuration had it.
  EXPECT_LE(std::abs(r.q[6] - seed[6]), M_PI);
  EXPECT_GT(r.q[6], 2.5);
}

TEST_F(IkTest, ComparingMoreSolutionsNeverMovesFarther) {
  IkOptions one = options(), five = options();
  five.solutions_to_compare = 5;
  std::mt19937 rng(21);
  for (int k = 0; k < 10; ++k) {
    IkSolver a(chain_, one), b(chain_, five);
    const Pose target = fk(random(rng));
    IkResult ra = a.solve(target, midway()), rb = b.solve(target, midway());
    ASSERT_TRUE(ra.success && rb.success);
    EXPECT_LE((rb.q - midway()).norm(), (ra.q - midway()).norm() + 1e-9);
  }
}

TEST_F(IkTest, OutOfReachIsRefusedAtOnce) {
  IkSolver solver(chain_, options());
  IkResult r = solver.solve(makePose(2.0, 0.0, 0.0), midway());
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.outcome, IkOutcome::kFailed);
  EXPECT_EQ(r.reason, IkFailure::kOutOfReach);
  EXPECT_THAT(r.message, HasSubstr("reaches at most"));
  EXPECT_STREQ(toString(r.reason), "out of reach");
}

TEST_F(IkTest, InvalidInputsAreRefused) {
  IkSolver solver(chain_, options());
  IkResult r = solver.solve(makePose(0.5, 0, 0), Eigen::VectorXd::Zero(3));
  EXPECT_EQ(r.reason, IkFailure::kInvalidInput);
  EXPECT_THAT(r.message, HasSubstr("7"));
  Pose bad = makePose(0.5, 0, 0);
  bad.linear() *= 2.0;
  r = solver.solve(bad, midway());
  EXPECT_EQ(r.reason, IkFailure::kInvalidInput);
}

TEST_F(IkTest, UnreachableInsideTheReachSphereSpendsTheBudget) {
  // Behind the shoulder, within the reach bound: no configuration gets there.
  IkOptions o = options();
  o.time_budget = 0.01;
  IkSolver solver(chain_, o);
  IkResult r = solver.solve(makePose(-0.25, -0.188, 0.0), midway());
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.outcome, IkOutcome::kApproximate);
  EXPECT_TRUE(r.reason == IkFailure::kJointLimits || r.reason == IkFailure::kBudgetExhausted) << toString(r.reason);
  EXPECT_GT(r.restarts, 0);
  EXPECT_GE(r.time_seconds, 0.01);
}

// The elbow (child frame of joint 3) must stay above a plane z >= h in the base frame.
class ElbowAbove : public IkConstraint {
 public:
  explicit ElbowAbove(double h) : h_(h) {}
  int size() const override { return 1; }
  void evaluate(const ChainModel& chain, const ChainData& data, const Eigen::VectorXd& /*q*/, double* values,
                double* gradient) override {
    const Eigen::Vector3d p = data.frames[3].translation();
    values[0] = h_ - p.z();
    if (gradient) {
      Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, chain.numJoints());
      pointJacobian(chain, data, 3, p, J);
      for (int j = 0; j < chain.numJoints(); ++j) gradient[j] = -J(2, j);
    }
  }

 private:
  double h_;
};

TEST_F(IkTest, ConstraintIsKeptInTheOptimization) {
  IkSolver solver(chain_, options());
  ChainData d(chain_);
  std::mt19937 rng(13);
  int tested = 0;
  for (int k = 0; k < 200 && tested < 20; ++k) {
    const Eigen::VectorXd q = random(rng);
    forwardKinematics(chain_, d, q);
    if (d.frames[3].translation().z() < 0.05) continue;  // the target config must satisfy it
    ++tested;
    ElbowAbove above(0.0);
    IkResult r = solver.solve(d.tip, midway(), &above);
    ASSERT_TRUE(r.success) << r.message;
    ChainData check(chain_);
    forwardKinematics(chain_, check, r.q);
    EXPECT_GE(check.frames[3].translation().z(), -1e-6);
  }
  EXPECT_EQ(tested, 20);
}

TEST_F(IkTest, UnsatisfiableConstraintIsReportedAsSuch) {
  IkOptions o = options();
  o.time_budget = 0.02;
  IkSolver solver(chain_, o);
  const Pose target = fk(midway());
  ElbowAbove impossible(5.0);
  IkResult r = solver.solve(target, midway(), &impossible);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, IkFailure::kCollision);
}

}  // namespace
}  // namespace pbd::planning
