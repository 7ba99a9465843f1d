// SPDX-License-Identifier: GPL-3.0-or-later
// Strict reading of JSON configuration documents. Every error names the source (file), the JSON
// pointer of the field and what was expected; objects list the keys they allow, so a typo is an
// error instead of a silent fall-back to a default.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/model/error.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {

class JsonNode;

/// A parsed document; owns the data that its JsonNode views refer to.
class JsonDocument {
 public:
  /// Reads and parses a file. @throws ConfigError naming the file (and line:column on a syntax error).
  static JsonDocument loadFile(const std::string& path);
  /// Parses text; `source` names it in errors. @throws ConfigError
  static JsonDocument parse(std::string_view text, std::string source);

  JsonNode root() const;
  const std::string& source() const { return *source_; }

 private:
  std::shared_ptr<const nlohmann::json> json_;
  std::shared_ptr<const std::string> source_;
};

/// A view of one value inside a JsonDocument, remembering where it is.
class JsonNode {
 public:
  JsonNode(std::shared_ptr<const nlohmann::json> doc, const nlohmann::json* value,
           std::shared_ptr<const std::string> source, std::string pointer);

  const std::string& pointer() const { return pointer_; }
  const std::string& source() const { return *source_; }
  const nlohmann::json& raw() const { return *value_; }

  bool isObject() const { return value_->is_object(); }
  bool isArray() const { return value_->is_array(); }
  bool isString() const { return value_->is_string(); }
  bool isNumber() const { return value_->is_number(); }
  bool isBool() const { return value_->is_boolean(); }
  bool isNull() const { return value_->is_null(); }

  /// Requires an object whose keys are all in `allowed`. @throws ConfigError
  const JsonNode& expectObject(std::initializer_list<std::string_view> allowed) const;
  /// Requires an object (any keys).
  const JsonNode& expectObject() const;
  /// The keys of an object, in document order.
  std::vector<std::string> keys() const;

  bool has(std::string_view key) const;
  /// Member `key`; @throws ConfigError when missing.
  JsonNode at(std::string_view key) const;
  std::optional<JsonNode> find(std::string_view key) const;

  /// Elements of an array with a size in [min_size, max_size]. @throws ConfigError
  std::vector<JsonNode> elements(std::size_t min_size = 0, std::size_t max_size = static_cast<std::size_t>(-1)) const;

  double asNumber(double min = -1e308, double max = 1e308) const;
  std::int64_t asInteger(std::int64_t min = INT64_MIN, std::int64_t max = INT64_MAX) const;
  bool asBool() const;
  std::string asString() const;
  /// One of `choices`.
  std::string asChoice(std::initializer_list<std::string_view> choices) const;
  /// An array of exactly n numbers.
  std::vector<double> asNumbers(std::size_t n) const;
  Vec2 asVec2() const;

  // Member conveniences: required, or with a default when absent.
  double number(std::string_view key, double min = -1e308, double max = 1e308) const;
  double number(std::string_view key, double fallback, double min, double max) const;
  std::int64_t integer(std::string_view key, std::int64_t fallback, std::int64_t min, std::int64_t max) const;
  bool boolean(std::string_view key, bool fallback) const;
  std::string string(std::string_view key) const;
  std::string string(std::string_view key, std::string fallback) const;
  /// A string that names a file or folder (a run's name becomes its folder under runs/): one path
  /// component of letters, digits and "._-+@ ", not "." or ".."; absent: fallback.
  std::string pathComponent(std::string_view key, std::string fallback) const;

  /// Throws a ConfigError for this node: "<source>: <pointer>: expected <what>, got <value>".
  [[noreturn]] void fail(const std::string& expected) const;
  /// Throws a ConfigError for this node with a free-form problem.
  [[noreturn]] void failWith(const std::string& problem) const;

 private:
  JsonNode child(const nlohmann::json* value, std::string_view token) const;

  std::shared_ptr<const nlohmann::json> doc_;
  const nlohmann::json* value_;
  std::shared_ptr<const std::string> source_;
  std::string pointer_;
};

/// Escapes one JSON-pointer reference token (~ -> ~0, / -> ~1).
std::string escapeJsonPointerToken(std::string_view token);

}  // namespace morepucks
