// SPDX-License-Identifier: GPL-3.0-or-later
// Hop-count data broadcasting of relative positions (thesis §3.4.3).
#include "weighted/broadcast.hpp"

#include <cmath>

namespace morepucks::controllers {

void BroadcastTable::reset(RobotId self, double max_age_s) {
  self_ = self;
  max_age_s_ = max_age_s;
  known_.clear();
  dropped_ = 0;
}

namespace {

bool isCount(double v) {
  return std::isfinite(v) && v >= 0.0 && v == std::floor(v) && v < 1e6;
}

// [sender, n, (id, dx, dy, hops) x n] with integer ids and hop counts >= 1, everything finite.
bool wellFormed(const control::Message& message) {
  const auto& d = message.data;
  if (d.size() < 2 || d[0] != static_cast<double>(message.sender.value) || !isCount(d[1]) ||
      d.size() != 2 + 4 * static_cast<std::size_t>(d[1])) {
    return false;
  }
  for (std::size_t k = 2; k < d.size(); k += 4) {
    if (!isCount(d[k]) || !std::isfinite(d[k + 1]) || !std::isfinite(d[k + 2]) || !isCount(d[k + 3]) ||
        d[k + 3] < 1.0) {
      return false;
    }
  }
  return true;
}

}  // namespace

void BroadcastTable::observe(double t_s, const std::vector<std::pair<RobotId, Vec2>>& measured) {
  for (auto it = known_.begin(); it != known_.end();) {
    // Direct measurements are renewed every step; a relayed entry lives max_age_s.
    const bool stale = it->second.hops == 1 ? it->second.t_s < t_s : t_s - it->second.t_s > max_age_s_;
    it = stale ? known_.erase(it) : std::next(it);
  }
  for (const auto& [id, rel] : measured) {
    if (id != self_) {
      known_[id] = {rel, 1, t_s, id};
    }
  }
}

void BroadcastTable::receive(double t_s, const control::Message& message) {
  if (message.topic != kBroadcastTopic) {
    return;
  }
  if (!wellFormed(message)) {
    ++dropped_;
    return;
  }
  const auto& d = message.data;
  const auto sender = known_.find(message.sender);
  if (sender == known_.end()) {
    return;  // the sender's own position is unknown: nothing to add the entries to
  }
  const KnownTeammate via = sender->second;
  for (std::size_t k = 2; k < d.size(); k += 4) {
    const RobotId id{static_cast<int>(d[k])};
    if (id == self_ || id == message.sender) {
      continue;
    }
    const int hops = static_cast<int>(d[k + 3]) + via.hops;
    const Vec2 rel = via.relative_m + Vec2{d[k + 1], d[k + 2]};
    auto it = known_.find(id);
    // Equal hops refresh only through the same relay: two relays must not keep each other's copy
    // of a departed teammate alive.
    if (it == known_.end() || hops < it->second.hops ||
        (hops == it->second.hops && it->second.hops > 1 && it->second.via == message.sender && t_s >= it->second.t_s)) {
      known_[id] = {rel, hops, t_s, message.sender};
    }
  }
}

std::vector<control::OutgoingMessage> BroadcastTable::packets() const {
  std::vector<control::OutgoingMessage> out;
  auto it = known_.begin();
  while (it != known_.end() && out.size() < control::kMaxMessagesPerStep) {
    control::OutgoingMessage m;
    m.topic = kBroadcastTopic;
    m.data = {static_cast<double>(self_.value), 0.0};
    std::size_t n = 0;
    for (; it != known_.end() && n < kBroadcastEntriesPerMessage; ++it, ++n) {
      m.data.insert(m.data.end(), {static_cast<double>(it->first.value), it->second.relative_m.x,
                                   it->second.relative_m.y, static_cast<double>(it->second.hops)});
    }
    m.data[1] = static_cast<double>(n);
    out.push_back(std::move(m));
  }
  return out;
}

std::size_t BroadcastTable::unsent() const {
  const std::size_t capacity = control::kMaxMessagesPerStep * kBroadcastEntriesPerMessage;
  return known_.size() > capacity ? known_.size() - capacity : 0;
}

std::optional<Vec2> BroadcastTable::relative(RobotId id) const {
  const auto it = known_.find(id);
  return it == known_.end() ? std::nullopt : std::optional<Vec2>(it->second.relative_m);
}

}  // namespace morepucks::controllers
