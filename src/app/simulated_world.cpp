// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/simulated_world.hpp"

#include <algorithm>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "morepucks/model/epuck.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::app {

std::pair<double, double> drawWheelScales(const SimulationSetup& simulation, RobotId id) {
  std::mt19937_64 rng(simulation.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(id.value) * 7919ULL + 3U);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double common = 1.0 + simulation.wheel_diameter_error * unit(rng);
  const double left = common * (1.0 + simulation.wheel_error * unit(rng));
  const double right = common * (1.0 + simulation.wheel_error * unit(rng));
  return {left, right};
}

std::vector<vision::Occluder> occludersAt(const std::vector<Occlusion>& occlusions, double t_s, double height_m) {
  std::vector<vision::Occluder> out;
  for (const Occlusion& o : occlusions) {
    if (t_s >= o.t_s && t_s < o.t_s + o.duration_s) {
      vision::Occluder hand;
      hand.center_m = o.center_m;
      hand.radii_m = o.radii_m;
      hand.height_m = height_m;
      out.push_back(hand);
    }
  }
  return out;
}

SimulatedWorld::SimulatedWorld(const Experiment& experiment)
    : experiment_(experiment), body_radius_m_(EpuckGeometry{}.body_radius_m) {
  for (const auto& r : experiment.robots) {
    if (r.port == "emulated") {
      addRobot(r);
    }
  }
}

std::string SimulatedWorld::SimRobot::port() const {
  return wifi ? wifi->address() : bluetooth->devicePath();
}

Pose2D SimulatedWorld::SimRobot::pose() const {
  return wifi ? wifi->status().pose : bluetooth->status().pose;
}

std::pair<int, int> SimulatedWorld::SimRobot::wheels() const {
  if (wifi) {
    const auto s = wifi->status();
    return {s.left_command, s.right_command};
  }
  const auto s = bluetooth->status();
  return {s.left_command, s.right_command};
}

void SimulatedWorld::SimRobot::kill() {
  if (wifi) {
    wifi->kill();
  } else {
    bluetooth->kill();
  }
}

void SimulatedWorld::SimRobot::push(Vec2 by_m) {
  if (wifi) {
    wifi->push(by_m);
  } else {
    bluetooth->push(by_m);
  }
}

void SimulatedWorld::SimRobot::setProximity(const std::array<std::int16_t, 8>& values) {
  if (wifi) {
    wifi->setProximity(values);
  } else {
    bluetooth->setProximity(values);
  }
}

std::string SimulatedWorld::addRobot(const ExperimentRobot& robot) {
  if (!robot.initial_pose) {
    throw InvalidArgument(fmt::format("simulated robot {} needs an initial pose", robot.id.value));
  }
  SimRobot emulated;
  const auto [left_scale, right_scale] = drawWheelScales(experiment_.simulation, robot.id);
  if (robot.radio == "wifi") {
    comm::WifiEmulatorConfig cfg;
    cfg.pose = *robot.initial_pose;
    cfg.left_wheel_scale = left_scale;
    cfg.right_wheel_scale = right_scale;
    emulated.wifi = std::make_unique<comm::EmulatedWifiEpuck>(cfg);
  } else {
    comm::EmulatorConfig cfg;
    cfg.latency_ms = experiment_.simulation.latency_ms;
    cfg.jitter_ms = experiment_.simulation.jitter_ms;
    cfg.reply_loss_probability = experiment_.simulation.reply_loss_probability;
    cfg.seed =
        static_cast<std::uint32_t>(experiment_.simulation.seed * 31U + static_cast<std::uint64_t>(robot.id.value));
    cfg.pose = *robot.initial_pose;
    cfg.left_wheel_scale = left_scale;
    cfg.right_wheel_scale = right_scale;
    cfg.streaming_extension = robot.firmware == "extended";
    cfg.firmware = robot.firmware == "epuck2" ? comm::FirmwareModel::epuck2 : comm::FirmwareModel::epuck1;
    emulated.bluetooth = std::make_unique<comm::EmulatedEpuck>(cfg);
  }
  std::string path = emulated.port();
  std::lock_guard<std::mutex> lock(mutex_);
  if (robots_.count(robot.id) != 0) {
    throw InvalidArgument(fmt::format("robot {} is already simulated", robot.id.value));
  }
  robots_.emplace(robot.id, std::move(emulated));
  wheel_scales_[robot.id] = {left_scale, right_scale};
  return path;
}

void SimulatedWorld::removeRobot(RobotId id) {
  SimRobot gone;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = robots_.find(id);
    if (it == robots_.end()) {
      return;
    }
    gone = std::move(it->second);
    robots_.erase(it);
  }
}

bool SimulatedWorld::killRobot(RobotId id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = robots_.find(id);
  if (it == robots_.end()) {
    return false;
  }
  it->second.kill();
  return true;
}

std::string SimulatedWorld::devicePath(RobotId id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = robots_.find(id);
  return it == robots_.end() ? std::string() : it->second.port();
}

std::vector<RobotObservation> SimulatedWorld::truth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<RobotObservation> out;
  for (const auto& [id, emu] : robots_) {
    out.push_back({id, emu.pose(), {}, true, 0.0});
  }
  return out;
}

std::optional<std::pair<double, double>> SimulatedWorld::wheelScales(RobotId id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = wheel_scales_.find(id);
  return it == wheel_scales_.end() ? std::nullopt : std::make_optional(it->second);
}

