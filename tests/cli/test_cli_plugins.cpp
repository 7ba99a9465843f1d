// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli with controller plugins: --plugins, the scenario "plugins" field, controllers --json
// and --check, the refusals, and a plugin controller under the framework's safety gate.
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace morepucks {
namespace {

namespace fs = std::filesystem;

std::string cli() {
  return test::binaryPath("morepucks-cli");
}
std::string pluginDir(const std::string& folder) {
  return fs::canonical(std::string(MOREPUCKS_TEST_PLUGIN_DIR) + "/" + folder).string();
}

std::size_t lineCount(const std::string& text) {
  std::istringstream in(text);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) {
    ++n;
  }
  return n;
}

/// A 3-robot scenario running `controller`, its plugins named relative to the file.
std::string scenarioText(const std::string& controller, const std::string& plugins) {
  return R"({"name": "plugin-run", "duration_s": 1.0, "dt_s": 0.002, "seed": 2, "plugins": )" + plugins +
         R"(, "defaults": {"controller": {"name": ")" + controller +
         R"("}}, "random_start": {"count": 3, "min_separation_m": 0.2, "margin_m": 0.2}})";
}

TEST(CliPlugins, ControllersJsonGivesSourceAndAbiVersion) {
  // runCommand adds 2>&1: the subshell keeps the log line (stderr) out of the JSON.
  const auto r = test::runCommand("(" + cli() + " controllers --json --plugins " + pluginDir("good") + " 2>/dev/null)");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_TRUE(j.is_array());
  std::map<std::string, std::string> source;
  for (const auto& c : j) {
    source[c.at("name")] = c.at("source");
    EXPECT_EQ(c.at("abi_version"), j.at(0).at("abi_version"));
    EXPECT_GE(c.at("abi_version").get<int>(), 1);
  }
  EXPECT_EQ(source["stop"], "built-in");
  EXPECT_EQ(source["plugin_drift"], pluginDir("good") + "/good_plugin.so");
  EXPECT_EQ(source["plugin_nan_after_start"], pluginDir("good") + "/nonconforming_plugin.so");
  // Nothing is loaded from anywhere unless named.
  const auto plain = test::runCommand("cd " + pluginDir("good") + " && " + cli() + " controllers --json");
  EXPECT_EQ(plain.output.find("plugin_drift"), std::string::npos);
}

TEST(CliPlugins, ARefusedPluginIsOneLineNamingTheFile) {
  for (const char* name : {"bad_abi_plugin", "clash_plugin", "throwing_plugin", "no_entry_plugin"}) {
    const std::string file = pluginDir("refused") + "/" + name + ".so";
    // Every command loads through the same option; `simulate` once shows it refuses before running.
    const char* command = std::string(name) == "clash_plugin" ? " simulate --no-plot --no-progress --plugins "
                                                              : " controllers --plugins ";
    const auto r = test::runCommand("(" + cli() + command + file + " >/dev/null)");  // stderr only
    EXPECT_EQ(r.exit_code, 1) << name << command;
    EXPECT_EQ(lineCount(r.output), 1U) << r.output;
    EXPECT_NE(r.output.find("controller plugin " + file + ": "), std::string::npos) << r.output;
  }
}

TEST(CliPlugins, CheckRunsTheConformanceSuiteOnAPlugin) {
  const auto good = test::runCommand(cli() + " controllers --check " + pluginDir("good") + "/good_plugin.so");
  EXPECT_EQ(good.exit_code, 0) << good.output;
  EXPECT_NE(good.output.find("plugin_drift: conforms"), std::string::npos) << good.output;
  const auto bad = test::runCommand(cli() + " controllers --check " + pluginDir("good") + "/nonconforming_plugin.so");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("command is not finite"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("1 of the 1 controller(s) of " + pluginDir("good") +
                            "/nonconforming_plugin.so fail the conformance suite"),
            std::string::npos)
      << bad.output;
}

TEST(CliPlugins, APluginControllerRunsUnderTheSafetyGate) {
  test::TempDir dir;
  fs::create_directories(dir.file("scenarios"));
  // The plugins field is relative to the scenario file, not to the working directory.
  const std::string relative = fs::relative(pluginDir("good"), dir.file("scenarios")).string();
  test::writeFile(dir.file("scenarios/nan.json"), scenarioText("plugin_nan_after_start", "[\"" + relative + "\"]"));
  const auto r = test::runCommand("cd / && " + cli() + " simulate --no-plot --no-progress --scenario " +
                                  dir.file("scenarios/nan.json") + " --out " + dir.file("run"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("3 robot(s) were stopped by the framework"), std::string::npos) << r.output;
  const auto metrics = nlohmann::json::parse(test::readFile(dir.file("run/metrics.json")));
  EXPECT_EQ(metrics.at("halted_robots"), 3);
  // The recorded scenario names the plugin folder absolutely, so it runs again from the run folder.
  const auto recorded = nlohmann::json::parse(test::readFile(dir.file("run/scenario.json")));
  EXPECT_EQ(recorded.at("plugins"), nlohmann::json::array({pluginDir("good")}));
  const auto again = test::runCommand(cli() + " simulate --no-plot --no-progress --scenario " +
                                      dir.file("run/scenario.json") + " --out " + dir.file("again"));
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

TEST(CliPlugins, StudyWorkersRunAPluginController) {
  test::TempDir dir;
  test::writeFile(dir.file("drift.json"), scenarioText("plugin_drift", "[]"));
  const std::string study = cli() + " study --no-progress --scenario " + dir.file("drift.json") +
                            " --seeds 2 --set '/duration_s=[0.5,1]' --jobs 2";
  const auto r = test::runCommand(study + " --plugins " + pluginDir("good") + " --out " + dir.file("s"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 runs: 4 done now"), std::string::npos) << r.output;
  const auto without = test::runCommand(study + " --out " + dir.file("t"));
  EXPECT_EQ(without.exit_code, 1) << without.output;
  EXPECT_NE(without.output.find("/defaults/controller/name"), std::string::npos) << without.output;
}

TEST(CliPlugins, EveryCommandThatRunsControllersTakesPlugins) {
  for (const char* sub : {"controllers", "simulate", "study", "run", "replay"}) {
    const auto r = test::runCommand(cli() + " " + sub + " --help");
    EXPECT_NE(r.output.find("--plugins"), std::string::npos) << sub;
  }
}

}  // namespace
}  // namespace morepucks
