// pbd/speech/grammar.h -- the recognizer's JSGF grammar, built from core's command list.
//
// The grammar is generated from pbd::allCommands() (core/commands.h), the one list
// of commands: adding a command there adds it to what the robot understands.
#pragma once

#include <set>
#include <string>
#include <vector>

namespace pbd::speech {

// A JSGF V1.0 grammar whose one public rule is the alternation of every command
// phrase, in lower case (the pronunciation dictionary's spelling):
//   #JSGF V1.0;
//   grammar pbd_commands;
//   public <command> = test microphone | release right arm | ... ;
std::string commandGrammarJsgf();

// Every word the grammar uses, lower case.
std::set<std::string> commandWords();

// The spelling of a filler (garbage) word in the grammar and the recognizer's
// dictionary: the word with this prefix ("_hand"), so that a filler path never spells
// a command ("release left arm" as three fillers is not RELEASE LEFT ARM).
inline constexpr const char* kFillerPrefix = "_";

// The command grammar with a garbage branch: the public rule is
//   public <utterance> = <command> | <filler> <filler>* ;
//   <filler> = /w/ _the | /w/ _to | ... ;   (filler_words, each with kFillerPrefix)
// A decoded filler path means "some other English words": out of grammar. The weight w
// (in (0, 1]) is on every filler word, so a filler path of k words pays it k times (a
// per-word penalty, in Pocketsphinx a transition log probability times the language
// weight); smaller keeps a command's path when both fit about as well.
// With no filler words this is commandGrammarJsgf().
std::string commandGrammarWithFillerJsgf(const std::vector<std::string>& filler_words, double filler_weight);

// The filler loop alone (public <garbage> = <filler> <filler>*;), for a separate
// reference decoder.
std::string fillerLoopJsgf(const std::vector<std::string>& filler_words, double filler_weight);

}  // namespace pbd::speech
