// SPDX-License-Identifier: GPL-3.0-or-later
// Robust csch^2, critical agents (Algorithm 3), the disconnecting law, obstacle repulsion and the
// obstacles' priority over the rest of a command.
#include "connectivity/connectivity_math.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers::connectivity {

double robustCsch2(double x, double max_value) {
  if (!(x > 0.0)) {
    return max_value;
  }
  const double s = std::sinh(x);
  return std::min(max_value, 1.0 / (s * s));
}

std::vector<std::size_t> isolatedNeighbours(Vec2 self, const std::vector<Vec2>& neighbours, double range_m,
                                            double delta) {
  const double close = delta * range_m;
  std::vector<std::size_t> isolated;
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    if (!(distance(self, neighbours[j]) > close)) {
      continue;  // a close neighbour is never isolated
    }
    bool bridged = false;
    for (std::size_t k = 0; k < neighbours.size() && !bridged; ++k) {
      bridged = k != j && distance(self, neighbours[k]) <= close && distance(neighbours[k], neighbours[j]) <= close;
    }
    if (!bridged) {
      isolated.push_back(j);
    }
  }
  return isolated;
}

bool isCritical(Vec2 self, const std::vector<Vec2>& neighbours, double range_m, double delta) {
  return !isolatedNeighbours(self, neighbours, range_m, delta).empty();
}

Vec2 disconnectingVelocity(std::size_t rank, std::size_t count, double speed_m_s) {
  const double a = 2.0 * M_PI * static_cast<double>(rank) / static_cast<double>(count + 1);
  return {speed_m_s * std::cos(a), speed_m_s * std::sin(a)};
}

namespace {

/// The unit outward normal of `o` at p: the gradient of the signed distance (central differences);
/// nullopt where it is not defined (the medial axis).
std::optional<Vec2> outwardNormal(const Obstacle& o, Vec2 p) {
  const double h = 1e-5;
  const Vec2 n{signedDistance(o, p + Vec2{h, 0.0}) - signedDistance(o, p - Vec2{h, 0.0}),
               signedDistance(o, p + Vec2{0.0, h}) - signedDistance(o, p - Vec2{0.0, h})};
  const double len = norm(n);
  return len < 1e-12 ? std::nullopt : std::optional<Vec2>(n / len);
}

/// 1 at the obstacle's surface (and inside), falling linearly to 0 at influence_m from it.
double closeness(double d_m, double influence_m) {
  return std::clamp((influence_m - d_m) / influence_m, 0.0, 1.0);
}

}  // namespace

Vec2 obstacleRepulsion(const Arena& arena, Vec2 p, double influence_m, double gain, double margin_m) {
  Vec2 u;
  if (!(influence_m > 0.0)) {
    return u;
  }
  for (const Obstacle& o : arena.obstacles) {
    const double d = signedDistance(o, p) - margin_m;
    const auto n = d < influence_m ? outwardNormal(o, p) : std::nullopt;
    if (n) {
      u += *n * (gain * closeness(d, influence_m));
    }
  }
  const double m = norm(u);
  return m > gain ? u * (gain / m) : u;
}

Vec2 withoutApproach(const Arena& arena, Vec2 p, double influence_m, Vec2 u, double margin_m) {
  if (!(influence_m > 0.0)) {
    return u;
  }
  for (const Obstacle& o : arena.obstacles) {
    const double d = signedDistance(o, p) - margin_m;
    const auto n = d < influence_m ? outwardNormal(o, p) : std::nullopt;
    const double inward = n ? -dot(u, *n) : 0.0;
    if (inward > 0.0) {
      u += *n * (inward * closeness(d, influence_m));
    }
  }
  return u;
}

Vec2 separationRepulsion(Vec2 self, const std::vector<Vec2>& others, double range_m, double gain) {
  Vec2 u;
  if (!(range_m > 0.0)) {
    return u;
  }
  for (const Vec2& q : others) {
    const double d = distance(self, q);
    if (d >= range_m || d < 1e-12) {
      continue;
    }
    u += (self - q) * (gain * (range_m - d) / (range_m * d));
  }
  const double m = norm(u);
  return m > gain ? u * (gain / m) : u;
}

}  // namespace morepucks::controllers::connectivity
