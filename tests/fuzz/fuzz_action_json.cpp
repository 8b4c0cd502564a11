// libFuzzer harness: action JSON import (core/json_exchange.h importActionsJson). Its one
// documented failure is JsonImportError; any other exception escapes and is a finding.
#include "fuzz_input.h"
#include "pbd/core/json_exchange.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)pbd::importActionsJson(pbd::fuzz::bytes(data, size), "fuzz.json");
  } catch (const pbd::JsonImportError&) {
  }
  return 0;
}
