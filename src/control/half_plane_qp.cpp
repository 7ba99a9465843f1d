// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/half_plane_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace morepucks::control {

namespace {

constexpr double kTolerance = 1e-12;

/// A half-plane with a unit normal: n'u >= c.
struct Line {
  Vec2 n;
  double c = 0.0;
};

bool feasible(Vec2 u, const std::vector<Line>& lines, double radius) {
  if (dot(u, u) > radius * radius * (1.0 + 1e-12) + kTolerance) {
    return false;
  }
  return std::all_of(lines.begin(), lines.end(), [&](const Line& l) { return dot(l.n, u) >= l.c - 1e-10; });
}

/// The closest feasible candidate to `nominal`, or nullopt-like {false} when none is feasible.
struct Best {
  bool found = false;
  Vec2 u;
  double d2 = std::numeric_limits<double>::infinity();
  void offer(Vec2 v, Vec2 nominal, const std::vector<Line>& lines, double radius) {
    const Vec2 e = v - nominal;
    const double d = dot(e, e);
    if (d < d2 && feasible(v, lines, radius)) {
      found = true;
      u = v;
      d2 = d;
    }
  }
};

/// The points where the line n'u = c meets the circle |u| = radius (0, 1 or 2 of them).
void offerCircleCrossings(const Line& l, double radius, Vec2 nominal, const std::vector<Line>& lines, Best& best) {
  const Vec2 foot = l.n * l.c;
  const double h2 = radius * radius - l.c * l.c;
  if (h2 < 0.0) {
    return;
  }
  const Vec2 along{-l.n.y, l.n.x};
  const double h = std::sqrt(h2);
  best.offer(foot + along * h, nominal, lines, radius);
  best.offer(foot - along * h, nominal, lines, radius);
}

Best solve(Vec2 nominal, const std::vector<Line>& lines, double radius) {
  Best best;
  const double n2 = dot(nominal, nominal);
  const Vec2 inside = n2 > radius * radius ? nominal * (radius / std::sqrt(n2)) : nominal;
  best.offer(inside, nominal, lines, radius);
  if (best.found) {
    return best;  // the disc's point closest to the nominal (the nominal itself when inside) is feasible
  }
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const Line& l = lines[k];
    best.offer(nominal + l.n * (l.c - dot(l.n, nominal)), nominal, lines, radius);
    offerCircleCrossings(l, radius, nominal, lines, best);
    for (std::size_t j = k + 1; j < lines.size(); ++j) {
      const Line& m = lines[j];
      const double det = l.n.x * m.n.y - l.n.y * m.n.x;
      if (std::abs(det) > 1e-12) {
        best.offer({(l.c * m.n.y - m.c * l.n.y) / det, (l.n.x * m.c - m.n.x * l.c) / det}, nominal, lines, radius);
      }
    }
  }
  return best;
}

std::vector<Line> relaxed(const std::vector<Line>& lines, double t) {
  std::vector<Line> out = lines;
  for (Line& l : out) {
    l.c -= t;
  }
  return out;
}

}  // namespace

HalfPlaneQpResult closestFeasible(Vec2 nominal, const std::vector<HalfPlane>& constraints, double radius) {
  std::vector<Line> lines;
  for (const HalfPlane& h : constraints) {
    const double norm = std::sqrt(dot(h.a, h.a));
    if (norm > 0.0 && h.b / norm > -radius) {  // else the whole disc meets it
      lines.push_back({h.a / norm, h.b / norm});
    }
  }
  const Best best = solve(nominal, lines, radius);
  if (best.found) {
    return {best.u, true, 0.0};
  }
  // Infeasible: the least t for which every half-plane moved back by t admits a point of the disc.
  // u = 0 is feasible at t = max c (the disc's centre), so t lies in [0, that].
  double hi = 0.0;
  for (const Line& l : lines) {
    hi = std::max(hi, l.c);
  }
  double lo = 0.0;
  for (int i = 0; i < 60 && hi - lo > 1e-12 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (solve(nominal, relaxed(lines, mid), radius).found ? hi : lo) = mid;
  }
  const Best relaxed_best = solve(nominal, relaxed(lines, hi), radius);
  return {relaxed_best.found ? relaxed_best.u : Vec2{0.0, 0.0}, false, hi};
}

}  // namespace morepucks::control
