// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

#include <fmt/format.h>

namespace morepucks {
namespace {

std::string describe(const nlohmann::json& v) {
  std::string text = v.dump();
  if (text.size() > 40) {
    text = text.substr(0, 37) + "...";
  }
  return fmt::format("{} {}", v.type_name(), text);
}

std::string lineColumn(std::string_view text, std::size_t byte) {
  std::size_t line = 1;
  std::size_t col = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return fmt::format("line {}, column {}", line, col);
}

}  // namespace

std::string escapeJsonPointerToken(std::string_view token) {
  std::string out;
  for (char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

JsonDocument JsonDocument::loadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(path, "", "cannot open file for reading");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    throw ConfigError(path, "", "read error");
  }
  return parse(buffer.str(), path);
}

JsonDocument JsonDocument::parse(std::string_view text, std::string source) {
  JsonDocument doc;
  doc.source_ = std::make_shared<const std::string>(std::move(source));
  try {
    doc.json_ = std::make_shared<const nlohmann::json>(nlohmann::json::parse(text.begin(), text.end()));
  } catch (const nlohmann::json::parse_error& e) {
    const std::string what = e.what();
    const auto pos = what.find("syntax error");
    throw ConfigError(*doc.source_, "",
                      fmt::format("invalid JSON at {}: {}", lineColumn(text, e.byte == 0 ? 0 : e.byte - 1),
                                  pos == std::string::npos ? what : what.substr(pos)));
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond double range ("1e400"): the library names the token but not its place.
    const std::string what = e.what();
    const auto open = what.find('\'');
    const auto close = open == std::string::npos ? open : what.find('\'', open + 1);
    const std::string token = close == std::string::npos ? std::string() : what.substr(open + 1, close - open - 1);
    const auto at = token.empty() ? std::string_view::npos : text.find(token);
    throw ConfigError(*doc.source_, "",
                      fmt::format("invalid JSON{}: the number {} is out of range",
                                  at == std::string_view::npos ? std::string() : " at " + lineColumn(text, at),
                                  token.empty() ? what : token));
  }
  return doc;
}

JsonNode JsonDocument::root() const {
  return JsonNode(json_, json_.get(), source_, "");
}

JsonNode::JsonNode(std::shared_ptr<const nlohmann::json> doc, const nlohmann::json* value,
                   std::shared_ptr<const std::string> source, std::string pointer)
    : doc_(std::move(doc)), value_(value), source_(std::move(source)), pointer_(std::move(pointer)) {}

JsonNode JsonNode::child(const nlohmann::json* value, std::string_view token) const {
  return JsonNode(doc_, value, source_, pointer_ + "/" + escapeJsonPointerToken(token));
}

void JsonNode::fail(const std::string& expected) const {
  throw ConfigError(*source_, pointer_, fmt::format("expected {}, got {}", expected, describe(*value_)));
}

void JsonNode::failWith(const std::string& problem) const {
  throw ConfigError(*source_, pointer_, problem);
}

const JsonNode& JsonNode::expectObject() const {
  if (!value_->is_object()) {
    fail("an object");
  }
  return *this;
}

const JsonNode& JsonNode::expectObject(std::initializer_list<std::string_view> allowed) const {
  expectObject();
  for (const auto& item : value_->items()) {
    const bool known = std::any_of(allowed.begin(), allowed.end(), [&](std::string_view k) { return k == item.key(); });
    if (!known) {
      std::string list;
      for (auto k : allowed) {
        list += list.empty() ? "" : ", ";
        list += k;
      }
      throw ConfigError(*source_, pointer_ + "/" + escapeJsonPointerToken(item.key()),
                        fmt::format("unknown field \"{}\" (allowed here: {})", item.key(), list));
    }
  }
  return *this;
}

std::vector<std::string> JsonNode::keys() const {
  expectObject();
  std::vector<std::string> out;
  for (const auto& item : value_->items()) {
    out.push_back(item.key());
  }
  return out;
}

bool JsonNode::has(std::string_view key) const {
  return value_->is_object() && value_->find(std::string(key)) != value_->end();
}

JsonNode JsonNode::at(std::string_view key) const {
  expectObject();
  auto it = value_->find(std::string(key));
  if (it == value_->end()) {
    throw ConfigError(*source_, pointer_ + "/" + escapeJsonPointerToken(key), "required field is missing");
  }
  return child(&*it, key);
}

std::optional<JsonNode> JsonNode::find(std::string_view key) const {
  expectObject();
  auto it = value_->find(std::string(key));
  if (it == value_->end()) {
    return std::nullopt;
  }
  return child(&*it, key);
}

std::vector<JsonNode> JsonNode::elements(std::size_t min_size, std::size_t max_size) const {
  if (!value_->is_array()) {
    fail("an array");
  }
  const std::size_t n = value_->size();
  if (n < min_size || n > max_size) {
    if (min_size == max_size) {
      fail(fmt::format("an array of {} elements", min_size));
    } else if (max_size == static_cast<std::size_t>(-1)) {
      fail(fmt::format("an array of at least {} elements", min_size));
    }
    fail(fmt::format("an array of {} to {} elements", min_size, max_size));
  }
  std::vector<JsonNode> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(child(&(*value_)[i], std::to_string(i)));
  }
  return out;
}

