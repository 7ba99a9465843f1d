// SPDX-License-Identifier: GPL-3.0-or-later
// The installed SDK end to end: `cmake --install` to a temporary prefix (then moved: it must run
// from any prefix, without LD_LIBRARY_PATH), the example plugin of docs/templates/plugin built out
// of tree with find_package(MorePucks), loaded with --plugins and run in its scenario.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace morepucks {
namespace {

namespace fs = std::filesystem;

test::CommandResult run(const std::string& command) {
  return test::runCommand("env -u LD_LIBRARY_PATH " + command);
}

TEST(Sdk, AnExamplePluginBuiltOutOfTreeAgainstTheInstalledSdkLoadsAndRuns) {
  const test::TempDir dir;
  const auto installed =
      run("cmake --install " + std::string(MOREPUCKS_BINARY_DIR) + " --prefix " + dir.file("first-prefix"));
  ASSERT_EQ(installed.exit_code, 0) << installed.output;
  fs::rename(dir.file("first-prefix"), dir.file("prefix"));  // nothing may point at where it was installed
  const std::string prefix = dir.file("prefix");
  for (const char* file :
       {"bin/morepucks-cli", "include/morepucks/control/plugin.hpp", "include/morepucks/model/geometry.hpp",
        "lib/cmake/MorePucks/MorePucksConfig.cmake", "share/morepucks/config/experiments/sim-rendezvous.json"}) {
    EXPECT_TRUE(fs::exists(prefix + "/" + file)) << file;
  }

  const std::string example = dir.file("example");
  fs::copy(test::sourcePath("docs/templates/plugin"), example, fs::copy_options::recursive);
  const auto configured = run("cmake -S " + example + " -B " + example + "/build -G Ninja -DCMAKE_BUILD_TYPE=Release" +
                              " -DCMAKE_CXX_COMPILER=" + MOREPUCKS_CXX_COMPILER + " -DCMAKE_PREFIX_PATH=" + prefix +
                              " -DCMAKE_CXX_COMPILER_LAUNCHER=" + MOREPUCKS_CXX_LAUNCHER);
  ASSERT_EQ(configured.exit_code, 0) << configured.output;
  const auto built = run("cmake --build " + example + "/build");
  ASSERT_EQ(built.exit_code, 0) << built.output;
  const std::string plugin = fs::canonical(example + "/build/example_orbit.so").string();

  const std::string cli = prefix + "/bin/morepucks-cli";
  const auto listed = test::runCommand("(env -u LD_LIBRARY_PATH " + cli + " controllers --json --plugins " + example +
                                       "/build 2>/dev/null)");
  ASSERT_EQ(listed.exit_code, 0) << listed.output;
  bool found = false;
  for (const auto& c : nlohmann::json::parse(listed.output)) {
    if (c.at("name") == "example_orbit") {
      found = true;
      EXPECT_EQ(c.at("source"), plugin);
      EXPECT_EQ(c.at("params").size(), 5U);
    }
  }
  EXPECT_TRUE(found) << listed.output;
  const auto checked = run(cli + " controllers --check " + plugin);
  EXPECT_EQ(checked.exit_code, 0) << checked.output;

  // The scenario names the plugin folder relative to itself ("plugins": ["build"]).
  const auto simulated =
      test::runCommand("cd / && env -u LD_LIBRARY_PATH " + cli + " simulate --no-progress --no-plot --scenario " +
                       example + "/scenario.json --out " + dir.file("run"));
  ASSERT_EQ(simulated.exit_code, 0) << simulated.output;
  EXPECT_NE(simulated.output.find("4 robots, 10.0 s simulated"), std::string::npos) << simulated.output;
  EXPECT_EQ(simulated.output.find("stopped by the framework"), std::string::npos) << simulated.output;

#ifdef MOREPUCKS_HAVE_GUI
  const auto gui = run("QT_QPA_PLATFORM=offscreen " + prefix + "/bin/morepucks --help");
  EXPECT_EQ(gui.exit_code, 0) << gui.output;
  EXPECT_NE(gui.output.find("--plugins"), std::string::npos) << gui.output;
#endif
}

}  // namespace
}  // namespace morepucks
