// SPDX-License-Identifier: GPL-3.0-or-later
// The registry of control functions. Each controller .cpp registers itself with one line:
//
//     MOREPUCKS_REGISTER_CONTROLLER(MyController);
//
// where MyController derives from ControlFunction, has a `static ControllerDescription describe()`,
// declares `using Params = ...;` (a parameters struct, control/param_fields.hpp) and takes
// `const Params&`; its ParamSpecs are generated from that struct. Plugins list theirs in
// MOREPUCKS_CONTROLLER_PLUGIN instead (morepucks/control/plugin.hpp); the loader adds them here,
// tagged with their file.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/param_fields.hpp"
#include "morepucks/control/parameters.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::control {

/// What a control function says of itself (its describe()).
struct ControllerDescription {
  std::string name;     ///< registry key, snake_case
  std::string family;   ///< folder / family ("basic", "consensus", ...)
  std::string summary;  ///< one line
  ViewScope scope = ViewScope::neighbourhood;
  CommandKind output = CommandKind::velocity;  ///< the kind of command step() returns
  /// step() reads ControlInput::proximity. The simulator emulates the eight IR sensors (a ray cast
  /// per sensor against every body and wall within reach) only for the robots whose controller
  /// says so; the others get none (nullopt), as a robot model without IR sensors does.
  bool reads_proximity = false;
};

/// A registered control function: its description and its parameters (generated from its Params).
struct ControllerInfo : ControllerDescription {
  std::vector<ParamSpec> params;
};

using ControllerFactory = std::function<std::unique_ptr<ControlFunction>(const ParamSet&)>;

/// The source of the controllers compiled into MORE-pucks.
inline constexpr const char* kBuiltInSource = "built-in";

/// Thread-safe singleton, in the shared control library so that executables and the plugins they
/// load see the same one. Built-in controllers register during static initialisation.
class ControllerRegistry {
 public:
  static ControllerRegistry& instance();

  /// @throws InvalidArgument on a duplicate or empty name, ParameterError on a bad declared default.
  void add(ControllerInfo info, ControllerFactory factory, const std::string& source = kBuiltInSource);
  /// Adds every controller or, when one is refused (as add() would), none.
  void addAll(std::vector<std::pair<ControllerInfo, ControllerFactory>> controllers, const std::string& source);
  /// kBuiltInSource or the plugin file a controller came from. @throws Error when the name is unknown.
  std::string source(const std::string& name) const;
  /// Whether some controller came from `source`.
  bool hasSource(const std::string& source) const;
  /// nullptr when no such controller exists.
  const ControllerInfo* find(const std::string& name) const;
  std::vector<std::string> names() const;
  std::vector<ControllerInfo> all() const;

  /// Validates parameters against the declaration. @throws ParameterError, Error (unknown name)
  ParamSet resolve(const std::string& name, const std::map<std::string, ParamValue>& given) const;
  /// @throws Error when the name is unknown.
  std::unique_ptr<ControlFunction> create(const std::string& name, const ParamSet& params) const;
  /// Builds the controller and resets it once in `context`, so that what only reset() can check (a
  /// parameter naming geometry that is not declared) fails when the file is read.
  /// @throws what reset() throws (ParameterError), Error when the name is unknown.
  void check(const std::string& name, const ParamSet& params, const ResetContext& context) const;

 private:
  ControllerRegistry() = default;
  struct Entry {
    ControllerInfo info;
    ControllerFactory factory;
    std::string source;
  };
  const Entry& entry(const std::string& name) const;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

/// Whether T declares a typed parameters struct (`using Params = ...;`).
template <class T, class = void>
struct HasTypedParams : std::false_type {};
template <class T>
struct HasTypedParams<T, std::void_t<typename T::Params>> : std::true_type {};

/// T's description with its parameters generated from T::Params, and its factory.
template <class T>
std::pair<ControllerInfo, ControllerFactory> controllerEntry() {
  static_assert(HasTypedParams<T>::value,
                "a controller declares its parameters as `using Params = ...;` (control/param_fields.hpp; "
                "control::NoParams when it has none) and takes `const Params&`");
  return {ControllerInfo{T::describe(), paramSpecs<typename T::Params>()},
          [](const ParamSet& p) -> std::unique_ptr<ControlFunction> {
            return std::make_unique<T>(readParams<typename T::Params>(p));
          }};
}

template <class T>
struct ControllerRegistrar {
  ControllerRegistrar() {
    auto [info, factory] = controllerEntry<T>();
    ControllerRegistry::instance().add(std::move(info), std::move(factory));
  }
};

}  // namespace morepucks::control

#define MOREPUCKS_CONTROLLER_CONCAT_(a, b) a##b
#define MOREPUCKS_CONTROLLER_CONCAT(a, b) MOREPUCKS_CONTROLLER_CONCAT_(a, b)
/// Registers a control function class; one line at namespace scope in its .cpp.
#ifdef MOREPUCKS_BUILDING_PLUGIN
#define MOREPUCKS_REGISTER_CONTROLLER(Class) \
  static_assert(sizeof(Class) == 0, "a plugin lists its controllers in MOREPUCKS_CONTROLLER_PLUGIN(...) instead")
#else
#define MOREPUCKS_REGISTER_CONTROLLER(Class)                                                                         \
  namespace {                                                                                                        \
  const ::morepucks::control::ControllerRegistrar<Class> MOREPUCKS_CONTROLLER_CONCAT(kMorepucksControllerRegistrar_, \
                                                                                     __LINE__){};                    \
  }                                                                                                                  \
  static_assert(true, "")
#endif
