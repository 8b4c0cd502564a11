// The baseline check of `ctest -L bench` (bench/baseline_check.h): a figure that moves
// the bad way beyond its tolerance fails, one within it passes, a missing one fails,
// times compare as ratios, and an update rewrites only what it should.
#include "baseline_check.h"

#include "bench_report.h"
#include "util/test_util.h"

namespace pbd::bench {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

BaselineFile localizationBaseline() {
  BaselineFile b;
  b.bench = "localization";
  b.figures = {
      {"ICP median position (m)", "/icp/median_position_error_m", "", FigureKind::kQuality, Better::kLower, 2e-5, 2.5e-4},
      {"objects found", "/objects_found", "", FigureKind::kQuality, Better::kHigher, 0, 160},
      {"violations", "/violations", "", FigureKind::kQuality, Better::kEqual, 0, 0},
      {"ICP / segmentation time", "/icp_ms", "/seg_ms", FigureKind::kTimeRatio, Better::kLower, 2.0, 5.0},
  };
  return b;
}

json output(double icp_median, int found, int violations, double icp_ms, double seg_ms) {
  return {{"icp", {{"median_position_error_m", icp_median}}}, {"objects_found", found}, {"violations", violations},
          {"icp_ms", icp_ms}, {"seg_ms", seg_ms}};
}

const FigureCheck& figure(const BaselineCheckSummary& s, const std::string& name) {
  for (const auto& f : s.figures)
    if (f.name == name) return f;
  throw std::runtime_error("no figure " + name);
}

TEST(BaselineCheck, WithinToleranceIsOk) {
  const auto s = checkAgainstBaseline(localizationBaseline(), output(2.6e-4, 160, 0, 100, 20));
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.regressed, 0);
  EXPECT_EQ(figure(s, "ICP / segmentation time").now, 5.0);
}

TEST(BaselineCheck, RegressionBeyondToleranceFailsWithTheAllowedValue) {
  // The ICP median doubled, one object lost, a violation: three regressions.
  const auto s = checkAgainstBaseline(localizationBaseline(), output(5e-4, 159, 1, 100, 20));
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.regressed, 3);
  const FigureCheck& icp = figure(s, "ICP median position (m)");
  EXPECT_EQ(icp.outcome, FigureOutcome::kRegressed);
  EXPECT_DOUBLE_EQ(icp.allowed, 2.7e-4);
  EXPECT_DOUBLE_EQ(figure(s, "objects found").allowed, 160);
  const std::string table = formatCheckTable(s);
  EXPECT_THAT(table, HasSubstr("figure"));
  EXPECT_THAT(table, HasSubstr("allowed"));
  EXPECT_THAT(table, ::testing::ContainsRegex("ICP median position \\(m\\) +0.00025 +0.0005 +<= 0.00027 +REGRESSED"));
  // Failures come first.
  EXPECT_LT(table.find("REGRESSED"), table.find("  ok"));
}

TEST(BaselineCheck, EqualFailsBothWaysOthersReportImprovement) {
  auto s = checkAgainstBaseline(localizationBaseline(), output(1e-4, 170, 0, 100, 20));
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.improved, 2);
  EXPECT_EQ(figure(s, "ICP median position (m)").outcome, FigureOutcome::kImproved);
  s = checkAgainstBaseline(localizationBaseline(), output(2.5e-4, 160, -1, 100, 20));
  EXPECT_EQ(figure(s, "violations").outcome, FigureOutcome::kRegressed);
}

TEST(BaselineCheck, TimeRatioComparesTheRatioNotTheTimes) {
  // Both times 10x slower (a loaded machine): the ratio is the same, so it passes.
  auto s = checkAgainstBaseline(localizationBaseline(), output(2.5e-4, 160, 0, 1000, 200));
  EXPECT_EQ(figure(s, "ICP / segmentation time").outcome, FigureOutcome::kOk);
  // ICP alone 2x slower: the ratio is 10 > 5 + 2.
  s = checkAgainstBaseline(localizationBaseline(), output(2.5e-4, 160, 0, 200, 20));
  EXPECT_EQ(figure(s, "ICP / segmentation time").outcome, FigureOutcome::kRegressed);
}

TEST(BaselineCheck, MissingFigureOrZeroDenominatorFails) {
  json out = output(2.5e-4, 160, 0, 100, 0);
  out.erase("objects_found");
  const auto s = checkAgainstBaseline(localizationBaseline(), out);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.missing, 2);
  EXPECT_EQ(figure(s, "objects found").outcome, FigureOutcome::kMissing);
  EXPECT_THAT(formatCheckTable(s), HasSubstr("MISSING"));
}

