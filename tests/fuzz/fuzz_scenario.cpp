// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the scenario loader (sim::parseScenario): any bytes either parse into a
// scenario that the simulator can be built from, or fail with a morepucks::Error naming the field.
// A parsed scenario of up to 64 robots is also built into a Simulator and stepped three times, since a value the parser
// lets through (a huge robot count, a degenerate shape) must fail there with the same error family, not crash.
#include <cstdint>
#include <string>

#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    const sim::Scenario s = sim::parseScenario(fuzz::text(data, size), "fuzz-scenario.json", 7);
    fuzz::check(!s.name.empty());
    if (s.robots.size() <= 64) {  // (a parsed 100 000-robot start is valid and slow, not a finding)
      sim::Simulator sim(s);
      for (int k = 0; k < 3 && !sim.finished(); ++k) {
        sim.step();
      }
    }
  });
  return 0;
}
