// SPDX-License-Identifier: GPL-3.0-or-later
// One robot's control tick, shared by the simulator and the experiment loop (see robot_control.hpp).
#include "morepucks/control/robot_control.hpp"

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"

namespace morepucks::control {

RobotControl::RobotControl(std::string controller, const ParamSet& params, const ModelConfig& model,
                           const SafetyFilterConfig& filter)
    : controller_(std::move(controller)), filter_(filter, model), adapter_(model) {
  const auto& registry = ControllerRegistry::instance();
  function_ = registry.create(controller_, params);
  const ControllerInfo* info = registry.find(controller_);
  scope_ = info->scope;
  reads_proximity_ = info->reads_proximity;
}

void RobotControl::reset(const ResetContext& context) {
  function_->reset(context);
  adapter_.reset();
  infeasible_ = false;
}

ControlResult RobotControl::step(ControlInput input) {
  const ModelConfig& model = adapter_.model();
  input.model = &model;
  input.lookahead_m = model.controlledPointOffset_m();
  input.point_velocity = estimator_.pointVelocity(input.lookahead_m);
  ControlResult r;
  r.step = runControlStep(*function_, input, controller_);
  if (r.step.fault != StepFault::none) {
    adapter_.reset();
    return r;
  }
  if (filter_.config().enabled) {
    const FilterOutcome f = filter_.apply(r.step.output.command, input);
    r.step.output.command = f.command;
    r.step.output.diagnostics.push_back({"safety_filter_active", f.active ? 1.0 : 0.0});
    r.step.output.diagnostics.push_back({"safety_filter_deviation_m_s", f.deviation_m_s});
    r.step.output.diagnostics.push_back({"safety_filter_infeasible", f.infeasible ? 1.0 : 0.0});
    r.filter_infeasible_began = f.infeasible && !infeasible_;
    infeasible_ = f.infeasible;
    r.filter = f;
  }
  const Adapted adapted = adapter_.adapt(r.step.output.command, input.pose, input.dt_s);
  if (adapted.refused) {
    r.step.fault = StepFault::refused_command;
    r.step.detail = fmt::format("controller \"{}\" returned {}", controller_, adapted.reason);
    r.step.output.command = Command::stop();
    r.step.output.outbox.clear();
    r.step.dropped_messages.clear();
    adapter_.reset();
    return r;
  }
  r.actuation = adapted.actuation;
  return r;
}

}  // namespace morepucks::control
