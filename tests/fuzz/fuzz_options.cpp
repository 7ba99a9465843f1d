// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the study option strings, each line of the input tried as all three:
// --seeds (study::parseSeeds: a non-empty run of consecutive seeds), --shard (study::parseShard:
// 1 <= K <= N) and --set (study::parseSet: a pointer and at least one value, then checked against
// and written into a small scenario document, as a study does). Anything else than a
// morepucks::Error escaping is a finding.
#include <cstdint>
#include <sstream>
#include <string>

#include "morepucks/study/study_spec.hpp"

#include "fuzz_support.hpp"

namespace {

const nlohmann::json& scenario() {
  static const nlohmann::json s = nlohmann::json::parse(
      R"({"name": "fuzz", "duration_s": 1, "defaults": {"controller": {"name": "rendezvous", "params": {"gain_1_s": 0.5}}},
          "robots": [{"id": 1, "initial_pose": [0.5, 0.5, 0]}], "simulation": {"dt_s": 0.02}})");
  return s;
}

void tryLine(const std::string& line) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    const auto seeds = study::parseSeeds(line);
    fuzz::check(!seeds.empty() && seeds.size() <= 1000000);
    for (std::size_t k = 1; k < seeds.size(); ++k) fuzz::check(seeds[k] == seeds[k - 1] + 1);
  });
  fuzz::expectOnlyProjectErrors([&] {
    const auto [k, n] = study::parseShard(line);
    fuzz::check(1 <= k && k <= n);
  });
  fuzz::expectOnlyProjectErrors([&] {
    const study::GridAxis axis = study::parseSet(line);
    fuzz::check(!axis.values.empty());
    study::checkAxis(axis, scenario(), "fuzz-scenario.json");
    (void)study::applyPoint(scenario(), {axis}, {axis.values.front()});
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(morepucks::fuzz::text(data, size));
  std::string line;
  while (std::getline(in, line)) tryLine(line);
  return 0;
}
