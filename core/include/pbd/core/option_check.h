#pragma once
// The one way an Options::IsValid reports what is wrong (Ceres' shape: IsValid(std::string*
// error) returns false and, when `error` is given, says which option and why).
#include <string>

namespace pbd {

// Stores `message` in `*error` when error is not null; returns false, so that
// `return optionInvalid(error, "timestep must be in (0, 0.01] s");` ends an IsValid.
inline bool optionInvalid(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace pbd
