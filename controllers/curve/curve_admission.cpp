// SPDX-License-Identifier: GPL-3.0-or-later
// Admission to closed curves by message passing: Algorithms 1-2 of thesis §3.3.5 and the counting
// rule with reservations (see curve_admission.hpp).
#include "curve_admission.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace morepucks::controllers::curve {
namespace {

constexpr double kClaimFreshness_s = 1.0;  // a claim heard longer ago than this is stale
constexpr double kExclusion_s = 10.0;
constexpr double kAnnouncePeriod_s = 0.5;   // an admitted robot says so this often (counting rule)
constexpr double kMemberFreshness_s = 1.5;  // and is forgotten this long after its last word (it left)      // a
                                            // contact that answered [0,0] is not asked again for this long

control::OutgoingMessage to(RobotId r, std::uint32_t topic, std::vector<double> data) {
  return {r, topic, std::move(data)};
}

RobotId idOf(double v) {
  return RobotId{static_cast<int>(std::lround(v))};
}

// Counting token: [curve, k, j, t0, number visited, visited ids..., counted ids...].
std::vector<double> tokenData(int c, RobotId k, RobotId j, double t0, const std::set<int>& visited,
                              const std::set<int>& ids) {
  std::vector<double> d{static_cast<double>(c), static_cast<double>(k.value), static_cast<double>(j.value), t0,
                        static_cast<double>(visited.size())};
  for (int v : visited) d.push_back(static_cast<double>(v));
  for (int id : ids) d.push_back(static_cast<double>(id));
  return d;
}

bool readToken(const std::vector<double>& d, std::set<int>& visited, std::set<int>& ids) {
  if (d.size() < 5) return false;
  const auto nv = static_cast<std::size_t>(std::lround(d[4]));
  if (5 + nv > d.size()) return false;
  for (std::size_t i = 5; i < d.size(); ++i) (i < 5 + nv ? visited : ids).insert(static_cast<int>(std::lround(d[i])));
  return true;
}

}  // namespace

AdmissionAgent::AdmissionAgent(RobotId self, AdmissionConfig config) : self_(self), config_(std::move(config)) {}

