// SPDX-License-Identifier: GPL-3.0-or-later
// ClosedCurve: closed forms for the circle; for ellipses, B-splines and polylines a table of pieces
// (chords with a bound on how far the curve strays from each) that gives arc length, s -> point and
// a pruned closest-point search refined on the exact curve.
#include "morepucks/model/curves.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

#include "curve_checks.hpp"

namespace morepucks {
namespace {

constexpr int kEllipsePieces = 512;
constexpr int kPiecesPerSplineSegment = 16;
constexpr std::size_t kPiecesPerChunk = 16;
constexpr double kCoincident_m = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();

// 8-point Gauss-Legendre rule on [-1, 1]: nodes +-kGaussX[i], weights kGaussW[i].
constexpr double kGaussX[4] = {0.1834346424956498, 0.525532409916329, 0.7966664774136268, 0.9602898564975363};
constexpr double kGaussW[4] = {0.362683783378362, 0.3137066458778874, 0.22238103445337445, 0.10122853629037618};

/// Position and first two derivatives of a parametric curve at one parameter value.
struct Derivs {
  Vec2 g;
  Vec2 d1;
  Vec2 d2;
};

/// One B-spline segment in power form: g(t) = a + b t + c t^2 + d t^3, t in [0, 1].
struct Cubic {
  Vec2 a;
  Vec2 b;
  Vec2 c;
  Vec2 d;
};

struct Box {
  double x0 = kInf;
  double y0 = kInf;
  double x1 = -kInf;
  double y1 = -kInf;
};

/// A run of consecutive pieces with a box that contains the curve along them.
struct Chunk {
  std::size_t first = 0;
  std::size_t count = 0;
  Box box;
};

Vec2 rightNormal(Vec2 t) {
  return {t.y, -t.x};
}

Vec2 unit(Vec2 v) {
  return v / norm(v);
}

double boxDistance(const Box& b, Vec2 p) {
  const double dx = std::max({b.x0 - p.x, 0.0, p.x - b.x1});
  const double dy = std::max({b.y0 - p.y, 0.0, p.y - b.y1});
  return std::hypot(dx, dy);
}

std::string vecText(Vec2 v) {
  return fmt::format("({:g}, {:g})", v.x, v.y);
}

}  // namespace

struct ClosedCurve::Impl {
  CurveKind kind = CurveKind::circle;
  std::vector<Vec2> defining;
  // circle and ellipse: centre, semi-axes and the ellipse's own axes
  Vec2 center;
  double a = 0.0;
  double b = 0.0;
  Vec2 ex{1.0, 0.0};
  Vec2 ey{0.0, 1.0};
  double rotation = 0.0;                        // ellipse: as given
  BSplineFit fit = BSplineFit::through_points;  // B-spline: as given
  // B-spline segments (segment i covers parameter u in [i, i + 1])
  std::vector<Cubic> cubics;
  // Table (ellipse, B-spline, polyline): piece j is the chord pts[j] -> pts[(j + 1) % K], covering
  // parameters [u[j], u[j + 1]] and abscissae [s[j], s[j + 1]]; the curve stays within dev[j] of it.
  std::vector<Vec2> pts;
  std::vector<double> u;
  std::vector<double> s;
  std::vector<double> dev;
  std::vector<Chunk> chunks;
  std::vector<double> vertex_curvature;  // polyline only, one per vertex
  double length = 0.0;
  bool ccw = true;

