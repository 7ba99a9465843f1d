// SPDX-License-Identifier: GPL-3.0-or-later
// Typed parameters declared once: a controller's plain parameters struct lists its fields in one
// member function, and that one list yields both the ParamSpec schema (GUI form, JSON validation,
// `controllers --json`) and the typed values read back from a validated ParamSet:
//
//     struct Params {
//       double gain_1_s;
//       std::string shape;
//       void fields(control::ParamFields& f) {
//         f.real(gain_1_s, "gain_1_s", 0.5, 0.0, 50.0, "1/s", "consensus gain k");
//         f.text(shape, "shape", "ring", {"ring", "line"}, "desired shape");
//       }
//     };
//
// A shared group of parameters is a struct of its own whose fields() the outer fields() calls.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "morepucks/control/parameters.hpp"

namespace morepucks::control {

/// The visitor a parameters struct's `void fields(ParamFields&)` declares its fields to. Each call
/// declares one parameter (the arguments of the ParamSpec factory of its kind) and binds it to a
/// member: the member receives the declared default, or the validated value when reading a ParamSet.
class ParamFields {
  template <class T>
  struct NonDeduced {
    using type = T;
  };

 public:
  /// Collects the declarations into `specs`; the fields receive their defaults.
  static ParamFields collecting(std::vector<ParamSpec>& specs);
  /// Reads every field from `values` (already validated against the declarations).
  static ParamFields reading(const ParamSet& values);

  void real(double& field, std::string name, double default_value, double min, double max, std::string unit,
            std::string doc);
  /// Any integer member type; the declared range must fit it.
  template <class Int>
  void integer(Int& field, std::string name, std::int64_t default_value, std::int64_t min, std::int64_t max,
               std::string doc) {
    static_assert(std::is_integral_v<Int> && !std::is_same_v<Int, bool>, "integer() binds an integer member");
    std::int64_t v = default_value;
    integer64(v, std::move(name), default_value, min, max, std::move(doc));
    field = static_cast<Int>(v);
  }
  void boolean(bool& field, std::string name, bool default_value, std::string doc);
  /// Free text, or one of `choices` when they are given.
  void text(std::string& field, std::string name, std::string default_value, std::vector<std::string> choices,
            std::string doc);
  /// A text parameter of fixed choices bound to a member of any comparable type (an enum, a bool, an
  /// optional): each choice names one value.
  template <class Enum>
  void choice(Enum& field, std::string name, const typename NonDeduced<Enum>::type& default_value,
              const std::vector<std::pair<std::string, Enum>>& options, std::string doc) {
    std::vector<std::string> names;
    std::string default_name;
    for (const auto& [n, e] : options) {
      names.push_back(n);
      if (e == default_value) {
        default_name = n;
      }
    }
    std::string chosen;
    text(chosen, std::move(name), default_name, std::move(names), std::move(doc));
    for (const auto& [n, e] : options) {
      if (n == chosen) {
        field = e;
      }
    }
  }
  void realList(std::vector<double>& field, std::string name, std::vector<double> default_value, std::size_t min_size,
                std::size_t max_size, double min, double max, std::string unit, std::string doc);

 private:
  ParamFields(std::vector<ParamSpec>* specs, const ParamSet* values) : specs_(specs), values_(values) {}
  void integer64(std::int64_t& field, std::string name, std::int64_t default_value, std::int64_t min, std::int64_t max,
                 std::string doc);
  /// Records the declaration (collecting) and returns whether the field is to be read from values_.
  bool declare(ParamSpec spec);

  std::vector<ParamSpec>* specs_;
  const ParamSet* values_;
};

/// @throws InvalidArgument naming the first repeated parameter name.
void requireUniqueNames(const std::vector<ParamSpec>& specs);

/// The declarations of a parameters struct `P` (with `void fields(ParamFields&)`), in order.
/// @throws InvalidArgument when two fields share a name (a shared group clashing with a field).
template <class P>
std::vector<ParamSpec> paramSpecs() {
  std::vector<ParamSpec> specs;
  P p{};
  auto f = ParamFields::collecting(specs);
  p.fields(f);
  requireUniqueNames(specs);
  return specs;
}

/// `P` with every field at its declared default.
template <class P>
P defaultParams() {
  std::vector<ParamSpec> specs;
  P p{};
  auto f = ParamFields::collecting(specs);
  p.fields(f);
  return p;
}

/// `P` filled from a ParamSet resolved against paramSpecs<P>().
/// @throws ParameterError when a declared name is missing from `values`.
template <class P>
P readParams(const ParamSet& values) {
  P p{};
  auto f = ParamFields::reading(values);
  p.fields(f);
  return p;
}

/// The parameters struct of a controller without parameters.
struct NoParams {
  void fields(ParamFields& /*f*/) {}
};

}  // namespace morepucks::control
