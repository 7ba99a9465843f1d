// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/control_step.hpp"

#include <cmath>
#include <exception>
#include <string>

#include <fmt/core.h>

namespace morepucks::control {
namespace {

bool allFinite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) {
      return false;
    }
  }
  return true;
}

StepOutcome faulted(StepOutcome o, StepFault fault, std::string detail) {
  o.fault = fault;
  o.detail = std::move(detail);
  o.output.command = Command::stop();
  o.output.outbox.clear();
  o.dropped_messages.clear();
  return o;
}

/// Keeps the messages within the limits; names each one dropped.
void enforceMessageLimits(StepOutcome& o, std::string_view controller) {
  auto& box = o.output.outbox;
  std::vector<OutgoingMessage> kept;
  for (std::size_t k = 0; k < box.size(); ++k) {
    if (k >= kMaxMessagesPerStep) {
      o.dropped_messages.push_back(
          fmt::format("controller \"{}\": message {} (topic {}) dropped: more than {} messages in one step", controller,
                      k, box[k].topic, kMaxMessagesPerStep));
    } else if (box[k].data.size() > kMaxMessageValues) {
      o.dropped_messages.push_back(
          fmt::format("controller \"{}\": message {} (topic {}) dropped: {} numbers, at most {}", controller, k,
                      box[k].topic, box[k].data.size(), kMaxMessageValues));
    } else {
      kept.push_back(std::move(box[k]));
    }
  }
  box = std::move(kept);
}

}  // namespace

const char* toString(StepFault fault) {
  switch (fault) {
    case StepFault::none: return "none";
    case StepFault::threw: return "controller_error";
    case StepFault::non_finite_command: return "non_finite_command";
    case StepFault::non_finite_message: return "non_finite_message";
    case StepFault::refused_command: return "refused_command";
  }
  return "?";
}

EventKind eventKindOf(StepFault fault) {
  switch (fault) {
    case StepFault::none:
    case StepFault::threw: return EventKind::controller_error;
    case StepFault::non_finite_command: return EventKind::non_finite_command;
    case StepFault::non_finite_message: return EventKind::non_finite_message;
    case StepFault::refused_command: return EventKind::refused_command;
  }
  return EventKind::controller_error;
}

StepOutcome runControlStep(ControlFunction& function, const ControlInput& input, std::string_view controller) {
  StepOutcome o;
  try {
    o.output = function.step(input);
  } catch (const std::exception& e) {
    return faulted(std::move(o), StepFault::threw, fmt::format("controller \"{}\" threw: {}", controller, e.what()));
  } catch (...) {
    return faulted(std::move(o), StepFault::threw,
                   fmt::format("controller \"{}\" threw something that is not a std::exception", controller));
  }
  if (!o.output.command.isFinite()) {
    return faulted(std::move(o), StepFault::non_finite_command,
                   fmt::format("controller \"{}\" returned a non-finite command", controller));
  }
  for (std::size_t k = 0; k < o.output.outbox.size(); ++k) {
    if (!allFinite(o.output.outbox[k].data)) {
      // The message first: an argument read from `o` next to std::move(o) may see it moved (lint found it).
      std::string message = fmt::format("controller \"{}\" sent a non-finite number in message {} (topic {})",
                                        controller, k, o.output.outbox[k].topic);
      return faulted(std::move(o), StepFault::non_finite_message, std::move(message));
    }
  }
  enforceMessageLimits(o, controller);
  return o;
}

}  // namespace morepucks::control
