// SPDX-License-Identifier: GPL-3.0-or-later
// The control tick of a run (see control_stage.hpp).
#include "control_stage.hpp"

#include <algorithm>
#include <filesystem>

namespace morepucks::app {

ControlStage::ControlStage(const Experiment& experiment, const std::string& dir, const RunClock& clock,
                           Recorder& recorder, LinkPool& links)
    : clock_(clock),
      recorder_(recorder),
      links_(links),
      loop_(experiment),
      diagnostics_((std::filesystem::path(dir) / "diagnostics.csv").string(), false) {}

std::optional<TickResult> ControlStage::step(const WorldSnapshot& s, Timestamp captured, Timestamp processed,
                                             std::vector<Event>& events) {
  to_processed_.add(toSeconds(processed - captured) * 1000.0);
  const auto health = links_.health();
  const auto proximity = links_.freshProximity();
  const std::uint64_t started = steps_started_.with([](std::uint64_t& n) { return ++n; });
  std::optional<TickResult> tick = loop_.with([&](ControlLoop& loop) {
    auto t = loop.process(s, health, proximity);
    for (auto& e : loop.takeEvents()) {
      events.push_back(std::move(e));
    }
    return t;
  });
  if (!tick) {
    return tick;  // no control step was due on this frame
  }
  const Timestamp commanded = clock_.now();
  links_.send(*tick);
  recorder_.commands(*tick);
  recordDiagnostics(*tick);
  const Timestamp written = clock_.now();
  to_commanded_.add(toSeconds(commanded - captured) * 1000.0);
  to_written_.add(toSeconds(written - captured) * 1000.0);
  last_tick_ns_.store(written.count());
  finishStep(started);
  return tick;
}

void ControlStage::finishStep(std::uint64_t started) {
  steps_done_.with([started](std::uint64_t& n) { n = std::max(n, started); });
  steps_done_.notify();
}

bool ControlStage::waitForNextStep(std::chrono::steady_clock::time_point deadline) const {
  const std::uint64_t after = steps_started_.with([](const std::uint64_t& n) { return n; });
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return steps_done_.waitFor([after](const std::uint64_t& n) { return n > after; },
                             std::max(left, std::chrono::milliseconds(0)));
}

void ControlStage::recordDiagnostics(const TickResult& tick) {
  std::vector<sim::DiagnosticsRecorder::RobotDiagnostics> reported;
  std::lock_guard<std::mutex> lock(diagnostics_mutex_);
  for (const auto& c : tick.commands) {
    if (c.gate == GateReason::none) {
      reported.emplace_back(c.id, &c.diagnostics);
      diagnostics_.effort(c.command, tick.dt_s);
    }
  }
  sim::GroupGraph group;
  group.lambda2_true = tick.lambda2_true;
  group.components = tick.components;
  diagnostics_.tick(toSeconds(tick.stamp), tick.dt_s, reported, group);
  if (tick.obstacle_clearance_m) {
    diagnostics_.clearance(*tick.obstacle_clearance_m);
  }
}

void ControlStage::latencies(SampleSummary& processed, SampleSummary& commanded, SampleSummary& written) const {
  processed = to_processed_.summarize();
  commanded = to_commanded_.summarize();
  written = to_written_.summarize();
}

void ControlStage::addGroupMetrics(nlohmann::json& j) const {
  std::lock_guard<std::mutex> lock(diagnostics_mutex_);
  diagnostics_.addToMetrics(j);
}

void ControlStage::flush() {
  std::lock_guard<std::mutex> lock(diagnostics_mutex_);
  diagnostics_.flush();
}

}  // namespace morepucks::app
