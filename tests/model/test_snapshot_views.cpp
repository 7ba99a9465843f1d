// SPDX-License-Identifier: GPL-3.0-or-later
// What the views show of a snapshot (spread of the robots seen, disk-graph edges) and the rate meter
// behind the camera's frames per second, against closed forms.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/model/rate_meter.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks {
namespace {

RobotObservation seen(int id, double x, double y, bool visible = true) {
  RobotObservation o;
  o.id = RobotId{id};
  o.pose = {x, y, 0.0};
  o.visible = visible;
  return o;
}

TEST(SnapshotViews, SpreadCountsOnlyTheRobotsSeen) {
  WorldSnapshot s;
  EXPECT_FALSE(visibleSpread(s).has_value());
  s.robots = {seen(1, 0.0, 0.0), seen(2, 2.0, 0.0), seen(3, 50.0, 50.0, false)};
  ASSERT_TRUE(visibleSpread(s).has_value());
  EXPECT_DOUBLE_EQ(*visibleSpread(s), 1.0);  // centroid (1, 0); the hidden robot far away does not count
  s.robots[0].visible = false;
  s.robots[1].visible = false;
  EXPECT_FALSE(visibleSpread(s).has_value());
}

TEST(SnapshotViews, DiskGraphJoinsVisiblePairsWithinRange) {
  WorldSnapshot s;
  // a 3-4-5 triangle and a hidden robot next to the first
  s.robots = {seen(1, 0.0, 0.0), seen(2, 0.3, 0.0), seen(3, 0.0, 0.4), seen(4, 0.01, 0.0, false)};
  EXPECT_EQ(diskGraphEdges(s, 0.35), (std::vector<SnapshotEdge>{{0, 1}}));
  EXPECT_EQ(diskGraphEdges(s, 0.4), (std::vector<SnapshotEdge>{{0, 1}, {0, 2}}));  // the range is inclusive
  EXPECT_EQ(diskGraphEdges(s, 0.5), (std::vector<SnapshotEdge>{{0, 1}, {0, 2}, {1, 2}}));
  EXPECT_EQ(diskGraphEdges(s, std::numeric_limits<double>::infinity()).size(), 3U);
  EXPECT_TRUE(diskGraphEdges(s, 0.1).empty());
}

TEST(RateMeter, GivesTheRateOfRegularTicksOverTheWindow) {
  RateMeter meter(1.0);
  EXPECT_EQ(meter.rate_hz(0.0), 0.0);
  for (int k = 0; k <= 90; ++k) {
    meter.tick(k / 30.0);  // 30 Hz for 3 s
  }
  EXPECT_NEAR(meter.rate_hz(3.0), 30.0, 1e-9);
}

TEST(RateMeter, FollowsAChangeOfRateAndReadsZeroWhenTheSourceStalls) {
  RateMeter meter(1.0);
  double t = 0.0;
  for (int k = 0; k < 60; ++k, t += 1.0 / 30.0) {
    meter.tick(t);
  }
  for (int k = 0; k < 40; ++k, t += 0.1) {
    meter.tick(t);  // 10 Hz from here
  }
  EXPECT_NEAR(meter.rate_hz(t - 0.1), 10.0, 1e-9);
  EXPECT_EQ(meter.rate_hz(t + 2.0), 0.0);  // nothing for two seconds
}

TEST(RateMeter, RefusesAWindowThatIsNotPositive) {
  EXPECT_THROW(RateMeter(0.0), InvalidArgument);
  EXPECT_THROW(RateMeter(std::nan("")), InvalidArgument);
}

}  // namespace
}  // namespace morepucks
