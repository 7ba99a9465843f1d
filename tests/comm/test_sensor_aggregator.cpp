// SPDX-License-Identifier: GPL-3.0-or-later
// SensorAggregator without a port: merging partial replies and unwrapping the 16-bit step counters.
#include <cstdint>
#include <random>

#include <gtest/gtest.h>

#include "morepucks/comm/sensor_aggregator.hpp"

namespace morepucks::comm {
namespace {

std::int16_t low16(std::int64_t v) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(static_cast<std::uint64_t>(v) & 0xFFFFU));
}

SensorValues stepsOnly(std::int64_t left, std::int64_t right) {
  SensorValues v;
  v.steps = std::array<std::int16_t, 2>{low16(left), low16(right)};
  return v;
}

TEST(SensorAggregator, StepTotalsFollowTheTrueCountersThroughManyWraps) {
  // Oracle: the true 64-bit counters of a random walk; the robot reports their low 16 bits.
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> stride(-3000, 9000);  // well under 32768 steps between replies
  std::int64_t left = 30000;
  std::int64_t right = -32000;
  SensorAggregator agg;
  agg.update(stepsOnly(left, right), Timestamp(1));
  for (int i = 0; i < 2000; ++i) {
    left += stride(rng);
    right -= stride(rng);
    const SensorSnapshot& s = agg.update(stepsOnly(left, right), Timestamp(i + 2));
    ASSERT_EQ(s.left_steps_total, left) << "reply " << i;
    ASSERT_EQ(s.right_steps_total, right) << "reply " << i;
  }
  EXPECT_GT(left, 4 * 65536) << "the walk wrapped the 16-bit counter several times";
  EXPECT_LT(right, -4 * 65536);
}

TEST(SensorAggregator, PartialRepliesKeepTheOtherValuesAndTheirTimes) {
  SensorAggregator agg;
  SensorValues prox;
  prox.proximity = std::array<std::int16_t, 8>{1, 2, 3, 4, 5, 6, 7, 8};
  agg.update(prox, Timestamp(100));
  agg.update(stepsOnly(5, 6), Timestamp(200));
  SensorValues battery;
  battery.battery_raw = 3650;
  const SensorSnapshot& s = agg.update(battery, Timestamp(300));
  ASSERT_TRUE(s.values.proximity.has_value());
  EXPECT_EQ((*s.values.proximity)[7], 8);
  EXPECT_EQ(s.proximity_time, Timestamp(100));
  EXPECT_EQ(s.steps_time, Timestamp(200));
  EXPECT_EQ(s.battery_time, Timestamp(300));
  EXPECT_EQ(s.values.battery_raw, 3650);
  EXPECT_EQ(s.ambient_time, Timestamp(0)) << "never received";
  EXPECT_FALSE(s.values.ambient.has_value());
  EXPECT_EQ(s.updates, 3U);
  EXPECT_EQ(s.left_steps_total, 5);
  EXPECT_EQ(s.right_steps_total, 6);
}

}  // namespace
}  // namespace morepucks::comm
