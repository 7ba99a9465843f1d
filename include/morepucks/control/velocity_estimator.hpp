// SPDX-License-Identifier: GPL-3.0-or-later
// The one velocity estimator of the closed loops: the finite difference of the poses measured at two
// consecutive control ticks. The simulator feeds it the noisy measured poses, the experiment loop the
// tracked ones, so a law that reads velocities sees the same estimate in both.
#pragma once

#include <optional>

#include "morepucks/model/types.hpp"

namespace morepucks::control {

class VelocityEstimator {
 public:
  /// Feeds the pose measured at `stamp` (later than the previous one); returns the estimate: zero
  /// for the first pose after construction or reset().
  Twist2D update(Timestamp stamp, const Pose2D& measured);
  /// Forgets the history (the robot was not seen, or it just joined).
  void reset();
  /// The current estimate (zero before two poses).
  const Twist2D& twist() const { return twist_; }
  /// Velocity of the point `offset_m` ahead of the pose (the e-puck's controlled point).
  Vec2 pointVelocity(double offset_m) const;

 private:
  std::optional<Timestamp> last_stamp_;
  Pose2D last_pose_;
  Pose2D previous_pose_;
  double dt_s_ = 0.0;
  Twist2D twist_;
};

}  // namespace morepucks::control
