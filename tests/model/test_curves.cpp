// SPDX-License-Identifier: GPL-3.0-or-later
// ClosedCurve against oracles computed another way: closed forms for circles and ellipse vertices,
// Ramanujan's and the Gauss-Kummer perimeter, brute-force dense sampling evaluated by the test's
// own formulas, finite differences, and point-in-polygon for the inside/outside sign.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/curves.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- independent oracles ----

/// Ramanujan's second approximation of an ellipse's perimeter.
double ramanujanPerimeter(double a, double b) {
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  return kPi * (a + b) * (1.0 + 3.0 * h / (10.0 + std::sqrt(4.0 - 3.0 * h)));
}

/// Gauss-Kummer series: P = pi (a + b) sum_n binom(1/2, n)^2 h^n (converges for every ellipse).
double gaussKummerPerimeter(double a, double b) {
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  double sum = 1.0;
  double binom = 1.0;  // binom(1/2, n)
  double hn = 1.0;
  for (int n = 1; n < 20000; ++n) {
    binom *= (0.5 - (n - 1)) / n;
    hn *= h;
    sum += binom * binom * hn;
  }
  return kPi * (a + b) * sum;
}

/// Uniform cubic B-spline from its de Boor points, segment i at fraction t (textbook basis).
Vec2 bsplineAt(const std::vector<Vec2>& d, double u) {
  const std::size_t n = d.size();
  const auto i = static_cast<std::size_t>(std::floor(u)) % n;
  const double t = u - std::floor(u);
  const double b0 = (1 - t) * (1 - t) * (1 - t) / 6.0;
  const double b1 = (3 * t * t * t - 6 * t * t + 4) / 6.0;
  const double b2 = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6.0;
  const double b3 = t * t * t / 6.0;
  return d[(i + n - 1) % n] * b0 + d[i] * b1 + d[(i + 1) % n] * b2 + d[(i + 2) % n] * b3;
}

std::vector<Vec2> denseBSpline(const std::vector<Vec2>& d, int per_segment) {
  std::vector<Vec2> out;
  const int total = per_segment * static_cast<int>(d.size());
  for (int k = 0; k < total; ++k) {
    out.push_back(bsplineAt(d, static_cast<double>(k) / per_segment));
  }
  return out;
}

std::vector<Vec2> denseEllipse(Vec2 c, double a, double b, double rot, int n) {
  std::vector<Vec2> out;
  for (int k = 0; k < n; ++k) {
    const double t = kTwoPi * k / n;
    out.push_back(c + rotate({a * std::cos(t), b * std::sin(t)}, rot));
  }
  return out;
}

double polylineLength(const std::vector<Vec2>& p) {
  double len = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    len += distance(p[i], p[(i + 1) % p.size()]);
  }
  return len;
}

double minDistance(const std::vector<Vec2>& pts, Vec2 p) {
  double best = kInf;
  for (const Vec2& q : pts) {
    best = std::min(best, distance(p, q));
  }
  return best;
}

/// Every edge of a closed polyline sampled at `per_edge` points: brute force by dense sampling.
std::vector<Vec2> densePolyline(const std::vector<Vec2>& p, int per_edge) {
  std::vector<Vec2> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2 a = p[i];
    const Vec2 b = p[(i + 1) % p.size()];
    for (int k = 0; k < per_edge; ++k) {
      out.push_back(a + (b - a) * (static_cast<double>(k) / per_edge));
    }
  }
  return out;
}

std::vector<Vec2> randomPoints(int n, unsigned seed, double x0, double y0, double x1, double y1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(x0, x1);
  std::uniform_real_distribution<double> y(y0, y1);
  std::vector<Vec2> out;
  for (int i = 0; i < n; ++i) {
    out.push_back({x(rng), y(rng)});
  }
  return out;
}

