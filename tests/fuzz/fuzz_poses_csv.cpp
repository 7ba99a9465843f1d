// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the poses.csv reader that `replay` uses (app::readPosesCsv): any bytes either
// read into snapshots or fail with a morepucks::Error naming the line and column; every snapshot
// read has at least one robot.
#include <cstdint>
#include <sstream>
#include <string>

#include "morepucks/app/replay.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    std::istringstream in(fuzz::text(data, size));
    const auto snapshots = app::readPosesCsv(in, "fuzz-poses.csv");
    for (const auto& s : snapshots) fuzz::check(!s.robots.empty());
  });
  return 0;
}
