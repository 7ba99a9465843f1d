// SPDX-License-Identifier: GPL-3.0-or-later
// The controller plugin ABI: what a controller shared library built against the installed SDK
// exports, and the version the loader checks before it runs any of the plugin's code.
//
// A plugin ends one of its .cpp files with
//
//     MOREPUCKS_CONTROLLER_PLUGIN(MyController, MyOtherController);
//
// which defines the two `extern "C"` entry points the loader looks up:
//
//     int  morepucks_controller_abi_version(void);   // must equal the host's ABI version
//     void morepucks_register_controllers(morepucks::control::PluginControllers* out);
//
// The loader (morepucks/control/plugin_loader.hpp) checks the version, calls the registration,
// then adds the controllers to the host's registry, all or none.
#pragma once

#include <utility>
#include <vector>

#include "morepucks/control/registry.hpp"

/// The controller ABI version. A plugin is loaded only when it was built with the same number.
/// Bump it in any change to an installed header (morepucks/control, morepucks/model) that changes a
/// type's layout, a virtual function, an inline function's behaviour or an exported signature: a
/// plugin built against the old headers would then misbehave instead of being refused. Comments,
/// new free functions and new headers do not need a bump. (docs/architecture.md, "Controller plugins")
#define MOREPUCKS_CONTROLLER_ABI_VERSION 5

namespace morepucks::control {

/// The controllers a plugin hands the loader, not yet registered.
class PluginControllers {
 public:
  struct Entry {
    ControllerInfo info;
    ControllerFactory factory;
  };

  void add(ControllerInfo info, ControllerFactory factory) {
    entries_.push_back({std::move(info), std::move(factory)});
  }
  /// Adds a class with a `static ControllerDescription describe()`, a `Params` struct and a
  /// constructor taking `const Params&`.
  template <class T>
  void add() {
    auto [info, factory] = controllerEntry<T>();
    add(std::move(info), std::move(factory));
  }
  template <class... Ts>
  void addAll() {
    (add<Ts>(), ...);
  }
  std::vector<Entry>& entries() { return entries_; }

 private:
  std::vector<Entry> entries_;
};

}  // namespace morepucks::control

extern "C" {
using MorepucksControllerAbiVersionFn = int (*)();
using MorepucksRegisterControllersFn = void (*)(morepucks::control::PluginControllers*);
}

#define MOREPUCKS_PLUGIN_EXPORT_ extern "C" __attribute__((visibility("default")))
/// Defines the plugin's entry points; list every controller class of the plugin once.
#define MOREPUCKS_CONTROLLER_PLUGIN(...)                                                                       \
  MOREPUCKS_PLUGIN_EXPORT_ int morepucks_controller_abi_version() {                                            \
    return MOREPUCKS_CONTROLLER_ABI_VERSION;                                                                   \
  }                                                                                                            \
  MOREPUCKS_PLUGIN_EXPORT_ void morepucks_register_controllers(::morepucks::control::PluginControllers* out) { \
    out->addAll<__VA_ARGS__>();                                                                                \
  }                                                                                                            \
  static_assert(true, "")
