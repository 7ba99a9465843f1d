// SPDX-License-Identifier: GPL-3.0-or-later
// The one exception family of MORE-pucks. Misuse, bad configuration and broken invariants throw a
// morepucks::Error (or a subclass); expected run-time outcomes (robot not found, timeout) are values.
#pragma once

#include <stdexcept>
#include <string>

namespace morepucks {

/// Base class of every exception the project throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A configuration file or document is malformed. Names the source, the JSON pointer of the
/// offending field and what was expected there.
class ConfigError : public Error {
 public:
  ConfigError(std::string source, std::string pointer, std::string problem);
  const std::string& source() const noexcept { return source_; }
  const std::string& pointer() const noexcept { return pointer_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string source_;
  std::string pointer_;
  std::string problem_;
};

/// A control function was given an unknown parameter, a value of the wrong type or out of range.
class ParameterError : public Error {
 public:
  using Error::Error;
};

/// An argument violates a documented precondition.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// An I/O operation on a file the project owns failed (cannot create, write, rename ...).
class IoError : public Error {
 public:
  using Error::Error;
};

namespace detail {
[[noreturn]] void throwFailedCheck(const char* condition, const char* file, int line, const std::string& message);
}  // namespace detail

}  // namespace morepucks

/// Throws morepucks::InvalidArgument naming the condition, file and line when `cond` is false.
#define MOREPUCKS_THROW_UNLESS(cond, message)                                      \
  do {                                                                             \
    if (!(cond)) {                                                                 \
      ::morepucks::detail::throwFailedCheck(#cond, __FILE__, __LINE__, (message)); \
    }                                                                              \
  } while (false)
