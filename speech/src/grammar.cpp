#include "pbd/speech/grammar.h"

#include <cctype>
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

}  // namespace

std::string commandGrammarJsgf() {
  std::ostringstream g;
  g << "#JSGF V1.0;\n\ngrammar pbd_commands;\n\n";
  writeCommandRule(g, true);
  return g.str();
}

std::string commandOrAnswerGrammarJsgf() {
  std::ostringstream g;
  g << "#JSGF V1.0;\n\ngrammar pbd_answers;\n\n";
  writeCommandRule(g, false);
  g << "\npublic <utterance> = <command>";
  for (const char* w : kAnswerWords) g << " | " << w;
  g << ";\n";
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
