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

// Every word the grammar uses, lower case.
std::set<std::string> commandWords();

}  // namespace pbd::speech
