// SPDX-License-Identifier: GPL-3.0-or-later
// Merging sensor replies into the latest snapshot (see sensor_aggregator.hpp).
#include "morepucks/comm/sensor_aggregator.hpp"

#include "morepucks/model/epuck.hpp"

namespace morepucks::comm {

namespace {

/// Takes `from` into `to` and stamps `when`, if `from` holds a value.
template <class T>
void take(const std::optional<T>& from, std::optional<T>& to, Timestamp now, Timestamp* when) {
  if (from) {
    to = from;
    if (when != nullptr) {
      *when = now;
    }
  }
}

}  // namespace

const SensorSnapshot& SensorAggregator::update(const SensorValues& v, Timestamp now, Timestamp sampled) {
  SensorSnapshot& s = snapshot_;
  take(v.proximity, s.values.proximity, now, &s.proximity_time);
  take(v.ambient, s.values.ambient, now, &s.ambient_time);
  take(v.speed_steps_s, s.values.speed_steps_s, now, &s.speed_time);
  take(v.accel, s.values.accel, now, &s.accel_time);
  take(v.microphone, s.values.microphone, now, nullptr);
  take(v.battery_raw, s.values.battery_raw, now, &s.battery_time);
  take(v.selector, s.values.selector, now, nullptr);
  if (v.steps) {
    updateSteps(*v.steps);
    s.values.steps = v.steps;
    s.steps_time = now;
    s.steps_sampled = sampled;
  }
  ++s.updates;
  return s;
}

void SensorAggregator::updateSteps(const std::array<std::int16_t, 2>& steps) {
  const auto l = steps[0];
  const auto r = steps[1];
  if (!have_steps_) {
    snapshot_.left_steps_total = l;
    snapshot_.right_steps_total = r;
    have_steps_ = true;
  } else {
    snapshot_.left_steps_total += unwrapStepDelta(last_left_, l);
    snapshot_.right_steps_total += unwrapStepDelta(last_right_, r);
  }
  last_left_ = l;
  last_right_ = r;
}

}  // namespace morepucks::comm
