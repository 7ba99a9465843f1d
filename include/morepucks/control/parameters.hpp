// SPDX-License-Identifier: GPL-3.0-or-later
// Declared parameters of control functions: a schema (ParamSpec) that the GUI renders as a form and
// the CLI prints, and a validated value set (ParamSet) that a control function is built from.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace morepucks {
class JsonNode;
}

namespace morepucks::control {

enum class ParamType { real, integer, boolean, text, real_list };

const char* toString(ParamType type);

using ParamValue = std::variant<double, std::int64_t, bool, std::string, std::vector<double>>;

/// One declared parameter. For numbers and lists of numbers, [min, max] bounds each value; lists
/// also bound their length. Text parameters may restrict themselves to `choices`.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::real;
  ParamValue default_value = 0.0;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string unit;  ///< SI unit ("m", "m/s", "1/s", "steps/s", "" for none)
  std::string doc;   ///< one line
  std::size_t min_size = 0;
  std::size_t max_size = std::numeric_limits<std::size_t>::max();
  std::vector<std::string> choices;

  static ParamSpec real(std::string name, double default_value, double min, double max, std::string unit,
                        std::string doc);
  static ParamSpec integer(std::string name, std::int64_t default_value, std::int64_t min, std::int64_t max,
                           std::string doc);
  static ParamSpec boolean(std::string name, bool default_value, std::string doc);
  static ParamSpec text(std::string name, std::string default_value, std::vector<std::string> choices, std::string doc);
  static ParamSpec realList(std::string name, std::vector<double> default_value, std::size_t min_size,
                            std::size_t max_size, double min, double max, std::string unit, std::string doc);
};

/// Validated parameter values: every declared parameter present, each of its declared type and in
/// range. Immutable once built.
class ParamSet {
 public:
  ParamSet() = default;

  /// Checks `given` against `specs` and fills in defaults. `owner` names the controller in errors.
  /// @throws ParameterError for an unknown name, a wrong type or an out-of-range value.
  static ParamSet resolve(const std::vector<ParamSpec>& specs, const std::map<std::string, ParamValue>& given,
                          const std::string& owner);
  /// The same from a JSON object {"name": value, ...}; errors carry the JSON pointer.
  /// @throws ConfigError
  static ParamSet fromJson(const std::vector<ParamSpec>& specs, const JsonNode& node, const std::string& owner);

  double real(const std::string& name) const;
  std::int64_t integer(const std::string& name) const;
  bool boolean(const std::string& name) const;
  const std::string& text(const std::string& name) const;
  const std::vector<double>& realList(const std::string& name) const;

  const std::map<std::string, ParamValue>& values() const { return values_; }
  /// {"name": value, ...}
  nlohmann::json toJson() const;

 private:
  const ParamValue& get(const std::string& name) const;
  std::map<std::string, ParamValue> values_;
  std::string owner_;
};

/// Checks one value against its spec; returns an empty string when valid, else the problem.
std::string checkValue(const ParamSpec& spec, const ParamValue& value);
/// Human-readable value ("0.5", "[1, 2]", "true", "\"text\"").
std::string formatValue(const ParamValue& value);
nlohmann::json toJson(const ParamValue& value);
nlohmann::json toJson(const ParamSpec& spec);

}  // namespace morepucks::control