  std::size_t pieces() const { return pts.size(); }
  Vec2 pieceEnd(std::size_t j) const { return pts[(j + 1) % pts.size()]; }
};

namespace {

using Impl = ClosedCurve::Impl;

// ---- parametric evaluation (ellipse: angle parameter; B-spline: segment index + fraction) ----

Derivs evalEllipse(const Impl& c, double t) {
  const double ct = std::cos(t);
  const double st = std::sin(t);
  const Vec2 r = c.ex * (c.a * ct) + c.ey * (c.b * st);
  return {c.center + r, c.ex * (-c.a * st) + c.ey * (c.b * ct), -r};
}

Derivs evalSpline(const Impl& c, double u) {
  const auto n = static_cast<double>(c.cubics.size());
  const double i = std::clamp(std::floor(u), 0.0, n - 1.0);
  const double t = u - i;
  const Cubic& k = c.cubics[static_cast<std::size_t>(i)];
  return {k.a + (k.b + (k.c + k.d * t) * t) * t, k.b + (k.c * 2.0 + k.d * (3.0 * t)) * t, k.c * 2.0 + k.d * (6.0 * t)};
}

Derivs eval(const Impl& c, double u) {
  return c.kind == CurveKind::ellipse ? evalEllipse(c, u) : evalSpline(c, u);
}

/// Arc length of the parametric curve over [u0, u1] (within one smooth segment).
double arcLength(const Impl& c, double u0, double u1) {
  const double half = 0.5 * (u1 - u0);
  const double mid = 0.5 * (u0 + u1);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    sum += kGaussW[i] * (norm(eval(c, mid - half * kGaussX[i]).d1) + norm(eval(c, mid + half * kGaussX[i]).d1));
  }
  return sum * half;
}

// ---- tables ----

std::vector<Chunk> makeChunks(const Impl& c) {
  std::vector<Chunk> chunks;
  for (std::size_t first = 0; first < c.pieces(); first += kPiecesPerChunk) {
    Chunk ch;
    ch.first = first;
    ch.count = std::min(kPiecesPerChunk, c.pieces() - first);
    double dev = 0.0;
    for (std::size_t j = first; j <= first + ch.count; ++j) {
      const Vec2 q = c.pts[j % c.pieces()];
      ch.box = {std::min(ch.box.x0, q.x), std::min(ch.box.y0, q.y), std::max(ch.box.x1, q.x), std::max(ch.box.y1, q.y)};
      if (j < first + ch.count) {
        dev = std::max(dev, c.dev[j]);
      }
    }
    ch.box = {ch.box.x0 - dev, ch.box.y0 - dev, ch.box.x1 + dev, ch.box.y1 + dev};
    chunks.push_back(ch);
  }
  return chunks;
}

/// Fills s, length, chunks and orientation once pts, u and dev are set.
void finishTable(Impl& c) {
  const std::size_t k = c.pieces();
  c.s.assign(k + 1, 0.0);
  for (std::size_t j = 0; j < k; ++j) {
    const double piece =
        c.kind == CurveKind::polyline ? distance(c.pts[j], c.pieceEnd(j)) : arcLength(c, c.u[j], c.u[j + 1]);
    c.s[j + 1] = c.s[j] + piece;
  }
  c.length = c.s[k];
  c.chunks = makeChunks(c);
  c.ccw = signedArea(Polygon{c.pts}) > 0.0;
}

void tabulateEllipse(Impl& c) {
  const double h = kTwoPi / kEllipsePieces;
  for (int j = 0; j <= kEllipsePieces; ++j) {
    c.u.push_back(j * h);
  }
  for (int j = 0; j < kEllipsePieces; ++j) {
    c.pts.push_back(evalEllipse(c, c.u[j]).g);
    // |g''| <= max(a, b), and a curve strays at most h^2/8 max|g''| from its chord
    c.dev.push_back(h * h / 8.0 * std::max(c.a, c.b));
  }
  finishTable(c);
}

void tabulateSpline(Impl& c) {
  const double h = 1.0 / kPiecesPerSplineSegment;
  for (std::size_t i = 0; i < c.cubics.size(); ++i) {
    const Cubic& k = c.cubics[i];
    // g'' is linear along the segment, so its largest norm is at an end
    const double d2 = std::max(norm(k.c * 2.0), norm(k.c * 2.0 + k.d * 6.0));
    for (int m = 0; m < kPiecesPerSplineSegment; ++m) {
      c.u.push_back(static_cast<double>(i) + m * h);
      c.pts.push_back(evalSpline(c, c.u.back()).g);
      c.dev.push_back(h * h / 8.0 * d2);
    }
  }
  c.u.push_back(static_cast<double>(c.cubics.size()));
  finishTable(c);
}

// ---- validation ----

std::string pointsProblem(const std::vector<Vec2>& p) {
  if (p.size() < 3) {
    return fmt::format("a closed curve needs at least 3 points, got {}", p.size());
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!isFinite(p[i])) {
      return fmt::format("point {} is not finite", i);
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t next = (i + 1) % p.size();
    if (distance(p[i], p[next]) <= kCoincident_m) {
      return next == 0 ? fmt::format(
                             "the last point {} repeats the first one {}; a closed curve closes by itself, "
                             "do not repeat the first point",
                             i, vecText(p[0]))
                       : fmt::format("points {} and {} coincide at {}; consecutive points must differ", i, next,
                                     vecText(p[i]));
    }
  }
  return {};
}

/// De Boor points of the periodic uniform cubic B-spline through p: (D[i-1] + 4 D[i] + D[i+1]) / 6 = p[i].
/// The system is strictly diagonally dominant, so Jacobi sweeps contract the error by 1/2 each.
std::vector<Vec2> deBoorThrough(const std::vector<Vec2>& p) {
  const std::size_t n = p.size();
  std::vector<Vec2> d = p;
  std::vector<Vec2> next(n);
  for (int sweep = 0; sweep < 200; ++sweep) {
    double change = 0.0;
    double scale = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      next[i] = (p[i] * 6.0 - d[(i + n - 1) % n] - d[(i + 1) % n]) / 4.0;
      change = std::max(change, distance(next[i], d[i]));
      scale = std::max(scale, norm(p[i] - p[0]));
    }
    d.swap(next);
    if (change <= 1e-16 * scale) {
      break;
    }
  }
  return d;
}

