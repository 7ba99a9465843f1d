// SPDX-License-Identifier: GPL-3.0-or-later
// The controller plugin loader (shared registry, ABI check, refusals, the "plugins" field) and the
// conformance suite run on plugin controllers. The plugins are built in tests/control/plugins/.
#include <dlfcn.h>

#include <filesystem>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "morepucks/control/conformance.hpp"
#include "morepucks/control/plugin.hpp"
#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/json_reader.hpp"

#include "support/test_support.hpp"

namespace morepucks::control {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

std::string goodPlugin(const std::string& name) {
  return fs::canonical(std::string(MOREPUCKS_TEST_PLUGIN_DIR) + "/good/" + name + ".so").string();
}
std::string refusedPlugin(const std::string& name) {
  return fs::canonical(std::string(MOREPUCKS_TEST_PLUGIN_DIR) + "/refused/" + name + ".so").string();
}

/// The message of the PluginError loading `file` throws; fails the test when it loads.
std::string refusal(const std::string& file) {
  try {
    (void)loadPlugin(file);
  } catch (const PluginError& e) {
    EXPECT_EQ(e.file(), file);
    return e.what();
  }
  ADD_FAILURE() << file << " was loaded";
  return "";
}

TEST(Plugins, APluginRegistersIntoTheHostsRegistry) {
  auto& registry = ControllerRegistry::instance();
  const std::string file = goodPlugin("good_plugin");
  const LoadedPlugin loaded = loadPlugin(file);
  EXPECT_EQ(loaded.file, file);
  EXPECT_FALSE(loaded.already_loaded);
  EXPECT_THAT(loaded.controllers, ElementsAre("plugin_drift"));
  EXPECT_EQ(registry.source("plugin_drift"), file);
  EXPECT_EQ(registry.source("stop"), kBuiltInSource);

  // The plugin links the shared control library: the registry it sees is this one, not a copy.
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(handle, nullptr) << "the loader did not keep the plugin loaded";
  using AddressFn = const void* (*)();
  const auto address = reinterpret_cast<AddressFn>(::dlsym(handle, "morepucks_test_registry_address"));
  ASSERT_NE(address, nullptr);
  EXPECT_EQ(address(), static_cast<const void*>(&registry));
  ::dlclose(handle);  // the NOLOAD reference only

  // Built through the registry like a built-in, with its declared default and a given value.
  ControlInput in;
  EXPECT_EQ(registry.create("plugin_drift", registry.resolve("plugin_drift", {}))->step(in).command.planar,
            (Vec2{0.05, 0.0}));
  EXPECT_EQ(registry.create("plugin_drift", registry.resolve("plugin_drift", {{"speed_m_s", 0.125}}))
                ->step(in)
                .command.planar,
            (Vec2{0.125, 0.0}));
  MOREPUCKS_EXPECT_THROW_WITH(registry.resolve("plugin_drift", {{"speed_m_s", 0.5}}), ParameterError, "outside");

  const LoadedPlugin again = loadPlugin(std::string(MOREPUCKS_TEST_PLUGIN_DIR) + "/good/../good/good_plugin.so");
  EXPECT_TRUE(again.already_loaded);
  EXPECT_THAT(again.controllers, ElementsAre("plugin_drift"));
}

TEST(Plugins, AFolderLoadsEverySharedLibraryInIt) {
  const test::TempDir dir;
  fs::create_symlink(goodPlugin("nonconforming_plugin"), dir.file("a_nan.so"));
  fs::create_symlink(goodPlugin("good_plugin"), dir.file("b_drift.so"));
  test::writeFile(dir.file("notes.txt"), "not a plugin, not loaded");
  fs::create_directory(dir.file("folder.so"));
  EXPECT_THAT(pluginFiles(dir.path().string()), ElementsAre(dir.file("a_nan.so"), dir.file("b_drift.so")));
  const auto loaded = loadPlugins(dir.path().string());
  ASSERT_EQ(loaded.size(), 2U);
  EXPECT_EQ(loaded[0].file, goodPlugin("nonconforming_plugin"));  // the registry's source: the real file
  EXPECT_THAT(loaded[0].controllers, ElementsAre("plugin_nan_after_start"));
  EXPECT_THAT(loaded[1].controllers, ElementsAre("plugin_drift"));
  EXPECT_EQ(ControllerRegistry::instance().source("plugin_nan_after_start"), goodPlugin("nonconforming_plugin"));
  MOREPUCKS_EXPECT_THROW_WITH((void)loadPlugins(dir.file("missing")), PluginError, "no such file or folder");
}

TEST(Plugins, RefusalsAreOneLineNamingTheFileAndRegisterNothing) {
  auto& registry = ControllerRegistry::instance();
  const auto before = registry.names();
  const test::TempDir dir;
  test::writeFile(dir.file("text.so"), "just text\n");
  const std::string text = fs::canonical(dir.file("text.so")).string();

  const std::vector<std::pair<std::string, std::string>> cases = {
      {refusedPlugin("bad_abi_plugin"),
       fmt::format("built for controller ABI version {}, this MORE-pucks has version {}",
                   MOREPUCKS_CONTROLLER_ABI_VERSION + 1, MOREPUCKS_CONTROLLER_ABI_VERSION)},
      {refusedPlugin("clash_plugin"), "controller \"stop\" registered twice (already registered by built-in)"},
      {refusedPlugin("throwing_plugin"), "its registration failed: plugin configuration is broken"},
      {refusedPlugin("no_entry_plugin"), "no morepucks_controller_abi_version() entry point"},
      {text, "not a shared library"},
  };
  for (const auto& [file, problem] : cases) {
    const std::string message = refusal(file);
    EXPECT_THAT(message, HasSubstr("controller plugin " + file + ": ")) << message;
    EXPECT_THAT(message, HasSubstr(problem));
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    // Refused plugins stay refused (nothing half-registered makes a second attempt pass).
    EXPECT_THROW((void)loadPlugin(file), PluginError);
  }
  EXPECT_EQ(registry.names(), before) << "a refused plugin registered a controller";
  EXPECT_EQ(registry.source("stop"), kBuiltInSource);
  MOREPUCKS_EXPECT_THROW_WITH((void)loadPlugin(dir.file("missing.so")), PluginError, "no such file");
}

TEST(Plugins, ThePluginsFieldIsRelativeToTheFileAndNamesTheElement) {
  const fs::path base = fs::path(MOREPUCKS_TEST_PLUGIN_DIR) / "good";
  const auto doc = JsonDocument::parse(R"({"plugins": ["good_plugin.so", "../good"]})", "scenario.json");
  EXPECT_THAT(loadPluginsField(doc.root(), base.string()),
              ElementsAre((base / "good_plugin.so").string(), (base.parent_path() / "good").string()));
  EXPECT_NE(ControllerRegistry::instance().find("plugin_nan_after_start"), nullptr);
  EXPECT_THAT(loadPluginsField(JsonDocument::parse("{}", "x.json").root(), base.string()), IsEmpty());

  const auto bad = JsonDocument::parse(R"({"plugins": ["good_plugin.so", "../refused/clash_plugin.so"]})", "s.json");
  try {
    (void)loadPluginsField(bad.root(), base.string());
    ADD_FAILURE() << "a clashing plugin was loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), "s.json");
    EXPECT_EQ(e.pointer(), "/plugins/1");
    EXPECT_THAT(e.problem(), HasSubstr("clash_plugin.so: controller \"stop\" registered twice"));
  }
  MOREPUCKS_EXPECT_THROW_WITH((void)loadPluginsField(JsonDocument::parse(R"({"plugins": "x"})", "t.json").root(), ""),
                              ConfigError, "/plugins");
  MOREPUCKS_EXPECT_THROW_WITH(
      (void)loadPluginsField(JsonDocument::parse(R"({"plugins": [""]})", "u.json").root(), base.string()), ConfigError,
      "/plugins/0");
}

TEST(Conformance, PassesAConformingPluginAndReportsABrokenOne) {
  (void)loadPlugins(std::string(MOREPUCKS_TEST_PLUGIN_DIR) + "/good");
  const auto& registry = ControllerRegistry::instance();
  EXPECT_THAT(checkConformance("plugin_drift", registry), IsEmpty());
  const auto problems = checkBehaviour("plugin_nan_after_start", registry);
  ASSERT_FALSE(problems.empty());
  EXPECT_THAT(problems.front(), HasSubstr("step 2, robot 1: command is not finite"));
  EXPECT_THROW((void)checkConformance("no_such_controller", registry), Error);
}

}  // namespace
}  // namespace morepucks::control
