// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli calibrate-odometry --run DIR [--out FILE]: each robot's effective wheel diameter and
// axle length from a run's camera track and step counters (app/odometry_calibration.hpp).
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "morepucks/app/odometry_calibration.hpp"
#include "morepucks/log/atomic_file.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {
struct CalibrateOdometryArgs {
  std::string run;
  std::string out;
  double window_s = 0.5;
};

std::string valueOr(const std::optional<double>& v, double scale, const char* none) {
  return v ? fmt::format("{:.2f}", *v * scale) : std::string(none);
}
}  // namespace

void addCalibrateOdometryCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand(
      "calibrate-odometry",
      "Each robot's effective wheel diameter and axle length, from a run where the camera saw it (poses.csv and "
      "odometry.csv of a run folder); writes odometry-calibration.json");
  auto a = std::make_shared<CalibrateOdometryArgs>();
  sub->add_option("--run", a->run, "Run folder (of `run` or the GUI)")->required()->check(inputFolder());
  sub->add_option("--out", a->out, "Where to write the JSON (default: RUN/odometry-calibration.json)");
  sub->add_option("--window", a->window_s, "Camera against counters over windows this long (s)")
      ->check(CLI::Range(0.1, 10.0));
  commands.push_back(
      {sub, [a]() {
         app::CalibrationOptions options;
         options.window_s = a->window_s;
         const auto result = app::calibrateRun(a->run, options);
         fmt::print("robot  windows  distance_m  rotation_rad  wheel_diameter_mm  axle_length_mm\n");
         for (const auto& [id, c] : result) {
           fmt::print("{:>5}  {:>7}  {:>10.2f}  {:>12.1f}  {:>17}  {:>14}\n", id.value, c.windows, c.distance_m,
                      c.rotation_rad, valueOr(c.wheel_diameter_m, 1000.0, "not enough motion"),
                      valueOr(c.axle_length_m, 1000.0, "not enough turning"));
         }
         fmt::print("nominal: wheel {:.2f} mm, axle {:.2f} mm\n", options.nominal.wheel_diameter_m * 1000.0,
                    options.nominal.axle_m * 1000.0);
         const std::string out =
             a->out.empty() ? (std::filesystem::path(a->run) / "odometry-calibration.json").string() : a->out;
         log::writeFileAtomically(out, app::calibrationToJson(result, options).dump(2) + "\n");
         fmt::print("written: {} (experiment robots take wheel_diameter_m and axle_length_m)\n", out);
         return result.empty() ? 1 : 0;
       }});
}

}  // namespace morepucks::cli
