// SPDX-License-Identifier: GPL-3.0-or-later
// The soak test's driver (tests/soak/soak.sh runs it): the simulated arena of soak-arena.json (16
// emulated e-pucks) for --minutes, with faults injected at intervals scaled from a 30-minute soak —
// a robot's link killed every 2 minutes (the robot then put back), 5 % of replies lost, a 1 s camera
// stall every 5 minutes, one controller that throws once — and every fault checked to be answered
// by its event and a stop of the robots it concerns; then every frame in poses.csv, resident memory
// after the first minute growing by at most 5 MB, and no file-descriptor growth. Writes soak.json
// (the figures) into --out and exits 1 when a check failed, naming it.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/app/experiment.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/control/registry.hpp"

namespace morepucks::soak {

/// Circles like its neighbours, and throws once, at its first step from `at_s` on (a control law's bug).
class ThrowsOnce final : public control::ControlFunction {
 public:
  struct Params {
    double at_s = 48.0;
    void fields(control::ParamFields& f) {
      f.real(at_s, "at_s", 48.0, 0.0, 1.0e6, "s", "from this time of the run it throws, once");
    }
  };
  explicit ThrowsOnce(const Params& p) : at_s_(p.at_s) {}
  static control::ControllerDescription describe() {
    return {"soak_throws_once", "test", "circles; throws once, at its first step from at_s on",
            control::ViewScope::neighbourhood, control::CommandKind::wheel_speeds};
  }
  control::ControlOutput step(const control::ControlInput& input) override {
    if (input.t_s >= at_s_ && !thrown().exchange(true)) {
      throw std::runtime_error("soak: the one injected controller fault");
    }
    return {control::Command::wheels(300.0, 500.0), {}, {}};
  }
  /// Once per process: the controller set again after the fault does not throw again.
  static std::atomic<bool>& thrown() {
    static std::atomic<bool> t{false};
    return t;
  }

 private:
  double at_s_;
};

}  // namespace morepucks::soak
MOREPUCKS_REGISTER_CONTROLLER(morepucks::soak::ThrowsOnce);

namespace morepucks::soak {
namespace {

using Clock = std::chrono::steady_clock;
using app::RuntimeEvent;
using namespace std::chrono_literals;

/// Resident memory of this process (kB) and its open descriptors.
struct Usage {
  double t_s = 0;
  long rss_kb = 0;
  long fds = 0;
};

Usage usageNow(double t_s) {
  Usage u;
  u.t_s = t_s;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) u.rss_kb = std::stol(line.substr(6));
  }
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++u.fds;
  return u;
}

/// The run's recent events, a way to wait for one, and the degraded-link check done as they come
/// (kept whole, the events themselves grew the driver's memory by about 2 KB/s: the soak measures
/// its own process).
class Events {
 public:
  explicit Events(double until_s) : until_(fromSeconds(until_s)) {}
  void add(const RuntimeEvent& e) {
    {
      std::lock_guard<std::mutex> lock(m_);
      recent_.push_back(e);
      if (recent_.size() > kRecent) recent_.pop_front();
      account(e);
    }
    cv_.notify_all();
  }
  /// Whether the gate holds `id` now (its last safety_stop not cleared).
  bool held(RobotId id) const {
    std::lock_guard<std::mutex> lock(m_);
    return heldLocked(id);
  }
  /// Waits up to `deadline` for a recent event after `from` that `match` accepts; its stamp, or -1.
  double waitFor(Timestamp from, const std::function<bool(const RuntimeEvent&)>& match, std::chrono::seconds deadline) {
    std::unique_lock<std::mutex> lock(m_);
    double found = -1.0;
    cv_.wait_for(lock, deadline, [&] {
      for (const auto& e : recent_) {
        if (e.stamp >= from && match(e)) {
          found = toSeconds(e.stamp);
          return true;
        }
      }
      return false;
    });
    return found;
  }
  /// Every "link degraded" while the robots drove, and those not answered within a second by the
  /// robot's stop (its own, or the watchdog's of every robot: robot 0) nor found it held.
  std::pair<std::size_t, std::size_t> degraded() const {
    std::lock_guard<std::mutex> lock(m_);
    return {degraded_, unanswered_ + pending_.size()};
  }

 private:
  static constexpr std::size_t kRecent = 4096;

  bool heldLocked(RobotId id) const {
    const auto it = held_.find(id);
    return it != held_.end() && it->second;
  }

