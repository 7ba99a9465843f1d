// SPDX-License-Identifier: GPL-3.0-or-later
// The control tick of a run: the control loop behind its lock, the wheel commands to the links,
// the commands.csv and diagnostics.csv records, and the latency from capture to processed,
// commanded and written. Thread-safe.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/latency.hpp"
#include "morepucks/app/recorder.hpp"
#include "morepucks/model/guarded.hpp"
#include "morepucks/sim/group_diagnostics.hpp"

#include "link_pool.hpp"

namespace morepucks::app {

/// The run's clock: every stamp in the logs is time since t0.
struct RunClock {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  Timestamp now() const { return std::chrono::duration_cast<Timestamp>(std::chrono::steady_clock::now() - t0); }
  /// A comm::steadyNow() stamp on this clock.
  Timestamp fromSteady(Timestamp steady) const {
    return steady - std::chrono::duration_cast<Timestamp>(t0.time_since_epoch());
  }
};

class ControlStage {
 public:
  /// diagnostics.csv goes to `dir`.
  ControlStage(const Experiment& experiment, const std::string& dir, const RunClock& clock, Recorder& recorder,
               LinkPool& links);

  /// Runs `f(loop)` under the loop's lock.
  template <class F>
  auto withLoop(F&& f) {
    return loop_.with(std::forward<F>(f));
  }
  template <class F>
  auto withLoop(F&& f) const {
    return loop_.with(std::forward<F>(f));
  }

  /// One control step on `s`, whose frame was captured at `captured` and tracked by `processed`
  /// (run clock): the commands go to the
  /// links and the records; the loop's events are appended to `events`. nullopt when no step was due.
  std::optional<TickResult> step(const WorldSnapshot& s, Timestamp captured, Timestamp processed,
                                 std::vector<Event>& events);
  /// When the last control step ended (0 before the first).
  Timestamp lastTick() const { return Timestamp{last_tick_ns_.load()}; }
  std::uint64_t steps() const { return to_written_.count(); }
  /// Blocks until a control step on a frame taken up after this call has been sent and recorded,
  /// at most until `deadline`; false on timeout (no frames, no step due).
  bool waitForNextStep(std::chrono::steady_clock::time_point deadline) const;
  /// capture_to_processed, capture_to_commanded, capture_to_written (ms).
  void latencies(SampleSummary& processed, SampleSummary& commanded, SampleSummary& written) const;
  /// The group aggregates of metrics.json (control_effort, lambda2_min, diagnostics, ...).
  void addGroupMetrics(nlohmann::json& j) const;
  void flush();

 private:
  /// diagnostics.csv rows and the aggregates of one step (robots the gate let through: a stopped
  /// robot reports nothing and spends no effort).
  void recordDiagnostics(const TickResult& tick);
  /// Announces the control step on the frame numbered `started`.
  void finishStep(std::uint64_t started);

  const RunClock& clock_;
  Recorder& recorder_;
  LinkPool& links_;
  Guarded<ControlLoop> loop_;
  mutable std::mutex diagnostics_mutex_;
  sim::DiagnosticsRecorder diagnostics_;
  LatencyStats to_processed_;
  LatencyStats to_commanded_;
  LatencyStats to_written_;
  std::atomic<Timestamp::rep> last_tick_ns_{0};
  Guarded<std::uint64_t> steps_started_{0};  // frames taken up by step()
  Guarded<std::uint64_t> steps_done_{0};     // the frame number of the last control step sent
};

}  // namespace morepucks::app
