// pbd/core/status.h -- the result of an operation that can fail for an expected reason.
//
// Expected failures (an unknown landmark, a step index out of range, a command
// that makes no sense in the current state) are results, not exceptions
// (exceptions are kept for I/O and parse boundaries). A Status is either OK or
// carries one human-readable message that names the offending input and says why.
#pragma once

#include <string>
#include <utility>

namespace pbd {

class Status {
 public:
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  // Empty when ok().
  const std::string& message() const { return message_; }

 private:
  Status() = default;
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}

  bool failed_ = false;
  std::string message_;
};

}  // namespace pbd
