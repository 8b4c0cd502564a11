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

// The document for `actions` (ids are not exported: they belong to a library).
// `indent` < 0 gives one line.
std::string exportActionsJson(const std::vector<Action>& actions, int indent = 2);

// Parses a document; `source` (a file name) prefixes every error message.
std::vector<Action> importActionsJson(const std::string& text, const std::string& source);

}  // namespace pbd
