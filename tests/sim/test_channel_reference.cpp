// SPDX-License-Identifier: GPL-3.0-or-later
// sim::Channel (spatial grid) against a brute-force reference written here: every pair tested, one
// loss draw per pair in range in id order, from the same seeded generator. Many moving robots, loss,
// delay, finite and unlimited ranges, invisible and removed robots: every view and every inbox must
// be identical bit for bit, and so must the message counters.
#include <deque>
#include <limits>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "morepucks/sim/channel.hpp"

namespace morepucks::sim {
namespace {

using control::Message;
using control::Neighbour;
using control::OutgoingMessage;
using control::ViewScope;

/// The O(N^2) channel: what sim::Channel's documentation promises, the obvious way.
class ReferenceChannel {
 public:
  ReferenceChannel(const ChannelConfig& c, std::uint64_t seed) : c_(c), rng_(seed) {}

  void publish(double t, const std::vector<RobotObservation>& all) {
    for (const auto& o : all) {
      auto& h = history_[o.id.value];
      h.push_back({t, o});
      while (h.size() > 2 && h[1].first <= t - c_.delay_s + kEps) {
        h.pop_front();
      }
    }
  }

  std::vector<Neighbour> view(RobotId self, double t, ViewScope scope) {
    std::vector<Neighbour> out;
    const auto mine = history_.find(self.value);
    const bool known = mine != history_.end() && !mine->second.empty();
    for (const auto& [id, h] : history_) {
      if (id == self.value) {
        continue;
      }
      const std::pair<double, RobotObservation>* s = nullptr;
      for (const auto& e : h) {  // oldest first: the last one old enough wins
        if (e.first <= t - c_.delay_s + kEps) {
          s = &e;
        }
      }
      if (s == nullptr || !s->second.visible) {
        continue;
      }
      const double d = known ? distance(mine->second.back().second.pose.position(), s->second.pose.position())
                             : std::numeric_limits<double>::infinity();
      const bool in_range = scope == ViewScope::whole_group || d <= c_.sensing_range_m;
      if (in_range && !lost()) {
        const auto& o = s->second;
        out.push_back({o.id, o.pose, o.velocity, o.age_s + (t - s->first), d});
      }
    }
    return out;
  }

  std::vector<Message> inbox(RobotId self, double t) {
    std::vector<Message> out;
    auto& q = queues_[self.value];
    while (!q.empty() && q.front().first <= t + kEps) {
      out.push_back(q.front().second);
      q.pop_front();
      ++delivered_;
    }
    return out;
  }

  void send(RobotId sender, double t, const std::vector<OutgoingMessage>& messages) {
    const auto from = history_.find(sender.value);
    if (from == history_.end() || from->second.empty()) {
      return;
    }
    for (std::size_t k = 0; k < messages.size() && k < control::kMaxMessagesPerStep; ++k) {
      const auto& m = messages[k];
      if (m.data.size() > control::kMaxMessageValues) {
        ++lost_;
        continue;
      }
      for (const auto& [id, h] : history_) {
        if (id == sender.value || h.empty() || (m.recipient && m.recipient->value != id)) {
          continue;
        }
        ++sent_;
        const double d = distance(from->second.back().second.pose.position(), h.back().second.pose.position());
        if (!(d <= c_.communication_range_m) || lost()) {
          ++lost_;
          continue;
        }
        auto& q = queues_[id];
        auto pos = q.begin();
        while (pos != q.end() && pos->first <= t + c_.delay_s) {
          ++pos;
        }
        q.insert(pos, {t + c_.delay_s, Message{sender, m.recipient, m.topic, m.data, t}});
      }
    }
  }

  void remove(RobotId id) {
    history_.erase(id.value);
    queues_.erase(id.value);
  }

  std::uint64_t sent_ = 0;
  std::uint64_t delivered_ = 0;
  std::uint64_t lost_ = 0;

 private:
  static constexpr double kEps = 1e-9;
  bool lost() {
    return c_.loss_probability > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < c_.loss_probability;
  }

