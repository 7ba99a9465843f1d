// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/parameters.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::control {

const char* toString(ParamType type) {
  switch (type) {
    case ParamType::real: return "real";
    case ParamType::integer: return "integer";
    case ParamType::boolean: return "boolean";
    case ParamType::text: return "text";
    case ParamType::real_list: return "real list";
  }
  return "?";
}

ParamSpec ParamSpec::real(std::string name, double default_value, double min, double max, std::string unit,
                          std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::real;
  s.default_value = default_value;
  s.min = min;
  s.max = max;
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  return s;
}

ParamSpec ParamSpec::integer(std::string name, std::int64_t default_value, std::int64_t min, std::int64_t max,
                             std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::integer;
  s.default_value = default_value;
  s.min = static_cast<double>(min);
  s.max = static_cast<double>(max);
  s.doc = std::move(doc);
  return s;
}

ParamSpec ParamSpec::boolean(std::string name, bool default_value, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::boolean;
  s.default_value = default_value;
  s.doc = std::move(doc);
  return s;
}

ParamSpec ParamSpec::text(std::string name, std::string default_value, std::vector<std::string> choices,
                          std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::text;
  s.default_value = std::move(default_value);
  s.choices = std::move(choices);
  s.doc = std::move(doc);
  return s;
}

ParamSpec ParamSpec::realList(std::string name, std::vector<double> default_value, std::size_t min_size,
                              std::size_t max_size, double min, double max, std::string unit, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::real_list;
  s.default_value = std::move(default_value);
  s.min_size = min_size;
  s.max_size = max_size;
  s.min = min;
  s.max = max;
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  return s;
}

namespace {

std::string rangeText(const ParamSpec& spec) {
  return fmt::format("[{}, {}]", spec.min, spec.max);
}

}  // namespace

std::string checkValue(const ParamSpec& spec, const ParamValue& value) {
  switch (spec.type) {
    case ParamType::real: {
      const auto* v = std::get_if<double>(&value);
      if (v == nullptr) {
        return "expected a real number";
      }
      if (!std::isfinite(*v) || *v < spec.min || *v > spec.max) {
        return fmt::format("value {} is outside {}{}", *v, rangeText(spec), spec.unit.empty() ? "" : " " + spec.unit);
      }
      return {};
    }
    case ParamType::integer: {
      const auto* v = std::get_if<std::int64_t>(&value);
      if (v == nullptr) {
        return "expected an integer";
      }
      if (static_cast<double>(*v) < spec.min || static_cast<double>(*v) > spec.max) {
        return fmt::format("value {} is outside {}", *v, rangeText(spec));
      }
      return {};
    }
    case ParamType::boolean:
      return std::holds_alternative<bool>(value) ? std::string() : std::string("expected true or false");
    case ParamType::text: {
      const auto* v = std::get_if<std::string>(&value);
      if (v == nullptr) {
        return "expected a string";
      }
      if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), *v) == spec.choices.end()) {
        return fmt::format("\"{}\" is not one of {}", *v, fmt::join(spec.choices, ", "));
      }
      return {};
    }
    case ParamType::real_list: {
      const auto* v = std::get_if<std::vector<double>>(&value);
      if (v == nullptr) {
        return "expected a list of real numbers";
      }
      if (v->size() < spec.min_size || v->size() > spec.max_size) {
        return fmt::format("list has {} values, expected {} to {}", v->size(), spec.min_size, spec.max_size);
      }
      for (std::size_t i = 0; i < v->size(); ++i) {
        const double x = (*v)[i];
        if (!std::isfinite(x) || x < spec.min || x > spec.max) {
          return fmt::format("element {} = {} is outside {}", i, x, rangeText(spec));
        }
      }
      return {};
    }
  }
  return "unknown type";
}

std::string formatValue(const ParamValue& value) {
  struct Visitor {
    std::string operator()(double v) const { return fmt::format("{}", v); }
    std::string operator()(std::int64_t v) const { return fmt::format("{}", v); }
    std::string operator()(bool v) const { return v ? "true" : "false"; }
    std::string operator()(const std::string& v) const { return fmt::format("\"{}\"", v); }
    std::string operator()(const std::vector<double>& v) const { return fmt::format("[{}]", fmt::join(v, ", ")); }
  };
  return std::visit(Visitor{}, value);
}

nlohmann::json toJson(const ParamValue& value) {
  return std::visit([](const auto& v) { return nlohmann::json(v); }, value);
}