  void account(const RuntimeEvent& e) {
    if (e.stamp > until_) return;  // the run ends: its stop answers what comes now
    // A degraded link waiting more than a second for its stop was not answered.
    while (!pending_.empty() && e.stamp > pending_.front().second + fromSeconds(1.0)) {
      ++unanswered_;
      pending_.pop_front();
    }
    if (e.kind == EventKind::started) driving_ = true;
    if (e.kind == EventKind::halted) driving_ = false;
    if (e.kind == EventKind::safety_stop) {
      held_[e.robot] = true;
      pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                    [&](const auto& p) { return e.robot == RobotId{0} || p.first == e.robot; }),
                     pending_.end());
    }
    if (e.kind == EventKind::safety_clear || e.kind == EventKind::robot_removed) held_[e.robot] = false;
    if (driving_ && e.kind == EventKind::link_state && contains(e.message, "degraded")) {
      ++degraded_;
      if (!heldLocked(e.robot) && !heldLocked(RobotId{0})) pending_.emplace_back(e.robot, e.stamp);
    }
  }

  static bool contains(const std::string& text, const char* part) { return text.find(part) != std::string::npos; }

  mutable std::mutex m_;
  std::condition_variable cv_;
  Timestamp until_;
  std::deque<RuntimeEvent> recent_;
  std::map<RobotId, bool> held_;  // robot 0: every robot, by the watchdog
  bool driving_ = false;
  std::deque<std::pair<RobotId, Timestamp>> pending_;
  std::size_t degraded_ = 0;
  std::size_t unanswered_ = 0;
};

bool contains(const std::string& text, const char* part) {
  return text.find(part) != std::string::npos;
}

