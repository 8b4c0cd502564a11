// pbd/core/confirmation.h -- asking a spoken command back before it is carried out.
//
// Speech recognition restricted to a grammar can take a sentence that sounds like a
// command for that command ("a safe pose" as SAVE POSE; speech/README.md measures how
// often). For most commands that is a nuisance, undone by UNDO or the next command.
// For the ones that move the robot or delete, it is not: those, and any spoken command
// the recognizer was unsure of, wait for the person's YES. The robot asks "Did you say
// execute action?"; YES carries the command out, NO (or no answer in time) cancels it.
// Commands from the GUI and the HTTP API are never asked back: a click is not misheard.
//
// Which commands ask back (asksBack):
// - EXECUTE ACTION moves both arms through the whole action;
// - so do REPEAT ACTION UNTIL DONE and EXECUTE WITH OTHER ARM (the latter mirrored);
// - DELETE LAST POSE and DELETE ALL POSES remove demonstrated steps (undoable, but a
//   person who did not notice the deletion has no reason to say UNDO);
// - not RELEASE ARM: the person says it while holding the arm (paper Sec. III), the
//   PR2's arms are passively counterbalanced so a released arm does not drop, and
//   HOLD ARM stiffens it again at once; asking back would make the person hold the arm
//   through a question and an answer at every demonstration;
// - never STOP EXECUTION: stopping must not wait for anything.
//
// Confirmation is the state machine; Session (session.h) holds one and speaks its
// sentences, `pbd listen` runs one without a session.
#pragma once

#include <optional>
#include <string>

#include "pbd/core/commands.h"

namespace pbd {

enum class Answer { kYes, kNo };
const char* toString(Answer answer);  // "yes", "no"
// "yes" / "no", any case and surrounding space; nullopt otherwise.
std::optional<Answer> parseAnswer(std::string_view text);

// Whether a spoken `command` is asked back whatever the recognizer's margin (see above).
bool asksBack(Command command);
// "Did you say execute action?"
std::string questionFor(Command command);

// At most one spoken command waiting for YES or NO.
class Confirmation {
 public:
  // What to do with a turn of the dialog.
  struct Decision {
    enum class Kind {
      kCarryOut,   // carry `command` out now
      kAsk,        // say questionFor(command) and wait for the answer
      kCancel,     // the pending `command` is dropped (NO, no answer, or another command)
      kNoQuestion, // an answer with no question pending: nothing to do
    };
    Kind kind = Kind::kNoQuestion;
    Command command = Command::kTestMicrophone;
  };

  // A spoken command; `uncertain`: the recognizer's margin was low. A pending question
  // is replaced (the person moved on: its command is dropped, as NO would).
  Decision spoken(Command command, bool uncertain);
  // The answer to the pending question.
  Decision answer(Answer answer);
  // No answer came in time: the pending question is cancelled (kNoQuestion if none).
  Decision expire();
  // Drops the pending question without an answer (a GUI command moved on).
  void clear() { pending_.reset(); }

  const std::optional<Command>& pending() const { return pending_; }

 private:
  std::optional<Command> pending_;
};

}  // namespace pbd
