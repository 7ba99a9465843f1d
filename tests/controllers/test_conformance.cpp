// SPDX-License-Identifier: GPL-3.0-or-later
// One suite for every registered controller: builds with defaults, gives finite and bounded output on
// random worlds, is deterministic, and rejects bad parameters.
#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "morepucks/control/conformance.hpp"
#include "morepucks/control/registry.hpp"

namespace morepucks::control {
namespace {

TEST(Registry, EveryShippedControllerIsRegistered) {
  const auto names = ControllerRegistry::instance().names();
  for (const char* expected : {"stop", "constant_wheel_speeds", "go_to_goal", "consensus_rendezvous",
                               "consensus_formation", "polygon_apf", "weighted_graph_formation", "apf_formation",
                               "connectivity_maintenance", "connectivity_lagrangian", "curve_tracking"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected << " was dropped";
  }
}

class EveryController : public ::testing::TestWithParam<std::string> {};

// The suite itself lives in the core (control/conformance.hpp) so that `morepucks-cli controllers
// --check` runs it on plugins; its own tests are in tests/control/test_plugins.cpp.
TEST_P(EveryController, FiniteBoundedDeterministicOnRandomWorlds) {
  EXPECT_THAT(checkBehaviour(GetParam(), ControllerRegistry::instance()), ::testing::IsEmpty());
}

TEST_P(EveryController, RejectsUnknownAndOutOfRangeParameters) {
  EXPECT_THAT(checkParameterChecks(GetParam(), ControllerRegistry::instance()), ::testing::IsEmpty());
}

std::string nameOf(const ::testing::TestParamInfo<std::string>& info) {
  return info.param;
}

INSTANTIATE_TEST_SUITE_P(Registered, EveryController, ::testing::ValuesIn(ControllerRegistry::instance().names()),
                         nameOf);

}  // namespace
}  // namespace morepucks::control