/// A star-shaped, non-convex, irregularly spaced closed polyline (counter-clockwise).
std::vector<Vec2> starPolygon() {
  std::vector<Vec2> p;
  const double angles[] = {0.0, 0.3, 0.45, 1.2, 1.9, 2.0, 2.8, 3.5, 4.4, 4.6, 5.3, 6.0};
  for (std::size_t i = 0; i < std::size(angles); ++i) {
    const double r = i % 2 == 0 ? 0.6 : 0.35;
    p.push_back(Vec2{1.0, 0.75} + headingVector(angles[i]) * r);
  }
  return p;
}

std::vector<ClosedCurve> everyKind() {
  return {ClosedCurve::circle({1.0, 0.75}, 0.5), ClosedCurve::ellipse({1.0, 0.75}, 0.7, 0.3, 0.4),
          ClosedCurve::bspline(starPolygon()), ClosedCurve::bspline(starPolygon(), BSplineFit::control_points),
          ClosedCurve::polyline(starPolygon())};
}

// ---- circle ----

TEST(Circle, ClosedForms) {
  const Vec2 c{1.0, 0.75};
  const double r = 0.4;
  const ClosedCurve curve = ClosedCurve::circle(c, r);
  EXPECT_EQ(curve.kind(), CurveKind::circle);
  EXPECT_NEAR(curve.length_m(), kTwoPi * r, 1e-15);
  EXPECT_TRUE(curve.counterClockwise());
  for (double s : {0.0, 0.3, 1.0, 2.0, -0.5, 7.0}) {
    const double angle = s / r;
    const Vec2 p = curve.point(s);
    EXPECT_NEAR(p.x, c.x + r * std::cos(angle), 1e-12);
    EXPECT_NEAR(p.y, c.y + r * std::sin(angle), 1e-12);
    const Vec2 t = curve.tangent(s);
    EXPECT_NEAR(t.x, -std::sin(angle), 1e-12);
    EXPECT_NEAR(t.y, std::cos(angle), 1e-12);
    EXPECT_NEAR(curve.curvature_1_m(s), 1.0 / r, 1e-12);
  }
}

TEST(Circle, ClosestPointIsRadial) {
  const Vec2 c{1.0, 0.75};
  const double r = 0.4;
  const ClosedCurve curve = ClosedCurve::circle(c, r);
  for (const Vec2& p : randomPoints(50, 1, 0.0, 0.0, 2.0, 1.5)) {
    const CurveProjection q = curve.closest(p);
    const Vec2 radial = (p - c) / distance(p, c);
    EXPECT_NEAR(q.point_m.x, c.x + r * radial.x, 1e-12);
    EXPECT_NEAR(q.point_m.y, c.y + r * radial.y, 1e-12);
    EXPECT_NEAR(q.distance_m, std::abs(distance(p, c) - r), 1e-12);
    EXPECT_NEAR(q.signed_distance_m, distance(p, c) - r, 1e-12);
    EXPECT_NEAR(q.s_m, r * wrapToTwoPi(std::atan2(radial.y, radial.x)), 1e-12);
    EXPECT_GE(q.s_m, 0.0);
    EXPECT_LT(q.s_m, curve.length_m());
    EXPECT_NEAR(q.curvature_1_m, 1.0 / r, 1e-12);
  }
  // at the centre every point is closest: one of them, at distance r
  EXPECT_NEAR(curve.closest(c).distance_m, r, 1e-15);
}

TEST(Circle, ImplicitFunction) {
  const ClosedCurve curve = ClosedCurve::circle({1.0, 0.75}, 0.5);
  ASSERT_TRUE(curve.isImplicit());
  EXPECT_NEAR(curve.implicitValue({1.5, 0.75}), 0.0, 1e-15);
  EXPECT_NEAR(curve.implicitValue({1.0, 0.75}), -1.0, 1e-15);
  EXPECT_NEAR(curve.implicitValue({2.0, 0.75}), 3.0, 1e-15);  // (1/0.5)^2 - 1
  const Vec2 g = curve.implicitGradient_1_m({2.0, 0.75});
  EXPECT_NEAR(g.x, 2.0 * 1.0 / 0.25, 1e-12);
  EXPECT_NEAR(g.y, 0.0, 1e-12);
}

