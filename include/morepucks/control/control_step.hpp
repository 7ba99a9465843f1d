// SPDX-License-Identifier: GPL-3.0-or-later
// One control step of one robot, as the simulator and the experiment control loop both run it:
// the control function is called, whatever it throws is caught, and what it returned is checked
// (a finite command, finite message contents, the message limits). A fault halts that robot only.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/model/event.hpp"

namespace morepucks::control {

enum class StepFault {
  none,
  threw,               ///< the function threw (a std::exception or anything else)
  non_finite_command,  ///< NaN or infinity in the command
  non_finite_message,  ///< NaN or infinity in an outgoing message
  refused_command,     ///< a command kind the robot's model does not accept (set by RobotControl)
};
const char* toString(StepFault fault);
/// The event that reports a fault (`fault` is not none).
EventKind eventKindOf(StepFault fault);

struct StepOutcome {
  ControlOutput output;  ///< on a fault: a stop command, no messages (diagnostics kept when returned)
  StepFault fault = StepFault::none;
  std::string detail;  ///< one line naming the controller and the fault ("" without a fault)
  /// One line per message dropped for breaking a limit (more than kMaxMessagesPerStep messages,
  /// more than kMaxMessageValues numbers); the step itself is not a fault.
  std::vector<std::string> dropped_messages;
};

/// Runs `function` once on `input`. `controller` names it in the fault and drop lines.
StepOutcome runControlStep(ControlFunction& function, const ControlInput& input, std::string_view controller);

}  // namespace morepucks::control
