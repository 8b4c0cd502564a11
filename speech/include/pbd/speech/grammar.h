// pbd/speech/grammar.h -- the recognizer's JSGF grammar, built from core's command list.
//
// The grammar is generated from pbd::allCommands() (core/commands.h), the one list
// of commands: adding a command there adds it to what the robot understands.
#pragma once

#include <set>
#include <string>

namespace pbd::speech {

// A JSGF V1.0 grammar whose one public rule is the alternation of every command
// phrase, in lower case (the pronunciation dictionary's spelling):
//   #JSGF V1.0;
//   grammar pbd_commands;
//   public <command> = test microphone | release right arm | ... ;
std::string commandGrammarJsgf();

// The grammar while the dialog waits for an answer (Recognizer::expectAnswer): the
// commands and the two answers,
//   public <utterance> = <command> | yes | no ;
std::string commandOrAnswerGrammarJsgf();
// The answers' words (core/confirmation.h), as the dictionary spells them.
inline constexpr const char* kAnswerWords[] = {"yes", "no"};

// Every command word, lower case.
std::set<std::string> commandWords();

}  // namespace pbd::speech
