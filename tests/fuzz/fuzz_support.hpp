// SPDX-License-Identifier: GPL-3.0-or-later
// What every fuzz target shares: the rule that a parser may only fail with the project's exception
// family (morepucks::Error: a one-line message naming source and place); anything else escaping —
// std::out_of_range from a JSON library, std::invalid_argument, a non-std throw — is a finding.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

#include "morepucks/model/error.hpp"

namespace morepucks::fuzz {

/// Traps (a finding) unless `ok`.
inline void check(bool ok) {
  if (!ok) __builtin_trap();
}

/// The input as text.
inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// Runs `parse`; a morepucks::Error is the expected outcome for bad input and must carry a message.
/// Any other exception escapes, and libFuzzer reports it as a crash.
template <class F>
void expectOnlyProjectErrors(F&& parse) {
  try {
    parse();
  } catch (const Error& e) {
    check(e.what() != nullptr && e.what()[0] != '\0');
  }
}

}  // namespace morepucks::fuzz
