// SPDX-License-Identifier: GPL-3.0-or-later
// The typed events of a run (simulated or on the arena): what happened, to which robot, when and
// why. Every layer reports through this one type; log/event_log.hpp writes it to events.csv.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "morepucks/model/types.hpp"

namespace morepucks {

// Every event kind; its name in events.csv (the `kind` column) is the constant's name. Adding a
// kind is one line here.
#define MOREPUCKS_EVENT_KINDS(X) \
  X(started)                     \
  X(stopped)                     \
  X(emergency_stop)              \
  X(capture_failed)              \
  X(vision_reconfigured)         \
  X(camera_settings)             \
  X(link_state)                  \
  X(link_timeout)                \
  X(stop_confirmed)              \
  X(stop_unconfirmed)            \
  X(safety_stop)                 \
  X(safety_clear)                \
  X(halted)                      \
  X(resumed)                     \
  X(manual)                      \
  X(automatic)                   \
  X(robot_added)                 \
  X(robot_removed)               \
  X(robot_joined)                \
  X(join_delayed)                \
  X(robot_left)                  \
  X(controller_changed)          \
  X(controller_error)            \
  X(non_finite_command)          \
  X(non_finite_message)          \
  X(refused_command)             \
  X(message_dropped)             \
  X(safety_filter_infeasible)    \
  X(robot_lost)                  \
  X(robot_reacquired)            \
  X(colour_drift)                \
  X(colour_drift_cleared)        \
  X(wheel_slip)                  \
  X(wheel_slip_cleared)

#define MOREPUCKS_EVENT_KIND_ENUM(name) name,
enum class EventKind { MOREPUCKS_EVENT_KINDS(MOREPUCKS_EVENT_KIND_ENUM) };
#undef MOREPUCKS_EVENT_KIND_ENUM

/// The kind's name in events.csv ("safety_stop").
const char* toString(EventKind kind);
/// The kind named `name` in events.csv; nullopt for a name no kind has.
std::optional<EventKind> eventKindNamed(std::string_view name);

struct Event {
  Event() = default;
  Event(Timestamp at, RobotId who, EventKind what, std::string text, std::string why = {})
      : stamp(at), robot(who), kind(what), message(std::move(text)), reason(std::move(why)) {}

  Timestamp stamp{0};  ///< on the run's clock (simulated time in a simulation)
  RobotId robot;       ///< 0 for the run as a whole
  EventKind kind = EventKind::started;
  std::string message;  ///< one line for people and the log ("robot 2 stopped: stale_pose (...)")
  /// What caused it, for kinds that have a cause (safety_stop: the gate and its detail,
  /// "stale_pose (pose 350 ms old)"); "" otherwise. Not in events.csv: the message says it.
  std::string reason;
};

}  // namespace morepucks
