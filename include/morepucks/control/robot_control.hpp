// SPDX-License-Identifier: GPL-3.0-or-later
// One robot's control, as both closed loops (the simulator and the experiment control loop) run it:
// its control function, its safety filter, the one velocity estimator and its model's command adapter. A control tick
// is: observe() the measured pose (-> velocity estimate, shared with the others through the channel),
// then step() with what the robot perceives and its inbox (-> command, actuation, outbox,
// diagnostics). Faults (a throw, a non-finite command or message, a command the model refuses) stop
// this robot only.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "morepucks/control/command_adapter.hpp"
#include "morepucks/control/control_step.hpp"
#include "morepucks/control/controller.hpp"
#include "morepucks/control/parameters.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/control/safety_filter.hpp"
#include "morepucks/control/velocity_estimator.hpp"

namespace morepucks::control {

struct ControlResult {
  StepOutcome step;     ///< command (filtered), outbox, diagnostics, fault (StepFault::refused_command included)
  Actuation actuation;  ///< what the body gets: stop on a fault
  std::optional<FilterOutcome> filter;  ///< what the safety filter did (enabled filters only)
  /// The filter found no command meeting every constraint, and the step before had found one: the
  /// loops log one safety_filter_infeasible event per such episode.
  bool filter_infeasible_began = false;
};

class RobotControl {
 public:
  /// Builds the registered controller `controller` with `params`. @throws Error when unknown.
  RobotControl(std::string controller, const ParamSet& params, const ModelConfig& model,
               const SafetyFilterConfig& filter = {});

  /// Resets the control function and the adapter (the estimator keeps what it observed).
  void reset(const ResetContext& context);
  /// Feeds the pose measured at this control tick; returns the velocity estimate.
  Twist2D observe(Timestamp stamp, const Pose2D& measured) { return estimator_.update(stamp, measured); }
  /// The robot was not seen at this tick: the next estimate starts afresh.
  void lostSight() { estimator_.reset(); }
  /// Runs the control function on `input` (its model, look-ahead and point velocity are filled in
  /// here), passes its command through the safety filter (when enabled: diagnostics
  /// safety_filter_active, safety_filter_deviation_m_s, safety_filter_infeasible) and adapts it.
  ControlResult step(ControlInput input);
  /// The robot was stopped from outside (safety gate, halt): the adapter's virtual velocity is cleared.
  void stopped() { adapter_.reset(); }

  const std::string& controller() const { return controller_; }
  ViewScope scope() const { return scope_; }
  /// Its control function reads the IR readings (ControllerDescription::reads_proximity).
  bool readsProximity() const { return reads_proximity_; }
  const ModelConfig& model() const { return adapter_.model(); }
  const VelocityEstimator& estimator() const { return estimator_; }

 private:
  std::string controller_;
  std::unique_ptr<ControlFunction> function_;
  ViewScope scope_ = ViewScope::neighbourhood;
  bool reads_proximity_ = false;
  SafetyFilter filter_;
  bool infeasible_ = false;  // the last filtered step was infeasible
  CommandAdapter adapter_;
  VelocityEstimator estimator_;
};

}  // namespace morepucks::control