// ---- ellipse ----

TEST(Ellipse, PerimeterMatchesRamanujanAndTheSeries) {
  struct Case {
    double a, b, ramanujan_rel_tol;
  };
  for (const Case& k : {Case{0.6, 0.4, 1e-11}, Case{1.0, 0.5, 1e-9}, Case{0.3, 0.3, 1e-14}, Case{0.2, 0.9, 1e-6}}) {
    const ClosedCurve e = ClosedCurve::ellipse({1.0, 0.75}, k.a, k.b, 0.7);
    EXPECT_NEAR(e.length_m(), ramanujanPerimeter(k.a, k.b), k.ramanujan_rel_tol * e.length_m()) << k.a << " " << k.b;
    EXPECT_NEAR(e.length_m(), gaussKummerPerimeter(k.a, k.b), 1e-12 * e.length_m()) << k.a << " " << k.b;
  }
  // a very flat ellipse: the series alone (Ramanujan's error grows with eccentricity)
  const ClosedCurve flat = ClosedCurve::ellipse({0.0, 0.0}, 1.0, 0.05);
  EXPECT_NEAR(flat.length_m(), gaussKummerPerimeter(1.0, 0.05), 1e-10 * flat.length_m());
}

TEST(Ellipse, VerticesByArcLengthAndTheirCurvature) {
  const Vec2 c{1.0, 0.75};
  const double a = 0.6;
  const double b = 0.4;
  const double rot = 0.5;
  const ClosedCurve e = ClosedCurve::ellipse(c, a, b, rot);
  const double quarter = e.length_m() / 4.0;
  // by symmetry the vertices sit at every quarter of the perimeter
  const Vec2 vertices[] = {c + rotate({a, 0}, rot), c + rotate({0, b}, rot), c + rotate({-a, 0}, rot),
                           c + rotate({0, -b}, rot)};
  for (int k = 0; k < 4; ++k) {
    const Vec2 p = e.point(k * quarter);
    EXPECT_NEAR(p.x, vertices[k].x, 1e-12) << k;
    EXPECT_NEAR(p.y, vertices[k].y, 1e-12) << k;
    EXPECT_NEAR(e.curvature_1_m(k * quarter), k % 2 == 0 ? a / (b * b) : b / (a * a), 1e-9) << k;
  }
  const Vec2 t0 = e.tangent(0.0);
  EXPECT_NEAR(t0.x, -std::sin(rot), 1e-12);
  EXPECT_NEAR(t0.y, std::cos(rot), 1e-12);
}

TEST(Ellipse, ClosestAgainstBruteForce) {
  const Vec2 c{1.0, 0.75};
  const double a = 0.7;
  const double b = 0.3;
  const double rot = -0.3;
  const ClosedCurve e = ClosedCurve::ellipse(c, a, b, rot);
  const int n = 100000;
  const std::vector<Vec2> dense = denseEllipse(c, a, b, rot, n);
  const double spacing = kTwoPi * a / n;
  for (const Vec2& p : randomPoints(200, 2, -0.2, -0.2, 2.2, 1.7)) {
    const CurveProjection q = e.closest(p);
    const double brute = minDistance(dense, p);
    EXPECT_LE(q.distance_m, brute + 1e-12);
    EXPECT_GE(q.distance_m, brute - spacing);
    EXPECT_NEAR(e.implicitValue(q.point_m), 0.0, 1e-10);
    // the sign of the implicit function says inside or outside
    EXPECT_EQ(q.signed_distance_m > 0.0, e.implicitValue(p) > 0.0);
  }
}