double JsonNode::asNumber(double min, double max) const {
  if (!value_->is_number()) {
    fail("a number");
  }
  const double v = value_->get<double>();
  if (!std::isfinite(v) || v < min || v > max) {
    fail(fmt::format("a number in [{}, {}]", min, max));
  }
  return v;
}

std::int64_t JsonNode::asInteger(std::int64_t min, std::int64_t max) const {
  if (!value_->is_number_integer()) {
    if (value_->is_number_float()) {
      const double d = value_->get<double>();
      if (std::isfinite(d) && std::floor(d) == d && std::abs(d) < 9e15) {
        const auto v = static_cast<std::int64_t>(d);
        if (v >= min && v <= max) {
          return v;
        }
      }
    }
    fail(fmt::format("an integer in [{}, {}]", min, max));
  }
  std::int64_t v = 0;
  if (value_->is_number_unsigned()) {
    const auto u = value_->get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(INT64_MAX)) {
      fail(fmt::format("an integer in [{}, {}]", min, max));
    }
    v = static_cast<std::int64_t>(u);
  } else {
    v = value_->get<std::int64_t>();
  }
  if (v < min || v > max) {
    fail(fmt::format("an integer in [{}, {}]", min, max));
  }
  return v;
}

bool JsonNode::asBool() const {
  if (!value_->is_boolean()) {
    fail("true or false");
  }
  return value_->get<bool>();
}

std::string JsonNode::asString() const {
  if (!value_->is_string()) {
    fail("a string");
  }
  return value_->get<std::string>();
}

std::string JsonNode::asChoice(std::initializer_list<std::string_view> choices) const {
  std::string list;
  for (auto c : choices) {
    list += list.empty() ? "" : ", ";
    list += fmt::format("\"{}\"", c);
  }
  if (!value_->is_string()) {
    fail("one of " + list);
  }
  std::string v = value_->get<std::string>();
  if (std::none_of(choices.begin(), choices.end(), [&](std::string_view c) { return c == v; })) {
    fail("one of " + list);
  }
  return v;
}

std::vector<double> JsonNode::asNumbers(std::size_t n) const {
  if (!value_->is_array() || value_->size() != n ||
      std::any_of(value_->begin(), value_->end(), [](const nlohmann::json& e) { return !e.is_number(); })) {
    fail(fmt::format("an array of {} numbers", n));
  }
  std::vector<double> out;
  for (const auto& e : *value_) {
    const double d = e.get<double>();
    if (!std::isfinite(d)) {
      fail(fmt::format("an array of {} finite numbers", n));
    }
    out.push_back(d);
  }
  return out;
}

Vec2 JsonNode::asVec2() const {
  const auto v = asNumbers(2);
  return {v[0], v[1]};
}

double JsonNode::number(std::string_view key, double min, double max) const {
  return at(key).asNumber(min, max);
}

double JsonNode::number(std::string_view key, double fallback, double min, double max) const {
  auto n = find(key);
  return n ? n->asNumber(min, max) : fallback;
}

std::int64_t JsonNode::integer(std::string_view key, std::int64_t fallback, std::int64_t min, std::int64_t max) const {
  auto n = find(key);
  return n ? n->asInteger(min, max) : fallback;
}

bool JsonNode::boolean(std::string_view key, bool fallback) const {
  auto n = find(key);
  return n ? n->asBool() : fallback;
}

std::string JsonNode::string(std::string_view key) const {
  return at(key).asString();
}

std::string JsonNode::string(std::string_view key, std::string fallback) const {
  auto n = find(key);
  return n ? n->asString() : std::move(fallback);
}

std::string JsonNode::pathComponent(std::string_view key, std::string fallback) const {
  auto n = find(key);
  if (!n) {
    return fallback;
  }
  std::string s = n->asString();
  const bool safe_chars = std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 ||
           std::string_view("._-+@ ").find(c) != std::string_view::npos;
  });
  if (s.empty() || s == "." || s == ".." || !safe_chars || s.size() > 100) {
    n->fail("a name usable as one folder name (letters, digits, ._-+@ and spaces; no / or ..; at most 100 characters)");
  }
  return s;
}

}  // namespace morepucks
