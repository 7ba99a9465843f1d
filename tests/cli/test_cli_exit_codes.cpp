// SPDX-License-Identifier: GPL-3.0-or-later
// The exit-code contract of every morepucks-cli command (README, "Exit codes"): 0 success, 1 a
// failed run or bad input (a missing or unreadable file included), 2 a usage error, 3 a bug, 4 a
// stop not confirmed, 130 interrupted; and each failure one line naming what and where.
#include <algorithm>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace morepucks {
namespace {

std::string cli() {
  return test::binaryPath("morepucks-cli");
}

struct Case {
  std::string args;     ///< after morepucks-cli
  int code;             ///< the exit code expected
  std::string culprit;  ///< what the one error line must name
};

/// The lines of `text` that report an error (the contract's one line), leaving out log lines.
std::vector<std::string> errorLines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("error") != std::string::npos && line.rfind('[', 0) != 0) {
      out.push_back(line);
    }
  }
  return out;
}

void expectCase(const Case& c) {
  const auto r = test::runCommand(cli() + " " + c.args + " 2>&1");
  EXPECT_EQ(r.exit_code, c.code) << c.args << "\n" << r.output;
  const auto errors = errorLines(r.output);
  ASSERT_EQ(errors.size(), 1U) << c.args << ": one error line expected, got\n" << r.output;
  EXPECT_NE(errors.front().find(c.culprit), std::string::npos)
      << c.args << ": the line names " << c.culprit << ": " << errors.front();
  EXPECT_EQ(errors.front().rfind("morepucks-cli", 0), 0U) << "it says which program: " << errors.front();
}

/// Every command, including the nested ones, as typed.
const std::vector<std::string>& commands() {
  static const std::vector<std::string> all = {
      "controllers", "simulate", "bench sim", "study",  "study merge",        "track", "calibrate",
      "link",        "emulate",  "run",       "replay", "calibrate-odometry", "edit"};
  return all;
}

TEST(ExitCodes, AnUnknownFlagIsAUsageErrorOnEveryCommand) {
  for (const auto& command : commands()) {
    expectCase({command + " --no-such-flag", 2, "--no-such-flag"});
  }
  expectCase({"", 2, "subcommand"});
  expectCase({"no-such-command", 2, "no-such-command"});
}

TEST(ExitCodes, MissingOrMalformedOptionsAreUsageErrors) {
  const std::vector<Case> cases = {
      {"study merge --out x", 2, "dirs"},
      {"track --video v.mp4 --out o.csv", 2, "--config"},
      {"link", 2, "--port"},
      {"run", 2, "--experiment"},
      {"replay", 2, "--poses"},
      {"calibrate-odometry", 2, "--run"},
      {"edit --out x.json", 2, "--experiment"},
      {"simulate --seed abc", 2, "--seed"},
      {"simulate --duration -3", 2, "--duration"},
      {"bench sim --seconds fast", 2, "--seconds"},
      {"study --jobs many", 2, "--jobs"},
      {"link --port /dev/null --baud quick", 2, "--baud"},
      {"emulate --robots two", 2, "--robots"},
      {"run --experiment " + test::sourcePath("config/experiments/sim-rendezvous.json") + " --duration soon", 2,
       "--duration"},
      {"calibrate --frame -1", 2, "--frame"},
      {"calibrate-odometry --run . --window 99", 2, "--window"},
      {"edit --experiment " + test::sourcePath("config/experiments/sim-rendezvous.json") + " --out y --add-robots some",
       2, "--add-robots"},
  };
  for (const auto& c : cases) {
    expectCase(c);
  }
}

TEST(ExitCodes, AMissingOrUnreadableInputFileIsBadInput) {
  test::TempDir dir;
  const std::string none = dir.file("none.json");
  const std::string folder = dir.path().string();
  const std::vector<Case> cases = {
      {"simulate --scenario " + none, 1, none},
      {"simulate --scenario " + folder, 1, "is a folder"},
      {"study --scenario " + none, 1, none},
      {"study --plan " + none, 1, none},
      {"study merge " + dir.file("no-shard") + " --out " + dir.file("m"), 1, "no-shard"},
      {"run --experiment " + none, 1, none},
      {"replay --poses " + dir.file("poses.csv") + " --experiment " + none, 1, "poses.csv"},
      {"calibrate-odometry --run " + dir.file("no-run"), 1, "no-run"},
      {"edit --experiment " + none + " --out " + dir.file("o.json"), 1, none},
      {"calibrate --image " + dir.file("none.png") + " --at 1,1", 1, "none.png"},
      {"controllers --check " + dir.file("none.so"), 1, "none.so"},
      {"track --video " + dir.file("none.mp4") + " --config " + none + " --out " + dir.file("t.csv"), 1, "none"},
      {"link --port " + dir.file("no-port"), 1, "no-port"},
  };
  for (const auto& c : cases) {
    expectCase(c);
  }
}

