// SPDX-License-Identifier: GPL-3.0-or-later
// Emulation of the e-puck's eight IR proximity readings: a documented response curve of the
// distance from each sensor to the surface it faces, seen through a cone of a few rays, against the
// arena's walls, its obstacles and other robots. See docs/configuration.md, "IR proximity emulation".
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/epuck_proximity.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {
class JsonNode;
}

namespace morepucks::sim {

/// The largest value the e-puck's 12-bit converter reports.
inline constexpr double kMaxProximityReading = 4095.0;

using ProximityReadings = std::array<double, kEpuckProximitySensors>;

/// How an IR sensor answers. The readings are offset-calibrated (the firmware subtracts what each
/// sensor reads with nothing in front), so nothing in range reads exactly 0.
///
/// On its axis, a surface at distance d from the sensor reads
///   r(d) = A (exp(-d / lambda) - exp(-R / lambda)) / (1 - exp(-R / lambda))   for 0 <= d < R,
///   r(d) = A for d < 0 (touching or overlapping), r(d) = 0 for d >= R,
/// with A = contact_reading, lambda = decay_length_m and R = range_m: A at contact, falling steeply
/// and continuously to exactly 0 at R. Off the axis by alpha, within the half-aperture alpha_h, the
/// sensitivity is s(alpha) = 1 - (alpha / alpha_h)^2 / 2 (one half at the cone's edge), 0 outside.
/// A sensor casts `rays` rays spread evenly over [-alpha_h, alpha_h] (one ray: the axis only) and
/// reads the strongest return, max_k s(alpha_k) r(d_k). A surface square to the axis at distance d
/// therefore reads r(d) exactly (every other ray is longer and less sensitive).
struct ProximityModel {
  bool enabled = true;              ///< for the caller: whether robots get readings at all
  double contact_reading = 3500;    ///< A, reading at contact
  double decay_length_m = 0.01;     ///< lambda
  double range_m = 0.06;            ///< R, the reading is 0 from here on
  double half_aperture_rad = 0.35;  ///< alpha_h, about 20 degrees
  int rays = 5;                     ///< odd, >= 1
  double noise_sigma = 0.0;         ///< standard deviation of the Gaussian noise (addProximityNoise)

  /// r(d) above.
  double response(double distance_m) const;
  /// s(alpha) above.
  double sensitivity(double off_axis_rad) const;
  /// Off-axis angle of ray k in [0, rays).
  double rayAngle(int k) const;
  /// A robot of body_radius_m cannot sense anything whose nearest point is farther than this from
  /// its centre: callers may leave out robots beyond it.
  double reach_m(double body_radius_m) const { return body_radius_m + range_m; }
};

/// Reads {"enabled", "contact_reading", "decay_length_m", "range_m", "half_aperture_rad", "rays",
/// "noise_sigma"}, every field optional (ProximityModel's defaults). @throws ConfigError
ProximityModel proximityModelFromJson(const JsonNode& node);

/// Another robot as the IR sensors see it: a disc.
struct ProximityTarget {
  Vec2 center_m;
  double radius_m = 0.0;
};

/// The noiseless readings IR0..IR7 of a robot of body_radius_m at `robot`, against the arena's walls
/// (the rectangle [0, width_m] x [0, height_m]), its circle and polygon obstacles and the discs in
/// `others` (the robot itself must not be among them). Ignores model.enabled. Cost: 8 x rays ray
/// casts against the surfaces within model.reach_m(body_radius_m) of the robot's centre.
ProximityReadings emulateProximity(const Pose2D& robot, double body_radius_m, const Arena& arena,
                                   const std::vector<ProximityTarget>& others, const ProximityModel& model);

/// A robot of a group: its pose and body radius.
struct ProximityBody {
  Pose2D pose;
  double radius_m = 0.035;
};

/// emulateProximity for every body of a group, each seeing the others within its reach; element i
/// belongs to bodies[i].
std::vector<ProximityReadings> emulateGroupProximity(const std::vector<ProximityBody>& bodies, const Arena& arena,
                                                     const ProximityModel& model);

/// Adds independent Gaussian noise of model.noise_sigma to every reading (nothing when it is 0: rng
/// is then left untouched) and clamps the result to [0, kMaxProximityReading].
void addProximityNoise(ProximityReadings& readings, const ProximityModel& model, std::mt19937_64& rng);

/// The integers the firmware's N command would return: rounded, clamped to [0, 4095].
std::array<std::int16_t, kEpuckProximitySensors> toFirmwareReadings(const ProximityReadings& readings);

}  // namespace morepucks::sim
