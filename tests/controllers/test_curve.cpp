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

#include "morepucks/control/registry.hpp"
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
  int members_most;        // the most members there were between the request and the reply
};

class Ring {
 public:
  Ring(AdmissionRule rule, std::vector<double> lengths, double ud, int robots, int travel_steps)
      : lengths_(std::move(lengths)), travel_(travel_steps), counting_(rule == AdmissionRule::counting) {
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

  /// Each robot sees each other robot's abscissa off by its own fixed amount in [-m, m]: members
  /// order the ring differently (a robot's successor is not everybody's), as poses measured by
  /// different robots of robots still moving to their places do.
  void setViewJitter(double m) { jitter_m_ = m; }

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
      // Counting rule: the ring is the announced members, landed or not (on the robots, from kMember
      // broadcasts); the thesis's rule: the robots on the curve.
      auto in_ring = [&](const RingRobot& r, int id) {
        return (counting_ || r.s_m) && curve_of_[static_cast<std::size_t>(id)] == static_cast<int>(c);
      };
      const bool mine = in_ring(me, i);
      v.self_on_curve = mine;
      v.gap_next_m = v.gap_prev_m = l;
      for (int j : active_) {
        const auto& o = robots_.at(j);
        if (j == i || !in_ring(o, j)) continue;
        v.on_curve.push_back(RobotId{j});
        if (!mine) continue;
        const double seen_s_m = o.landing_s_m + jitter_m_ * std::sin(12.9898 * i + 78.233 * j);
        const double ahead = std::fmod(seen_s_m - me.landing_s_m + 4.0 * l, l);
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
    if (o.topic == kReply) {
      int now = 0;  // others may have been admitted while the request went round
      for (int j : active_) now += curve_of_[static_cast<std::size_t>(j)] == static_cast<int>(o.data[2]) ? 1 : 0;
      replies.push_back({k, o.data[0], o.data[1], asked_[k].first, asked_[k].second, std::max(now, asked_[k].first)});
    }
    in_flight_.push_back({to, control::Message{RobotId{from}, o.recipient, o.topic, o.data, t}});
  }

  std::vector<double> lengths_;
  int travel_;
  bool counting_;
  AdmissionConfig config_;
  std::map<int, RingRobot> robots_;
  std::vector<int> active_;
  std::vector<int> curve_of_;
  std::vector<std::pair<int, control::Message>> in_flight_;
  std::map<int, std::pair<int, int>> asked_;
  int step_ = 0;
  double jitter_m_ = 0.0;
};

TEST(CurveAdmission, FirstRobotFoundsAnEmptyCurveAndAdmitsTheNext) {
  Ring ring(AdmissionRule::counting, {2.0}, 0.5, 2, 1000);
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
    Ring ring(AdmissionRule::counting, {length}, ud, capacity + 3, 5);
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
    for (AdmissionRule rule : {AdmissionRule::counting}) {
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
        EXPECT_LE(r.messages, 2 * std::max(1, r.members_most)) << "trial " << trial;
        worst_ratio_hits += r.messages == 2 * r.members_most ? 1 : 0;
      }
    }
  }
  EXPECT_GT(requests, 300);
  EXPECT_GT(worst_ratio_hits, 0);  // the bound is reached (n = 1 and 2), so it is the right bound
}

TEST(CurveAdmission, MembersOrderingTheRingDifferentlyStillCountEveryMemberOnce) {
  // Every member sees the others' places off by up to half a spacing, so the successors they pick do
  // not form one cycle: a request that went only from successor to successor came back to its first
  // member before visiting them all, counted too few and overfilled the curve. It goes on to every
  // announced member not yet visited, so the count stays exact.
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const int capacity = 3 + trial % 5;
    const double ud = 0.25;
    const double length = capacity * ud + 0.02;
    Ring ring(AdmissionRule::counting, {length}, ud, capacity + 3, 1 + trial % 10);
    ring.setViewJitter(0.5 * ud);
    std::uniform_real_distribution<double> where(0.0, length);
    std::uniform_int_distribution<int> gap(0, 8);
    for (int i = 1; i <= capacity + 3; ++i) {
      ring.activate(i, where(rng));
      runChecked(ring, gap(rng), {capacity});
    }
    runChecked(ring, 600, {capacity});
    EXPECT_EQ(ring.admittedCount(0), capacity) << "trial " << trial;
  }
}

