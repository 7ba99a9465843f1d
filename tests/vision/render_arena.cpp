// SPDX-License-Identifier: GPL-3.0-or-later
// render_arena: writes an independently rendered arena video (ArenaRenderer), its vision config and
// its ground truth, for `morepucks-cli track --truth`.
//   render_arena PREFIX CONDITION [WIDTH] [FRAMES] [SEED]
// CONDITION: spread | drop30 | shadow | occlusion | parallax | separated. Writes PREFIX.mp4 (H.264
// when OpenCV's FFmpeg has an encoder for it, else MPEG-4 part 2), PREFIX.json, PREFIX.gt.csv.
#include <cstdio>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <opencv2/videoio.hpp>

#include "arena_renderer.hpp"

using morepucks::vision::test::ArenaRenderer;
using morepucks::vision::test::SceneConditions;
using morepucks::vision::test::TruePose;

namespace {
bool conditionsFor(const std::string& name, SceneConditions& c) {
  if (name == "spread") return true;
  if (name == "drop30") {
    c.drop = 0.3;
    c.noise_sigma = 5.0;
    return true;
  }
  if (name == "shadow") {
    c.shadow = 0.4;
    return true;
  }
  if (name == "occlusion") {
    c.hand = true;
    return true;
  }
  if (name == "parallax") {
    c.marker_height_m = 0.05;
    return true;
  }
  if (name == "separated") {
    c.wide_palette = false;
    c.robots = 8;
    return true;
  }
  return false;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: render_arena PREFIX CONDITION [WIDTH] [FRAMES] [SEED]\n");
    return 2;
  }
  const std::string prefix = argv[1];
  SceneConditions c;
  if (!conditionsFor(argv[2], c)) {
    std::fprintf(stderr, "unknown condition %s\n", argv[2]);
    return 2;
  }
  if (argc > 3) c.width_px = std::stoi(argv[3]);
  c.height_px = c.width_px * 3 / 4;
  if (argc > 4) c.frames = std::stoi(argv[4]);
  if (argc > 5) c.seed = static_cast<unsigned>(std::stoul(argv[5]));
  const ArenaRenderer renderer(c);
  std::ofstream(prefix + ".json") << renderer.configJson();
  cv::VideoWriter video;
  for (const char* fourcc : {"avc1", "H264", "mp4v"}) {
    if (video.open(prefix + ".mp4", cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), c.fps,
                   cv::Size(c.width_px, c.height_px))) {
      std::fprintf(stderr, "codec %s\n", fourcc);
      break;
    }
  }
  if (!video.isOpened()) {
    std::fprintf(stderr, "cannot open a video writer for %s.mp4\n", prefix.c_str());
    return 1;
  }
  std::ofstream gt(prefix + ".gt.csv");
  gt << "frame,t,robot,x_m,y_m,theta_rad,visible\n";
  std::vector<TruePose> truth;
  for (int k = 0; k < c.frames; ++k) {
    video.write(renderer.render(k, truth));
    for (const auto& p : truth) {
      const double t = k / c.fps;
      if (p.visible || p.partly) {
        gt << fmt::format("{},{:.6f},{},{:.6f},{:.6f},{:.6f},{}\n", k, t, p.id, p.x_m, p.y_m, p.theta_rad,
                          p.visible ? 1 : 0);
      } else {
        gt << fmt::format("{},{:.6f},{},,,,0\n", k, t, p.id);
      }
    }
  }
  return 0;
}
