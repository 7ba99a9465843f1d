// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/channel.hpp"

#include <algorithm>
#include <cmath>

#include "morepucks/model/json_reader.hpp"

namespace morepucks::sim {

namespace {
constexpr double kTimeEpsilon = 1e-9;
}

ChannelConfig channelConfigFromJson(const JsonNode& c) {
  c.expectObject({"sensing_range_m", "communication_range_m", "delay_s", "loss_probability", "symmetric_loss",
                  "weight_threshold"});
  ChannelConfig config;
  config.sensing_range_m = c.number("sensing_range_m", config.sensing_range_m, 0.0, 1e6);
  config.communication_range_m = c.number("communication_range_m", config.sensing_range_m, 0.0, 1e6);
  config.delay_s = c.number("delay_s", 0.0, 0.0, 10.0);
  config.loss_probability = c.number("loss_probability", 0.0, 0.0, 1.0);
  config.symmetric_loss = c.boolean("symmetric_loss", false);
  config.weight_threshold = c.number("weight_threshold", config.weight_threshold, 1e-9, 1.0 - 1e-9);
  return config;
}

nlohmann::json channelConfigToJson(const ChannelConfig& config) {
  nlohmann::json j = {{"delay_s", config.delay_s},
                      {"loss_probability", config.loss_probability},
                      {"symmetric_loss", config.symmetric_loss},
                      {"weight_threshold", config.weight_threshold}};
  if (std::isfinite(config.sensing_range_m)) {
    j["sensing_range_m"] = config.sensing_range_m;
    if (!std::isfinite(config.communication_range_m)) {
      throw InvalidArgument("channel: an unlimited communication range with a limited sensing range cannot be written");
    }
  }
  if (std::isfinite(config.communication_range_m)) {
    j["communication_range_m"] = config.communication_range_m;
  }
  return j;
}

Channel::Channel(const ChannelConfig& config, std::uint64_t seed) : config_(config), rng_(seed), seed_(seed) {}

void Channel::setConfig(const ChannelConfig& config) {
  config_ = config;
  invalidate();
}

bool Channel::lose(RobotId a, RobotId b, double t_s) {
  if (!(config_.loss_probability > 0.0)) {
    return false;
  }
  if (!config_.symmetric_loss) {
    return uniform_(rng_) < config_.loss_probability;
  }
  return linkDown(a, b, t_s);
}

bool Channel::linkDown(RobotId a, RobotId b, double t_s) const {
  if (!(config_.loss_probability > 0.0)) {
    return false;
  }
  // The link {a, b} is down at this instant or not, in both directions and for poses and messages
  // alike: a draw that depends only on the seed, the unordered pair and the time.
  const auto lo = static_cast<std::uint64_t>(std::min(a, b).value);
  const auto hi = static_cast<std::uint64_t>(std::max(a, b).value);
  std::uint64_t h = seed_ ^ (lo * 0x9E3779B97F4A7C15ULL) ^ (hi * 0xC2B2AE3D27D4EB4FULL) ^
                    static_cast<std::uint64_t>(std::llround(t_s * 1e6));
  // splitmix64 finaliser
  h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ULL;
  h = (h ^ (h >> 27)) * 0x94D049BB133111EBULL;
  h ^= h >> 31;
  return static_cast<double>(h >> 11) * 0x1.0p-53 < config_.loss_probability;
}

void Channel::invalidate() {
  view_index_.valid = false;
  latest_index_.valid = false;
}

void Channel::publish(double t_s, const std::vector<RobotObservation>& measured) {
  invalidate();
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

const Channel::Sample* Channel::sampleAt(const std::deque<Sample>& samples, double when_s) {
  // Newest sample not younger than the delay (samples are in time order; scan from the back).
  for (auto it = samples.rbegin(); it != samples.rend(); ++it) {
    if (it->t_s <= when_s) {
      return &*it;
    }
  }
  return nullptr;
}

const Channel::Index& Channel::viewIndex(double t_s) {
  Index& index = view_index_;
  if (index.valid && index.t_s == t_s) {
    return index;
  }
  const double when = t_s - config_.delay_s + kTimeEpsilon;
  index.ids.clear();
  index.samples.clear();
  index.positions.clear();
  for (const auto& [id, samples] : history_) {
    const Sample* s = sampleAt(samples, when);
    if (s != nullptr && s->state.hasPose()) {
      index.ids.push_back(id);
      index.samples.push_back(s);
      index.positions.push_back(s->state.pose.position());
    }
  }
  index.grid.assign(index.positions, config_.sensing_range_m);
  index.t_s = t_s;
  index.valid = true;
  return index;
}

const Channel::Index& Channel::latestIndex() {
  Index& index = latest_index_;
  if (index.valid) {
    return index;
  }
  index.ids.clear();
  index.samples.clear();
  index.positions.clear();
  for (const auto& [id, samples] : history_) {
    if (!samples.empty()) {
      index.ids.push_back(id);
      index.samples.push_back(&samples.back());
      index.positions.push_back(samples.back().state.pose.position());
    }
  }
  index.grid.assign(index.positions, config_.communication_range_m);
  index.valid = true;
  return index;
}

std::vector<control::Neighbour> Channel::view(RobotId self, double t_s, control::ViewScope scope) {
  const RobotObservation* me = latestState(self);
  if (scope == control::ViewScope::whole_group || me == nullptr || !std::isfinite(config_.sensing_range_m)) {
    return viewEveryRobot(self, t_s, scope);
  }
  return localView(*me, self, viewIndex(t_s), t_s, hits_, [&](RobotId other) { return lose(self, other, t_s); });
}

template <typename Lost>
std::vector<control::Neighbour> Channel::localView(const RobotObservation& me, RobotId self, const Index& index,
                                                   double t_s, std::vector<std::size_t>& hits, Lost&& lost) const {
  std::vector<control::Neighbour> out;
  index.grid.query(me.pose.position(), hits);  // ascending index = ascending id
  for (const std::size_t k : hits) {
    if (index.ids[k] == self) {
      continue;
    }
    const Sample* s = index.samples[k];
    const double d = distance(me.pose.position(), s->state.pose.position());
    if (lost(index.ids[k])) {
      continue;
    }
    out.push_back({index.ids[k], s->state.pose, s->state.velocity, s->state.age_s + (t_s - s->t_s), d});
  }
  return out;
}

std::vector<control::Neighbour> Channel::sharedView(RobotId self, double t_s, std::vector<std::size_t>& scratch) const {
  const RobotObservation* me = latestState(self);
  if (me == nullptr || !std::isfinite(config_.sensing_range_m) || !view_index_.valid || view_index_.t_s != t_s ||
      !viewsShareable()) {
    throw InvalidArgument("Channel::sharedView: call prepareViews() for this time first, with shareable losses");
  }
  return localView(*me, self, view_index_, t_s, scratch, [&](RobotId other) { return linkDown(self, other, t_s); });
}

std::vector<control::Neighbour> Channel::viewEveryRobot(RobotId self, double t_s, control::ViewScope scope) {
  std::vector<control::Neighbour> out;
  const RobotObservation* me = latestState(self);
  const double when = t_s - config_.delay_s + kTimeEpsilon;
  for (const auto& [id, samples] : history_) {
    if (id == self) {
      continue;
    }
    const Sample* s = sampleAt(samples, when);
    if (s == nullptr || !s->state.hasPose()) {
      continue;
    }
    const double d = me != nullptr ? distance(me->pose.position(), s->state.pose.position())
                                   : std::numeric_limits<double>::infinity();
    if (scope == control::ViewScope::neighbourhood && !(d <= config_.sensing_range_m)) {
      continue;
    }
    if (lose(self, id, t_s)) {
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
    if (m.recipient) {
      const RobotObservation* to = latestState(*m.recipient);
      if (*m.recipient != sender && to != nullptr) {
        offer(sender, *from, *m.recipient, *to, t_s, m);
      }
    } else if (std::isfinite(config_.communication_range_m)) {
      broadcastInRange(sender, *from, t_s, m);
    } else {
      for (const auto& [id, samples] : history_) {
        if (id != sender && !samples.empty()) {
          offer(sender, *from, id, samples.back().state, t_s, m);
        }
      }
    }
  }
}

void Channel::broadcastInRange(RobotId sender, const RobotObservation& from, double t_s,
                               const control::OutgoingMessage& m) {
  // Every other robot counts as one delivery attempt; those out of range are lost without a draw.
  const Index& index = latestIndex();
  index.grid.query(from.pose.position(), hits_);
  std::uint64_t in_range = 0;
  for (const std::size_t k : hits_) {
    const RobotId to = index.ids[k];
    if (to == sender) {
      continue;
    }
    ++in_range;
    ++sent_;
    if (lose(sender, to, t_s)) {
      ++lost_;
      continue;
    }
    enqueue(sender, to, t_s, m);
  }
  const std::uint64_t out_of_range = index.ids.size() - 1 - in_range;  // the sender is in the index
  sent_ += out_of_range;
  lost_ += out_of_range;
}

void Channel::offer(RobotId sender, const RobotObservation& from, RobotId to, const RobotObservation& to_state,
                    double t_s, const control::OutgoingMessage& m) {
  ++sent_;
  const double d = distance(from.pose.position(), to_state.pose.position());
  if (!(d <= config_.communication_range_m) || lose(sender, to, t_s)) {
    ++lost_;
    return;
  }
  enqueue(sender, to, t_s, m);
}

void Channel::enqueue(RobotId sender, RobotId to, double t_s, const control::OutgoingMessage& m) {
  control::Message msg{sender, m.recipient, m.topic, m.data, t_s};
  auto& q = queues_[to];
  const double when = t_s + config_.delay_s;
  // Queues stay sorted by delivery time (constant delay keeps insertion order).
  auto pos = std::upper_bound(q.begin(), q.end(), when, [](double w, const InFlight& f) { return w < f.deliver_t_s; });
  q.insert(pos, InFlight{when, std::move(msg)});
}

void Channel::remove(RobotId id) {
  invalidate();
  history_.erase(id);
  queues_.erase(id);
}

control::ControlInput Channel::perceive(const RobotObservation& own, double t_s, control::ViewScope scope) {
  std::vector<control::Neighbour> neighbours = view(own.id, t_s, scope);  // (its draws before the inbox's)
  control::ControlInput in = perceiveAllButView(own, t_s);
  in.neighbours = std::move(neighbours);
  return in;
}

control::ControlInput Channel::perceiveAllButView(const RobotObservation& own, double t_s) {
  control::ControlInput in;
  in.self = own.id;
  in.t_s = t_s;
  in.pose = own.pose;
  in.velocity = own.velocity;
  in.inbox = inbox(own.id, t_s);
  in.sensing_range_m = config_.sensing_range_m;
  in.communication_range_m = config_.communication_range_m;
  in.weight_threshold = config_.weight_threshold;
  return in;
}

}  // namespace morepucks::sim