TEST(BaselineCheck, UpdateRewritesQualityAndOnlyOutOfToleranceRatios) {
  BaselineFile updated;
  ASSERT_THAT(updatedBaseline(localizationBaseline(), output(3e-4, 158, 0, 110, 20), &updated), IsOk());
  EXPECT_EQ(updated.figures[0].baseline, 3e-4);
  EXPECT_EQ(updated.figures[1].baseline, 158);
  EXPECT_EQ(updated.figures[3].baseline, 5.0) << "a ratio within its tolerance keeps its baseline";
  EXPECT_EQ(updated.figures[0].tolerance, 2e-5) << "tolerances are not touched";
  ASSERT_THAT(updatedBaseline(localizationBaseline(), output(3e-4, 158, 0, 200, 20), &updated), IsOk());
  EXPECT_EQ(updated.figures[3].baseline, 10.0);
  json out = output(3e-4, 158, 0, 110, 20);
  out.erase("violations");
  EXPECT_THAT(updatedBaseline(localizationBaseline(), out, &updated), IsErrorWith(HasSubstr("'violations'")));
}

TEST(BaselineCheck, FileRoundTripsAndBadFilesNameTheProblem) {
  test::TempDir dir;
  const std::string path = dir.file("localization.json");
  ASSERT_THAT(writeBaseline(path, localizationBaseline()), IsOk());
  BaselineFile read;
  ASSERT_THAT(readBaseline(path, &read), IsOk());
  ASSERT_EQ(read.figures.size(), 4u);
  EXPECT_EQ(read.figures[3].divided_by, "/seg_ms");
  EXPECT_EQ(read.figures[3].kind, FigureKind::kTimeRatio);
  EXPECT_EQ(read.figures[1].better, Better::kHigher);
  EXPECT_EQ(read.figures[0].baseline, 2.5e-4);

  EXPECT_THAT(readBaseline(dir.file("none.json"), &read), IsErrorWith(HasSubstr("cannot be opened")));
  test::writeFile(path, R"({"bench": "x", "figures": [{"name": "t", "path": "/t", "kind": "time_ratio",
                            "better": "lower", "tolerance": 1, "baseline": 1}]})");
  EXPECT_THAT(readBaseline(path, &read), IsErrorWith(HasSubstr("a time_ratio needs \"divided_by\"")));
  test::writeFile(path, R"({"bench": "x", "figures": [{"name": "t", "path": "t", "better": "lower",
                            "tolerance": 1, "baseline": 1}]})");
  EXPECT_THAT(readBaseline(path, &read), IsErrorWith(HasSubstr("is not a JSON pointer")));
  test::writeFile(path, R"({"bench": "x", "figures": [{"name": "t", "path": "/t", "better": "up",
                            "tolerance": 1, "baseline": 1}]})");
  EXPECT_THAT(readBaseline(path, &read), IsErrorWith(HasSubstr("\"better\" must be lower, higher or equal")));
  test::writeFile(path, R"({"bench": "x", "figures": [{"name": "t", "path": "/t", "better": "lower",
                            "tolerance": -1, "baseline": 1}]})");
  EXPECT_THAT(readBaseline(path, &read), IsErrorWith(HasSubstr("\"tolerance\" must be >= 0")));
  test::writeFile(path, "{not json");
  EXPECT_THAT(readBaseline(path, &read), IsErrorWith(HasSubstr(path)));
}

TEST(BenchReport, CombinesChecksAndDrawsEveryFigure) {
  const auto good = checkAgainstBaseline(localizationBaseline(), output(2.5e-4, 160, 0, 100, 20));
  auto bad = checkAgainstBaseline(localizationBaseline(), output(5e-4, 160, 0, 100, 20));
  bad.bench = "other";
  BaselineCheckSummary back;
  ASSERT_THAT(checkFromJson(checkJson(bad), &back), IsOk());
  EXPECT_EQ(back.regressed, 1);
  EXPECT_EQ(back.figures[0].now, 5e-4);
  const json r = benchReportJson({good, back});
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_EQ(r["figures"], 8);
  EXPECT_EQ(r["regressed"], 1);
  const std::string svg = benchReportSvg({good, back});
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("7/8 figures within their tolerance"));
  EXPECT_THAT(svg, HasSubstr("other (FAILED)"));
  EXPECT_THAT(svg, HasSubstr("REGRESSED: 0.0005"));
}

}  // namespace
}  // namespace pbd::bench