TEST(CurveAdmission, ThesisRuleAdmitsAFifthWhileTheFourAreBunchedCountingRefuses) {
  // Capacity 4 (L = 2, u_d = 0.5). Four members bunched at 0, 0.1, 0.2, 0.3: the last one's gap
  // ahead is 1.7 > u_d, so Algorithm 2 says "room" although n = L / u_d.
  for (AdmissionRule rule : {AdmissionRule::thesis, AdmissionRule::counting}) {
    Ring ring(rule, {2.0}, 0.5, 5, 0);
    for (int i = 1; i <= 4; ++i) {
      ring.activate(i, 0.1 * (i - 1));
      for (int s = 0; s < 100; ++s) ring.step();
    }
    ASSERT_EQ(ring.admittedCount(0), 4);
    ring.activate(5, 1.0);
    for (int s = 0; s < 100; ++s) ring.step();
    EXPECT_EQ(ring.admittedCount(0), rule == AdmissionRule::thesis ? 5 : 4);
    EXPECT_EQ(ring.replies.back().b, rule == AdmissionRule::thesis ? 1.0 : 0.0);
  }
}

TEST(CurveAdmission, TwoRequestsForTheLastPlaceOnlyOneGetsIt) {
  // Capacity 3 (L = 1.5, u_d = 0.5), two members spread out, two robots ask in the same step and
  // take 40 steps to land: the thesis's rule admits both, the reservation only one.
  for (AdmissionRule rule : {AdmissionRule::thesis, AdmissionRule::counting}) {
    Ring ring(rule, {1.5}, 0.5, 4, 40);
    ring.activate(1, 0.0);
    for (int s = 0; s < 60; ++s) ring.step();
    ring.activate(2, 0.75);
    for (int s = 0; s < 100; ++s) ring.step();
    ASSERT_EQ(ring.admittedCount(0), 2);
    ring.activate(3, 0.375);
    ring.activate(4, 1.125);
    runChecked(ring, 100, {rule == AdmissionRule::thesis ? 4 : 3});
    // Counted together, both may be refused; asking again (staggered) one of them gets the place.
    runChecked(ring, 600, {rule == AdmissionRule::thesis ? 4 : 3});
    EXPECT_EQ(ring.admittedCount(0), rule == AdmissionRule::thesis ? 4 : 3);
  }
}

TEST(CurveAdmission, RefusedByAFullCurveTriesTheNextThenStops) {
  // Task list: capacities 2 and 3; seven robots, one after another.
  Ring ring(AdmissionRule::counting, {1.0, 1.5}, 0.5, 7, 5);
  for (int i = 1; i <= 7; ++i) {
    ring.activate(i, 0.13 * i);
    runChecked(ring, 80, {2, 3});
  }
  EXPECT_EQ(ring.admittedCount(0), 2);
  EXPECT_EQ(ring.admittedCount(1), 3);
}

// ---------------------------------------------------------------------------------------------
// The law's terms against closed forms.

using controllers::curve::CurveGains;
using controllers::curve::CurveNeighbour;
using controllers::curve::CurveVariant;
using controllers::curve::SpacingLaw;
using controllers::curve::TrackedCurve;

TEST(CurveLaw, ImplicitOnTheEllipseMovesAlongTheCounterClockwiseTangent) {
  const double a = 0.6, b = 0.45;
  const TrackedCurve c(ClosedCurve::ellipse({1.0, 0.75}, a, b), CurveVariant::implicit, 0, {}, 0.0);
  CurveGains g;
  g.omega_m_s2 = 2.0;
  for (double phi : {0.0, 0.7, 2.0, 3.5, 5.1}) {
    const Vec2 on{1.0 + a * std::cos(phi), 0.75 + b * std::sin(phi)};
    Vec2 t{-a * std::sin(phi), b * std::cos(phi)};  // d/dphi of the parametrisation: counter-clockwise
    t = t / norm(t);
    const Vec2 f = c.force(1, on, 0.0, {}, g);
    EXPECT_NEAR(f.x, 2.0 * t.x, 1e-9);
    EXPECT_NEAR(f.y, 2.0 * t.y, 1e-9);
    // Outside along the normal, the attraction points back in: -K f grad f / |grad f|^2.
    const Vec2 n{std::cos(phi) / a, std::sin(phi) / b};
    const Vec2 out = on + n / norm(n) * 0.05;
    const Vec2 fo = c.force(1, out, 0.0, {}, g);
    EXPECT_LT(dot(fo - t * 2.0, n), 0.0);
  }
}