std::vector<Cubic> cubicsOf(const std::vector<Vec2>& d) {
  const std::size_t n = d.size();
  std::vector<Cubic> out;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 p0 = d[(i + n - 1) % n];
    const Vec2 p1 = d[i];
    const Vec2 p2 = d[(i + 1) % n];
    const Vec2 p3 = d[(i + 2) % n];
    out.push_back(
        {(p0 + p1 * 4.0 + p2) / 6.0, (p2 - p0) / 2.0, (p0 - p1 * 2.0 + p2) / 2.0, (p3 - p0 + (p1 - p2) * 3.0) / 6.0});
  }
  return out;
}

/// A cusp makes the velocity vanish and the direction reverse: look for a reversal (or a vanishing
/// speed) between consecutive samples, eight times finer than the table.
std::string cuspProblem(const Impl& c) {
  const int per_segment = 8 * kPiecesPerSplineSegment;
  const double n = static_cast<double>(c.cubics.size());
  const double mean_speed = c.length / n;
  Vec2 prev = eval(c, 0.0).d1;
  for (int k = 1; k <= static_cast<int>(n) * per_segment; ++k) {
    const double u = std::min(n, static_cast<double>(k) / per_segment);
    const Vec2 v = eval(c, u).d1;
    if (norm(v) <= 1e-9 * mean_speed || dot(v, prev) <= 0.0) {
      const auto near = static_cast<std::size_t>(std::lround(u)) % c.cubics.size();
      return fmt::format("the B-spline has a cusp (its direction reverses) near point {}; move the points apart", near);
    }
    prev = v;
  }
  return {};
}

std::string buildSpline(const std::vector<Vec2>& points, BSplineFit fit, Impl& c) {
  if (std::string problem = pointsProblem(points); !problem.empty()) {
    return problem;
  }
  c.kind = CurveKind::b_spline;
  c.defining = points;
  c.cubics = cubicsOf(fit == BSplineFit::through_points ? deBoorThrough(points) : points);
  tabulateSpline(c);
  return cuspProblem(c);
}

