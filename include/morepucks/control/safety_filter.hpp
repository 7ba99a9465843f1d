// SPDX-License-Identifier: GPL-3.0-or-later
// The safety filter of the one control step: safety barrier certificates (Wang, Ames, Egerstedt,
// IEEE T-RO 2017) in their decentralised form. Each robot changes its own command as little as it
// can (least squares) so that, for every neighbour it perceives, h = |p_i - p_j|^2 - D^2 falls no
// faster than -gain h^3 (it takes half of each pair's constraint; the neighbour takes the other
// half), and likewise for the arena walls and obstacles (whole); a robot held to less than a quarter
// of a command that is not small steps to the right along the barrier that binds it most (a
// right-hand rule that turns symmetric deadlocks into roundabouts). Every robot of a run must have
// the same controlled-point offset l (the reader refuses a mix): each robot places its neighbours'
// controlled points with its own. See docs/writing-a-controller.md for what it guarantees and what it does not.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::control {

struct SafetyFilterConfig {
  bool enabled = false;
  double safety_distance_m = 0.10;  ///< D_s, between body centres (on e-pucks, D_s + 2 l between controlled points)
  double gain = 1.0e4;              ///< gamma of the cubic class-K function of h (h in m^2)
  bool walls = true;                ///< keep D_s / 2 (+ l) from the arena walls
  bool obstacles = true;            ///< and from the arena's obstacles
  bool deadlock_resolution = true;  ///< break a symmetric standstill by a right-hand rule
};

/// Reads {"enabled", "safety_distance_m", "gain", "walls", "obstacles", "deadlock_resolution"}
/// over `defaults`. @throws ConfigError
SafetyFilterConfig safetyFilterConfigFromJson(const JsonNode& node, SafetyFilterConfig defaults);
nlohmann::json toJson(const SafetyFilterConfig& config);
/// Whether the filter can keep a robot of this model safe: single integrators and e-pucks (through
/// their controlled point). The second-order models are refused: a velocity barrier does not bound
/// a body that carries momentum.
bool filterSupports(ModelKind kind);

struct FilterOutcome {
  Command command;             ///< the nominal one, or the filtered velocity of the controlled point
  bool active = false;         ///< the command was changed
  double deviation_m_s = 0.0;  ///< |u - u_nominal| of the controlled point
  bool infeasible = false;     ///< no command met every constraint: the least-violating one was taken
  bool deadlock = false;       ///< the right-hand rule was applied
};

/// One robot's filter. Deterministic and stateless between ticks: the outcome depends on the
/// command and the input only.
class SafetyFilter {
 public:
  SafetyFilter(const SafetyFilterConfig& config, const ModelConfig& model);
  const SafetyFilterConfig& config() const { return config_; }
  /// Filters `nominal` for the robot of `input` (its pose, the neighbours it perceives within its
  /// sensing range, the arena). Commands that are not planar velocities on a single integrator or
  /// velocities, unicycle or wheel speeds on an e-puck pass unchanged.
  FilterOutcome apply(const Command& nominal, const ControlInput& input) const;

 private:
  SafetyFilterConfig config_;
  ModelConfig model_;
};

}  // namespace morepucks::control
