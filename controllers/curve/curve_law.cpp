// SPDX-License-Identifier: GPL-3.0-or-later
// The closed-curve tracking law of thesis §3.3 (see curve_law.hpp).
#include "curve_law.hpp"

#include <cmath>
#include <limits>

#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers::curve {
namespace {

std::vector<Vec2> discretise(const ClosedCurve& c, CurveVariant variant, int points) {
  if (variant != CurveVariant::discretised) return {};
  if (c.kind() == CurveKind::polyline) return c.definingPoints();
  return c.sample(points);
}

ClosedCurve base(const ClosedCurve& c, const std::vector<Vec2>& points) {
  return points.empty() ? c : ClosedCurve::polyline(points);
}

Vec2 leftNormal(Vec2 v) {
  return {-v.y, v.x};
}

}  // namespace

TrackedCurve::TrackedCurve(ClosedCurve curve, CurveVariant variant, int points, Vec2 rotation_center_m,
                           double rotation_rad_s)
    : curve_(std::move(curve)),
      variant_(variant),
      points_(discretise(curve_, variant, points)),
      polyline_(base(curve_, points_)),
      orientation_(polyline_.counterClockwise() ? 1.0 : -1.0),
      center_m_(rotation_center_m),
      rotation_rad_s_(rotation_rad_s) {
  if (variant == CurveVariant::implicit && !curve_.isImplicit()) {
    throw InvalidArgument("the implicit variant needs a circle or an ellipse (f(x) = 0)");
  }
}

int TrackedCurve::capacity(double ud_m) const {
  return static_cast<int>(std::floor(curve_.length_m() / ud_m + 1e-9));
}

Vec2 TrackedCurve::toCurveFrame(Vec2 p_m, double t_s) const {
  if (rotation_rad_s_ == 0.0) return p_m;
  return center_m_ + rotate(p_m - center_m_, -rotation_rad_s_ * t_s);
}

Vec2 TrackedCurve::fromCurveFrame(Vec2 v, double t_s) const {
  if (rotation_rad_s_ == 0.0) return v;
  return rotate(v, rotation_rad_s_ * t_s);
}

Vec2 TrackedCurve::frameVelocity(Vec2 p_m) const {
  return leftNormal(p_m - center_m_) * rotation_rad_s_;
}

double TrackedCurve::abscissaCcw_m(Vec2 p_m, double t_s) const {
  const double s = polyline_.closest(toCurveFrame(p_m, t_s)).s_m;
  return orientation_ > 0.0 ? s : polyline_.wrap(-s);
}

double TrackedCurve::distance_m(Vec2 p_m, double t_s) const {
  return curve_.closest(toCurveFrame(p_m, t_s)).distance_m;
}

double TrackedCurve::arcCcw_m(double from_m, double to_m) const {
  return polyline_.signedArcDistance_m(from_m, to_m);
}

Vec2 TrackedCurve::attractionAndMotion(Vec2 q, const CurveGains& g, Vec2& tangent_ccw) const {
  switch (variant_) {
    case CurveVariant::implicit: {
      // -K grad f^2 scaled by 1/(2 |grad f|^2): the same direction, and -K d n near the curve, so
      // that K has one unit (1/s^2) in every variant. f_t = ω R_θ (-grad f^2 / |grad f^2|) is the
      // counter-clockwise tangent on both sides (Eqs. 3.46-3.48).
      const double f = curve_.implicitValue(q);
      const Vec2 grad = curve_.implicitGradient_1_m(q);
      const double n2 = dot(grad, grad);
      if (n2 < 1e-18) {  // the centre: no direction to go (x_p of Eq. 3.49 undefined)
        const auto pr = curve_.closest(q);
        tangent_ccw = pr.tangent * orientation_;
        return tangent_ccw * g.omega_m_s2;
      }
      tangent_ccw = leftNormal(grad / std::sqrt(n2));
      return grad * (-g.k_1_s2 * f / n2) + tangent_ccw * g.omega_m_s2;
    }
    case CurveVariant::parametric: {  // Eqs. 3.65-3.67, -K d n = -grad(K d^2 / 2)
      const auto pr = curve_.closest(q);
      tangent_ccw = pr.tangent * orientation_;
      return (pr.point_m - q) * g.k_1_s2 + tangent_ccw * g.omega_m_s2;
    }
    case CurveVariant::discretised: {  // Eqs. 3.73-3.78: attraction to g((u* + ω) mod L)
      std::size_t best = 0;
      double best_d2 = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < points_.size(); ++i) {
        const Vec2 d = points_[i] - q;
        const double d2 = dot(d, d);
        if (d2 < best_d2) {
          best_d2 = d2;
          best = i;
        }
      }
      const auto n = static_cast<long>(points_.size());
      long target = static_cast<long>(best) + static_cast<long>(orientation_) * g.omega_points;
      target = ((target % n) + n) % n;
      tangent_ccw = polyline_.closest(q).tangent * orientation_;
      return (points_[static_cast<std::size_t>(target)] - q) * g.k_1_s2;
    }
  }
  return {};
}

Vec2 TrackedCurve::force(int self_id, Vec2 p_m, double t_s, const std::vector<CurveNeighbour>& neighbours,
                         const CurveGains& g) const {
  const Vec2 q = toCurveFrame(p_m, t_s);
  Vec2 tangent_ccw;
  Vec2 f = attractionAndMotion(q, g, tangent_ccw);
  const double pull = norm(f);
  if (pull > g.attraction_cap_m_s2) f = f * (g.attraction_cap_m_s2 / pull);  // f_r and f_q stay stronger
  const bool self_on = polyline_.closest(q).distance_m <= g.on_curve_m;
  const double s_i = abscissaCcw_m(p_m, t_s);
  for (const auto& n : neighbours) {
    const Vec2 qj = toCurveFrame(n.p_m, t_s);
    const double d = distance(q, qj);
    const bool other_on = polyline_.closest(qj).distance_m <= g.on_curve_m;
    // f_r, Eqs. 3.51-3.52; with yield_to_curve a robot on the curve leaves the avoiding to newcomers.
    if (d < g.ds_m && d > 1e-12 && !(g.yield_to_curve && self_on && !other_on)) {
      f += (q - qj) * (g.kr_1_s2 * (g.ds_m - d) / d);
    }
    if (!self_on || !other_on) continue;
    const double u = arcCcw_m(abscissaCcw_m(n.p_m, t_s), s_i);  // u_i - u_j, counter-clockwise
    if (std::abs(u) > g.ud_m) continue;
    const double sign = u > 0.0 ? 1.0 : u < 0.0 ? -1.0 : (self_id > n.id ? 1.0 : -1.0);
    const double magnitude =
        g.spacing == SpacingLaw::thesis ? g.ku_1_s2 * u : g.ku_1_s2 * sign * (g.ud_m - std::abs(u));
    f += tangent_ccw * magnitude;  // f_q, Eqs. 3.53 and 3.68
  }
  return fromCurveFrame(f, t_s);
}

}  // namespace morepucks::controllers::curve