std::string buildPolyline(const std::vector<Vec2>& points, Impl& c) {
  if (std::string problem = pointsProblem(points); !problem.empty()) {
    return problem;
  }
  const std::size_t n = points.size();
  c.kind = CurveKind::polyline;
  c.defining = points;
  c.pts = points;
  c.u.assign(n + 1, 0.0);
  c.dev.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 in = points[k] - points[(k + n - 1) % n];
    const Vec2 out = points[(k + 1) % n] - points[k];
    if (std::abs(cross(in, out)) <= 1e-12 * norm(in) * norm(out) && dot(in, out) < 0.0) {
      return fmt::format("the polyline turns straight back on itself at point {}", k);
    }
    // curvature of the circle through the vertex and its two neighbours
    c.vertex_curvature.push_back(2.0 * cross(in, out) / (norm(in) * norm(out) * norm(in + out)));
  }
  finishTable(c);
  return {};
}

void requirePositive(const char* where, const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw InvalidArgument(fmt::format("ClosedCurve::{}: {} must be finite and > 0, got {}", where, field, value));
  }
}

void requireFiniteCenter(Vec2 c, const char* where) {
  if (!isFinite(c)) {
    throw InvalidArgument(fmt::format("ClosedCurve::{}: center_m must be finite, got {}", where, vecText(c)));
  }
}

// ---- queries on the table ----

std::size_t pieceAt(const Impl& c, double s) {
  const auto it = std::upper_bound(c.s.begin(), c.s.end(), s);
  const auto j = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - c.s.begin()) - 1));
  return std::min(j, c.pieces() - 1);
}

/// The parameter at abscissa s inside piece j: Newton on the (increasing) arc length.
double paramAt(const Impl& c, std::size_t j, double s) {
  const double lo = c.u[j];
  const double hi = c.u[j + 1];
  const double span = c.s[j + 1] - c.s[j];
  const double r = s - c.s[j];
  double x = lo + (hi - lo) * std::clamp(r / span, 0.0, 1.0);
  for (int it = 0; it < 20; ++it) {
    const double next = std::clamp(x - (arcLength(c, lo, x) - r) / norm(eval(c, x).d1), lo, hi);
    const bool done = std::abs(next - x) <= 1e-15 * std::max(1.0, std::abs(x));
    x = next;
    if (done) {
      break;
    }
  }
  return x;
}

/// (g - p) . g' (half the derivative of the squared distance) and its derivative.
double distanceSlope(const Impl& c, Vec2 p, double u, double& slope_derivative) {
  const Derivs e = eval(c, u);
  const Vec2 r = e.g - p;
  slope_derivative = dot(e.d1, e.d1) + dot(r, e.d2);
  return dot(r, e.d1);
}

/// Parameter of the point of piece j nearest to p: a safeguarded Newton (bisection fallback) on the
/// derivative of the squared distance when it changes sign over the piece, else the nearer end.
double refine(const Impl& c, std::size_t j, Vec2 p, double start) {
  double lo = c.u[j];
  double hi = c.u[j + 1];
  double unused = 0.0;
  if (!(distanceSlope(c, p, lo, unused) < 0.0 && distanceSlope(c, p, hi, unused) > 0.0)) {
    return distance(eval(c, lo).g, p) <= distance(eval(c, hi).g, p) ? lo : hi;
  }
  double x = std::clamp(start, lo, hi);
  for (int it = 0; it < 100; ++it) {
    double df = 0.0;
    const double f = distanceSlope(c, p, x, df);
    if (f == 0.0) {
      return x;
    }
    (f < 0.0 ? lo : hi) = x;
    double next = df > 0.0 ? x - f / df : lo;
    if (!(next > lo && next < hi)) {
      next = 0.5 * (lo + hi);
    }
    const bool done = std::abs(next - x) <= 1e-15 * std::max(1.0, std::abs(x));
    x = next;
    if (done) {
      break;
    }
  }
  return x;
}

/// Smallest upper bound on the distance from p to the curve, from chords plus their deviation bounds.
double upperBound(const Impl& c, Vec2 p, std::size_t& best_piece) {
  double ub = kInf;
  for (const Chunk& ch : c.chunks) {
    ub = std::min(ub, distance(p, c.pts[ch.first]));
  }
  for (const Chunk& ch : c.chunks) {
    if (boxDistance(ch.box, p) > ub) {
      continue;
    }
    for (std::size_t j = ch.first; j < ch.first + ch.count; ++j) {
      const double d = distanceToSegment(p, c.pts[j], c.pieceEnd(j)) + c.dev[j];
      if (d <= ub) {
        ub = d;
        best_piece = j;
      }
    }
  }
  return ub;
}

