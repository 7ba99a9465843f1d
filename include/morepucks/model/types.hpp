// SPDX-License-Identifier: GPL-3.0-or-later
// Small value types shared by every layer. SI units; the unit is part of each field's name.
// Arena frame: origin at the arena corner shown bottom-left in the image, x along the long side,
// y along the short side, heading counter-clockwise from +x.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

namespace morepucks {

/// Identity of a robot: a small integer from the configuration.
struct RobotId {
  int value = 0;
  friend constexpr bool operator==(RobotId a, RobotId b) { return a.value == b.value; }
  friend constexpr bool operator!=(RobotId a, RobotId b) { return a.value != b.value; }
  friend constexpr bool operator<(RobotId a, RobotId b) { return a.value < b.value; }
};

/// A plain 2-D vector (metres, metres per second, ... as the context says).
struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  constexpr Vec2& operator+=(Vec2 o) {
    x += o.x;
    y += o.y;
    return *this;
  }
  constexpr Vec2& operator-=(Vec2 o) {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  constexpr Vec2& operator*=(double s) {
    x *= s;
    y *= s;
    return *this;
  }
  friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend constexpr Vec2 operator-(Vec2 a) { return {-a.x, -a.y}; }
  friend constexpr Vec2 operator*(Vec2 a, double s) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator*(double s, Vec2 a) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator/(Vec2 a, double s) { return {a.x / s, a.y / s}; }
  friend constexpr bool operator==(Vec2 a, Vec2 b) { return a.x == b.x && a.y == b.y; }
  friend constexpr bool operator!=(Vec2 a, Vec2 b) { return !(a == b); }
};

inline double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
inline double cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
inline double norm(Vec2 a) {
  return std::hypot(a.x, a.y);
}
inline double squaredNorm(Vec2 a) {
  return a.x * a.x + a.y * a.y;
}
inline double distance(Vec2 a, Vec2 b) {
  return norm(a - b);
}
inline bool isFinite(Vec2 a) {
  return std::isfinite(a.x) && std::isfinite(a.y);
}

/// Planar pose of a robot in the arena frame: barycentre of its marker and heading.
struct Pose2D {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;

  constexpr Vec2 position() const { return {x_m, y_m}; }
  friend constexpr bool operator==(const Pose2D& a, const Pose2D& b) {
    return a.x_m == b.x_m && a.y_m == b.y_m && a.theta_rad == b.theta_rad;
  }
};

inline bool isFinite(const Pose2D& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.theta_rad);
}

/// Planar velocity of a robot in the arena frame.
struct Twist2D {
  double vx_m_s = 0.0;
  double vy_m_s = 0.0;
  double omega_rad_s = 0.0;

  constexpr Vec2 linear() const { return {vx_m_s, vy_m_s}; }
};

/// Time since the start of a run. Monotonic; nanosecond resolution.
using Timestamp = std::chrono::nanoseconds;

inline double toSeconds(Timestamp t) {
  return std::chrono::duration<double>(t).count();
}
/// Rounds to the nearest nanosecond, so that seconds printed with full precision read back exactly.
inline Timestamp fromSeconds(double s) {
  return Timestamp(static_cast<Timestamp::rep>(std::llround(s * 1e9)));
}

}  // namespace morepucks

template <>
struct std::hash<morepucks::RobotId> {
  std::size_t operator()(morepucks::RobotId id) const noexcept { return std::hash<int>{}(id.value); }
};
