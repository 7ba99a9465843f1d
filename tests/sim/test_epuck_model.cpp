// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/sim/epuck_model.hpp"

namespace morepucks::sim {
namespace {

TEST(EpuckFirmware, SpeedQuantisationMatchesTheStepTimer) {
  EXPECT_NEAR(firmwareRealSpeed(700), 10000.0 / 14.0, 1e-9);  // 714.29
  EXPECT_NEAR(firmwareRealSpeed(600), 625.0, 1e-9);
  EXPECT_NEAR(firmwareRealSpeed(300), 10000.0 / 33.0, 1e-9);  // 303.03
  EXPECT_NEAR(firmwareRealSpeed(-300), -10000.0 / 33.0, 1e-9);
  EXPECT_DOUBLE_EQ(firmwareRealSpeed(1000), 1000.0);
  EXPECT_DOUBLE_EQ(firmwareRealSpeed(0), 0.0);
  EXPECT_DOUBLE_EQ(firmwareRealSpeed(1), 1.0);
}

TEST(EpuckFirmwareSpeed, ReSendingDBelow601StepsPerSecondSlowsTheWheel) {
  // Each D restarts the 33-tick step period of 300 steps/s: one step per 5 ms re-send period.
  EXPECT_NEAR(firmwareRealSpeed(300, 0.005), 200.0, 1e-9);
  EXPECT_NEAR(firmwareRealSpeed(-300, 0.005), -200.0, 1e-9);
  EXPECT_NEAR(firmwareRealSpeed(300, 0.020), 300.0, 1e-9);                    // 6 steps of 3.3 ms in 20 ms
  EXPECT_NEAR(firmwareRealSpeed(300, 0.0), firmwareRealSpeed(300), 1e-12);    // sent once
  EXPECT_NEAR(firmwareRealSpeed(300, 10.0), firmwareRealSpeed(300), 0.05);    // rare re-sends: no cost
  EXPECT_DOUBLE_EQ(firmwareRealSpeed(100, 0.005), 0.0);                       // a 10 ms step never completes
  EXPECT_NEAR(firmwareRealSpeed(700, 0.005), firmwareRealSpeed(700), 1e-12);  // no power-save stepping
}

TEST(EpuckFirmware, CommandsAreRoundedAndClamped) {
  EXPECT_EQ(clampSpeedCommand(1500.0), 1000);
  EXPECT_EQ(clampSpeedCommand(-2000.0), -1000);
  EXPECT_EQ(clampSpeedCommand(299.6), 300);
  EXPECT_EQ(clampSpeedCommand(std::nan("")), 0);
}

TEST(EpuckFirmware, StepCountersWrapAt16Bits) {
  EXPECT_EQ(wrapStepCounter(32767), 32767);
  EXPECT_EQ(wrapStepCounter(32768), -32768);
  EXPECT_EQ(wrapStepCounter(-32769), 32767);
  EXPECT_EQ(wrapStepCounter(65536 + 5), 5);
  EXPECT_EQ(unwrapStepDelta(32760, -32766), 10);
  EXPECT_EQ(unwrapStepDelta(-32766, 32760), -10);
}

TEST(EpuckBody, StraightLineAtFullSpeed) {
  EpuckBody body({}, {0.1, 0.2, 0.0});
  body.setSpeedCommand(1000, 1000);
  for (int i = 0; i < 1000; ++i) {
    body.advance(0.001);
  }
  EXPECT_NEAR(body.pose().x_m, 0.1 + kPi * 0.041, 1e-9);  // one wheel revolution
  EXPECT_NEAR(body.pose().y_m, 0.2, 1e-12);
  EXPECT_EQ(body.leftSteps(), 1000);
  EXPECT_EQ(body.rightSteps(), 1000);
}

TEST(EpuckBody, ArcIsExactWhateverTheStep) {
  // Constant wheel speeds trace a circle; one big step and many small ones must agree.
  EpuckBody coarse({}, {1.0, 0.75, 0.3});
  EpuckBody fine({}, {1.0, 0.75, 0.3});
  coarse.setSpeedCommand(200, 500);
  fine.setSpeedCommand(200, 500);
  coarse.advance(2.0);
  for (int i = 0; i < 2000; ++i) {
    fine.advance(0.001);
  }
  EXPECT_NEAR(coarse.pose().x_m, fine.pose().x_m, 1e-9);
  EXPECT_NEAR(coarse.pose().y_m, fine.pose().y_m, 1e-9);
  EXPECT_NEAR(coarse.pose().theta_rad, fine.pose().theta_rad, 1e-9);
}

TEST(EpuckBody, SpinInPlaceTurnsByTheExpectedAngle) {
  EpuckBody body({}, {1.0, 0.75, 0.0});
  body.setSpeedCommand(-500, 500);  // real rate 500 steps/s each way
  body.advance(0.5);
  const EpuckGeometry g;
  const double expected = 2.0 * 500 * g.metresPerStep() / g.axle_m * 0.5;
  EXPECT_NEAR(body.pose().theta_rad, wrapToPi(expected), 1e-9);
  EXPECT_NEAR(body.pose().x_m, 1.0, 1e-12);
  EXPECT_NEAR(body.pose().y_m, 0.75, 1e-12);
}

TEST(EpuckBody, QuantisedSpeedIsWhatMoves) {
  EpuckBody body;
  body.setSpeedCommand(700, 700);
  EXPECT_EQ(body.leftCommand(), 700);
  EXPECT_NEAR(body.leftSpeed(), 714.2857142857, 1e-6);
  body.advance(1.0);
  EXPECT_EQ(body.leftSteps(), 714);
  EXPECT_NEAR(body.pose().x_m, 714.2857142857 * EpuckGeometry{}.metresPerStep(), 1e-9);
}

TEST(EpuckBody, CountersWrapDuringLongRuns) {
  EpuckBody body;
  body.setSpeedCommand(-1000, 1000);
  body.advance(40.0);  // 40000 steps
  EXPECT_EQ(body.rightSteps(), wrapStepCounter(40000));
  EXPECT_EQ(body.leftSteps(), wrapStepCounter(-40000));
  body.setStepCounters(5, -5);
  EXPECT_EQ(body.leftSteps(), 5);
  EXPECT_EQ(body.rightSteps(), -5);
}

}  // namespace
}  // namespace morepucks::sim