TEST(CurveLaw, DiscretisedPullsToThePointOmegaAheadAChordOfTheCircle) {
  const double r = 0.4;
  const int n = 400, omega = 5;
  const TrackedCurve c(ClosedCurve::circle({1.0, 0.75}, r), CurveVariant::discretised, n, {}, 0.0);
  CurveGains g;
  g.k_1_s2 = 100.0;
  g.omega_points = omega;
  const Vec2 p{1.0 + r, 0.75};  // vertex 0
  const Vec2 f = c.force(1, p, 0.0, {}, g);
  const double chord = 2.0 * r * std::sin(kPi * omega / n);
  EXPECT_NEAR(norm(f), 100.0 * chord, 1e-9);
  EXPECT_GT(f.y, 0.0);  // counter-clockwise from (R, 0)
  EXPECT_EQ(c.capacity(0.4), static_cast<int>(std::floor(kTwoPi * r / 0.4)));
}

TEST(CurveLaw, SpacingTermThesisJumpsAtUdContinuousVanishesThere) {
  const double r = 0.5;
  const TrackedCurve c(ClosedCurve::circle({1.0, 0.75}, r), CurveVariant::parametric, 0, {}, 0.0);
  CurveGains g;
  g.omega_m_s2 = 0.0;
  g.kr_1_s2 = 0.0;
  g.ku_1_s2 = 10.0;
  g.ud_m = 0.3;
  const Vec2 me{1.0 + r, 0.75};
  auto along = [&](double arc, SpacingLaw law) {
    g.spacing = law;
    const Vec2 other{1.0 + r * std::cos(-arc / r), 0.75 + r * std::sin(-arc / r)};  // behind by arc
    return c.force(1, me, 0.0, {CurveNeighbour{2, other}}, g).y;                    // tangent at (R, 0) is +y
  };
  EXPECT_NEAR(along(0.1, SpacingLaw::thesis), 10.0 * 0.1, 1e-9);
  EXPECT_NEAR(along(0.2999, SpacingLaw::thesis), 10.0 * 0.2999, 1e-9);
  EXPECT_NEAR(along(0.3001, SpacingLaw::thesis), 0.0, 1e-12);
  EXPECT_NEAR(along(0.1, SpacingLaw::continuous), 10.0 * 0.2, 1e-9);
  EXPECT_NEAR(along(0.2999, SpacingLaw::continuous), 10.0 * 0.0001, 1e-9);
  EXPECT_NEAR(along(0.3001, SpacingLaw::continuous), 0.0, 1e-12);
}

