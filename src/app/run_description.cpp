// SPDX-License-Identifier: GPL-3.0-or-later
// Reading a run description as what it is, and seeing a scenario as an experiment on the simulated
// arena or an experiment as a scenario for the simulator (see run_description.hpp).
#include "morepucks/app/run_description.hpp"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

#include "embedded_arena.hpp"

namespace morepucks::app {

namespace fs = std::filesystem;

namespace {

/// ConfigError at robot `index` of the run's file.
[[noreturn]] void failAtRobot(const std::string& file, std::size_t index, const std::string& problem) {
  throw ConfigError(file, fmt::format("/robots/{}", index), problem);
}

/// The simulated camera's view of `arena`: the shipped 640 x 480 camera, its marker colours, and
/// the arena's corners fitted, centred, into the frame less 20 px left and right and 15 px above
/// and below (square pixels; the shipped 2 m x 1.5 m arena's own corners).
vision::VisionConfig simulatedArenaVision(const Arena& arena) {
  vision::VisionConfig v =
      vision::visionConfigFromJson(JsonDocument::parse(kEmbeddedSimArena640, "<sim-arena-640.json>").root());
  const double w_px = v.camera.width_px - 2 * 20.0;
  const double h_px = v.camera.height_px - 2 * 15.0;
  const double px_per_m = std::min(w_px / arena.width_m, h_px / arena.height_m);
  const double x0 = 0.5 * (v.camera.width_px - px_per_m * arena.width_m);
  const double y_bottom = 0.5 * (v.camera.height_px + px_per_m * arena.height_m);  // image y grows downwards
  const double x1 = x0 + px_per_m * arena.width_m;
  const double y_top = y_bottom - px_per_m * arena.height_m;
  v.image_corners_px = {Vec2{x0, y_bottom}, Vec2{x1, y_bottom}, Vec2{x1, y_top}, Vec2{x0, y_top}};
  v.camera.nadir_m = {0.5 * arena.width_m, 0.5 * arena.height_m};
  v.arena = arena;
  return v;
}

/// What a scenario says that the simulated arena does not take (it has its own camera noise and
/// physics): "" when nothing.
std::string arenaIgnores(const nlohmann::json& doc) {
  std::vector<std::string> given;
  for (const char* key : {"noise", "proximity", "stop_when", "dt_s", "log_period_s", "logging"}) {
    if (doc.contains(key)) {
      given.emplace_back(key);
    }
  }
  if (given.empty()) {
    return "";
  }
  return fmt::format("the simulated arena does not use the scenario's {}", fmt::join(given, ", "));
}

/// The scenario's robots as emulated e-pucks wearing the simulated camera's marker colours.
void addArenaRobots(const sim::Scenario& s, const std::vector<vision::RobotVisionConfig>& colours, Experiment& e) {
  e.vision.robots.clear();
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const sim::RobotSpec& spec = s.robots[i];
    if (spec.model.kind != control::ModelKind::epuck) {
      failAtRobot(s.source, i,
                  fmt::format("robot {} is a {} model: the simulated arena shows e-pucks only", spec.id.value,
                              control::toString(spec.model.kind)));
    }
    if (i >= colours.size()) {
      failAtRobot(s.source, i,
                  fmt::format("robot {}: the simulated arena has {} distinct marker colours for {} robots",
                              spec.id.value, colours.size(), s.robots.size()));
    }
    if (spec.active_from_s > 0.0 || spec.active_until_s) {
      failAtRobot(s.source, i,
                  fmt::format("robot {} joins or leaves during the run: an experiment's robots take part from "
                              "its start to its end",
                              spec.id.value));
    }
    vision::RobotVisionConfig colour = colours[i];
    colour.id = spec.id;
    colour.name = spec.name;
    e.vision.robots.push_back(colour);
    ExperimentRobot r;
    r.id = spec.id;
    r.name = spec.name;
    r.port = "emulated";
    r.controller = spec.controller;
    r.params = spec.params;
    r.initial_pose = spec.initial_pose;
    r.model = spec.model;
    e.robots.push_back(std::move(r));
  }
}

}  // namespace

const char* toString(RunKind kind) {
  return kind == RunKind::scenario ? "scenario" : "experiment";
}

