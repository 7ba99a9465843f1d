// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the pose CSV reader of `track --truth` (vision::readTrackCsv): any bytes
// either read or fail with a morepucks::Error naming the line. What reads compares with itself as
// a perfect track, the oracle: every visible robot-frame detected, none false, errors zero.
#include <cstdint>
#include <sstream>
#include <string>

#include "morepucks/vision/track_accuracy.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    std::istringstream in(fuzz::text(data, size));
    const vision::TrackRows rows = vision::readTrackCsv(in, "fuzz-truth.csv");
    const vision::TrackAccuracy a = vision::compareTrackRows(rows, rows);
    fuzz::check(a.detected == a.truth_visible && a.false_positives == 0);
    fuzz::check(a.position_rmse_m == 0.0 && a.heading_rmse_rad == 0.0);
  });
  return 0;
}