TEST(CurveLaw, RotatingCurveIsTheFixedLawSeenInTheTurningFrame) {
  // Eq. 3.44: at time t the curve is M(Omega t) applied to it about the centre; the law there is the
  // fixed law rotated, plus the frame's velocity in the command.
  const Vec2 c{1.0, 0.75};
  const double w = 0.3;
  const TrackedCurve fixed(ClosedCurve::ellipse(c, 0.6, 0.45), CurveVariant::parametric, 0, c, 0.0);
  const TrackedCurve turning(ClosedCurve::ellipse(c, 0.6, 0.45), CurveVariant::parametric, 0, c, w);
  CurveGains g;
  const double t = 2.0;
  for (const Vec2 p : {Vec2{1.5, 0.9}, Vec2{0.7, 0.3}, Vec2{1.0, 1.3}}) {
    const Vec2 pt = c + rotate(p - c, w * t);
    const Vec2 expected = rotate(fixed.force(1, p, 0.0, {}, g), w * t);
    const Vec2 got = turning.force(1, pt, t, {}, g);
    EXPECT_NEAR(got.x, expected.x, 1e-9);
    EXPECT_NEAR(got.y, expected.y, 1e-9);
    EXPECT_NEAR(turning.distance_m(pt, t), fixed.distance_m(p, 0.0), 1e-12);
    const Vec2 v = turning.frameVelocity(pt);
    EXPECT_NEAR(dot(v, pt - c), 0.0, 1e-12);
    EXPECT_NEAR(norm(v), w * norm(pt - c), 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Closed loop through the simulator.

std::string pointScenario(const std::string& geometry, const std::string& params, const std::string& model,
                          double duration) {
  return R"({"duration_s": )" + std::to_string(duration) + R"(, "collisions": false, "geometry": )" + geometry +
         R"(, "defaults": {"model": )" + model + R"(, "controller": {"name": "curve_tracking", "params": )" + params +
         R"(}},
         "robots": [{"id": 1, "pose": [0.3, 0.2, 0]}, {"id": 2, "pose": [1.8, 0.3, 0]}, {"id": 3, "pose": [1.0, 1.4, 0]}]})";
}

double diag(const sim::SimRobot& r, const std::string& name) {
  for (const auto& d : r.diagnostics) {
    if (d.name == name) return d.value;
  }
  return std::nan("");
}

constexpr const char* kEllipse = R"({"c": {"type": "ellipse", "center_m": [1.0, 0.75], "semi_axes_m": [0.6, 0.45]}})";
constexpr const char* kSpline =
    R"({"c": {"type": "bspline", "control_points_m": [[0.4, 0.5], [0.7, 0.35], [1.5, 0.4], [1.7, 0.8], [1.4, 1.15], [0.6, 1.1]]}})";
constexpr const char* kPointMass = R"({"type": "double_integrator", "max_speed_m_s": 1.0, "max_accel_m_s2": 50})";

TEST(CurveTracking, PointMassesConvergeAndMoveAtOmegaOverB) {
  // Continuous laws: along the curve the thesis's steady speed is omega / b (Eq. 3.64).
  // The discretised variant (omega in points) is shown converging on the same ellipse.
  for (const std::string variant : {"implicit", "parametric", "discretised"}) {
    const auto s = sim::parseScenario(
        pointScenario(
            kEllipse,
            std::string(
                R"({"curves": "c", "admission": "none", "omega_m_s2": 1.2, "max_speed_m_s": 1.0, "variant": ")") +
                variant + R"("})",
            kPointMass, 25.0),
        "t");
    sim::Simulator sim(s);
    sim.runUntil(25.0);
    const ClosedCurve e = ClosedCurve::ellipse({1.0, 0.75}, 0.6, 0.45);
    for (const auto& r : sim.robots()) {
      EXPECT_LT(e.closest(r.body.pose().position()).distance_m, 2e-3) << variant;
      if (variant != "discretised") {
        EXPECT_NEAR(diag(r, "curve_speed_m_s"), 1.2 / 15.0, 0.004) << variant;
      }
      EXPECT_GT(diag(r, "curve_speed_m_s"), 0.01) << variant;
    }
  }
}

TEST(CurveTracking, AccelerationLawOnAPointMassTendsToOmegaOverBAsEq363Says) {
  // command = acceleration sends Eq. 3.45 itself to a point mass x'' = u (Eq. 3.1, no model
  // damping). A robot at rest on the ellipse then speeds up along it as Eq. 3.63 with c = -omega/b:
  // v(t) = (omega / b)(1 - exp(-b t)), tending to omega / b (Eq. 3.64), not reaching it at once as
  // the velocity command does. The speed is measured from the body's arc-length abscissa (truth).
  const double omega = 0.2, b = 2.0;
  const auto s = sim::parseScenario(
      R"({"duration_s": 8, "collisions": false, "control_period_s": 0.02, "geometry": )" + std::string(kEllipse) +
          R"(, "defaults": {"model": {"type": "double_integrator", "damping_1_s": 0.0, "max_speed_m_s": 1.0,
          "max_accel_m_s2": 50}, "controller": {"name": "curve_tracking", "params": {"curves": "c", "admission": "none",
          "variant": "implicit", "command": "acceleration", "omega_m_s2": 0.2, "damping_1_s": 2.0, "max_speed_m_s": 1.0}}},
          "robots": [{"id": 1, "pose": [1.6, 0.75, 0]}]})",
      "t");
  sim::Simulator sim(s);
  const ClosedCurve e = ClosedCurve::ellipse({1.0, 0.75}, 0.6, 0.45);
  const auto abscissa = [&] { return e.closest(sim.robots()[0].body.pose().position()).s_m; };
  for (const double t : {0.25, 0.5, 1.0, 2.0, 4.0, 7.9}) {
    sim.runUntil(t - 0.05);
    const double s0 = abscissa();
    sim.runUntil(t + 0.05);
    const double speed = std::remainder(abscissa() - s0, e.length_m()) / 0.1;
    const double expected = omega / b * (1.0 - std::exp(-b * t));
    EXPECT_NEAR(speed, expected, 0.05 * omega / b) << "t = " << t;
    EXPECT_LT(e.closest(sim.robots()[0].body.pose().position()).distance_m, 5e-3) << "t = " << t;
  }
  EXPECT_LT(std::abs(diag(sim.robots()[0], "curve_speed_m_s") - omega / b), 0.01 * omega / b);
}

