// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the experiment loader (app::parseExperiment): any bytes either parse into an
// experiment or fail with a morepucks::Error naming the field. Relative paths resolve against the
// shipped config/experiments folder, so seeds that name the shipped vision configs load them.
#include <cstdint>
#include <string>

#include "morepucks/app/experiment.hpp"

#include "fuzz_support.hpp"

#ifndef MOREPUCKS_FUZZ_EXPERIMENT_DIR
#error "MOREPUCKS_FUZZ_EXPERIMENT_DIR must name config/experiments"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    const app::Experiment e =
        app::parseExperiment(fuzz::text(data, size), "fuzz-experiment.json", MOREPUCKS_FUZZ_EXPERIMENT_DIR);
    fuzz::check(!e.name.empty());
    // What the GUI and the run folder write must read back.
    (void)app::experimentToJson(e).dump();
  });
  return 0;
}
