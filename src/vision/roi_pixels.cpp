// SPDX-License-Identifier: GPL-3.0-or-later
// The robot's colour mask of an ROI as bit rows (see roi_pixels.hpp).
#include "roi_pixels.hpp"

#include <algorithm>

namespace morepucks::vision::detail {

int classifyRoi(const ColorClassifier& classifier, const LightingMap& map, std::size_t index, const std::uint8_t* roi0,
                std::size_t stride, int w, int h, Word* bits, int nw, std::int64_t sum[3]) {
  std::fill(bits, bits + static_cast<std::size_t>(h) * nw, 0);
  const ColorEntry* const table = classifier.table();
  const auto want = static_cast<std::uint8_t>(index + 1);
  int count = 0;
  std::int64_t sb = 0, sg = 0, sr = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* px = roi0 + static_cast<std::size_t>(y) * stride;
    Word* row = bits + static_cast<std::size_t>(y) * nw;
    for (int x = 0; x < w; ++x, px += 3) {
      // Branch-free: marker and non-marker pixels alternate unpredictably at the marker's edges.
      const Word hit = table[map.index(px)].accepts(want) ? 1 : 0;
      row[x >> 6] |= hit << (x & 63);
      const int m = -static_cast<int>(hit);
      sb += px[0] & m;
      sg += px[1] & m;
      sr += px[2] & m;
      count += static_cast<int>(hit);
    }
  }
  sum[0] = sb;
  sum[1] = sg;
  sum[2] = sr;
  return count;
}

}  // namespace morepucks::vision::detail
