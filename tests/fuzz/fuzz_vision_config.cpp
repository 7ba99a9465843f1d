// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the vision config loader (JSON text -> vision::VisionConfig): any bytes
// either parse or fail with a morepucks::Error naming the field; a parsed config names each robot
// once and has a positive frame size.
#include <cstdint>
#include <set>
#include <string>

#include "morepucks/model/json_reader.hpp"
#include "morepucks/vision/vision_config.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    const JsonDocument doc = JsonDocument::parse(fuzz::text(data, size), "fuzz-vision.json");
    const vision::VisionConfig c = vision::visionConfigFromJson(doc.root());
    fuzz::check(c.camera.width_px > 0 && c.camera.height_px > 0);
    std::set<int> ids;
    for (const auto& r : c.robots) fuzz::check(ids.insert(r.id.value).second);
  });
  return 0;
}
