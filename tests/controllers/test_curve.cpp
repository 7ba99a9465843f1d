// SPDX-License-Identifier: GPL-3.0-or-later
// Closed-curve tracking (thesis §3.3): the admission protocol's state machine on a simulated ring
// (no simulator), the law's terms against closed forms, and closed-loop runs on point masses and
// e-pucks.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "curve/curve_admission.hpp"
#include "curve/curve_law.hpp"

namespace morepucks {
namespace {

using controllers::curve::AdmissionAgent;
using controllers::curve::AdmissionConfig;
using controllers::curve::AdmissionRule;
using controllers::curve::RingView;

// ---------------------------------------------------------------------------------------------
// The protocol on an abstract ring: robots have an abscissa on a circle of length L when they are
// on the curve; messages take one step; an admitted robot lands on the curve `travel` steps later.

struct RingRobot {
  std::unique_ptr<AdmissionAgent> agent;
  std::optional<double> s_m;  // on the curve at this abscissa
  int admitted_step = -1;
  double landing_s_m = 0.0;
};

struct Reply {
  int k;
  double a, b;
  int members_when_asked;  // robots admitted (on the curve or approaching) when the request left
  int messages;            // request, tokens and reply for this k since its request
};

class Ring {
 public:
  Ring(AdmissionRule rule, std::vector<double> lengths, double ud, int robots, int travel_steps)
      : lengths_(std::move(lengths)), travel_(travel_steps) {
    AdmissionConfig c;
    c.rule = rule;
    c.u_d_m = ud;
    for (double l : lengths_) c.capacities.push_back(static_cast<int>(std::floor(l / ud + 1e-9)));
    config_ = c;
    for (int i = 1; i <= robots; ++i) robots_[i].agent = std::make_unique<AdmissionAgent>(RobotId{i}, c);
    curve_of_.assign(static_cast<std::size_t>(robots) + 1, -1);
  }

  /// Activates robot i (it starts seeking) at this step.
  void activate(int i, double landing_s_m) {
    active_.push_back(i);
    robots_[i].landing_s_m = landing_s_m;
  }

  int admittedCount(int curve) const {
    int n = 0;
    for (int i : active_) n += robots_.at(i).agent->curveIndex() == curve ? 1 : 0;
    return n;
  }

  void step() {
    const double t = 0.05 * step_;
    std::map<int, std::vector<control::Message>> inbox;
    for (auto& m : in_flight_) inbox[m.first].push_back(m.second);
    in_flight_.clear();
    for (int i : active_) {
      auto& r = robots_[i];
      const auto out = r.agent->step(t, inbox[i], views(i));
      for (const auto& o : out) send(i, o, t);
      const int c = r.agent->curveIndex();
      if (c >= 0 && r.admitted_step < 0) r.admitted_step = step_;
      if (c >= 0 && !r.s_m && step_ - r.admitted_step >= travel_) r.s_m = r.landing_s_m;
      curve_of_[static_cast<std::size_t>(i)] = c;
    }
    ++step_;
  }

  std::vector<Reply> replies;
  std::map<int, int> claims;  // broadcasts, per robot

 private:
  std::vector<RingView> views(int i) const {
    std::vector<RingView> out;
    for (std::size_t c = 0; c < lengths_.size(); ++c) {
      RingView v;
      const double l = lengths_[c];
      const auto& me = robots_.at(i);
      const bool mine = me.s_m && curve_of_[static_cast<std::size_t>(i)] == static_cast<int>(c);
      v.self_on_curve = mine;
      v.gap_next_m = v.gap_prev_m = l;
      for (int j : active_) {
        const auto& o = robots_.at(j);
        if (j == i || !o.s_m || curve_of_[static_cast<std::size_t>(j)] != static_cast<int>(c)) continue;
        v.on_curve.push_back(RobotId{j});
        if (!mine) continue;
        const double ahead = std::fmod(*o.s_m - *me.s_m + 2.0 * l, l);
        if (ahead > 0.0 && ahead < v.gap_next_m) {
          v.gap_next_m = ahead;
          v.next = RobotId{j};
        }
        if (l - ahead < v.gap_prev_m) {
          v.gap_prev_m = l - ahead;
          v.prev = RobotId{j};
        }
      }
      out.push_back(v);
    }
    return out;
  }

