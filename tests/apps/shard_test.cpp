// --shard I/N and `pbd merge-results` (apps/shard.h): the split covers every unit once,
// bad partials are refused with the file and the reason, and for each sharded command
// the merged partials are exactly the report of one run (timing fields aside).
#include "shard.h"

#include <cstdlib>
#include <fstream>

#include "util/test_util.h"

namespace pbd::cli {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

TEST(Shard, ParsesIOverNAndRefusesTheRest) {
  Shard s;
  ASSERT_THAT(parseShard("3/8", &s), IsOk());
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 8);
  EXPECT_TRUE(s.sharded());
  ASSERT_THAT(parseShard("1/1", &s), IsOk());
  EXPECT_FALSE(s.sharded());
  EXPECT_THAT(parseShard("3", &s), IsErrorWith(HasSubstr("--shard '3': no '/'")));
  EXPECT_THAT(parseShard("0/4", &s), IsErrorWith(HasSubstr("I must be between 1 and N")));
  EXPECT_THAT(parseShard("5/4", &s), IsErrorWith(HasSubstr("I must be between 1 and N")));
  EXPECT_THAT(parseShard("1/0", &s), IsErrorWith(HasSubstr("N must be at least 1")));
  EXPECT_THAT(parseShard("a/4", &s), IsErrorWith(HasSubstr("whole numbers")));
  EXPECT_THAT(parseShard("1/4x", &s), IsErrorWith(HasSubstr("N is not a whole number")));
}

TEST(Shard, BlocksCoverEveryUnitOnceInOrder) {
  for (int units : {0, 1, 5, 12, 1000})
    for (int n : {1, 2, 3, 7, 16}) {
      int next = 0;
      for (int i = 1; i <= n; ++i) {
        const UnitRange r = shardRange(units, Shard{i, n});
        EXPECT_EQ(r.begin, next) << units << " units, shard " << i << "/" << n;
        EXPECT_LE(r.end - r.begin, units / n + 1);
        EXPECT_GE(r.end - r.begin, units / n);
        next = r.end;
      }
      EXPECT_EQ(next, units);
    }
}

json partial(const std::string& command, int i, int n, const json& config = {{"seed", "1"}}) {
  return partialJson(command, Shard{i, n}, 10, config, {{"i", i}});
}

TEST(Shard, CheckPartialsNamesTheBadFile) {
  PartialSet set;
  ASSERT_THAT(checkPartials({partial("trial", 2, 2), partial("trial", 1, 2)}, {"b.json", "a.json"}, &set), IsOk());
  EXPECT_EQ(set.command, "trial");
  ASSERT_EQ(set.data.size(), 2u);
  EXPECT_EQ(set.data[0]["i"], 1) << "data in shard order";
  EXPECT_THAT(checkPartials({partial("trial", 1, 2)}, {"a.json"}, &set), IsErrorWith(HasSubstr("shard 2/2 is missing")));
  EXPECT_THAT(checkPartials({partial("trial", 1, 2), partial("trial", 1, 2)}, {"a.json", "b.json"}, &set),
              IsErrorWith(HasSubstr("'b.json': shard 1/2 is given twice (also 'a.json')")));
  EXPECT_THAT(checkPartials({partial("trial", 1, 2), partial("eval-localization", 2, 2)}, {"a.json", "b.json"}, &set),
              IsErrorWith(HasSubstr("'b.json': a partial of 'eval-localization'")));
  EXPECT_THAT(checkPartials({partial("trial", 1, 2), partial("trial", 2, 3)}, {"a.json", "b.json"}, &set),
              IsErrorWith(HasSubstr("'b.json': shard 2/3, the first is one of 2")));
  EXPECT_THAT(checkPartials({partial("trial", 1, 2), partial("trial", 2, 2, {{"seed", "2"}})}, {"a.json", "b.json"}, &set),
              IsErrorWith(HasSubstr("'b.json': another run's partial")));
  EXPECT_THAT(checkPartials({json{{"successes", 3}}}, {"report.json"}, &set),
              IsErrorWith(HasSubstr("'report.json': not a partial result")));
}

