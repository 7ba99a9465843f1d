// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/replay.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "morepucks/app/recorder.hpp"
#include "morepucks/log/event_log.hpp"
#include "morepucks/log/line_reader.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::app {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    out.push_back(field);
  }
  if (!line.empty() && line.back() == ',') {
    out.emplace_back();
  }
  return out;
}

double number(const std::string& text, const std::string& path, std::size_t line, const char* column) {
  if (text.empty()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size()) {
      throw std::invalid_argument(text);
    }
    return v;
  } catch (const std::exception&) {
    throw ConfigError(path, fmt::format("line {}", line),
                      fmt::format("column {}: \"{}\" is not a number", column, text));
  }
}

/// A column that must hold a whole number in [0, max]: a frame number or a robot id.
std::uint64_t count(const std::string& text, const std::string& path, std::size_t line, const char* column,
                    double max) {
  const double v = number(text, path, line, column);
  if (!(v >= 0.0 && v <= max && v == std::floor(v))) {
    throw ConfigError(path, fmt::format("line {}", line),
                      fmt::format("column {}: \"{}\" is not a whole number in [0, {}]", column, text, max));
  }
  return static_cast<std::uint64_t>(v);
}

}  // namespace

std::vector<WorldSnapshot> readPosesCsv(const std::string& path, std::vector<WorldSnapshot>* estimated) {
  std::istringstream in(log::readCompleteLines(path));  // poses.csv or poses.csv.gz
  return readPosesCsv(in, path, estimated);
}

namespace {

PoseSource sourceNamed(const std::string& text, const std::string& path, std::size_t line) {
  for (const PoseSource s : {PoseSource::camera, PoseSource::fused, PoseSource::predicted}) {
    if (text == toString(s)) {
      return s;
    }
  }
  throw ConfigError(path, fmt::format("line {}", line),
                    fmt::format("column source: \"{}\" is not camera, fused or predicted", text));
}

/// The snapshot of `list` for this frame (a new one when the frame changes).
WorldSnapshot& frameOf(std::vector<WorldSnapshot>& list, std::uint64_t frame, Timestamp stamp) {
  if (list.empty() || list.back().sequence != frame || list.back().stamp != stamp) {
    WorldSnapshot s;
    s.sequence = frame;
    s.stamp = stamp;
    list.push_back(std::move(s));
  }
  return list.back();
}

}  // namespace

std::vector<WorldSnapshot> readPosesCsv(std::istream& in, const std::string& path,
                                        std::vector<WorldSnapshot>* estimated) {
  std::string line;
  std::getline(in, line);
  const bool v1 = line == kPosesHeaderV1;
  if (line != kPosesHeader && !v1) {
    throw ConfigError(path, "line 1", fmt::format("expected the header \"{}\"", kPosesHeader));
  }
  const std::size_t columns = v1 ? 11 : 13;
  std::vector<WorldSnapshot> out;
  std::vector<WorldSnapshot> estimates;
  std::size_t n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (in.eof()) {
      break;  // no newline: the unfinished last line of a run killed mid-write (docs/architecture.md, Logging)
    }
    if (line.empty()) {
      continue;
    }
    const auto f = split(line);
    if (f.size() != columns) {
      throw ConfigError(path, fmt::format("line {}", n), fmt::format("expected {} columns, got {}", columns, f.size()));
    }
    const std::uint64_t frame = count(f[0], path, n, "frame", 9.0e15);
    const double t_s = number(f[1], path, n, "t");
    if (!(std::abs(t_s) < 1.0e9)) {
      throw ConfigError(path, fmt::format("line {}", n),
                        fmt::format("column t: \"{}\" is not a time in seconds", f[1]));
    }
    const Timestamp stamp = fromSeconds(t_s);
    RobotObservation o;
    o.id = RobotId{static_cast<int>(count(f[2], path, n, "robot", 1.0e6))};
    o.pose = {number(f[3], path, n, "x_m"), number(f[4], path, n, "y_m"), number(f[5], path, n, "theta_rad")};
    o.velocity = {number(f[6], path, n, "vx_m_s"), number(f[7], path, n, "vy_m_s"),
                  number(f[8], path, n, "omega_rad_s")};
    o.visible = f[9] == "1";
    o.age_s = number(f[10], path, n, "age_s");
    if (!v1) {
      o.source = sourceNamed(f[11], path, n);
      o.pos_std_m = o.source == PoseSource::camera ? 0.0 : number(f[12], path, n, "pos_std_m");
    }
    if (o.source == PoseSource::camera) {
      frameOf(out, frame, stamp).robots.push_back(o);
    } else {
      frameOf(estimates, frame, stamp).robots.push_back(o);
    }
  }
  if (estimated != nullptr) {
    *estimated = std::move(estimates);
  }
  return out;
}