TEST(Ellipse, ImplicitGradientMatchesFiniteDifferencesAndIsNormal) {
  const ClosedCurve e = ClosedCurve::ellipse({1.0, 0.75}, 0.6, 0.4, 1.1);
  const double h = 1e-6;
  for (const Vec2& p : randomPoints(20, 3, 0.0, 0.0, 2.0, 1.5)) {
    const Vec2 g = e.implicitGradient_1_m(p);
    EXPECT_NEAR(g.x, (e.implicitValue(p + Vec2{h, 0}) - e.implicitValue(p - Vec2{h, 0})) / (2 * h), 1e-6);
    EXPECT_NEAR(g.y, (e.implicitValue(p + Vec2{0, h}) - e.implicitValue(p - Vec2{0, h})) / (2 * h), 1e-6);
  }
  for (double s = 0.0; s < e.length_m(); s += 0.1) {
    const Vec2 p = e.point(s);
    EXPECT_NEAR(e.implicitValue(p), 0.0, 1e-12);
    EXPECT_NEAR(dot(e.implicitGradient_1_m(p), e.tangent(s)), 0.0, 1e-9);
    // the gradient points outwards: to the right of a counter-clockwise curve
    EXPECT_LT(cross(e.tangent(s), e.implicitGradient_1_m(p)), 0.0);
  }
}

// ---- B-spline ----

TEST(BSpline, ControlPointsCurveAgainstBruteForce) {
  const std::vector<Vec2> d = starPolygon();
  const ClosedCurve curve = ClosedCurve::bspline(d, BSplineFit::control_points);
  // the length of a dense chord polygon converges to the arc length from below (O(h^2))
  const double chords = polylineLength(denseBSpline(d, 20000));
  EXPECT_NEAR(curve.length_m(), chords, 1e-7);
  EXPECT_GE(curve.length_m(), chords);
  const std::vector<Vec2> dense = denseBSpline(d, 5000);
  double spacing = 0.0;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    spacing = std::max(spacing, distance(dense[i], dense[(i + 1) % dense.size()]));
  }
  const Polygon outline{denseBSpline(d, 200)};  // within 1e-6 m of the curve
  for (const Vec2& p : randomPoints(200, 4, 0.0, 0.0, 2.0, 1.5)) {
    const CurveProjection q = curve.closest(p);
    const double brute = minDistance(dense, p);
    EXPECT_LE(q.distance_m, brute + 1e-12);
    EXPECT_GE(q.distance_m, brute - spacing);
    EXPECT_LT(minDistance(dense, q.point_m), spacing);  // the point lies on the test's own curve
    if (q.distance_m > 1e-4) {
      EXPECT_EQ(q.signed_distance_m < 0.0, contains(outline, p)) << p.x << " " << p.y;
    }
  }
  // the curve starts at (d[n-1] + 4 d[0] + d[1]) / 6
  const Vec2 start = curve.point(0.0);
  const Vec2 expected = bsplineAt(d, 0.0);
  EXPECT_NEAR(start.x, expected.x, 1e-12);
  EXPECT_NEAR(start.y, expected.y, 1e-12);
}

TEST(BSpline, ThroughPointsPassesThroughThemInOrder) {
  const std::vector<Vec2> p = starPolygon();
  const ClosedCurve curve = ClosedCurve::bspline(p);
  EXPECT_EQ(curve.kind(), CurveKind::b_spline);
  EXPECT_EQ(curve.definingPoints().size(), p.size());
  EXPECT_NEAR(curve.signedArcDistance_m(0.0, curve.closest(p[0]).s_m), 0.0, 1e-9);  // starts at p[0]
  double previous_s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const CurveProjection q = curve.closest(p[i]);
    EXPECT_NEAR(q.distance_m, 0.0, 1e-12) << i;
    if (i > 0) {
      EXPECT_GT(q.s_m, previous_s) << i;  // visited in the given order
      previous_s = q.s_m;
    }
  }
}

TEST(BSpline, ThroughPointsClosestAgainstExhaustiveScan) {
  const ClosedCurve curve = ClosedCurve::bspline(starPolygon());
  const std::vector<Vec2> dense = curve.sample(100000);
  const double spacing = curve.length_m() / 100000;
  for (const Vec2& p : randomPoints(200, 5, 0.0, 0.0, 2.0, 1.5)) {
    const CurveProjection q = curve.closest(p);
    const double brute = minDistance(dense, p);
    EXPECT_LE(q.distance_m, brute + 1e-12);
    EXPECT_GE(q.distance_m, brute - spacing);
  }
}