  ChannelConfig c_;
  std::mt19937_64 rng_;
  std::map<int, std::deque<std::pair<double, RobotObservation>>> history_;
  std::map<int, std::deque<std::pair<double, Message>>> queues_;
};

void expectSame(const std::vector<Neighbour>& a, const std::vector<Neighbour>& b, const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].id, b[k].id) << where;
    EXPECT_EQ(a[k].pose, b[k].pose) << where;
    EXPECT_EQ(a[k].velocity.vx_m_s, b[k].velocity.vx_m_s) << where;
    EXPECT_EQ(a[k].velocity.vy_m_s, b[k].velocity.vy_m_s) << where;
    EXPECT_EQ(a[k].age_s, b[k].age_s) << where;
    EXPECT_EQ(a[k].distance_m, b[k].distance_m) << where;
  }
}

void expectSame(const std::vector<Message>& a, const std::vector<Message>& b, const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].sender, b[k].sender) << where;
    EXPECT_EQ(a[k].recipient, b[k].recipient) << where;
    EXPECT_EQ(a[k].topic, b[k].topic) << where;
    EXPECT_EQ(a[k].data, b[k].data) << where;
    EXPECT_EQ(a[k].sent_t_s, b[k].sent_t_s) << where;
  }
}

struct Walker {
  RobotObservation obs;
  ViewScope scope;
  bool present = true;
};

struct Totals {
  std::size_t neighbours = 0;
  std::size_t messages = 0;
};

