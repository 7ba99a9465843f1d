// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/channel.hpp"

#include <algorithm>

#include "morepucks/model/json_reader.hpp"

namespace morepucks::sim {

namespace {
constexpr double kTimeEpsilon = 1e-9;
}

ChannelConfig channelConfigFromJson(const JsonNode& c) {
  c.expectObject({"sensing_range_m", "communication_range_m", "delay_s", "loss_probability", "weight_threshold"});
  ChannelConfig config;
  config.sensing_range_m = c.number("sensing_range_m", config.sensing_range_m, 0.0, 1e6);
  config.communication_range_m = c.number("communication_range_m", config.sensing_range_m, 0.0, 1e6);
  config.delay_s = c.number("delay_s", 0.0, 0.0, 10.0);
  config.loss_probability = c.number("loss_probability", 0.0, 0.0, 1.0);
  config.weight_threshold = c.number("weight_threshold", config.weight_threshold, 1e-9, 1.0 - 1e-9);
  return config;
}

Channel::Channel(const ChannelConfig& config, std::uint64_t seed) : config_(config), rng_(seed) {}

bool Channel::lose() {
  return config_.loss_probability > 0.0 && uniform_(rng_) < config_.loss_probability;
}

void Channel::publish(double t_s, const std::vector<RobotObservation>& measured) {
  for (const auto& obs : measured) {
    auto& h = history_[obs.id];
    h.push_back({t_s, obs});
    // Keep one sample older than the delay horizon, so a delayed view always finds one.
    while (h.size() > 2 && h[1].t_s <= t_s - config_.delay_s + kTimeEpsilon) {
      h.pop_front();
    }
  }
}

const RobotObservation* Channel::latestState(RobotId id) const {
  const auto it = history_.find(id);
  return (it == history_.end() || it->second.empty()) ? nullptr : &it->second.back().state;
}

std::vector<control::Neighbour> Channel::view(RobotId self, double t_s, control::ViewScope scope) {
  std::vector<control::Neighbour> out;
  const RobotObservation* me = latestState(self);
  const double when = t_s - config_.delay_s + kTimeEpsilon;
  for (const auto& [id, samples] : history_) {
    if (id == self || samples.empty()) {
      continue;
    }
    // Newest sample not younger than the delay (samples are in time order; scan from the back).
    const Sample* s = nullptr;
    for (auto it = samples.rbegin(); it != samples.rend(); ++it) {
      if (it->t_s <= when) {
        s = &*it;
        break;
      }
    }
    if (s == nullptr || !s->state.visible) {
      continue;
    }
    const double d = me != nullptr ? distance(me->pose.position(), s->state.pose.position())
                                   : std::numeric_limits<double>::infinity();
    if (scope == control::ViewScope::Neighbourhood && !(d <= config_.sensing_range_m)) {
      continue;
    }
    if (lose()) {
      continue;
    }
    out.push_back({id, s->state.pose, s->state.velocity, s->state.age_s + (t_s - s->t_s), d});
  }
  return out;  // std::map iteration: sorted by id
}

std::vector<control::Message> Channel::inbox(RobotId self, double t_s) {
  std::vector<control::Message> out;
  auto it = queues_.find(self);
  if (it == queues_.end()) {
    return out;
  }
  auto& q = it->second;
  while (!q.empty() && q.front().deliver_t_s <= t_s + kTimeEpsilon) {
    out.push_back(std::move(q.front().message));
    q.pop_front();
    ++delivered_;
  }
  return out;
}

void Channel::send(RobotId sender, double t_s, const std::vector<control::OutgoingMessage>& messages) {
  const RobotObservation* from = latestState(sender);
  if (from == nullptr) {
    return;
  }
  const std::size_t n = std::min(messages.size(), control::kMaxMessagesPerStep);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& m = messages[k];
    if (m.data.size() > control::kMaxMessageValues) {
      ++lost_;
      continue;
    }
    for (const auto& [id, samples] : history_) {
      if (id == sender || samples.empty() || (m.recipient && *m.recipient != id)) {
        continue;
      }
      const double d = distance(from->pose.position(), samples.back().state.pose.position());
      ++sent_;
      if (!(d <= config_.communication_range_m) || lose()) {
        ++lost_;
        continue;
      }
      control::Message msg{sender, m.recipient, m.topic, m.data, t_s};
      auto& q = queues_[id];
      const double when = t_s + config_.delay_s;
      // Queues stay sorted by delivery time (constant delay keeps insertion order).
      auto pos =
          std::upper_bound(q.begin(), q.end(), when, [](double w, const InFlight& f) { return w < f.deliver_t_s; });
      q.insert(pos, InFlight{when, std::move(msg)});
    }
  }
}

void Channel::remove(RobotId id) {
  history_.erase(id);
  queues_.erase(id);
}

}  // namespace morepucks::sim