TEST(BSpline, ThroughPointsOfACircleIsNearlyThatCircle) {
  std::vector<Vec2> p;
  for (int k = 0; k < 64; ++k) {
    p.push_back(Vec2{1.0, 0.75} + headingVector(kTwoPi * k / 64) * 0.5);
  }
  const ClosedCurve curve = ClosedCurve::bspline(p);
  EXPECT_NEAR(curve.length_m(), kTwoPi * 0.5, 1e-6);
  for (double s = 0.0; s < curve.length_m(); s += 0.05) {
    EXPECT_NEAR(curve.curvature_1_m(s), 2.0, 5e-3) << s;  // interpolation error O(h^2), h = 2 pi / 64
    EXPECT_NEAR(distance(curve.point(s), {1.0, 0.75}), 0.5, 1e-6) << s;
  }
  EXPECT_TRUE(curve.counterClockwise());
  std::reverse(p.begin(), p.end());
  const ClosedCurve cw = ClosedCurve::bspline(p);
  EXPECT_FALSE(cw.counterClockwise());
  EXPECT_NEAR(cw.curvature_1_m(0.3), -2.0, 5e-3);
  EXPECT_LT(cw.closest({1.0, 0.8}).signed_distance_m, 0.0);  // still negative inside
  EXPECT_GT(cw.closest({1.0, 1.4}).signed_distance_m, 0.0);
}

// ---- polyline ----

TEST(Polyline, ClosestAgainstDenseSampling) {
  const std::vector<Vec2> p = starPolygon();
  const ClosedCurve curve = ClosedCurve::polyline(p);
  EXPECT_NEAR(curve.length_m(), polylineLength(p), 1e-14);
  const int per_edge = 5000;
  const std::vector<Vec2> dense = densePolyline(p, per_edge);
  const Polygon polygon{p};
  for (const Vec2& q : randomPoints(200, 6, 0.0, 0.0, 2.0, 1.5)) {
    const CurveProjection c = curve.closest(q);
    const double brute = minDistance(dense, q);
    EXPECT_LE(c.distance_m, brute + 1e-14);
    EXPECT_GE(c.distance_m, brute - 0.6 / per_edge);
    EXPECT_NEAR(c.distance_m, distanceToBoundary(polygon, q), 1e-14);
    EXPECT_EQ(c.signed_distance_m < 0.0, contains(polygon, q));
  }
}

TEST(Polyline, ArcLengthOfVerticesAndTangents) {
  const std::vector<Vec2> p = starPolygon();
  const ClosedCurve curve = ClosedCurve::polyline(p);
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2 next = p[(i + 1) % p.size()];
    const Vec2 at = curve.point(s);
    EXPECT_NEAR(at.x, p[i].x, 1e-14);
    EXPECT_NEAR(at.y, p[i].y, 1e-14);
    const Vec2 t = curve.tangent(s);  // a vertex takes its outgoing edge
    const Vec2 edge = (next - p[i]) / distance(next, p[i]);
    EXPECT_NEAR(t.x, edge.x, 1e-14);
    EXPECT_NEAR(t.y, edge.y, 1e-14);
    EXPECT_NEAR(curve.closest(p[i]).s_m, s, 1e-14);
    s += distance(p[i], next);
  }
}

TEST(Polyline, NonUniformSamplesOfACircleReportItsCurvature) {
  const double angles[] = {0.0, 0.1, 0.15, 0.9, 1.7, 2.0, 3.1, 4.0, 4.2, 5.5};
  std::vector<Vec2> p;
  for (double a : angles) {
    p.push_back(Vec2{1.0, 0.75} + headingVector(a) * 0.25);
  }
  const ClosedCurve curve = ClosedCurve::polyline(p);
  for (double s = 0.0; s < curve.length_m(); s += 0.01) {
    EXPECT_NEAR(curve.curvature_1_m(s), 4.0, 1e-12) << s;
  }
  std::reverse(p.begin(), p.end());
  EXPECT_NEAR(ClosedCurve::polyline(p).curvature_1_m(0.2), -4.0, 1e-12);
  EXPECT_FALSE(ClosedCurve::polyline(p).counterClockwise());
}