void setSignedDistance(const Impl& c, Vec2 p, Vec2 outward_right, CurveProjection& out) {
  const double side = dot(p - out.point_m, outward_right);
  out.signed_distance_m = (c.ccw ? side : -side) > 0.0 ? out.distance_m : -out.distance_m;
}

CurveProjection polylineClosest(const Impl& c, Vec2 p, std::size_t j) {
  const Vec2 a = c.pts[j];
  const Vec2 ab = c.pieceEnd(j) - a;
  double t = std::clamp(dot(p - a, ab) / squaredNorm(ab), 0.0, 1.0);
  if (t >= 1.0) {  // the end vertex belongs to the next edge
    j = (j + 1) % c.pieces();
    t = 0.0;
  }
  const std::size_t next = (j + 1) % c.pieces();
  const Vec2 edge = c.pieceEnd(j) - c.pts[j];
  CurveProjection out;
  out.point_m = c.pts[j] + edge * t;
  out.s_m = c.s[j] + t * (c.s[j + 1] - c.s[j]);
  out.distance_m = distance(p, out.point_m);
  out.tangent = unit(edge);
  out.curvature_1_m = (1.0 - t) * c.vertex_curvature[j] + t * c.vertex_curvature[next];
  Vec2 outward = rightNormal(out.tangent);
  if (t == 0.0) {  // at a vertex the side comes from both edges' normals
    const std::size_t prev = (j + c.pieces() - 1) % c.pieces();
    outward += rightNormal(unit(c.pts[j] - c.pts[prev]));
  }
  setSignedDistance(c, p, outward, out);
  return out;
}

CurveProjection parametricClosest(const Impl& c, Vec2 p, double ub) {
  double best = kInf;
  double best_u = 0.0;
  std::size_t best_j = 0;
  for (const Chunk& ch : c.chunks) {
    if (boxDistance(ch.box, p) > std::min(ub, best)) {
      continue;
    }
    for (std::size_t j = ch.first; j < ch.first + ch.count; ++j) {
      const Vec2 a = c.pts[j];
      const Vec2 ab = c.pieceEnd(j) - a;
      const double t = std::clamp(dot(p - a, ab) / squaredNorm(ab), 0.0, 1.0);
      if (distance(p, a + ab * t) - c.dev[j] > std::min(ub, best)) {
        continue;
      }
      const double u = refine(c, j, p, c.u[j] + t * (c.u[j + 1] - c.u[j]));
      const double d = distance(p, eval(c, u).g);
      if (d < best) {
        best = d;
        best_u = u;
        best_j = j;
      }
    }
  }
  const Derivs e = eval(c, best_u);
  const double speed = norm(e.d1);
  CurveProjection out;
  out.point_m = e.g;
  out.s_m = c.s[best_j] + arcLength(c, c.u[best_j], best_u);
  if (out.s_m >= c.length) {
    out.s_m -= c.length;
  }
  out.distance_m = best;
  out.tangent = e.d1 / speed;
  out.curvature_1_m = cross(e.d1, e.d2) / (speed * speed * speed);
  setSignedDistance(c, p, rightNormal(out.tangent), out);
  return out;
}

CurveProjection circleClosest(const Impl& c, Vec2 p) {
  const Vec2 v = p - c.center;
  const double r = norm(v);
  const double angle = r > 0.0 ? wrapToTwoPi(std::atan2(v.y, v.x)) : 0.0;
  CurveProjection out;
  out.tangent = {-std::sin(angle), std::cos(angle)};
  out.point_m = c.center + Vec2{out.tangent.y, -out.tangent.x} * c.a;
  out.s_m = angle * c.a < c.length ? angle * c.a : 0.0;
  out.distance_m = std::abs(r - c.a);
  out.signed_distance_m = r - c.a;
  out.curvature_1_m = 1.0 / c.a;
  return out;
}

}  // namespace

