#include "pbd/speech/grammar.h"

#include <cctype>
#include <iomanip>
#include <sstream>

#include "pbd/core/commands.h"

namespace pbd::speech {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// "<command> = test microphone | release right arm | ... ;", public or not.
void writeCommandRule(std::ostringstream& g, bool is_public) {
  g << (is_public ? "public " : "") << "<command> =";
  bool first = true;
  for (const CommandInfo& info : allCommands()) {
    g << (first ? " " : "\n    | ") << lower(info.phrase);
    first = false;
  }
  g << ";\n";
}

// "<filler> = /w/ _the | /w/ _to | ...;"
// The weight is on every filler word, not on the branch: Pocketsphinx 0.8 (sphinxbase
// jsgf.c) turns a word's weight into its transition's log probability, while a weight
// on a rule reference ("/w/ <filler>+") had no measurable effect. So a filler path of
// k words pays the weight k times: a per-word penalty of the garbage loop.
void writeFillerRule(std::ostringstream& g, const std::vector<std::string>& filler_words, double filler_weight) {
  g << std::scientific << std::setprecision(3) << "<filler> =";
  bool first = true;
  for (const std::string& w : filler_words) {
    g << (first ? " " : " | ") << "/" << filler_weight << "/ " << kFillerPrefix << lower(w);
    first = false;
  }
  g << ";\n";
}

}  // namespace

std::string commandGrammarJsgf() {
  std::ostringstream g;
  g << "#JSGF V1.0;\n\ngrammar pbd_commands;\n\n";
  writeCommandRule(g, true);
  return g.str();
}

std::string commandGrammarWithFillerJsgf(const std::vector<std::string>& filler_words, double filler_weight) {
  if (filler_words.empty()) return commandGrammarJsgf();
  std::ostringstream g;
  g << "#JSGF V1.0;\n\ngrammar pbd_commands;\n\n";
  writeCommandRule(g, false);
  g << "\n";
  writeFillerRule(g, filler_words, filler_weight);
  // "<filler> <filler>*", not "<filler>+": sphinxbase expands "+" as a right recursion
  // back to the entry state of the rule that holds it, here the public rule's, which
  // would let a filler path go on into a command ("_to hold left arm", measured).
  g << "\npublic <utterance> = <command> | <filler> <filler>*;\n";
  return g.str();
}

std::string fillerLoopJsgf(const std::vector<std::string>& filler_words, double filler_weight) {
  std::ostringstream g;
  g << "#JSGF V1.0;\n\ngrammar pbd_fillers;\n\n";
  writeFillerRule(g, filler_words, filler_weight);
  g << "\npublic <garbage> = <filler> <filler>*;\n";
  return g.str();
}

std::set<std::string> commandWords() {
  std::set<std::string> words;
  for (const CommandInfo& info : allCommands()) {
    std::istringstream in{std::string(info.phrase)};
    std::string w;
    while (in >> w) words.insert(lower(w));
  }
  return words;
}

}  // namespace pbd::speech