TEST(CurveTracking, AccelerationLawOnNoCurveBrakesThePointMass) {
  // A robot still seeking admission (its first step: no reply yet) is on no curve. The velocity law
  // then commands zero velocity; the acceleration law commands the damping alone, -b x', so a point
  // mass without model damping stops instead of coasting on.
  const auto& reg = control::ControllerRegistry::instance();
  auto f = reg.create("curve_tracking",
                      reg.resolve("curve_tracking", {{"command", std::string("acceleration")}, {"damping_1_s", 4.0}}));
  control::ResetContext ctx;
  ctx.self = RobotId{1};
  ctx.group = {RobotId{1}, RobotId{2}};
  f->reset(ctx);
  control::ControlInput in;
  in.self = RobotId{1};
  in.pose = {0.2, 0.2, 0.0};
  in.point_velocity = {0.05, -0.02};
  const auto out = f->step(in);
  ASSERT_EQ(out.command.kind, control::CommandKind::acceleration);
  const auto index = std::find_if(out.diagnostics.begin(), out.diagnostics.end(),
                                  [](const control::Diagnostic& d) { return d.name == "curve_index"; });
  ASSERT_NE(index, out.diagnostics.end());
  EXPECT_EQ(index->value, -1.0) << "seeking";
  EXPECT_NEAR(out.command.planar.x, -0.2, 1e-12);
  EXPECT_NEAR(out.command.planar.y, 0.08, 1e-12);
}

TEST(CurveTracking, EveryVariantConvergesOnANonUniformBSpline) {
  for (const char* variant : {"parametric", "discretised"}) {
    const auto s = sim::parseScenario(
        pointScenario(
            kSpline,
            std::string(R"({"curves": "c", "admission": "none", "omega_points": 2, "variant": ")") + variant + R"("})",
            R"({"type": "single_integrator"})", 40.0),
        "t");
    sim::Simulator sim(s);
    sim.runUntil(40.0);
    const ClosedCurve spline =
        ClosedCurve::bspline({{0.4, 0.5}, {0.7, 0.35}, {1.5, 0.4}, {1.7, 0.8}, {1.4, 1.15}, {0.6, 1.1}});
    for (const auto& r : sim.robots()) {
      EXPECT_LT(spline.closest(r.body.pose().position()).distance_m, 3e-3) << variant;
      EXPECT_GT(diag(r, "curve_speed_m_s"), 0.01) << variant;  // counter-clockwise for omega > 0
    }
  }
}

TEST(CurveTracking, DiscretisedRobotIsFasterWhereThePointsAreSparser) {
  // A circle sampled with 300 points on its upper half and 60 on its lower half: the look-ahead of
  // omega points spans five times the arc below, so the speed there is about five times higher.
  std::string pts = "[";
  for (int i = 0; i < 360; ++i) {
    const double phi = i < 300 ? kPi * i / 300.0 : kPi + kPi * (i - 300) / 60.0;
    pts += (i ? "," : "") + std::string("[") + std::to_string(1.0 + 0.4 * std::cos(phi)) + "," +
           std::to_string(0.75 + 0.4 * std::sin(phi)) + "]";
  }
  pts += "]";
  const auto s = sim::parseScenario(
      R"({"duration_s": 60, "collisions": false, "geometry": {"c": {"type": "polyline", "points_m": )" + pts +
          R"(}}, "defaults": {"model": {"type": "single_integrator", "max_speed_m_s": 1.0}, "controller": {"name": "curve_tracking",
          "params": {"curves": "c", "admission": "none", "variant": "discretised", "omega_points": 2, "attraction_gain_1_s2": 100, "max_speed_m_s": 1.0}}},
          "robots": [{"id": 1, "pose": [1.4, 0.75, 0]}]})",
      "t");
  sim::Simulator sim(s);
  double upper = 0.0, lower = 0.0;
  int nu = 0, nl = 0;
  for (double t = 5.0; t <= 60.0; t += 0.05) {
    sim.runUntil(t);
    const auto& r = sim.robots()[0];
    const double y = r.body.pose().y_m - 0.75;
    const double v = diag(r, "curve_speed_m_s");
    if (y > 0.2) upper += v, ++nu;
    if (y < -0.2) lower += v, ++nl;
  }
  ASSERT_GT(nu, 10);
  ASSERT_GT(nl, 10);
  const double ratio = (lower / nl) / (upper / nu);
  EXPECT_NEAR(ratio, 5.0, 0.75);
  // Dense half: the chord of 2 points (2 R sin(pi / 300)) at K / b = 100 / 15 per second.
  EXPECT_NEAR(upper / nu, 100.0 / 15.0 * 2.0 * 0.4 * std::sin(kPi / 300.0), 0.003);
}

