// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli track --video FILE --config FILE --out CSV [--stats JSON] [--truth CSV] [--force] [--no-progress]
#include <memory>

#include <fmt/format.h>

#include "morepucks/vision/track_video.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

void addTrackCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("track", "Track the robots of a recorded video (colour markers) into a CSV");
  auto o = std::make_shared<vision::TrackVideoOptions>();
  auto no_progress = std::make_shared<bool>(false);
  sub->add_option("--video", o->video_path, "Video file (any format FFmpeg decodes)")->required();
  sub->add_option("--config", o->config_path, "Vision config JSON (arena corners, camera, marker, robots)")->required();
  sub->add_option("--out", o->out_csv, "Output CSV: frame,t,robot,x_m,y_m,theta_rad,visible")->required();
  sub->add_option("--stats", o->stats_json, "Also write timing statistics as JSON");
  sub->add_option("--truth", o->truth_csv, "Ground-truth CSV (same columns): adds accuracy to the output and stats");
  sub->add_flag("--force", o->overwrite, "Replace existing output files");
  sub->add_flag("--no-progress", *no_progress, "No progress bar on stderr");
  sub->footer(
      "One CSV row per frame and configured robot; visible=0 rows have empty pose fields.\n"
      "The CSV appears under its final name only once the whole video was tracked.");
  commands.push_back(
      {sub, [o, no_progress]() {
         o->progress = !*no_progress;
         o->interrupt = &interruptRequested();
         const auto s = vision::trackVideo(*o);
         if (s.interrupted) {
           fmt::print(stderr, "interrupted after {} frames; partial output left in {}.partial\n", s.frames, o->out_csv);
           return kExitInterrupted;
         }
         fmt::print(
             "{} frames, {:.2f} % of robot-frames visible, processing {:.3f} ms mean / "
             "{:.3f} ms p99 per frame\n",
             s.frames, s.robot_frames ? 100.0 * double(s.visible_robot_frames) / double(s.robot_frames) : 0.0,
             s.processing_ms_mean, s.processing_ms_p99);
         if (s.has_accuracy) {
           const auto& a = s.accuracy;
           fmt::print(
               "vs truth: {:.2f} % detected, {} false, position RMSE {:.3f} mm, heading RMSE {:.3f} deg "
               "(p95 {:.3f}, max {:.1f})\n",
               100.0 * a.detectionRate(), a.false_positives, 1000.0 * a.position_rmse_m, a.heading_rmse_rad * 57.29578,
               a.heading_p95_rad * 57.29578, a.heading_max_rad * 57.29578);
         }
         fmt::print("poses:      {}\n", o->out_csv);
         if (!o->stats_json.empty()) fmt::print("stats:      {}\n", o->stats_json);
         return 0;
       }});
}

}  // namespace morepucks::cli
