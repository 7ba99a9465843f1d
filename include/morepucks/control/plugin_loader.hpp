// SPDX-License-Identifier: GPL-3.0-or-later
// Loads controller plugins (shared libraries built with morepucks_add_controller) into the registry,
// only from files and folders named explicitly: never the working directory or a search path.
#pragma once

#include <string>
#include <vector>

#include "morepucks/model/error.hpp"

namespace morepucks {
class JsonNode;
}

namespace morepucks::control {

class ControllerRegistry;

/// A plugin was refused; the message is one line naming the file.
class PluginError : public Error {
 public:
  PluginError(std::string file, const std::string& problem);
  const std::string& file() const noexcept { return file_; }

 private:
  std::string file_;
};

struct LoadedPlugin {
  std::string file;                      ///< canonical path: the registry's source of its controllers
  std::vector<std::string> controllers;  ///< the names it registered, sorted
  bool already_loaded = false;           ///< loaded earlier in this process (nothing was done)
};

/// The plugin files `path` names: itself when it is a file, else every `*.so` in the folder, sorted.
/// @throws PluginError when the path does not exist.
std::vector<std::string> pluginFiles(const std::string& path);

/// Loads one plugin: checks its ABI version, calls its registration and adds its controllers to
/// `registry`, all or none. Loading a file twice is a no-op. Thread-safe.
/// @throws PluginError (not a shared library, no entry point, another ABI version, the registration
/// threw, a controller name already registered, a bad declared default).
LoadedPlugin loadPlugin(const std::string& file, ControllerRegistry& registry);
LoadedPlugin loadPlugin(const std::string& file);

/// Loads every plugin of pluginFiles(path) into the shared registry. @throws PluginError
std::vector<LoadedPlugin> loadPlugins(const std::string& path);

/// Loads the optional "plugins" array of a configuration document (`root` is its top-level object):
/// paths of plugin files or folders, relative to `base_dir`. Returns them made absolute (to record
/// the document so it reads back from anywhere). @throws ConfigError naming the element.
std::vector<std::string> loadPluginsField(const JsonNode& root, const std::string& base_dir);

}  // namespace morepucks::control