TEST(CurveTracking, DiscretisedLawOnAnUnevenlySampledBSplineTracksItAndSpeedsUpWhereSparse) {
  // The non-uniform B-spline given as points sampled unevenly along it: 200 on the first half of its
  // length, 40 on the second. The robot stays on the spline within the sag of the chords it follows
  // and, omega being a number of points, moves about five times faster along the sparse half.
  const ClosedCurve spline =
      ClosedCurve::bspline({{0.4, 0.5}, {0.7, 0.35}, {1.5, 0.4}, {1.7, 0.8}, {1.4, 1.15}, {0.6, 1.1}});
  const double l = spline.length_m();
  std::vector<Vec2> points;
  std::string pts = "[";
  for (int i = 0; i < 240; ++i) {
    const double s_m = i < 200 ? 0.5 * l * i / 200.0 : 0.5 * l + 0.5 * l * (i - 200) / 40.0;
    points.push_back(spline.point(s_m));
    pts += (i ? "," : "") + std::string("[") + std::to_string(points.back().x) + "," + std::to_string(points.back().y) +
           "]";
  }
  pts += "]";
  // The law pulls towards the point omega = 2 points past the nearest point, and the robot is up to
  // one point behind that: it rides chords spanning 2 to 3 points, and its distance to the spline is
  // bounded by their sag (largest on the sparse half).
  const auto sag = [&](std::size_t span) {
    double worst = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Vec2 mid = (points[i] + points[(i + span) % points.size()]) * 0.5;
      worst = std::max(worst, spline.closest(mid).distance_m);
    }
    return worst;
  };
  const Vec2 start = spline.point(0.05 * l);
  const auto s = sim::parseScenario(
      R"({"duration_s": 60, "collisions": false, "geometry": {"c": {"type": "polyline", "points_m": )" + pts +
          R"(}}, "defaults": {"model": {"type": "single_integrator", "max_speed_m_s": 1.0}, "controller": {"name": "curve_tracking",
          "params": {"curves": "c", "admission": "none", "variant": "discretised", "omega_points": 2, "max_speed_m_s": 1.0,
                     "attraction_gain_1_s2": 25}}},
          "robots": [{"id": 1, "pose": [)" +
          std::to_string(start.x) + "," + std::to_string(start.y) + R"(, 0]}]})",
      "t");
  sim::Simulator sim(s);
  double dense = 0.0, sparse = 0.0, worst_m = 0.0, worst_at_jumps_m = 0.0;
  int nd = 0, ns = 0;
  for (double t = 2.0; t <= 60.0; t += 0.05) {
    sim.runUntil(t);
    const auto& r = sim.robots()[0];
    const CurveProjection at = spline.closest(r.body.pose().position());
    const bool away_from_the_jumps = (at.s_m > 0.1 * l && at.s_m < 0.4 * l) || (at.s_m > 0.6 * l && at.s_m < 0.9 * l);
    (away_from_the_jumps ? worst_m : worst_at_jumps_m) =
        std::max(away_from_the_jumps ? worst_m : worst_at_jumps_m, at.distance_m);
    const double v = diag(r, "curve_speed_m_s");
    if (at.s_m > 0.1 * l && at.s_m < 0.4 * l) dense += v, ++nd;
    if (at.s_m > 0.6 * l && at.s_m < 0.9 * l) sparse += v, ++ns;
  }
  ASSERT_GT(nd, 10);
  ASSERT_GT(ns, 10);
  EXPECT_LT(worst_m, sag(3) + 5e-4) << "on the spline, up to the sag of the chords it rides";
  EXPECT_GT(worst_m, sag(2)) << "and it does ride them (the bound is not vacuous)";
  // Where the spacing jumps five-fold the look-ahead point leaps ahead and the robot, speeding up,
  // cuts the corner: about 8 mm at the dense-to-sparse jump.
  EXPECT_LT(worst_at_jumps_m, 0.01);
  EXPECT_NEAR((sparse / ns) / (dense / nd), 5.0, 1.0);
}