std::vector<control::OutgoingMessage> AdmissionAgent::step(double t_s, const std::vector<control::Message>& inbox,
                                                           const std::vector<RingView>& views) {
  std::vector<control::OutgoingMessage> out;
  for (const auto& m : inbox) {
    handle(t_s, m, views, out);
  }
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (t_s - it->second.t0_s > config_.token_timeout_s) {
      reservations_.erase(it->first);  // the token was lost (a member left): the seeker asks again
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  switch (state_) {
    case State::seeking: seek(t_s, views, out); break;
    case State::waiting:
      if (t_s - since_t_s_ > config_.reply_timeout_s) {
        state_ = State::seeking;
        seek(t_s, views, out);
      }
      break;
    case State::claiming: {
      bool abort = !views[static_cast<std::size_t>(curve_)].on_curve.empty();
      for (const auto& [id, c] : claims_[curve_]) {
        if (t_s - c.t_s <= kClaimFreshness_s && (c.founded || id < self_.value)) abort = true;
      }
      if (abort) {
        state_ = State::seeking;
      } else if (t_s - since_t_s_ >= config_.claim_wait_s) {
        state_ = State::admitted;
        admitted_ = curve_;
        founder_ = true;
      } else {
        out.push_back({std::nullopt, kClaim, {static_cast<double>(curve_), 0.0}});
      }
      break;
    }
    case State::admitted: maintain(t_s, views[static_cast<std::size_t>(admitted_)], out); break;
    case State::refused:
      // Staggered by id, so that robots refused together (a conservative count) do not ask together again.
      if (t_s - since_t_s_ >= config_.retry_period_s * (1.0 + 0.07 * static_cast<double>(self_.value % 13))) {
        state_ = State::seeking;
        curve_ = 0;
      }
      break;
  }
  return out;
}

void AdmissionAgent::handle(double t_s, const control::Message& m, const std::vector<RingView>& views,
                            std::vector<control::OutgoingMessage>& out) {
  if (m.data.empty()) return;
  if (m.topic == kReply) {
    onReply(t_s, m);  // [a, b, curve]: the thesis's two bits first
    return;
  }
  const int c = static_cast<int>(std::lround(m.data[0]));
  if (c < 0 || c >= static_cast<int>(views.size())) return;
  const RingView& view = views[static_cast<std::size_t>(c)];
  switch (m.topic) {
    case kRequest: onRequest(t_s, m.sender, c, view, out); break;
    case kToken: onToken(t_s, m, view, out); break;
    case kMember: members_[c][m.sender.value] = t_s; break;
    case kClaim: claims_[c][m.sender.value] = {t_s, m.data.size() > 1 && m.data[1] > 0.5}; break;
    default: break;
  }
}

void AdmissionAgent::onRequest(double t_s, RobotId k, int c, const RingView& view,
                               std::vector<control::OutgoingMessage>& out) {
  const auto cd = static_cast<double>(c);
  if (admitted_ != c || (!view.self_on_curve && !(founder_ && config_.rule == AdmissionRule::counting))) {
    out.push_back(to(k, kReply, {0.0, 0.0, cd}));  // Algorithm 1, line 2
    return;
  }
  if (config_.rule == AdmissionRule::thesis) {
    if (view.gap_next_m > config_.u_d_m && view.gap_prev_m > config_.u_d_m) {
      out.push_back(to(k, kReply, {1.0, 1.0, cd}));  // Algorithm 1, line 5
    } else if (!view.next) {
      out.push_back(to(k, kReply, {1.0, 0.0, cd}));  // alone on a curve no longer than u_d
    } else {
      out.push_back(to(*view.next, kToken, {cd, static_cast<double>(k.value), static_cast<double>(self_.value), 0.0}));
    }
    return;
  }
  if (pending_.count(k.value) != 0) return;  // already being counted
  reservations_[k.value] = Reservation{t_s, true, std::nullopt};
  std::set<int> ids;
  addMemberIds(ids);
  const std::set<int> visited{self_.value};
  const auto hop = nextHop(view, self_, visited, t_s);
  if (!hop) {
    finishCount(k, c, ids, out);
    return;
  }
  pending_[k.value] = Pending{t_s};
  out.push_back(to(*hop, kToken, tokenData(c, k, self_, t_s, visited, ids)));
}

void AdmissionAgent::onToken(double t_s, const control::Message& m, const RingView& view,
                             std::vector<control::OutgoingMessage>& out) {
  if (m.data.size() < 4) return;
  const int c = static_cast<int>(std::lround(m.data[0]));
  const RobotId k = idOf(m.data[1]);
  const RobotId j = idOf(m.data[2]);
  if (config_.rule == AdmissionRule::thesis) {  // Algorithm 2
    const double flag = m.data[3];
    if (j == self_) {
      out.push_back(to(k, kReply, {1.0, flag, static_cast<double>(c)}));
      return;
    }
    if (admitted_ != c) return;
    std::vector<double> data = m.data;
    const RobotId back = view.prev.value_or(j);
    if (flag > 0.5) {
      out.push_back(to(back, kToken, std::move(data)));
    } else if (view.gap_next_m > config_.u_d_m) {
      data[3] = 1.0;
      out.push_back(to(back, kToken, std::move(data)));
    } else {
      out.push_back(to(view.next.value_or(j), kToken, std::move(data)));
    }
    return;
  }
  std::set<int> visited;
  std::set<int> ids;
  if (!readToken(m.data, visited, ids)) return;
  if (j == self_) {
    const auto p = pending_.find(k.value);
    if (p == pending_.end() || p->second.t0_s != m.data[3]) return;  // timed out meanwhile
    pending_.erase(p);
    finishCount(k, c, ids, out);
    return;
  }
  if (admitted_ != c || t_s - m.data[3] > config_.token_timeout_s || visited.count(self_.value) != 0) return;
  addMemberIds(ids);
  visited.insert(self_.value);
  const auto hop = nextHop(view, j, visited, t_s);
  auto data = tokenData(c, k, j, m.data[3], visited, ids);
  if (data.size() > control::kMaxMessageValues) return;  // more members than a message can count
  out.push_back(to(hop.value_or(j), kToken, std::move(data)));
}

void AdmissionAgent::finishCount(RobotId k, int c, const std::set<int>& counted,
                                 std::vector<control::OutgoingMessage>& out) {
  std::set<int> ids = counted;
  addMemberIds(ids);
  ids.erase(k.value);
  const bool room = static_cast<int>(ids.size()) < config_.capacities[static_cast<std::size_t>(c)];
  if (room) {
    reservations_[k.value].tentative = false;
  } else {
    reservations_.erase(k.value);
  }
  out.push_back(to(k, kReply, {1.0, room ? 1.0 : 0.0, static_cast<double>(c)}));
}

void AdmissionAgent::onReply(double t_s, const control::Message& m) {
  if (state_ != State::waiting || m.sender != contact_ || m.data.size() < 3) return;
  if (static_cast<int>(std::lround(m.data[2])) != curve_) return;
  if (m.data[0] > 0.5 && m.data[1] > 0.5) {
    state_ = State::admitted;
    admitted_ = curve_;
    founder_ = false;
  } else if (m.data[0] > 0.5) {
    nextCurve(t_s);
  } else {
    excluded_[contact_.value] = t_s + kExclusion_s;
    state_ = State::seeking;
  }
}

void AdmissionAgent::seek(double t_s, const std::vector<RingView>& views, std::vector<control::OutgoingMessage>& out) {
  const RingView& view = views[static_cast<std::size_t>(curve_)];
  auto usable = [&](RobotId r) {
    const auto e = excluded_.find(r.value);
    return e == excluded_.end() || e->second <= t_s;
  };
  std::optional<RobotId> contact;
  for (RobotId r : view.on_curve) {
    if (usable(r)) {
      contact = r;
      break;
    }
  }
  bool founded = false;
  for (const auto& [id, c] : claims_[curve_]) {
    if (t_s - c.t_s > kClaimFreshness_s || !c.founded) continue;
    founded = true;
    if (!contact && usable(RobotId{id})) contact = RobotId{id};
  }
  if (contact) {
    contact_ = *contact;
    state_ = State::waiting;
    since_t_s_ = t_s;
    out.push_back(to(*contact, kRequest, {static_cast<double>(curve_), static_cast<double>(self_.value)}));
  } else if (!founded && view.on_curve.empty()) {
    state_ = State::claiming;  // nobody on this curve: found it, unless a lower id claims it too
    since_t_s_ = t_s;
    out.push_back({std::nullopt, kClaim, {static_cast<double>(curve_), 0.0}});
  }
}

void AdmissionAgent::maintain(double t_s, const RingView& view, std::vector<control::OutgoingMessage>& out) {
  for (auto it = reservations_.begin(); it != reservations_.end();) {
    Reservation& r = it->second;
    const bool known = config_.rule == AdmissionRule::counting ? heardMember(admitted_, RobotId{it->first}, t_s)
                                                               : std::find(view.on_curve.begin(), view.on_curve.end(),
                                                                           RobotId{it->first}) != view.on_curve.end();
    if (!r.tentative && !r.seen_t_s && known) {
      r.seen_t_s = t_s;
    }
    const bool arrived = r.seen_t_s && t_s - *r.seen_t_s > config_.reservation_hold_s;
    const bool expired = !r.tentative && t_s - r.since_t_s > config_.reservation_timeout_s;
    it = arrived || expired ? reservations_.erase(it) : std::next(it);
  }
  if (founder_ && view.self_on_curve) {
    founder_ = false;  // now part of the ring: found by its pose
  }
  if (founder_) {
    out.push_back({std::nullopt, kClaim, {static_cast<double>(admitted_), 1.0}});
  }
  if (config_.rule == AdmissionRule::counting && t_s - last_announce_t_s_ >= kAnnouncePeriod_s - 1e-9) {
    last_announce_t_s_ = t_s;
    out.push_back({std::nullopt, kMember, {static_cast<double>(admitted_)}});
  }
}

bool AdmissionAgent::heardMember(int curve, RobotId id, double t_s) const {
  const auto c = members_.find(curve);
  if (c == members_.end()) return false;
  const auto m = c->second.find(id.value);
  return m != c->second.end() && t_s - m->second <= kMemberFreshness_s;
}

std::optional<RobotId> AdmissionAgent::nextHop(const RingView& view, RobotId origin, const std::set<int>& visited,
                                               double t_s) const {
  if (view.next && *view.next != origin && visited.count(view.next->value) == 0) return view.next;
  const auto c = claims_.find(admitted_);
  if (c != claims_.end()) {
    for (const auto& [id, claim] : c->second) {
      if (claim.founded && t_s - claim.t_s <= kClaimFreshness_s && visited.count(id) == 0 && id != self_.value) {
        return RobotId{id};  // a founder still approaching: a member off the ring
      }
    }
  }
  // Members can order the ring differently (each from its own measured poses), so the successors
  // need not form one cycle: every announced member not yet visited is asked before the way home.
  const auto m = members_.find(admitted_);
  if (m != members_.end()) {
    for (const auto& [id, heard_t_s] : m->second) {
      if (t_s - heard_t_s <= kMemberFreshness_s && visited.count(id) == 0 && id != self_.value) return RobotId{id};
    }
  }
  if (origin != self_) return origin;
  return std::nullopt;
}

void AdmissionAgent::addMemberIds(std::set<int>& ids) const {
  ids.insert(self_.value);
  for (const auto& [id, r] : reservations_) ids.insert(id);
}

void AdmissionAgent::nextCurve(double t_s) {
  if (curve_ + 1 < static_cast<int>(config_.capacities.size())) {
    ++curve_;
    state_ = State::seeking;
  } else {
    state_ = State::refused;
    since_t_s_ = t_s;
    curve_ = 0;
  }
}

}  // namespace morepucks::controllers::curve
