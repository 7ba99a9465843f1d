// SPDX-License-Identifier: GPL-3.0-or-later
// The controller template of docs/writing-a-controller.md compiles, registers and behaves.
#include <gtest/gtest.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

namespace morepucks {
namespace {

TEST(Template, RegistersAndKeepsTheGroupTogetherWithoutCollisions) {
  ASSERT_NE(control::ControllerRegistry::instance().find("my_controller"), nullptr);
  const auto s = sim::parseScenario(
      R"({"duration_s": 30, "collisions": false, "channel": {"sensing_range_m": 1.0},
          "defaults": {"controller": {"name": "my_controller"}},
          "random_start": {"count": 6, "min_separation_m": 0.25, "margin_m": 0.5, "require_connected": true}})",
      "t");
  sim::Simulator sim(s);
  const double before = sim.spread();
  sim.runUntil(30.0);
  EXPECT_LT(sim.spread(), before);
  EXPECT_GT(sim.minimumDistance(), 0.05) << "separation keeps them apart";
  EXPECT_GT(sim.channel().messagesDelivered(), 0U) << "headings were exchanged";
}

}  // namespace
}  // namespace morepucks
