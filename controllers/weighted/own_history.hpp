// SPDX-License-Identifier: GPL-3.0-or-later
// The robot's own controlled point over the last seconds, so a relative position can be formed from
// one snapshot: a neighbour measured age_s ago minus where this robot was age_s ago. That is what a
// delayed relative measurement is when every position comes from the same delayed source (the
// thesis's communication delay, Fig. 3.27); with the current own point instead, a delay only ages
// the neighbours.
#pragma once

#include <deque>
#include <utility>

#include "morepucks/model/types.hpp"

namespace morepucks::controllers {

class OwnHistory {
 public:
  void clear() { samples_.clear(); }
  /// Records the point at t_s and forgets what is older than keep_s before it.
  void record(double t_s, Vec2 point, double keep_s) {
    samples_.emplace_back(t_s, point);
    while (samples_.size() > 1 && samples_[1].first <= t_s - keep_s) {
      samples_.pop_front();
    }
  }
  /// The newest recorded point not younger than t_s (the oldest kept if none).
  Vec2 at(double t_s) const {
    for (auto it = samples_.rbegin(); it != samples_.rend(); ++it) {
      if (it->first <= t_s + 1e-9) {
        return it->second;
      }
    }
    return samples_.empty() ? Vec2{} : samples_.front().second;
  }

 private:
  std::deque<std::pair<double, Vec2>> samples_;
};

}  // namespace morepucks::controllers