// ---- every kind ----

TEST(ClosedCurve, ArcLengthParametrisationHasUnitSpeedAndTangent) {
  // small enough for the truncation error h^2 kappa^2 / 6 at the sharpest tip (kappa ~ 160 1/m)
  const double h = 1e-6;
  for (const ClosedCurve& curve : everyKind()) {
    if (curve.kind() == CurveKind::polyline) {
      continue;  // not differentiable at vertices; its tangents are checked per edge above
    }
    for (double s = 0.013; s < curve.length_m(); s += 0.071) {
      const Vec2 fd = (curve.point(s + h) - curve.point(s - h)) / (2 * h);
      const Vec2 t = curve.tangent(s);
      EXPECT_NEAR(norm(t), 1.0, 1e-12);
      EXPECT_NEAR(norm(fd), 1.0, 1e-6) << static_cast<int>(curve.kind()) << " s=" << s;
      EXPECT_NEAR(fd.x, t.x, 1e-6);
      EXPECT_NEAR(fd.y, t.y, 1e-6);
      // curvature = d(heading)/ds
      const Vec2 dt = (curve.tangent(s + h) - curve.tangent(s - h)) / (2 * h);
      EXPECT_NEAR(cross(t, dt), curve.curvature_1_m(s), 1e-4 * std::max(1.0, std::abs(curve.curvature_1_m(s))));
    }
  }
}

TEST(ClosedCurve, ClosestIsConsistentWithTheAbscissa) {
  for (const ClosedCurve& curve : everyKind()) {
    for (const Vec2& p : randomPoints(100, 7, 0.0, 0.0, 2.0, 1.5)) {
      const CurveProjection q = curve.closest(p);
      ASSERT_GE(q.s_m, 0.0);
      ASSERT_LT(q.s_m, curve.length_m());
      const Vec2 back = curve.point(q.s_m);
      EXPECT_NEAR(back.x, q.point_m.x, 1e-11) << static_cast<int>(curve.kind());
      EXPECT_NEAR(back.y, q.point_m.y, 1e-11) << static_cast<int>(curve.kind());
      EXPECT_NEAR(q.distance_m, distance(p, q.point_m), 1e-15);
      EXPECT_NEAR(std::abs(q.signed_distance_m), q.distance_m, 1e-15);
      const Vec2 t = curve.tangent(q.s_m);
      EXPECT_NEAR(q.tangent.x, t.x, 1e-9);
      EXPECT_NEAR(q.tangent.y, t.y, 1e-9);
      EXPECT_NEAR(q.curvature_1_m, curve.curvature_1_m(q.s_m), 1e-6 * std::max(1.0, std::abs(q.curvature_1_m)));
      if (curve.kind() != CurveKind::polyline) {
        // a smooth curve's closest point is a foot of the normal
        EXPECT_NEAR(dot(p - q.point_m, q.tangent), 0.0, 1e-10);
      }
    }
  }
}