  void send(int from, const control::OutgoingMessage& o, double t) {
    using namespace controllers::curve;
    if (!o.recipient) {
      ++claims[from];
      for (int j : active_) {
        if (j != from) in_flight_.push_back({j, control::Message{RobotId{from}, std::nullopt, o.topic, o.data, t}});
      }
      return;
    }
    const int to = o.recipient->value;
    if (o.topic == kRequest) {
      int members = 0;
      for (int j : active_) members += curve_of_[static_cast<std::size_t>(j)] == static_cast<int>(o.data[0]) ? 1 : 0;
      asked_[from] = {members, 0};
    }
    const int k = o.topic == kReply ? to : static_cast<int>(o.data[1]);
    ++asked_[k].second;
    if (o.topic == kReply) replies.push_back({k, o.data[0], o.data[1], asked_[k].first, asked_[k].second});
    in_flight_.push_back({to, control::Message{RobotId{from}, o.recipient, o.topic, o.data, t}});
  }

  std::vector<double> lengths_;
  int travel_;
  AdmissionConfig config_;
  std::map<int, RingRobot> robots_;
  std::vector<int> active_;
  std::vector<int> curve_of_;
  std::vector<std::pair<int, control::Message>> in_flight_;
  std::map<int, std::pair<int, int>> asked_;
  int step_ = 0;
};

TEST(CurveAdmission, FirstRobotFoundsAnEmptyCurveAndAdmitsTheNext) {
  Ring ring(AdmissionRule::kCounting, {2.0}, 0.5, 2, 1000);
  ring.activate(1, 0.0);
  ring.activate(2, 1.0);
  for (int s = 0; s < 40; ++s) ring.step();
  EXPECT_EQ(ring.admittedCount(0), 2);
  ASSERT_EQ(ring.replies.size(), 1u);
  EXPECT_EQ(ring.replies[0].a, 1.0);
  EXPECT_EQ(ring.replies[0].b, 1.0);
}

// Runs a ring for `steps` steps, checking after each that no curve holds more than its capacity.
void runChecked(Ring& ring, int steps, const std::vector<int>& capacities) {
  for (int s = 0; s < steps; ++s) {
    ring.step();
    for (std::size_t c = 0; c < capacities.size(); ++c) {
      ASSERT_LE(ring.admittedCount(static_cast<int>(c)), capacities[c]) << "curve " << c << " step " << s;
    }
  }
}

TEST(CurveAdmission, OneAtATimeTheReplyIsOneOneExactlyWhileThereIsRoom) {
  // Members land anywhere (not spread out): the counting rule still answers from the true count.
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const int capacity = 2 + trial % 6;
    const double ud = 0.3;
    const double length = capacity * ud + 0.05;
    Ring ring(AdmissionRule::kCounting, {length}, ud, capacity + 3, 5);
    std::uniform_real_distribution<double> where(0.0, length);
    for (int i = 1; i <= capacity + 3; ++i) {
      ring.activate(i, where(rng));
      runChecked(ring, 120, {capacity});  // long enough for the reply and the landing
    }
    EXPECT_EQ(ring.admittedCount(0), capacity);
    ASSERT_GE(ring.replies.size(), static_cast<std::size_t>(capacity + 2));  // robot 1 founded the curve
    for (const auto& r : ring.replies) {
      EXPECT_EQ(r.a, 1.0);
      EXPECT_EQ(r.b, r.members_when_asked < capacity ? 1.0 : 0.0) << "members " << r.members_when_asked;
      EXPECT_LE(r.messages, 2 * r.members_when_asked) << "members " << r.members_when_asked;
    }
  }
}

TEST(CurveAdmission, RandomJoinOrdersNeverOverfillAndStayWithinTwoNMessages) {
  std::mt19937_64 rng(11);
  int requests = 0;
  int worst_ratio_hits = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int capacity = 2 + trial % 7;
    const double ud = 0.25;
    const double length = capacity * ud + 0.01 * (trial % 5);
    const int robots = capacity + 1 + trial % 4;
    for (AdmissionRule rule : {AdmissionRule::kCounting}) {
      Ring ring(rule, {length}, ud, robots, 1 + trial % 30);
      std::uniform_real_distribution<double> where(0.0, length);
      std::uniform_int_distribution<int> gap(0, 12);  // several robots often ask in the same step
      std::vector<int> order(static_cast<std::size_t>(robots));
      std::iota(order.begin(), order.end(), 1);
      std::shuffle(order.begin(), order.end(), rng);
      for (int i : order) {
        ring.activate(i, where(rng));
        runChecked(ring, gap(rng), {capacity});
      }
      runChecked(ring, 1200, {capacity});  // refused robots ask again after 10 s: still never more
      EXPECT_EQ(ring.admittedCount(0), capacity) << "trial " << trial;
      for (const auto& r : ring.replies) {
        ++requests;
        EXPECT_LE(r.messages, 2 * std::max(1, r.members_when_asked)) << "trial " << trial;
        worst_ratio_hits += r.messages == 2 * r.members_when_asked ? 1 : 0;
      }
    }
  }
  EXPECT_GT(requests, 300);
  EXPECT_GT(worst_ratio_hits, 0);  // the bound is reached (n = 1 and 2), so it is the right bound
}

