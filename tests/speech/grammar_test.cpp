// The grammar comes from core's one command list.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>

#include "pbd/core/commands.h"
#include "pbd/speech/grammar.h"
#include "speech/speech_test_util.h"

namespace pbd::speech {
namespace {

using ::testing::HasSubstr;

using fixture::lower;

TEST(Grammar, HasEveryCommandPhraseAsAnAlternative) {
  const std::string g = commandGrammarJsgf();
  EXPECT_THAT(g, HasSubstr("#JSGF V1.0;"));
  EXPECT_THAT(g, HasSubstr("public <command> ="));
  for (const CommandInfo& info : allCommands()) {
    const std::string phrase = lower(info.phrase);
    // Delimited by the rule's '=' or '|' and by '|' or ';'.
    const bool found = g.find("= " + phrase + "\n") != std::string::npos ||
                       g.find("| " + phrase + "\n") != std::string::npos ||
                       g.find("| " + phrase + ";") != std::string::npos;
    EXPECT_TRUE(found) << "missing \"" << phrase << "\" in\n" << g;
  }
}

TEST(Grammar, WordsAreTheCommandsWords) {
  const auto words = commandWords();
  EXPECT_TRUE(words.count("microphone"));
  EXPECT_TRUE(words.count("undo"));
  EXPECT_FALSE(words.count("MICROPHONE"));
  for (const CommandInfo& info : allCommands()) {
    std::string phrase = lower(info.phrase);
    std::size_t start = 0;
    while (start < phrase.size()) {
      std::size_t end = phrase.find(' ', start);
      if (end == std::string::npos) end = phrase.size();
      EXPECT_TRUE(words.count(phrase.substr(start, end - start)));
      start = end + 1;
    }
  }
}

TEST(Grammar, TheAnswerGrammarHoldsEveryCommandAndYesAndNo) {
  const std::string g = commandOrAnswerGrammarJsgf();
  EXPECT_THAT(g, HasSubstr("public <utterance> = <command> | yes | no;"));
  EXPECT_THAT(g, ::testing::Not(HasSubstr("public <command>")));
  for (const CommandInfo& info : allCommands()) EXPECT_THAT(g, HasSubstr(lower(info.phrase)));
  EXPECT_THAT(commandGrammarJsgf(), ::testing::Not(HasSubstr("yes")));
}

}  // namespace
}  // namespace pbd::speech
