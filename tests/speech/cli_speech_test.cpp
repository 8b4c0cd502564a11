// `pbd say` and `pbd listen` end to end, through the built binary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <sys/wait.h>

#include "pbd/speech/audio.h"
#include "speech/speech_test_util.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

struct CliRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(PBD_BINARY_DIR) + "/bin/pbd " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(PbdListen, PrintsTheCommandSpokenInAWavFile) {
  test::TempDir dir;
  const std::string wav = dir.file("cmd.wav");
  CliRun say = run("say 'record object poses' -o " + wav);
  ASSERT_EQ(say.exit_code, 0) << say.out;
  CliRun listen = run("listen " + wav);
  EXPECT_EQ(listen.exit_code, 0) << listen.out;
  EXPECT_EQ(listen.out, "RECORD OBJECT POSES\n");

  CliRun json = run("listen --json " + wav);
  EXPECT_EQ(json.exit_code, 0) << json.out;
  EXPECT_THAT(json.out, HasSubstr("\"commands\": [\"record_object_poses\"]"));
  EXPECT_THAT(json.out, HasSubstr("\"outcome\": \"command\""));
}

TEST(PbdListen, IgnoresASentenceThatIsNotACommand) {
  test::TempDir dir;
  const std::string wav = dir.file("chat.wav");
  ASSERT_EQ(run("say 'what time is it' -o " + wav).exit_code, 0);
  CliRun listen = run("listen --json " + wav);
  EXPECT_EQ(listen.exit_code, 0) << listen.out;
  EXPECT_THAT(listen.out, HasSubstr("\"commands\": []"));
}

// Confirmation without a session: EXECUTE ACTION is asked back and confirmed by YES
// (printed: carried out), DELETE ALL POSES is asked back and the file ends before an
// answer (cancelled, not printed).
TEST(PbdListen, AsksBackAndPrintsOnlyWhatWasConfirmed) {
  test::TempDir dir;
  const std::string wav = dir.file("confirm.wav");
  ASSERT_THAT(speech::writeWav(wav, speech::fixture::concat({speech::fixture::spokenAudio("execute action", "en-us", 175, -1, 0.5, 0.8, 1),
                                                             speech::fixture::spokenAudio("yes", "en-us", 175, -1, 0.0, 0.8, 2),
                                                             speech::fixture::spokenAudio("delete all poses", "en-us", 175, -1, 0.0, 1.0, 3)})),
              IsOk());
  CliRun listen = run("listen " + wav);
  EXPECT_EQ(listen.exit_code, 0) << listen.out;
  EXPECT_THAT(listen.out, HasSubstr("Did you say execute action? (YES or NO)"));
  EXPECT_THAT(listen.out, HasSubstr("EXECUTE ACTION\n"));
  EXPECT_THAT(listen.out, HasSubstr("cancelled DELETE ALL POSES: no answer"));
  EXPECT_THAT(listen.out, Not(HasSubstr("DELETE ALL POSES\n")));

  CliRun json = run("listen --json " + wav);
  EXPECT_EQ(json.exit_code, 0) << json.out;
  EXPECT_THAT(json.out, HasSubstr("\"commands\": [\"execute_action\"]"));
  EXPECT_THAT(json.out, HasSubstr("\"answer\": \"yes\""));
  EXPECT_THAT(json.out, HasSubstr("\"expired\": true"));

  CliRun bad = run("listen --answer-timeout 0 " + wav);
  EXPECT_EQ(bad.exit_code, 1) << bad.out;
  EXPECT_THAT(bad.out, HasSubstr("--answer-timeout"));
}

TEST(PbdListen, BadInputAndMissingModelAreClearErrors) {
  test::TempDir dir;
  test::writeFile(dir.file("notes.wav"), "these are my notes, not audio");
  CliRun bad = run("listen " + dir.file("notes.wav"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.out, HasSubstr("not a RIFF/WAVE file"));

  CliRun missing = run("listen --model /nonexistent/model " + dir.file("notes.wav"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.out, HasSubstr("pocketsphinx-en-us"));

  CliRun voice = run("say hello --voice xx-nope -o " + dir.file("x.wav"));
  EXPECT_EQ(voice.exit_code, 1);
  EXPECT_THAT(voice.out, HasSubstr("xx-nope"));
}

}  // namespace
}  // namespace pbd
