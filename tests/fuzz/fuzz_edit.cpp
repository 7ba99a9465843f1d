// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for `edit`'s argument syntax (app::applyEdit): each input line is "c ARG",
// "p ARG" or "w ARG" (--controller ID=NAME, --param ID:NAME=VALUE, --widgets ID=LIST) applied to
// the shipped sim-rendezvous experiment and to the shipped rendezvous scenario. Any line either
// applies or fails with a morepucks::Error; the experiment edited still writes and reads back.
#include <cstdint>
#include <sstream>
#include <string>

#include "morepucks/app/edit_syntax.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/model/json_reader.hpp"

#include "fuzz_support.hpp"

#ifndef MOREPUCKS_FUZZ_EXPERIMENT_DIR
#error "MOREPUCKS_FUZZ_EXPERIMENT_DIR must name config/experiments"
#endif
#ifndef MOREPUCKS_FUZZ_SCENARIO_DIR
#error "MOREPUCKS_FUZZ_SCENARIO_DIR must name config/scenarios"
#endif

namespace {

const morepucks::app::Experiment& experiment() {
  static const auto e = morepucks::app::loadExperiment(MOREPUCKS_FUZZ_EXPERIMENT_DIR "/sim-rendezvous.json");
  return e;
}

const nlohmann::json& scenario() {
  static const auto s = morepucks::JsonDocument::loadFile(MOREPUCKS_FUZZ_SCENARIO_DIR "/rendezvous.json").root().raw();
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  app::ExperimentEditor editor(experiment());
  app::ScenarioEditor scenario_editor(scenario(), "rendezvous.json");
  std::istringstream in(fuzz::text(data, size));
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[1] != ' ') continue;
    app::EditOption option = app::EditOption::controller;
    if (line[0] == 'p') option = app::EditOption::param;
    if (line[0] == 'w') option = app::EditOption::widgets;
    const std::string arg = line.substr(2);
    fuzz::expectOnlyProjectErrors([&] { app::applyEdit(editor, option, arg); });
    fuzz::expectOnlyProjectErrors([&] { app::applyEdit(scenario_editor, option, arg); });
  }
  const std::string written = app::experimentToJson(editor.experiment()).dump();
  fuzz::expectOnlyProjectErrors(
      [&] { (void)app::parseExperiment(written, "fuzz-edited.json", MOREPUCKS_FUZZ_EXPERIMENT_DIR); });
  return 0;
}