/// Polls `ok` every 10 ms for up to `deadline` (a state that follows an event, not a guess).
bool within(std::chrono::milliseconds deadline, const std::function<bool()>& ok) {
  const auto end = Clock::now() + deadline;
  while (!ok()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

struct Plan {
  double duration_s = 0;
  double kill_every_s = 0;
  double stall_every_s = 0;
  double stall_s = 1.0;
  double throw_at_s = 0;
};

Plan planFor(double minutes) {
  const double scale = minutes / 30.0;
  Plan p;
  p.duration_s = minutes * 60.0;
  p.kill_every_s = 120.0 * scale;
  p.stall_every_s = 300.0 * scale;
  p.throw_at_s = 0.4 * p.duration_s;
  return p;
}

struct Soak {  // NOLINT(bugprone-exception-escape): its implicit members allocate; only std::bad_alloc escapes
  std::vector<std::string> failures;
  nlohmann::json figures;
  void fail(const std::string& what) {
    failures.push_back(what);
    std::fprintf(stderr, "soak: FAILED: %s\n", what.c_str());
  }
};

/// Kills robot `id`'s link, checks its event (the link disconnected) and its stop (the gate holds
/// it), and puts a fresh robot back in its place.
void killAndRestore(app::Runtime& rt, Events& events, const app::ExperimentRobot& spec, Soak& soak,
                    nlohmann::json& log) {
  const Timestamp at = fromSeconds(rt.elapsedSeconds());
  rt.killSimulatedRobot(spec.id);
  const double noticed = events.waitFor(
      at,
      [&](const RuntimeEvent& e) {
        return e.robot == spec.id && e.kind == EventKind::link_state && contains(e.message, "disconnected");
      },
      10s);
  const bool held = noticed >= 0 && within(2000ms, [&] { return events.held(spec.id); });
  log.push_back({{"robot", spec.id.value}, {"killed_at_s", toSeconds(at)}, {"noticed_at_s", noticed}, {"held", held}});
  if (noticed < 0) {
    soak.fail(fmt::format("robot {}: its link was killed at {:.1f} s and no link_state \"disconnected\" followed",
                          spec.id.value, toSeconds(at)));
  } else if (!held) {
    soak.fail(fmt::format("robot {}: its link was killed at {:.1f} s and the gate did not hold it", spec.id.value,
                          toSeconds(at)));
  }
  app::ExperimentRobot back = spec;
  if (const auto snap = rt.latestSnapshot()) {
    for (const auto& r : snap->robots) {
      if (r.id == spec.id && r.hasPose()) back.initial_pose = r.pose;
    }
  }
  rt.removeRobot(spec.id);
  rt.addRobot(back);
}

/// Waits for the stall's watchdog stop, then every robot's wheels at zero.
void checkStall(app::Runtime& rt, Events& events, double from_s, Soak& soak, nlohmann::json& log) {
  const double tripped = events.waitFor(
      fromSeconds(from_s),
      [](const RuntimeEvent& e) { return e.kind == EventKind::safety_stop && e.reason == "no_control_step"; }, 5s);
  bool still = tripped >= 0 && within(900ms, [&] {
                 for (const auto& [id, wheels] : rt.simulatedWheelCommands()) {
                   if (wheels.first != 0 || wheels.second != 0) return false;
                 }
                 return true;
               });
  log.push_back({{"from_s", from_s}, {"tripped_at_s", tripped}, {"all_wheels_zero", still}});
  if (tripped < 0) soak.fail(fmt::format("camera stall at {:.1f} s: no no_control_step stop", from_s));
  if (tripped >= 0 && !still) soak.fail(fmt::format("camera stall at {:.1f} s: a robot kept driving", from_s));
}

/// Every frame index from the first to the last is in poses.csv; returns how many frames.
std::size_t checkFrames(const std::string& poses, Soak& soak) {
  std::ifstream in(poses);
  std::string line;
  std::getline(in, line);
  std::set<long> frames;
  while (std::getline(in, line)) {
    frames.insert(std::stol(line.substr(0, line.find(','))));
  }
  if (frames.empty()) {
    soak.fail(poses + ": no frame");
    return 0;
  }
  const auto span = static_cast<std::size_t>(*frames.rbegin() - *frames.begin() + 1);
  if (span != frames.size()) {
    soak.fail(fmt::format("{}: {} of the {} frames from {} to {} are missing", poses, span - frames.size(), span,
                          *frames.begin(), *frames.rbegin()));
  }
  return frames.size();
}

void checkUsage(const std::vector<Usage>& samples, const std::vector<Usage>& quiet, Soak& soak) {
  const auto after = std::find_if(samples.begin(), samples.end(), [](const Usage& u) { return u.t_s >= 60.0; });
  if (after == samples.end()) {
    soak.fail("the run was shorter than a minute: no memory figure after it");
    return;
  }
  long most = after->rss_kb;
  for (auto it = after; it != samples.end(); ++it) most = std::max(most, it->rss_kb);
  soak.figures["rss_kb_at_60_s"] = after->rss_kb;
  soak.figures["rss_kb_max_after_60_s"] = most;
  soak.figures["rss_kb_end"] = samples.back().rss_kb;
  soak.figures["rss_kb_every_30_s"] = nlohmann::json::array();
  double next_s = 0.0;
  for (const auto& u : samples) {
    if (u.t_s >= next_s) {
      soak.figures["rss_kb_every_30_s"].push_back(u.rss_kb);
      next_s += 30.0;
    }
  }
  soak.figures["rss_growth_kb"] = most - after->rss_kb;
  if (most - after->rss_kb > 5 * 1024) {
    soak.fail(fmt::format("resident memory grew by {} kB after the first minute (at most 5120)", most - after->rss_kb));
  }
  // Descriptors counted when every robot is connected (just before each kill) after the first minute.
  std::vector<Usage> steady;
  std::copy_if(quiet.begin(), quiet.end(), std::back_inserter(steady), [](const Usage& u) { return u.t_s >= 60.0; });
  soak.figures["fds_steady"] = nlohmann::json::array();
  for (const auto& u : steady) soak.figures["fds_steady"].push_back(u.fds);
  if (steady.size() >= 2 && steady.back().fds > steady.front().fds) {
    soak.fail(fmt::format("open descriptors grew from {} to {}", steady.front().fds, steady.back().fds));
  }
}

int run(double minutes, const std::string& experiment_path, const std::string& out) {
  app::Experiment e = app::loadExperiment(experiment_path);
  const Plan plan = planFor(minutes);
  e.duration_s = plan.duration_s;
  e.simulation.reply_loss_probability = 0.05;
  for (double t = plan.stall_every_s; t < plan.duration_s - 2.0; t += plan.stall_every_s) {
    e.simulation.camera_stalls.push_back({t, plan.stall_s});
  }
  const RobotId thrower{16};
  for (auto& r : e.robots) {
    if (r.id == thrower) {
      r.params = control::ControllerRegistry::instance().resolve("soak_throws_once",
                                                                 {{"at_s", control::ParamValue{plan.throw_at_s}}});
    }
  }
  std::filesystem::create_directories(out);
  Soak soak;
  Events events(plan.duration_s - 1.0);
  app::Runtime rt(e, (std::filesystem::path(out) / "run").string());
  rt.onEvent([&](const RuntimeEvent& ev) { events.add(ev); });
  rt.start();
  std::vector<Usage> samples;
  std::vector<Usage> quiet;
  nlohmann::json kills = nlohmann::json::array();
  nlohmann::json stalls = nlohmann::json::array();
  std::size_t next_stall = 0;
  double next_kill = plan.kill_every_s;
  int victim = 0;
  bool thrown_checked = false;
  while (!rt.finished() && rt.failure().empty()) {
    const double t = rt.elapsedSeconds();
    samples.push_back(usageNow(t));
    if (next_stall < e.simulation.camera_stalls.size() && t >= e.simulation.camera_stalls[next_stall].t_s - 0.5) {
      checkStall(rt, events, e.simulation.camera_stalls[next_stall].t_s - 0.5, soak, stalls);
      ++next_stall;
    } else if (t >= next_kill && t < plan.duration_s - 5.0) {
      quiet.push_back(usageNow(t));
      killAndRestore(rt, events, e.robots[static_cast<std::size_t>(victim % 15)], soak, kills);
      ++victim;
      next_kill += plan.kill_every_s;
    } else if (!thrown_checked && soak::ThrowsOnce::thrown()) {
      thrown_checked = true;
      const double err = events.waitFor(
          Timestamp{0},
          [&](const RuntimeEvent& ev) {
            return ev.robot == thrower && ev.kind == EventKind::safety_stop && contains(ev.reason, "controller_error");
          },
          5s);
      const bool held = err >= 0 && within(2000ms, [&] {
                          const auto w = rt.simulatedWheelCommands();
                          return w.count(thrower) != 0 && w.at(thrower) == std::pair<int, int>{0, 0};
                        });
      soak.figures["controller_error_at_s"] = err;
      if (err < 0 || !held) soak.fail("the controller that threw: no controller_error stop, or robot 16 kept driving");
      rt.setController(thrower, "soak_throws_once", e.robots.back().params);  // back to work (it threw once)
    }
    std::this_thread::sleep_for(250ms);
  }
  rt.stop();
  if (!rt.failure().empty()) soak.fail("the run failed: " + rt.failure());
  if (!thrown_checked) soak.fail("the controller never threw (the run ended before its step)");
  std::size_t unconfirmed = 0;
  for (const auto& [id, report] : rt.stopReports()) unconfirmed += report.confirmed ? 0 : 1;
  if (unconfirmed > 0) soak.fail(fmt::format("{} robots did not confirm their final stop", unconfirmed));
  const auto [degraded, unanswered] = events.degraded();
  if (degraded == 0) soak.fail("5 % of replies were lost and no link was ever degraded");
  if (unanswered > 0) {
    soak.fail(fmt::format("{} of {} degraded links were not followed by the robot's stop", unanswered, degraded));
  }
  const std::size_t frames = checkFrames((std::filesystem::path(out) / "run" / "poses.csv").string(), soak);
  checkUsage(samples, quiet, soak);
  soak.figures["minutes"] = minutes;
  soak.figures["robots"] = e.robots.size();
  soak.figures["frames"] = frames;
  soak.figures["kills"] = kills;
  soak.figures["stalls"] = stalls;
  soak.figures["links_degraded"] = degraded;
  soak.figures["failures"] = soak.failures;
  std::ofstream(std::filesystem::path(out) / "soak.json") << soak.figures.dump(2) << "\n";
  std::printf("soak: %.1f min, %zu frames, %zu kills, %zu stalls, %zu degraded links, RSS +%ld kB after 1 min: %s\n",
              minutes, frames, kills.size(), stalls.size(), degraded, soak.figures.value("rss_growth_kb", -1L),
              soak.failures.empty() ? "passed" : "FAILED");
  return soak.failures.empty() ? 0 : 1;
}

}  // namespace
}  // namespace morepucks::soak

int main(int argc, char** argv) try {
  CLI::App app{"The soak test's driver (see tests/soak/soak.sh)"};
  double minutes = 30;
  std::string experiment;
  std::string out;
  app.add_option("--minutes", minutes, "How long (the faults' intervals scale with it)")->check(CLI::Range(1.0, 600.0));
  app.add_option("--experiment", experiment, "The soak arena (tests/soak/soak-arena.json)")->required();
  app.add_option("--out", out, "Folder for the run and soak.json")->required();
  CLI11_PARSE(app, argc, argv);
  return morepucks::soak::run(minutes, experiment, out);
} catch (const std::exception& e) {
  std::fprintf(stderr, "soak: %s\n", e.what());
  return 1;
}
