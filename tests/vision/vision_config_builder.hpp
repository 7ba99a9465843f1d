// SPDX-License-Identifier: GPL-3.0-or-later
// Vision configs built in code, for the vision tests and the vision benchmarks (no GoogleTest here,
// so the benchmark program can use it too).
#pragma once

#include <string>

#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision::test {

/// JSON text of a config for a W x H px camera over the 2.0 x 1.5 m arena (slightly perspective
/// corners) with the first `robots` of a fixed palette of 12 well-separated colours, each with a
/// per-channel standard deviation of `color_std`.
std::string makeConfigJson(int width_px, int height_px, int robots, double color_std = 4.0);
/// The same, parsed; the markers sit `marker_height_m` above the floor.
VisionConfig makeConfig(int width_px, int height_px, int robots, double marker_height_m = 0.0, double color_std = 4.0);

}  // namespace morepucks::vision::test