TEST(ExitCodes, AConfigCutAtARandomByteIsBadInputNamingTheFile) {
  test::TempDir dir;
  const std::string whole = test::readFile(test::sourcePath("config/scenarios/rendezvous.json"));
  std::mt19937 rng(20261225);
  for (int k = 0; k < 5; ++k) {
    const std::size_t at = std::uniform_int_distribution<std::size_t>(1, whole.size() - 2)(rng);
    const std::string path = dir.file("cut" + std::to_string(k) + ".json");
    test::writeFile(path, whole.substr(0, at));
    expectCase({"simulate --no-progress --out " + dir.file("o" + std::to_string(k)) + " --scenario " + path, 1, path});
    EXPECT_FALSE(std::filesystem::exists(dir.file("o" + std::to_string(k) + "/metrics.json"))) << "at byte " << at;
  }
}

TEST(ExitCodes, EditsOfRobotsThatDoNotExistOrMalformedParametersAreBadInput) {
  test::TempDir dir;
  const std::string experiment = test::sourcePath("config/experiments/sim-rendezvous.json");
  const std::string out = " --out " + dir.file("e.json");
  expectCase({"edit --experiment " + experiment + out + " --remove-robot 999", 1, "999"});
  expectCase({"edit --experiment " + experiment + out + " --param 1-gain", 1, "1-gain"});
  expectCase({"edit --experiment " + experiment + out + " --controller 999=stop", 1, "999"});
  // A value that is not UTF-8 (fuzz_edit found it an internal error, exit 3).
  expectCase({"edit --experiment " + experiment + out + " --param '1:gain_1_s=\xff'", 1, "not UTF-8 text"});
  expectCase({"edit --experiment " + experiment + out + " --widgets 1=communication,plots", 1, "plots"});
  EXPECT_FALSE(std::filesystem::exists(dir.file("e.json")));
}

/// A finished three-seed study of the shipped rendezvous in `folder`.
void smallStudy(const std::string& folder) {
  const auto r = test::runCommand(cli() + " study --no-progress --seeds 3 --jobs 1 --scenario " +
                                  test::sourcePath("config/scenarios/rendezvous.json") + " --out " + folder + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

std::vector<std::string> fileLines(const std::string& path) {
  std::vector<std::string> out;
  std::istringstream in(test::readFile(path));
  std::string line;
  while (std::getline(in, line)) {
    out.push_back(line);
  }
  return out;
}

TEST(ExitCodes, MergeRefusesAGarbledMiddleLineAndSkipsACutLastOne) {
  test::TempDir dir;
  smallStudy(dir.file("a"));
  const auto lines = fileLines(dir.file("a/runs.jsonl"));
  ASSERT_EQ(lines.size(), 3U);
  // A garbled middle line: refused with its line number.
  std::filesystem::copy(dir.file("a"), dir.file("g"), std::filesystem::copy_options::recursive);
  test::writeFile(dir.file("g/runs.jsonl"), lines[0] + "\n{\"index\": 1, garbled\n" + lines[2] + "\n");
  expectCase({"study merge " + dir.file("g") + " --out " + dir.file("mg"), 1, "runs.jsonl line 2"});
  EXPECT_FALSE(std::filesystem::exists(dir.file("mg/runs.csv")));
  // A last line cut by a kill, newline or not: skipped with a warning; the merge has the others.
  for (const std::string end : {"\n", ""}) {
    const std::string cut = dir.file("c" + std::to_string(end.size()));
    std::filesystem::copy(dir.file("a"), cut, std::filesystem::copy_options::recursive);
    test::writeFile(cut + "/runs.jsonl", lines[0] + "\n" + lines[1] + "\n" + lines[2].substr(0, 30) + end);
    const auto r = test::runCommand(cli() + " study merge " + cut + " --out " + cut + "-m 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("runs.jsonl line 3: not a whole run record"), std::string::npos) << r.output;
    EXPECT_EQ(fileLines(cut + "-m/runs.jsonl").size(), 2U);
    // --resume runs the cut one again and leaves whole lines only.
    const auto resumed =
        test::runCommand(cli() + " study --no-progress --seeds 3 --jobs 1 --resume --scenario " +
                         test::sourcePath("config/scenarios/rendezvous.json") + " --out " + cut + " 2>&1");
    EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
    EXPECT_NE(resumed.output.find("1 done now, 2 already done"), std::string::npos) << resumed.output;
    const auto after = fileLines(cut + "/runs.jsonl");
    EXPECT_EQ(after.size(), 3U);
    EXPECT_TRUE(std::all_of(after.begin(), after.end(), [](const std::string& l) { return l.back() == '}'; }));
  }
  // A study.json without its study: bad input naming the file.
  std::filesystem::copy(dir.file("a"), dir.file("s"), std::filesystem::copy_options::recursive);
  test::writeFile(dir.file("s/study.json"), "{\"shard\": [1, 2]}\n");
  expectCase({"study merge " + dir.file("s") + " --out " + dir.file("ms"), 1, "study.json"});
}

}  // namespace
}  // namespace morepucks