RunKind runKindOf(const nlohmann::json& document) {
  return document.is_object() && (document.contains("source") || document.contains("vision")) ? RunKind::experiment
                                                                                              : RunKind::scenario;
}

const std::string& RunDescription::name() const {
  return kind == RunKind::scenario ? scenario->name : experiment->name;
}

RunDescription parseRun(const nlohmann::json& document, const std::string& path, std::optional<std::uint64_t> seed) {
  RunDescription run;
  run.kind = runKindOf(document);
  if (run.kind == RunKind::scenario) {
    run.scenario = sim::parseScenario(document.dump(), path, seed);
    return run;
  }
  run.experiment = parseExperiment(document.dump(), path, fs::path(path).parent_path().string());
  if (seed) {
    run.experiment->simulation.seed = *seed;
  }
  return run;
}

RunDescription loadRun(const std::string& path, std::optional<std::uint64_t> seed) {
  const JsonDocument doc = JsonDocument::loadFile(path);  // reports unreadable files and syntax errors
  return parseRun(doc.root().raw(), path, seed);
}

sim::Scenario asScenario(const RunDescription& run, std::string* note) {
  if (run.kind == RunKind::scenario) {
    return *run.scenario;
  }
  const Experiment& e = *run.experiment;
  if (!(e.duration_s > 0.0)) {
    throw ConfigError(e.source_file, "/duration_s",
                      "the simulator needs a finite duration (the experiment runs until stopped); give --duration");
  }
  sim::Scenario s;
  s.name = e.name;
  s.description = e.description;
  s.source = e.source_file;
  s.arena = e.vision.arena;
  s.geometry = e.geometry;
  s.duration_s = e.duration_s;
  s.control_period_s = std::max(s.dt_s, 1.0 / e.control_rate_hz);
  s.seed = e.simulation.seed;
  s.channel = e.channel;
  s.success = e.success;
  s.safety_filter = e.safety_filter;
  for (std::size_t i = 0; i < e.robots.size(); ++i) {
    const ExperimentRobot& r = e.robots[i];
    if (!r.initial_pose) {
      failAtRobot(
          e.source_file, i,
          fmt::format("robot {} has no \"initial_pose\": the simulator needs to know where it starts", r.id.value));
    }
    sim::RobotSpec spec;
    spec.id = r.id;
    spec.name = r.name;
    spec.initial_pose = *r.initial_pose;
    spec.model = r.model;
    spec.controller = r.controller;
    spec.params = r.params;
    s.robots.push_back(std::move(spec));
  }
  std::sort(s.robots.begin(), s.robots.end(),
            [](const sim::RobotSpec& a, const sim::RobotSpec& b) { return a.id < b.id; });
  s.document = experimentToJson(e);  // scenario.json: this experiment, whole, readable anywhere
  if (note != nullptr) {
    *note = fmt::format(
        "experiment \"{}\" runs in the simulator: its source, vision, ports, widgets, recording and arena safety "
        "settings are not used",
        e.name);
  }
  return s;
}

Experiment asExperiment(const RunDescription& run, std::string* note) {
  if (run.kind == RunKind::experiment) {
    return *run.experiment;
  }
  const sim::Scenario& s = *run.scenario;
  Experiment e;
  e.name = s.name;
  e.description = s.description;
  e.source_file = s.source;
  e.source = SourceKind::simulated;
  e.vision = simulatedArenaVision(s.arena);
  const std::vector<vision::RobotVisionConfig> colours = e.vision.robots;
  e.geometry = s.geometry;
  e.control_rate_hz = 1.0 / s.control_period_s;
  e.channel = s.channel;
  e.duration_s = s.duration_s;
  e.simulation.seed = s.seed;
  e.success = s.success;
  e.safety_filter = s.safety_filter;  // the scenario's, off unless it says
  e.simulation.collisions = s.collisions;
  if (s.document.contains("plugins")) {
    e.plugins = s.document.at("plugins").get<std::vector<std::string>>();
  }
  addArenaRobots(s, colours, e);
  if (note != nullptr) {
    *note = arenaIgnores(s.document);
  }
  return e;
}

}  // namespace morepucks::app
