// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <map>
#include <numeric>

#include <gtest/gtest.h>

#include "morepucks/sim/channel.hpp"

namespace morepucks::sim {
namespace {

RobotObservation at(int id, double x, double y) {
  return {RobotId{id}, {x, y, 0.0}, {}, true, 0.0};
}

TEST(Channel, SensingRangeLimitsTheView) {
  Channel ch({0.5, 0.5, 0.0, 0.0}, 1);
  ch.publish(0.0, {at(1, 0, 0), at(2, 0.4, 0), at(3, 0.6, 0)});
  const auto v = ch.view(RobotId{1}, 0.0, control::ViewScope::neighbourhood);
  ASSERT_EQ(v.size(), 1U);
  EXPECT_EQ(v[0].id, RobotId{2});
  EXPECT_NEAR(v[0].distance_m, 0.4, 1e-12);
  EXPECT_EQ(ch.view(RobotId{1}, 0.0, control::ViewScope::whole_group).size(), 2U);
}

TEST(Channel, DelayShowsOldPoses) {
  Channel ch({10, 10, 0.1, 0.0}, 1);
  for (int k = 0; k <= 10; ++k) {
    const double t = 0.05 * k;
    ch.publish(t, {at(1, 0, 0), at(2, t, 0)});  // robot 2 moves at 1 m/s
  }
  const auto v = ch.view(RobotId{1}, 0.5, control::ViewScope::neighbourhood);
  ASSERT_EQ(v.size(), 1U);
  EXPECT_NEAR(v[0].pose.x_m, 0.4, 1e-12);  // 0.1 s old
  EXPECT_NEAR(v[0].age_s, 0.1, 1e-9);
}

TEST(Channel, MessagesArriveNextStepWithinRangeOnly) {
  Channel ch({10, 0.5, 0.0, 0.0}, 1);
  ch.publish(0.0, {at(1, 0, 0), at(2, 0.3, 0), at(3, 0.9, 0)});
  ch.send(RobotId{1}, 0.0, {{std::nullopt, 7, {1.0, 2.0}}});
  EXPECT_TRUE(ch.inbox(RobotId{3}, 0.05).empty()) << "0.9 m is out of communication range";
  const auto in = ch.inbox(RobotId{2}, 0.05);
  ASSERT_EQ(in.size(), 1U);
  EXPECT_EQ(in[0].sender, RobotId{1});
  EXPECT_EQ(in[0].topic, 7U);
  EXPECT_EQ(in[0].data, (std::vector<double>{1.0, 2.0}));
  EXPECT_TRUE(ch.inbox(RobotId{2}, 0.1).empty()) << "delivered once";
}

TEST(Channel, AddressedMessagesAndDelay) {
  Channel ch({10, 10, 0.2, 0.0}, 1);
  ch.publish(0.0, {at(1, 0, 0), at(2, 0.3, 0), at(3, 0.4, 0)});
  ch.send(RobotId{1}, 0.0, {{RobotId{3}, 1, {42.0}}});
  EXPECT_TRUE(ch.inbox(RobotId{2}, 1.0).empty());
  EXPECT_TRUE(ch.inbox(RobotId{3}, 0.1).empty()) << "still in flight";
  EXPECT_EQ(ch.inbox(RobotId{3}, 0.2).size(), 1U);
}

TEST(Channel, OversizedMessagesAreDropped) {
  Channel ch({10, 10, 0.0, 0.0}, 1);
  ch.publish(0.0, {at(1, 0, 0), at(2, 0.3, 0)});
  ch.send(RobotId{1}, 0.0, {{std::nullopt, 0, std::vector<double>(control::kMaxMessageValues + 1, 0.0)}});
  EXPECT_TRUE(ch.inbox(RobotId{2}, 1.0).empty());
  EXPECT_EQ(ch.messagesLost(), 1U);
}

TEST(Channel, LossRateIsRespectedAndSeeded) {
  auto run = [](std::uint64_t seed) {
    Channel ch({10, 10, 0.0, 0.3}, seed);
    std::vector<int> seen;
    for (int k = 0; k < 2000; ++k) {
      ch.publish(k * 0.05, {at(1, 0, 0), at(2, 0.3, 0)});
      seen.push_back(static_cast<int>(ch.view(RobotId{1}, k * 0.05, control::ViewScope::neighbourhood).size()));
    }
    return seen;
  };
  const auto a = run(5);
  const auto b = run(5);
  const auto c = run(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  const double kept = std::accumulate(a.begin(), a.end(), 0.0) / static_cast<double>(a.size());
  EXPECT_NEAR(kept, 0.7, 0.04);
}

}  // namespace
}  // namespace morepucks::sim

namespace morepucks::sim {
namespace {

TEST(Channel, SymmetricLossCutsLinksInBothDirectionsForPosesAndMessages) {
  ChannelConfig c;
  c.sensing_range_m = 1.0;
  c.communication_range_m = 1.0;
  c.loss_probability = 0.4;
  c.symmetric_loss = true;
  Channel ch(c, 11);
  const std::vector<RobotObservation> group = {{RobotId{1}, {0.2, 0.2, 0}, {}, true, 0.0},
                                               {RobotId{2}, {0.5, 0.2, 0}, {}, true, 0.0},
                                               {RobotId{3}, {0.4, 0.6, 0}, {}, true, 0.0}};
  const auto sees = [](const std::vector<control::Neighbour>& v, int id) {
    return std::any_of(v.begin(), v.end(), [&](const control::Neighbour& n) { return n.id.value == id; });
  };
  int cut = 0, links = 0;
  for (int step = 0; step < 400; ++step) {
    const double t = 0.05 * step;
    ch.publish(t, group);
    std::map<int, std::vector<control::Neighbour>> views;
    for (int i = 1; i <= 3; ++i) {
      views[i] = ch.view(RobotId{i}, t, control::ViewScope::neighbourhood);
      ch.inbox(RobotId{i}, t);
    }
    for (int i = 1; i <= 3; ++i) {
      for (int j = i + 1; j <= 3; ++j) {
        EXPECT_EQ(sees(views[i], j), sees(views[j], i)) << "step " << step << ": " << i << "-" << j;
        ++links;
        cut += sees(views[i], j) ? 0 : 1;
      }
    }
    // Messages sent this step cross exactly the links that are up in this step's views.
    for (int i = 1; i <= 3; ++i) {
      ch.send(RobotId{i}, t, {{std::nullopt, 0, {static_cast<double>(i)}}});
    }
    for (int j = 1; j <= 3; ++j) {
      for (const auto& m : ch.inbox(RobotId{j}, t + 0.05)) {
        EXPECT_TRUE(sees(views[j], m.sender.value)) << "a message crossed a cut link at step " << step;
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(cut) / links, 0.4, 0.06) << "the loss rate per link";
}

}  // namespace
}  // namespace morepucks::sim

namespace morepucks::sim {
namespace {

TEST(Channel, PerceiveCarriesTheRangesAndTheWeightThreshold) {
  ChannelConfig c;
  c.sensing_range_m = 0.6;
  c.communication_range_m = 0.7;
  c.weight_threshold = 0.25;
  Channel ch(c, 3);
  const RobotObservation me{RobotId{1}, {0.2, 0.2, 0}, {}, true, 0.0};
  ch.publish(0.0, {me});
  const control::ControlInput in = ch.perceive(me, 0.0, control::ViewScope::neighbourhood);
  EXPECT_EQ(in.sensing_range_m, 0.6);
  EXPECT_EQ(in.communication_range_m, 0.7);
  EXPECT_EQ(in.weight_threshold, 0.25);
}

}  // namespace
}  // namespace morepucks::sim
