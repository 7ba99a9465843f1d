// SPDX-License-Identifier: GPL-3.0-or-later
// The controller plugin loader: dlopen, ABI check, registration into the shared registry.
#include "morepucks/control/plugin_loader.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <fmt/format.h>

#include "morepucks/control/plugin.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::control {

namespace fs = std::filesystem;

PluginError::PluginError(std::string file, const std::string& problem)
    : Error(fmt::format("controller plugin {}: {}", file, problem)), file_(std::move(file)) {}

namespace {

bool hasElfHeader(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {};
  in.read(magic, sizeof magic);
  return in.gcount() == 4 && magic[0] == 0x7f && magic[1] == 'E' && magic[2] == 'L' && magic[3] == 'F';
}

/// Closes the library unless released: a refused plugin leaves nothing behind.
class Library {
 public:
  explicit Library(void* handle) : handle_(handle) {}
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;
  ~Library() {
    if (handle_ != nullptr) {
      ::dlclose(handle_);
    }
  }
  template <class Fn>
  Fn symbol(const char* name) const {
    return reinterpret_cast<Fn>(::dlsym(handle_, name));
  }
  void release() { handle_ = nullptr; }  // registered factories live in the library: never closed

 private:
  void* handle_;
};

std::vector<std::pair<ControllerInfo, ControllerFactory>> callRegistration(const Library& lib,
                                                                           const std::string& file) {
  const auto abi = lib.symbol<MorepucksControllerAbiVersionFn>("morepucks_controller_abi_version");
  const auto reg = lib.symbol<MorepucksRegisterControllersFn>("morepucks_register_controllers");
  if (abi == nullptr || reg == nullptr) {
    throw PluginError(
        file, fmt::format("not a MORE-pucks controller plugin: no {}() entry point (end a source file "
                          "with MOREPUCKS_CONTROLLER_PLUGIN(...))",
                          abi == nullptr ? "morepucks_controller_abi_version" : "morepucks_register_controllers"));
  }
  if (const int version = abi(); version != MOREPUCKS_CONTROLLER_ABI_VERSION) {
    throw PluginError(file, fmt::format("built for controller ABI version {}, this MORE-pucks has version {}; "
                                        "rebuild it against this SDK",
                                        version, MOREPUCKS_CONTROLLER_ABI_VERSION));
  }
  PluginControllers staged;
  try {
    reg(&staged);
  } catch (const std::exception& e) {
    throw PluginError(file, fmt::format("its registration failed: {}", e.what()));
  } catch (...) {
    throw PluginError(file, "its registration failed with a non-standard exception");
  }
  if (staged.entries().empty()) {
    throw PluginError(file, "registers no controller");
  }
  std::vector<std::pair<ControllerInfo, ControllerFactory>> out;
  for (auto& e : staged.entries()) {
    out.emplace_back(std::move(e.info), std::move(e.factory));
  }
  return out;
}

std::mutex& loaderMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

std::vector<std::string> pluginFiles(const std::string& path) {
  // Error codes throughout: a path from a configuration file must fail as a PluginError, never as
  // a std::filesystem exception.
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (!fs::exists(status)) {
    throw PluginError(path, "no such file or folder");
  }
  if (!fs::is_directory(status)) {
    return {path};
  }
  std::vector<std::string> out;
  for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() == ".so" && !it->is_directory(ec)) {
      out.push_back(it->path().string());
    }
  }
  if (ec) {
    throw PluginError(path, fmt::format("cannot list the folder: {}", ec.message()));
  }
  std::sort(out.begin(), out.end());
  return out;
}

LoadedPlugin loadPlugin(const std::string& file, ControllerRegistry& registry) {
  std::error_code ec;
  const fs::path canonical = fs::canonical(file, ec);
  if (ec || !fs::is_regular_file(canonical, ec)) {
    throw PluginError(file, "no such file");
  }
  LoadedPlugin loaded;
  loaded.file = canonical.string();
  std::lock_guard<std::mutex> lock(loaderMutex());
  if (!registry.hasSource(loaded.file)) {
    if (!hasElfHeader(loaded.file)) {
      throw PluginError(loaded.file, "not a shared library (no ELF header)");
    }
    void* handle = ::dlopen(loaded.file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = ::dlerror();
      throw PluginError(loaded.file, fmt::format("cannot be loaded: {}", why != nullptr ? why : "dlopen failed"));
    }
    Library lib(handle);
    auto controllers = callRegistration(lib, loaded.file);
    try {
      registry.addAll(std::move(controllers), loaded.file);
    } catch (const Error& e) {
      throw PluginError(loaded.file, e.what());
    }
    lib.release();
  } else {
    loaded.already_loaded = true;
  }
  for (const auto& name : registry.names()) {
    if (registry.source(name) == loaded.file) {
      loaded.controllers.push_back(name);
    }
  }
  return loaded;
}

LoadedPlugin loadPlugin(const std::string& file) {
  return loadPlugin(file, ControllerRegistry::instance());
}

std::vector<LoadedPlugin> loadPlugins(const std::string& path) {
  std::vector<LoadedPlugin> out;
  for (const auto& file : pluginFiles(path)) {
    out.push_back(loadPlugin(file));
  }
  return out;
}

std::vector<std::string> loadPluginsField(const JsonNode& root, const std::string& base_dir) {
  std::vector<std::string> out;
  const auto field = root.find("plugins");
  if (!field) {
    return out;
  }
  for (const JsonNode& item : field->elements()) {
    fs::path path = item.asString();
    if (path.empty()) {
      item.fail("the path of a plugin file or folder");  // "" would name the file's own folder
    }
    if (path.is_relative()) {
      std::error_code ec;
      path = fs::absolute(base_dir.empty() ? path : fs::path(base_dir) / path, ec).lexically_normal();
    }
    try {
      (void)loadPlugins(path.string());
    } catch (const PluginError& e) {
      item.failWith(e.what());
    }
    out.push_back(path.string());
  }
  return out;
}

}  // namespace morepucks::control