void SimulatedWorld::resolveCollisions() {
  if (!experiment_.simulation.collisions) {
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<SimRobot*> bodies;
  std::vector<Vec2> at;
  for (auto& [id, emu] : robots_) {
    bodies.push_back(&emu);
    at.push_back(emu.pose().position());
  }
  std::vector<Vec2> moved = at;
  const double r = body_radius_m_;
  for (std::size_t i = 0; i < moved.size(); ++i) {  // the arena's few robots: every pair
    for (std::size_t j = i + 1; j < moved.size(); ++j) {
      const Vec2 half = halfSeparation(moved[i], moved[j], 2.0 * r);  // the simulator's rule
      moved[i] -= half;
      moved[j] += half;
    }
  }
  for (std::size_t i = 0; i < moved.size(); ++i) {
    moved[i] = experiment_.vision.arena.pushOut(moved[i], r);
    const Vec2 by = moved[i] - at[i];
    if (by.x != 0.0 || by.y != 0.0) {
      bodies[i]->push(by);
    }
  }
}

std::map<RobotId, std::pair<int, int>> SimulatedWorld::wheelCommands() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<RobotId, std::pair<int, int>> out;
  for (const auto& [id, emu] : robots_) {
    out[id] = emu.wheels();
  }
  return out;
}

std::map<RobotId, std::array<std::int16_t, kEpuckProximitySensors>> SimulatedWorld::refreshProximity(
    const std::vector<RobotObservation>& truth) {
  std::vector<sim::ProximityBody> bodies;
  bodies.reserve(truth.size());
  for (const auto& t : truth) {
    bodies.push_back({t.pose, body_radius_m_});
  }
  const auto readings = sim::emulateGroupProximity(bodies, experiment_.vision.arena, proximity_model_);
  std::map<RobotId, std::array<std::int16_t, kEpuckProximitySensors>> out;
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    auto it = robots_.find(truth[i].id);
    if (it == robots_.end()) {
      continue;
    }
    const auto values = sim::toFirmwareReadings(readings[i]);
    it->second.setProximity(values);
    out.emplace(truth[i].id, values);
  }
  return out;
}

SimulatedCameraSource::SimulatedCameraSource(SimulatedWorld& world, const vision::VisionConfig& config,
                                             double noise_sigma, Clock clock, TruthSink on_truth, Renderer renderer,
                                             std::vector<Occlusion> occlusions, std::vector<CameraStall> stalls)
    : world_(world),
      camera_(config),
      noise_sigma_(noise_sigma),
      clock_(std::move(clock)),
      on_truth_(std::move(on_truth)),
      renderer_(std::move(renderer)),
      occlusions_(std::move(occlusions)),
      stalls_(std::move(stalls)) {}

Timestamp SimulatedCameraSource::sitOutStalls() {
  for (Timestamp now = clock_();; now = clock_()) {
    const auto stall = std::find_if(stalls_.begin(), stalls_.end(), [&](const CameraStall& s) {
      return now >= fromSeconds(s.t_s) && now < fromSeconds(s.t_s + s.duration_s);
    });
    if (stall == stalls_.end() || closed_) {
      return now;
    }
    // Short slices, so that close() ends a long stall at once.
    std::this_thread::sleep_for(
        std::min<Timestamp>(fromSeconds(stall->t_s + stall->duration_s) - now, std::chrono::milliseconds(20)));
    next_ = clock_();  // no burst of the frames it did not deliver
  }
}

bool SimulatedCameraSource::read(vision::Frame& frame) {
  if (closed_) {
    return false;
  }
  const double fps = camera_.config().camera.fps;
  const Timestamp period = fromSeconds(1.0 / fps);
  Timestamp now = clock_();
  if (next_ == Timestamp{0}) {
    next_ = now;
  }
  if (now < next_) {
    std::this_thread::sleep_for(next_ - now);
  }
  next_ += period;
  if (clock_() > next_ + period) {
    next_ = clock_();  // fell behind by more than a frame: do not burst
  }
  const Timestamp stamp = sitOutStalls();
  if (closed_) {
    return false;
  }
  world_.resolveCollisions();
  const auto truth = world_.truth();
  world_.refreshProximity(truth);
  frame.stamp = stamp;
  if (renderer_) {
    frame.image = renderer_(truth, index_);
    const auto& c = camera_.config().camera;
    MOREPUCKS_THROW_UNLESS(
        frame.image.type() == CV_8UC3 && frame.image.cols == c.width_px && frame.image.rows == c.height_px,
        "the simulated camera's renderer gave a frame that is not BGR of the configured size");
  } else {
    std::vector<vision::MarkerPose> markers;
    markers.reserve(truth.size());
    for (const auto& t : truth) {
      markers.push_back({t.id, t.pose});
    }
    vision::RenderEffects effects;
    effects.noise_sigma = noise_sigma_;
    effects.noise_seed = index_ + 1;
    // Drawn just above the markers, so that region_m is the part of the arena it hides.
    effects.occluders = occludersAt(occlusions_, toSeconds(frame.stamp), camera_.config().marker.height_m + 0.01);
    frame.image = camera_.render(markers, effects);
  }
  frame.index = index_++;
  if (on_truth_) {
    on_truth_(frame.stamp, truth);
  }
  return true;
}

vision::SourceInfo SimulatedCameraSource::info() const {
  const auto& c = camera_.config().camera;
  return {"simulated overhead camera", c.width_px, c.height_px, c.fps, -1};
}

}  // namespace morepucks::app