namespace detail {

std::string bsplineProblem(const std::vector<Vec2>& points_m, BSplineFit fit) {
  Impl scratch;
  return buildSpline(points_m, fit, scratch);
}

std::string polylineProblem(const std::vector<Vec2>& points_m) {
  Impl scratch;
  return buildPolyline(points_m, scratch);
}

}  // namespace detail

// ---- factories ----

ClosedCurve::ClosedCurve(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

ClosedCurve ClosedCurve::circle(Vec2 center_m, double radius_m) {
  requireFiniteCenter(center_m, "circle");
  requirePositive("circle", "radius_m", radius_m);
  auto c = std::make_shared<Impl>();
  c->kind = CurveKind::circle;
  c->center = center_m;
  c->a = radius_m;
  c->b = radius_m;
  c->length = kTwoPi * radius_m;
  return ClosedCurve(std::move(c));
}

ClosedCurve ClosedCurve::ellipse(Vec2 center_m, double semi_axis_x_m, double semi_axis_y_m, double rotation_rad) {
  requireFiniteCenter(center_m, "ellipse");
  requirePositive("ellipse", "semi_axis_x_m", semi_axis_x_m);
  requirePositive("ellipse", "semi_axis_y_m", semi_axis_y_m);
  if (!std::isfinite(rotation_rad)) {
    throw InvalidArgument(fmt::format("ClosedCurve::ellipse: rotation_rad must be finite, got {}", rotation_rad));
  }
  auto c = std::make_shared<Impl>();
  c->kind = CurveKind::ellipse;
  c->center = center_m;
  c->a = semi_axis_x_m;
  c->b = semi_axis_y_m;
  c->rotation = rotation_rad;
  c->ex = headingVector(rotation_rad);
  c->ey = {-c->ex.y, c->ex.x};
  tabulateEllipse(*c);
  return ClosedCurve(std::move(c));
}

ClosedCurve ClosedCurve::bspline(const std::vector<Vec2>& points_m, BSplineFit fit) {
  auto c = std::make_shared<Impl>();
  c->fit = fit;
  if (std::string problem = buildSpline(points_m, fit, *c); !problem.empty()) {
    throw InvalidArgument("ClosedCurve::bspline: points_m: " + problem);
  }
  return ClosedCurve(std::move(c));
}

ClosedCurve ClosedCurve::polyline(const std::vector<Vec2>& points_m) {
  auto c = std::make_shared<Impl>();
  if (std::string problem = buildPolyline(points_m, *c); !problem.empty()) {
    throw InvalidArgument("ClosedCurve::polyline: points_m: " + problem);
  }
  return ClosedCurve(std::move(c));
}

// ---- queries ----

CurveKind ClosedCurve::kind() const {
  return impl_->kind;
}

const std::vector<Vec2>& ClosedCurve::definingPoints() const {
  return impl_->defining;
}

CurveDefinition ClosedCurve::definition() const {
  CurveDefinition d;
  d.kind = impl_->kind;
  d.center_m = impl_->center;
  d.semi_axis_x_m = impl_->a;
  d.semi_axis_y_m = impl_->b;
  d.rotation_rad = impl_->rotation;
  d.points_m = impl_->defining;
  d.fit = impl_->fit;
  return d;
}

double ClosedCurve::length_m() const {
  return impl_->length;
}

bool ClosedCurve::counterClockwise() const {
  return impl_->ccw;
}

double ClosedCurve::wrap(double s_m) const {
  if (!std::isfinite(s_m)) {
    throw InvalidArgument(fmt::format("ClosedCurve: arc-length abscissa s_m must be finite, got {}", s_m));
  }
  double r = std::fmod(s_m, impl_->length);
  if (r < 0.0) {
    r += impl_->length;
  }
  return r < impl_->length ? r : 0.0;
}

double ClosedCurve::signedArcDistance_m(double from_s_m, double to_s_m) const {
  const double d = wrap(wrap(to_s_m) - wrap(from_s_m));
  return d >= 0.5 * impl_->length ? d - impl_->length : d;
}

Vec2 ClosedCurve::point(double s_m) const {
  const Impl& c = *impl_;
  const double s = wrap(s_m);
  if (c.kind == CurveKind::circle) {
    return c.center + headingVector(s / c.a) * c.a;
  }
  const std::size_t j = pieceAt(c, s);
  if (c.kind == CurveKind::polyline) {
    const double t = (s - c.s[j]) / (c.s[j + 1] - c.s[j]);
    return c.pts[j] + (c.pieceEnd(j) - c.pts[j]) * t;
  }
  return eval(c, paramAt(c, j, s)).g;
}

Vec2 ClosedCurve::tangent(double s_m) const {
  const Impl& c = *impl_;
  const double s = wrap(s_m);
  if (c.kind == CurveKind::circle) {
    return headingVector(s / c.a + 0.5 * kPi);
  }
  const std::size_t j = pieceAt(c, s);
  if (c.kind == CurveKind::polyline) {
    return unit(c.pieceEnd(j) - c.pts[j]);
  }
  return unit(eval(c, paramAt(c, j, s)).d1);
}

double ClosedCurve::curvature_1_m(double s_m) const {
  const Impl& c = *impl_;
  const double s = wrap(s_m);
  if (c.kind == CurveKind::circle) {
    return 1.0 / c.a;
  }
  const std::size_t j = pieceAt(c, s);
  if (c.kind == CurveKind::polyline) {
    const double t = (s - c.s[j]) / (c.s[j + 1] - c.s[j]);
    return (1.0 - t) * c.vertex_curvature[j] + t * c.vertex_curvature[(j + 1) % c.pieces()];
  }
  const Derivs e = eval(c, paramAt(c, j, s));
  const double speed = norm(e.d1);
  return cross(e.d1, e.d2) / (speed * speed * speed);
}

CurveProjection ClosedCurve::closest(Vec2 p_m) const {
  if (!isFinite(p_m)) {
    throw InvalidArgument(fmt::format("ClosedCurve::closest: point p_m must be finite, got {}", vecText(p_m)));
  }
  const Impl& c = *impl_;
  if (c.kind == CurveKind::circle) {
    return circleClosest(c, p_m);
  }
  std::size_t best_piece = 0;
  const double ub = upperBound(c, p_m, best_piece);
  return c.kind == CurveKind::polyline ? polylineClosest(c, p_m, best_piece) : parametricClosest(c, p_m, ub);
}

std::vector<Vec2> ClosedCurve::sample(int n) const {
  if (n < 1) {
    throw InvalidArgument(fmt::format("ClosedCurve::sample: n must be >= 1, got {}", n));
  }
  std::vector<Vec2> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    out.push_back(point(impl_->length * k / n));
  }
  return out;
}

bool ClosedCurve::isImplicit() const {
  return impl_->kind == CurveKind::circle || impl_->kind == CurveKind::ellipse;
}

double ClosedCurve::implicitValue(Vec2 p_m) const {
  if (!isImplicit()) {
    throw InvalidArgument("ClosedCurve::implicitValue: only circles and ellipses have an implicit function");
  }
  const Impl& c = *impl_;
  const double x = dot(p_m - c.center, c.ex) / c.a;
  const double y = dot(p_m - c.center, c.ey) / c.b;
  return x * x + y * y - 1.0;
}

Vec2 ClosedCurve::implicitGradient_1_m(Vec2 p_m) const {
  if (!isImplicit()) {
    throw InvalidArgument("ClosedCurve::implicitGradient_1_m: only circles and ellipses have an implicit function");
  }
  const Impl& c = *impl_;
  const double x = dot(p_m - c.center, c.ex);
  const double y = dot(p_m - c.center, c.ey);
  return c.ex * (2.0 * x / (c.a * c.a)) + c.ey * (2.0 * y / (c.b * c.b));
}

}  // namespace morepucks
