// SPDX-License-Identifier: GPL-3.0-or-later
// Typed parameter declarations: one visitor both collects ParamSpecs and reads validated values.
#include "morepucks/control/param_fields.hpp"

#include <set>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::control {

ParamFields ParamFields::collecting(std::vector<ParamSpec>& specs) {
  return ParamFields(&specs, nullptr);
}

ParamFields ParamFields::reading(const ParamSet& values) {
  return ParamFields(nullptr, &values);
}

bool ParamFields::declare(ParamSpec spec) {
  if (specs_ != nullptr) {
    specs_->push_back(std::move(spec));
  }
  return values_ != nullptr;
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the controller ABI's signature (plugins call it)
void ParamFields::real(double& field, std::string name, double default_value, double min, double max, std::string unit,
                       std::string doc) {
  field = default_value;
  if (declare(ParamSpec::real(name, default_value, min, max, std::move(unit), std::move(doc)))) {
    field = values_->real(name);
  }
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the controller ABI's signature (plugins call it)
void ParamFields::integer64(std::int64_t& field, std::string name, std::int64_t default_value, std::int64_t min,
                            std::int64_t max, std::string doc) {
  field = default_value;
  if (declare(ParamSpec::integer(name, default_value, min, max, std::move(doc)))) {
    field = values_->integer(name);
  }
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the controller ABI's signature (plugins call it)
void ParamFields::boolean(bool& field, std::string name, bool default_value, std::string doc) {
  field = default_value;
  if (declare(ParamSpec::boolean(name, default_value, std::move(doc)))) {
    field = values_->boolean(name);
  }
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the controller ABI's signature (plugins call it)
void ParamFields::text(std::string& field, std::string name, std::string default_value,
                       std::vector<std::string> choices, std::string doc) {
  field = default_value;
  if (declare(ParamSpec::text(name, std::move(default_value), std::move(choices), std::move(doc)))) {
    field = values_->text(name);
  }
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the controller ABI's signature (plugins call it)
void ParamFields::realList(std::vector<double>& field, std::string name, std::vector<double> default_value,
                           std::size_t min_size, std::size_t max_size, double min, double max, std::string unit,
                           std::string doc) {
  field = default_value;
  if (declare(ParamSpec::realList(name, std::move(default_value), min_size, max_size, min, max, std::move(unit),
                                  std::move(doc)))) {
    field = values_->realList(name);
  }
}

void requireUniqueNames(const std::vector<ParamSpec>& specs) {
  std::set<std::string> seen;
  for (const auto& s : specs) {
    if (!seen.insert(s.name).second) {
      throw InvalidArgument(fmt::format("parameter \"{}\" is declared twice", s.name));
    }
  }
}

}  // namespace morepucks::control
