// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/error.hpp"

#include <utility>

#include <fmt/format.h>

namespace morepucks {

ConfigError::ConfigError(std::string source, std::string pointer, std::string problem)
    : Error(fmt::format("{}: {}: {}", source, pointer.empty() ? std::string("/") : pointer, problem)),
      source_(std::move(source)),
      pointer_(std::move(pointer)),
      problem_(std::move(problem)) {}

namespace detail {
void throwFailedCheck(const char* condition, const char* file, int line, const std::string& message) {
  throw InvalidArgument(fmt::format("{} (failed check `{}` at {}:{})", message, condition, file, line));
}
}  // namespace detail

}  // namespace morepucks