TEST(CurveTracking, ShippedEllipseEpucksTrackWithinACentimetreAndKeepApart) {
  auto s = sim::loadScenario(std::string(MOREPUCKS_SOURCE_DIR) + "/config/scenarios/thesis/curve-ellipse.json", 2);
  sim::Simulator sim(s);
  double closest = 1.0;
  for (double t = 0.05; t <= 60.0; t += 0.05) {
    sim.runUntil(t);
    closest = std::min(closest, sim.minimumDistance());
  }
  EXPECT_GT(closest, 0.075);
  int on = 0;
  for (const auto& r : sim.robots()) {
    if (!r.active) continue;
    EXPECT_EQ(diag(r, "curve_index"), 0.0);
    if (r.joined_at_s && 60.0 - *r.joined_at_s >= 15.0) {
      EXPECT_LT(diag(r, "curve_error_m"), 0.01) << r.spec.id.value;
      EXPECT_GT(diag(r, "curve_speed_m_s"), 0.05);
      ++on;
    }
  }
  EXPECT_EQ(on, 7);
}

TEST(CurveTracking, ShippedAdmissionFillsTheFirstCurveThenTheSecondAndStopsTheRest) {
  auto s = sim::loadScenario(std::string(MOREPUCKS_SOURCE_DIR) + "/config/scenarios/thesis/curve-admission.json", 1);
  sim::Simulator sim(s);
  for (double t = 0.5; t <= 45.0; t += 0.5) {
    sim.runUntil(t);
    int first = 0, second = 0;
    for (const auto& r : sim.robots()) {
      if (!r.active) continue;
      first += diag(r, "curve_index") == 0.0 ? 1 : 0;
      second += diag(r, "curve_index") == 1.0 ? 1 : 0;
    }
    ASSERT_LE(first, 4) << t;
    ASSERT_LE(second, 4) << t;
  }
  std::vector<int> count(3, 0);
  for (const auto& r : sim.robots()) {
    const double c = diag(r, "curve_index");
    ++count[static_cast<std::size_t>(c + 1)];
    if (c < 0) {
      EXPECT_LT(norm(Vec2{r.body.twist().vx_m_s, r.body.twist().vy_m_s}), 1e-3);  // stopped
    }
  }
  EXPECT_EQ(count[1], 4);
  EXPECT_EQ(count[2], 4);
  EXPECT_EQ(count[0], 2);
}

TEST(CurveTracking, ShippedAdmissionPerCurveDiagnosticsCountFourFourAndTwoOnNone) {
  // The per-robot on_curve_i / on_no_curve diagnostics give the exact counts, not only a mean index.
  for (const std::uint64_t seed : {3u, 7u}) {
    auto s =
        sim::loadScenario(std::string(MOREPUCKS_SOURCE_DIR) + "/config/scenarios/thesis/curve-admission.json", seed);
    sim::Simulator sim(s);
    sim.runUntil(45.0);
    int first = 0, second = 0, refused = 0;
    for (const auto& r : sim.robots()) {
      first += diag(r, "on_curve_0") == 1.0 ? 1 : 0;
      second += diag(r, "on_curve_1") == 1.0 ? 1 : 0;
      if (diag(r, "on_no_curve") == 1.0) {
        ++refused;
        EXPECT_EQ(diag(r, "curve_index"), -1.0);
        EXPECT_LT(norm(Vec2{r.body.twist().vx_m_s, r.body.twist().vy_m_s}), 1e-3) << seed;  // stopped
      }
    }
    EXPECT_EQ(first, 4) << seed;
    EXPECT_EQ(second, 4) << seed;
    EXPECT_EQ(refused, 2) << seed;
  }
}

}  // namespace
}  // namespace morepucks
