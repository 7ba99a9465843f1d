// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the study plan reader (study::parsePlan, what `study --plan` and the report
// command read): any bytes either give a plan whose every study has a folder name used once, a
// scenario file that exists, seeds and metrics, or fail with a morepucks::Error naming the field.
// Relative scenario paths resolve against the shipped config/studies folder.
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>

#include "morepucks/study/plan.hpp"

#include "fuzz_support.hpp"

#ifndef MOREPUCKS_FUZZ_STUDY_DIR
#error "MOREPUCKS_FUZZ_STUDY_DIR must name config/studies"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    const auto doc = JsonDocument::parse(fuzz::text(data, size), "fuzz-plan.json");
    const study::Plan plan = study::parsePlan(doc, MOREPUCKS_FUZZ_STUDY_DIR);
    std::set<std::string> names;
    for (const auto& s : plan.studies) {
      fuzz::check(!s.name.empty() && names.insert(s.name).second);
      fuzz::check(std::filesystem::exists(s.options.scenario_path));
      fuzz::check(!s.options.seeds.empty() && !s.metrics.empty());
      for (const auto& axis : s.options.grid) fuzz::check(!axis.values.empty());
    }
  });
  return 0;
}