TEST(CurveAdmission, ThesisRuleAdmitsAFifthWhileTheFourAreBunchedCountingRefuses) {
  // Capacity 4 (L = 2, u_d = 0.5). Four members bunched at 0, 0.1, 0.2, 0.3: the last one's gap
  // ahead is 1.7 > u_d, so Algorithm 2 says "room" although n = L / u_d.
  for (AdmissionRule rule : {AdmissionRule::kThesis, AdmissionRule::kCounting}) {
    Ring ring(rule, {2.0}, 0.5, 5, 0);
    for (int i = 1; i <= 4; ++i) {
      ring.activate(i, 0.1 * (i - 1));
      for (int s = 0; s < 100; ++s) ring.step();
    }
    ASSERT_EQ(ring.admittedCount(0), 4);
    ring.activate(5, 1.0);
    for (int s = 0; s < 100; ++s) ring.step();
    EXPECT_EQ(ring.admittedCount(0), rule == AdmissionRule::kThesis ? 5 : 4);
    EXPECT_EQ(ring.replies.back().b, rule == AdmissionRule::kThesis ? 1.0 : 0.0);
  }
}

TEST(CurveAdmission, TwoRequestsForTheLastPlaceOnlyOneGetsIt) {
  // Capacity 3 (L = 1.5, u_d = 0.5), two members spread out, two robots ask in the same step and
  // take 40 steps to land: the thesis's rule admits both, the reservation only one.
  for (AdmissionRule rule : {AdmissionRule::kThesis, AdmissionRule::kCounting}) {
    Ring ring(rule, {1.5}, 0.5, 4, 40);
    ring.activate(1, 0.0);
    for (int s = 0; s < 60; ++s) ring.step();
    ring.activate(2, 0.75);
    for (int s = 0; s < 100; ++s) ring.step();
    ASSERT_EQ(ring.admittedCount(0), 2);
    ring.activate(3, 0.375);
    ring.activate(4, 1.125);
    runChecked(ring, 100, {rule == AdmissionRule::kThesis ? 4 : 3});
    // Counted together, both may be refused; asking again (staggered) one of them gets the place.
    runChecked(ring, 600, {rule == AdmissionRule::kThesis ? 4 : 3});
    EXPECT_EQ(ring.admittedCount(0), rule == AdmissionRule::kThesis ? 4 : 3);
  }
}

TEST(CurveAdmission, RefusedByAFullCurveTriesTheNextThenStops) {
  // Task list: capacities 2 and 3; seven robots, one after another.
  Ring ring(AdmissionRule::kCounting, {1.0, 1.5}, 0.5, 7, 5);
  for (int i = 1; i <= 7; ++i) {
    ring.activate(i, 0.13 * i);
    runChecked(ring, 80, {2, 3});
  }
  EXPECT_EQ(ring.admittedCount(0), 2);
  EXPECT_EQ(ring.admittedCount(1), 3);
}

}  // namespace
}  // namespace morepucks