nlohmann::json toJson(const ParamSpec& spec) {
  nlohmann::json j;
  j["name"] = spec.name;
  j["type"] = toString(spec.type);
  j["default"] = toJson(spec.default_value);
  if (spec.type == ParamType::real || spec.type == ParamType::integer || spec.type == ParamType::real_list) {
    j["min"] = std::isfinite(spec.min) ? nlohmann::json(spec.min) : nlohmann::json(nullptr);
    j["max"] = std::isfinite(spec.max) ? nlohmann::json(spec.max) : nlohmann::json(nullptr);
  }
  if (spec.type == ParamType::real_list) {
    j["min_size"] = spec.min_size;
    j["max_size"] = spec.max_size == std::numeric_limits<std::size_t>::max() ? nlohmann::json(nullptr)
                                                                             : nlohmann::json(spec.max_size);
  }
  if (!spec.choices.empty()) {
    j["choices"] = spec.choices;
  }
  j["unit"] = spec.unit;
  j["doc"] = spec.doc;
  return j;
}

ParamSet ParamSet::resolve(const std::vector<ParamSpec>& specs, const std::map<std::string, ParamValue>& given,
                           const std::string& owner) {
  ParamSet set;
  set.owner_ = owner;
  for (const auto& [name, value] : given) {
    const std::string& key = name;  // a structured binding cannot be captured before C++20 (clang)
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == key; });
    if (it == specs.end()) {
      std::vector<std::string> names;
      names.reserve(specs.size());
      for (const auto& s : specs) {
        names.push_back(s.name);
      }
      throw ParameterError(
          fmt::format("controller \"{}\": unknown parameter \"{}\" (declared: {})", owner, name,
                      names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
    }
    ParamValue v = value;
    // Integers are acceptable where reals are declared.
    if (it->type == ParamType::real && std::holds_alternative<std::int64_t>(v)) {
      v = static_cast<double>(std::get<std::int64_t>(v));
    }
    const std::string problem = checkValue(*it, v);
    if (!problem.empty()) {
      throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\": {}", owner, name, problem));
    }
    set.values_[name] = std::move(v);
  }
  for (const auto& s : specs) {
    if (set.values_.count(s.name) == 0) {
      const std::string problem = checkValue(s, s.default_value);
      if (!problem.empty()) {
        throw ParameterError(
            fmt::format("controller \"{}\": default of \"{}\" is invalid: {}", owner, s.name, problem));
      }
      set.values_[s.name] = s.default_value;
    }
  }
  return set;
}

ParamSet ParamSet::fromJson(const std::vector<ParamSpec>& specs, const JsonNode& node, const std::string& owner) {
  node.expectObject();
  std::map<std::string, ParamValue> given;
  for (const auto& key : node.keys()) {
    const JsonNode v = node.at(key);
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == key; });
    if (it == specs.end()) {
      std::vector<std::string> names;
      names.reserve(specs.size());
      for (const auto& s : specs) {
        names.push_back(s.name);
      }
      v.failWith(fmt::format("unknown parameter \"{}\" of controller \"{}\" (declared: {})", key, owner,
                             names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
    }
    ParamValue value;
    switch (it->type) {
      case ParamType::real: value = v.asNumber(); break;
      case ParamType::integer: value = v.asInteger(); break;
      case ParamType::boolean: value = v.asBool(); break;
      case ParamType::text: value = v.asString(); break;
      case ParamType::real_list: {
        std::vector<double> list;
        for (const auto& e : v.elements()) {
          list.push_back(e.asNumber());
        }
        value = std::move(list);
        break;
      }
    }
    const std::string problem = checkValue(*it, value);
    if (!problem.empty()) {
      v.failWith(fmt::format("parameter \"{}\" of controller \"{}\": {}", key, owner, problem));
    }
    given[key] = std::move(value);
  }
  return resolve(specs, given, owner);
}

const ParamValue& ParamSet::get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) {
    throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\" was not declared", owner_, name));
  }
  return it->second;
}

double ParamSet::real(const std::string& name) const {
  const auto& v = get(name);
  if (const auto* d = std::get_if<double>(&v)) {
    return *d;
  }
  throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\" is not a real", owner_, name));
}

std::int64_t ParamSet::integer(const std::string& name) const {
  const auto& v = get(name);
  if (const auto* d = std::get_if<std::int64_t>(&v)) {
    return *d;
  }
  throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\" is not an integer", owner_, name));
}

bool ParamSet::boolean(const std::string& name) const {
  const auto& v = get(name);
  if (const auto* d = std::get_if<bool>(&v)) {
    return *d;
  }
  throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\" is not a boolean", owner_, name));
}

const std::string& ParamSet::text(const std::string& name) const {
  const auto& v = get(name);
  if (const auto* d = std::get_if<std::string>(&v)) {
    return *d;
  }
  throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\" is not text", owner_, name));
}

const std::vector<double>& ParamSet::realList(const std::string& name) const {
  const auto& v = get(name);
  if (const auto* d = std::get_if<std::vector<double>>(&v)) {
    return *d;
  }
  throw ParameterError(fmt::format("controller \"{}\": parameter \"{}\" is not a list", owner_, name));
}

nlohmann::json ParamSet::toJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : values_) {
    j[k] = control::toJson(v);
  }
  return j;
}

}  // namespace morepucks::control