OdometryLog readOdometryCsv(const std::string& path) {
  std::istringstream in(log::readCompleteLines(path));  // odometry.csv or odometry.csv.gz
  return readOdometryCsv(in, path);
}

OdometryLog readOdometryCsv(std::istream& in, const std::string& path) {
  std::string line;
  std::getline(in, line);
  if (line != kOdometryHeader) {
    throw ConfigError(path, "line 1", fmt::format("expected the header \"{}\"", kOdometryHeader));
  }
  OdometryLog out;
  std::size_t n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (in.eof()) {
      break;  // the unfinished last line of a killed run
    }
    if (line.empty()) {
      continue;
    }
    const auto f = split(line);
    if (f.size() != 5) {
      throw ConfigError(path, fmt::format("line {}", n), fmt::format("expected 5 columns, got {}", f.size()));
    }
    const double t_s = number(f[0], path, n, "t");
    if (!(std::abs(t_s) < 1.0e9)) {
      throw ConfigError(path, fmt::format("line {}", n),
                        fmt::format("column t: \"{}\" is not a time in seconds", f[0]));
    }
    OdometrySample o;
    o.t = fromSeconds(t_s);
    o.robot = RobotId{static_cast<int>(count(f[1], path, n, "robot", 1.0e6))};
    const double left = number(f[2], path, n, "left_steps");
    const double right = number(f[3], path, n, "right_steps");
    if (!(std::abs(left) < 9.0e15 && std::abs(right) < 9.0e15 && left == std::floor(left) &&
          right == std::floor(right))) {
      throw ConfigError(path, fmt::format("line {}", n), "columns left_steps, right_steps: whole numbers of steps");
    }
    o.left_steps = static_cast<std::int64_t>(left);
    o.right_steps = static_cast<std::int64_t>(right);
    out[count(f[4], path, n, "frame", 9.0e15)].push_back(o);
  }
  return out;
}

ReplayResult replay(const Experiment& experiment, const std::vector<WorldSnapshot>& snapshots,
                    const std::string& commands_out, const std::string& events_out, const OdometryLog& odometry) {
  ControlLoop loop(experiment);
  PoseFusion fusion(experiment);
  log::CsvWriter commands(commands_out, kCommandsHeader, true);
  std::unique_ptr<log::EventLog> events;
  if (!events_out.empty()) {
    events = std::make_unique<log::EventLog>(events_out, true);
  }
  ReplayResult r;
  for (const auto& s : snapshots) {
    ++r.frames;
    static const std::vector<OdometrySample> kNone;
    const auto samples = odometry.find(s.sequence);
    const WorldSnapshot poses = fusion.update(s, samples == odometry.end() ? kNone : samples->second);
    if (auto tick = loop.process(poses, {})) {
      ++r.ticks;
      for (const auto& c : tick->commands) {
        commands.writeRow(formatCommandRow(*tick, c));
        r.gated_commands += c.gate == GateReason::none ? 0 : 1;
      }
    }
    // Taken every frame, written when asked for: the events would otherwise pile up in memory.
    for (const auto& list : {fusion.takeEvents(), loop.takeEvents()}) {
      for (const auto& e : list) {
        if (events) {
          events->write(e);
        }
      }
    }
  }
  return r;
}

}  // namespace morepucks::app
