// SPDX-License-Identifier: GPL-3.0-or-later
#include "vision_config_builder.hpp"

#include <fmt/format.h>

#include "morepucks/model/json_reader.hpp"

namespace morepucks::vision::test {

namespace {
struct Palette {
  const char* name;
  double r, g, b;
  const char* triangle;
};
const Palette kPalette[12] = {
    {"red", 200, 38, 36, "white"},     {"green", 40, 160, 56, "white"},    {"blue", 40, 68, 194, "white"},
    {"yellow", 230, 205, 37, "black"}, {"magenta", 204, 48, 176, "white"}, {"cyan", 47, 186, 198, "black"},
    {"orange", 228, 126, 27, "black"}, {"purple", 104, 38, 134, "white"},  {"lime", 158, 223, 57, "black"},
    {"brown", 117, 71, 38, "white"},   {"pink", 227, 134, 165, "black"},   {"navy", 20, 30, 98, "white"}};
}  // namespace

std::string makeConfigJson(int width_px, int height_px, int robots, double color_std) {
  const double sx = width_px / 640.0, sy = height_px / 480.0;
  std::string out = fmt::format(
      R"({{"arena": {{"width_m": 2.0, "height_m": 1.5, "image_corners_px": [[{:.2f}, {:.2f}], [{:.2f}, {:.2f}], [{:.2f}, {:.2f}], [{:.2f}, {:.2f}]]}},
  "camera": {{"width_px": {}, "height_px": {}, "fps": 30, "height_m": 1.7, "nadir_m": [1.0, 0.75]}},
  "marker": {{"side_m": 0.06, "triangle_base_m": 0.028, "triangle_height_m": 0.036, "height_m": 0.0}},
  "robots": [)",
      26.0 * sx, 458.0 * sy, 616.0 * sx, 462.0 * sy, 620.0 * sx, 20.0 * sy, 22.0 * sx, 16.0 * sy, width_px, height_px);
  for (int i = 0; i < robots; ++i) {
    const auto& p = kPalette[i % 12];
    out += fmt::format(
        R"({}{{"id": {}, "name": "epuck-{}", "triangle": "{}", "color": {{"mean": [{}, {}, {}], "std": [{}, {}, {}]}}}})",
        i == 0 ? "" : ", ", i + 1, p.name, p.triangle, p.r, p.g, p.b, color_std, color_std, color_std);
  }
  out += "]}\n";
  return out;
}

VisionConfig makeConfig(int width_px, int height_px, int robots, double marker_height_m, double color_std) {
  auto doc = JsonDocument::parse(makeConfigJson(width_px, height_px, robots, color_std), "<test config>");
  VisionConfig c = visionConfigFromJson(doc.root());
  c.marker.height_m = marker_height_m;
  return c;
}

}  // namespace morepucks::vision::test