/// `robots` robots on random walks over a width_m x 0.75 width_m area (a few far outside it), for
/// `steps` control steps of 50 ms: both channels get the same calls, and every answer is compared.
Totals runBoth(const ChannelConfig& config, std::uint64_t seed, int robots, double width_m, int steps) {
  Channel channel(config, seed);
  ReferenceChannel reference(config, seed);
  std::mt19937_64 rng(seed + 99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Walker> walkers;
  for (int i = 0; i < robots; ++i) {
    const bool far = i % 37 == 5;
    const Pose2D p{far ? -3.0 - 10.0 * u(rng) : width_m * u(rng), 0.75 * width_m * u(rng), 0.0};
    walkers.push_back({{RobotId{3 * i + 1}, p, {0.1 * u(rng), -0.1 * u(rng), 0.0}, true, 0.01 * u(rng)},
                       i % 5 == 0 ? ViewScope::whole_group : ViewScope::neighbourhood});
  }
  Totals totals;
  for (int k = 0; k < steps; ++k) {
    const double t = 0.05 * k;
    std::vector<RobotObservation> measured;
    for (auto& w : walkers) {
      if (w.present) {
        w.obs.pose.x_m += 0.08 * (u(rng) - 0.5);
        w.obs.pose.y_m += 0.08 * (u(rng) - 0.5);
        w.obs.visible = u(rng) > 0.1;
        measured.push_back(w.obs);
      }
    }
    channel.publish(t, measured);
    reference.publish(t, measured);
    for (const auto& w : walkers) {
      const std::string where = "step " + std::to_string(k) + " robot " + std::to_string(w.obs.id.value);
      const auto view = channel.view(w.obs.id, t, w.scope);
      expectSame(view, reference.view(w.obs.id, t, w.scope), where + " view");
      const auto inbox = channel.inbox(w.obs.id, t);
      expectSame(inbox, reference.inbox(w.obs.id, t), where + " inbox");
      totals.neighbours += view.size();
      totals.messages += inbox.size();
    }
    for (const auto& w : walkers) {
      std::vector<OutgoingMessage> out;
      const auto count = static_cast<std::size_t>(rng() % (control::kMaxMessagesPerStep + 3));
      for (std::size_t m = 0; m < count; ++m) {
        OutgoingMessage msg{std::nullopt, static_cast<std::uint32_t>(m), {t, static_cast<double>(w.obs.id.value)}};
        if (rng() % 4 == 0) {
          msg.recipient = RobotId{static_cast<int>(rng() % (3 * robots + 3))};  // maybe nobody, maybe itself
        }
        if (rng() % 20 == 0) {
          msg.data.resize(control::kMaxMessageValues + 1);
        }
        out.push_back(std::move(msg));
      }
      channel.send(w.obs.id, t, out);
      reference.send(w.obs.id, t, out);
    }
    if (k % 10 == 9) {  // one robot leaves for good; removing a stranger is harmless
      auto& w = walkers[rng() % walkers.size()];
      w.present = false;
      channel.remove(w.obs.id);
      reference.remove(w.obs.id);
      channel.remove(RobotId{-5});
      reference.remove(RobotId{-5});
    }
    EXPECT_EQ(channel.messagesSent(), reference.sent_) << "step " << k;
    EXPECT_EQ(channel.messagesDelivered(), reference.delivered_) << "step " << k;
    EXPECT_EQ(channel.messagesLost(), reference.lost_) << "step " << k;
  }
  return totals;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ChannelReference, LossDelayAndFiniteRanges) {
  const Totals t = runBoth({0.5, 0.7, 0.1, 0.3}, 11, 150, 6.0, 60);
  EXPECT_GT(t.neighbours, 20000U);
  EXPECT_GT(t.messages, 20000U);
}

TEST(ChannelReference, DenseGroupNoDelay) {
  const Totals t = runBoth({0.3, 0.2, 0.0, 0.5}, 12, 200, 2.0, 30);
  EXPECT_GT(t.neighbours, 10000U);
  EXPECT_GT(t.messages, 5000U);
}

TEST(ChannelReference, LongDelaySeesOldPositions) {
  const Totals t = runBoth({0.4, 0.4, 0.37, 0.1}, 13, 80, 3.0, 40);
  EXPECT_GT(t.neighbours, 10000U);
  EXPECT_GT(t.messages, 10000U);
}

TEST(ChannelReference, UnlimitedRanges) {
  const Totals both = runBoth({kInf, kInf, 0.05, 0.2}, 14, 40, 2.0, 20);
  const Totals sensing_limited = runBoth({0.3, kInf, 0.0, 0.2}, 15, 40, 2.0, 20);
  const Totals talk_limited = runBoth({kInf, 0.3, 0.0, 0.2}, 16, 40, 2.0, 20);
  // The ranges act (the comparisons above agree answer by answer; these check there was much to agree on).
  EXPECT_GT(both.neighbours, 3 * sensing_limited.neighbours) << "an unlimited sensing range sees far more";
  EXPECT_GT(talk_limited.neighbours, 3 * sensing_limited.neighbours);
  EXPECT_GT(sensing_limited.messages, 5 * talk_limited.messages) << "an unlimited radio delivers far more";
  EXPECT_GT(both.messages, 5 * talk_limited.messages);
  EXPECT_GT(talk_limited.messages, 0U);
  EXPECT_GT(sensing_limited.neighbours, 0U);
}

TEST(ChannelReference, ZeroRangeAndNoLoss) {
  const Totals zero = runBoth({0.0, 0.0, 0.0, 0.0}, 17, 30, 1.0, 10);
  EXPECT_EQ(zero.messages, 0U) << "a zero radio range delivers nothing";
  EXPECT_GT(zero.neighbours, 0U) << "whole-group controllers still see everyone";
  const Totals lossless = runBoth({0.6, 0.6, 0.0, 0.0}, 18, 60, 2.0, 10);
  EXPECT_GT(lossless.neighbours, 5000U);
  EXPECT_GT(lossless.messages, 10000U);
}

TEST(ChannelReference, ChangingTheConfigTakesEffect) {
  // Shrinking the range between steps must not leave the old range's grid in use.
  Channel channel({1.0, 1.0, 0.0, 0.0}, 1);
  const std::vector<RobotObservation> obs{{RobotId{1}, {0, 0, 0}, {}, true, 0.0},
                                          {RobotId{2}, {0.5, 0, 0}, {}, true, 0.0}};
  channel.publish(0.0, obs);
  EXPECT_EQ(channel.view(RobotId{1}, 0.0, ViewScope::neighbourhood).size(), 1U);
  channel.setConfig({0.4, 0.4, 0.0, 0.0});
  EXPECT_TRUE(channel.view(RobotId{1}, 0.0, ViewScope::neighbourhood).empty());
  channel.send(RobotId{1}, 0.0, {{std::nullopt, 0, {1.0}}});
  EXPECT_TRUE(channel.inbox(RobotId{2}, 1.0).empty());
  EXPECT_EQ(channel.messagesLost(), 1U);
}

}  // namespace
}  // namespace morepucks::sim
