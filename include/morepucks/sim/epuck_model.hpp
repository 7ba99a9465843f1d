// SPDX-License-Identifier: GPL-3.0-or-later
// The simulator's name for the e-puck body, which lives in the model layer
// (morepucks/model/epuck_body.hpp) so that the comm layer's emulators share it without sim.
#pragma once

#include "morepucks/model/epuck_body.hpp"

namespace morepucks::sim {
using EpuckBody = morepucks::EpuckBody;
}  // namespace morepucks::sim