TEST(ClosedCurve, WrapAndSignedArcDistance) {
  const ClosedCurve c = ClosedCurve::circle({0, 0}, 1.0);
  const double len = c.length_m();
  EXPECT_NEAR(c.wrap(len + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(c.wrap(-0.5), len - 0.5, 1e-12);
  EXPECT_EQ(c.wrap(len), 0.0);
  EXPECT_NEAR(c.signedArcDistance_m(0.5, 1.0), 0.5, 1e-12);
  EXPECT_NEAR(c.signedArcDistance_m(1.0, 0.5), -0.5, 1e-12);
  EXPECT_NEAR(c.signedArcDistance_m(len - 0.1, 0.2), 0.3, 1e-12);  // across the start
  EXPECT_NEAR(c.signedArcDistance_m(0.2, len - 0.1), -0.3, 1e-12);
  const std::vector<Vec2> s = c.sample(4);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_NEAR(s[1].x, 0.0, 1e-12);
  EXPECT_NEAR(s[1].y, 1.0, 1e-12);
}

TEST(ClosedCurve, CopiesShareTheirTables) {
  const ClosedCurve a = ClosedCurve::bspline(starPolygon());
  const ClosedCurve b = a;
  EXPECT_EQ(a.length_m(), b.length_m());
  EXPECT_EQ(a.point(0.3), b.point(0.3));
}

// ---- bad input ----

TEST(ClosedCurveErrors, EveryMessageNamesTheField) {
  const double nan = std::nan("");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::circle({0, 0}, 0.0), InvalidArgument,
                              "radius_m must be finite and > 0, got 0");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::circle({0, 0}, -1.0), InvalidArgument, "radius_m");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::circle({nan, 0}, 1.0), InvalidArgument, "center_m must be finite");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::circle({0, 0}, kInf), InvalidArgument, "radius_m");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::ellipse({0, 0}, 0.0, 1.0), InvalidArgument, "semi_axis_x_m");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::ellipse({0, 0}, 1.0, nan), InvalidArgument, "semi_axis_y_m");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::ellipse({0, 0}, 1.0, 1.0, kInf), InvalidArgument, "rotation_rad");
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::ellipse({0, kInf}, 1.0, 1.0), InvalidArgument, "center_m");

  const Vec2 a{0, 0};
  const Vec2 b{1, 0};
  const Vec2 c{1, 1};
  const Vec2 d{0, 1};
  for (const auto& make : {+[](const std::vector<Vec2>& p) { return ClosedCurve::bspline(p); },
                           +[](const std::vector<Vec2>& p) { return ClosedCurve::polyline(p); }}) {
    MOREPUCKS_EXPECT_THROW_WITH(make({a, b}), InvalidArgument,
                                "points_m: a closed curve needs at least 3 points, got 2");
    MOREPUCKS_EXPECT_THROW_WITH(make({}), InvalidArgument, "got 0");
    MOREPUCKS_EXPECT_THROW_WITH(make({a, b, {nan, 1}}), InvalidArgument, "points_m: point 2 is not finite");
    MOREPUCKS_EXPECT_THROW_WITH(make({a, b, b, c}), InvalidArgument,
                                "points_m: points 1 and 2 coincide at (1, 0); consecutive points must differ");
    MOREPUCKS_EXPECT_THROW_WITH(make({a, b, c, d, a}), InvalidArgument,
                                "points_m: the last point 4 repeats the first one (0, 0)");
  }
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::polyline({a, b, a, c}), InvalidArgument,
                              "points_m: the polyline turns straight back on itself at point 1");
  // control polygon a b a c: the velocity at the knot of b is (a - a) / 2 = 0
  MOREPUCKS_EXPECT_THROW_WITH(ClosedCurve::bspline({a, b, a, c}, BSplineFit::control_points), InvalidArgument,
                              "points_m: the B-spline has a cusp");

  const ClosedCurve poly = ClosedCurve::polyline({a, b, c});
  EXPECT_FALSE(poly.isImplicit());
  MOREPUCKS_EXPECT_THROW_WITH(poly.implicitValue({0, 0}), InvalidArgument, "only circles and ellipses");
  MOREPUCKS_EXPECT_THROW_WITH(poly.implicitGradient_1_m({0, 0}), InvalidArgument, "only circles and ellipses");
  MOREPUCKS_EXPECT_THROW_WITH(poly.closest({nan, 0}), InvalidArgument, "p_m must be finite");
  MOREPUCKS_EXPECT_THROW_WITH(poly.point(nan), InvalidArgument, "s_m must be finite");
  MOREPUCKS_EXPECT_THROW_WITH(poly.sample(0), InvalidArgument, "n must be >= 1, got 0");
}

}  // namespace
}  // namespace morepucks
