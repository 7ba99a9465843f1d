// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

#include "morepucks/app/experiment.hpp"

#include "support/test_support.hpp"

namespace morepucks::app::test {

/// An experiment on the simulated arena (vision config from config/arenas/sim-arena-640.json) with
/// the given robots array (JSON text) and extra top-level fields.
inline Experiment simExperiment(const std::string& robots_json, const std::string& extra = "") {
  const std::string text = R"({"name": "t", "source": {"type": "simulated"}, "vision": ")" +
                           morepucks::test::sourcePath("config/arenas/sim-arena-640.json") + R"(", "robots": )" +
                           robots_json + (extra.empty() ? "" : ", " + extra) + "}";
  return parseExperiment(text, "test.json", "");
}

}  // namespace morepucks::app::test
