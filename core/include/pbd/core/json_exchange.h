// pbd/core/json_exchange.h -- JSON export and import of actions (docs/json-format.md).
//
// One document format for one action or a whole library:
//   { "format": "pbd-actions", "version": 1, "actions": [ <action>, ... ] }
// Poses are { "position": [x, y, z], "orientation": {"x":..,"y":..,"z":..,"w":..} }.
// Import is strict: unknown fields, wrong types, NaN or infinite numbers, a
// non-unit quaternion, a step whose frame names a missing landmark, duplicate
// names: JsonImportError whose message names the source and the JSON path of the
// element, e.g. "file.json: actions[0].steps[2].left.frame: landmark 'cup' is not
// defined in this action". Nothing is returned on error (all or nothing).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "pbd/core/action.h"

namespace pbd {

class JsonImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kJsonFormatVersion = 1;

// The document for `actions` (ids are not exported: they belong to a library),
// ending with a newline. `indent` < 0 gives one line; otherwise nested objects are
// indented by `indent` spaces and arrays of numbers stay on one line. Poses are
// written as the canonical quaternion (w >= 0) with round-trip precision, model
// points as the shortest decimal of their float. The actions are not validated: an
// invalid one (NaN pose) gives a document that importActionsJson refuses.
std::string exportActionsJson(const std::vector<Action>& actions, int indent = 2);

// Parses a document; `source` (a file name) prefixes every error message. Every
// returned action passes validateAction and has a non-empty name unique in the
// document; ids are 0. Throws JsonImportError.
std::vector<Action> importActionsJson(const std::string& text, const std::string& source);

}  // namespace pbd