// Runs `pbd ARGS` with stdout to `out`; returns the exit code.
int pbd(const std::string& args, const std::string& out) {
  const std::string cmd = std::string(PBD_CLI_PATH) + " " + args + " > '" + out + "' 2> '" + out + ".err'";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// Removes the measured (not computed) fields, at any depth.
void dropTiming(json* j, const std::vector<std::string>& keys) {
  if (j->is_object()) {
    for (const auto& k : keys) j->erase(k);
    for (auto& [k, v] : j->items()) dropTiming(&v, keys);
  } else if (j->is_array()) {
    for (auto& v : *j) dropTiming(&v, keys);
  }
}

// The single run's report and the merge of its N shards, timing removed.
void expectShardsMergeToTheSingleRun(const test::TempDir& dir, const std::string& args, int n,
                                     const std::vector<std::string>& timing) {
  ASSERT_EQ(pbd(args + " --json", dir.file("single.json")), 0) << test::readFileIfAny(dir.file("single.json.err"));
  std::string parts;
  for (int i = 1; i <= n; ++i) {
    const std::string part = dir.file("part" + std::to_string(i) + ".json");
    ASSERT_EQ(pbd(args + " --shard " + std::to_string(i) + "/" + std::to_string(n), part), 0)
        << test::readFileIfAny(part + ".err");
    EXPECT_TRUE(readJson(part).contains("partial"));
    parts = " " + part + parts;  // given in reverse: the order of the files does not matter
  }
  ASSERT_EQ(pbd("merge-results" + parts + " --json", dir.file("merged.json")), 0)
      << test::readFileIfAny(dir.file("merged.json.err"));
  json single = readJson(dir.file("single.json")), merged = readJson(dir.file("merged.json"));
  dropTiming(&single, timing);
  dropTiming(&merged, timing);
  EXPECT_EQ(merged, single) << "merged:\n" << merged.dump(1) << "\nsingle:\n" << single.dump(1);
}

TEST(ShardIdentity, EvalLocalization) {
  test::TempDir dir;
  ASSERT_EQ(pbd("dataset objects --seed 3 --views 24 " + dir.file("set"), dir.file("gen.txt")), 0);
  // 2 groups in 2 shards, with every record.
  // A small ICP model keeps it quick: the identity does not depend on the settings.
  expectShardsMergeToTheSingleRun(dir, "eval-localization " + dir.file("set") + " --records --icp-max-model-points 60", 2,
                                  {"median_icp_ms", "p90_icp_ms", "max_icp_ms", "median_segmentation_ms", "icp_ms"});
}

TEST(ShardIdentity, Trial) {
  test::TempDir dir;
  const std::string ex = std::string(PBD_SOURCE_DIR) + "/datasets/examples/pick_place";
  ASSERT_EQ(pbd("demo-script " + ex + "/demo.txt --scene " + ex + "/scene.json --db " + dir.file("a.db") +
                    " --name pp --quiet",
                dir.file("demo.txt")),
            0);
  expectShardsMergeToTheSingleRun(
      dir, "trial --quiet --db " + dir.file("a.db") + " --action pp --scene " + ex + "/scene.json --variations 5 --seed 4",
      3, {"wall_seconds"});
}

TEST(ShardIdentity, MergeRefusesAMissingShardNamingIt) {
  test::TempDir dir;
  test::writeFile(dir.file("p1.json"), partialJson("trial", Shard{1, 2}, 4, {}, {}).dump());
  EXPECT_EQ(pbd("merge-results " + dir.file("p1.json"), dir.file("out.json")), 1);
  EXPECT_THAT(test::readFile(dir.file("out.json.err")), HasSubstr("shard 2/2 is missing"));
  EXPECT_EQ(pbd("merge-results " + dir.file("none.json"), dir.file("out.json")), 1);
  EXPECT_THAT(test::readFile(dir.file("out.json.err")), HasSubstr("none.json': cannot be opened"));
}

}  // namespace
}  // namespace pbd::cli
