// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the two readers `replay` uses, poses.csv (app::readPosesCsv: camera rows and
// the estimator's rows) and odometry.csv (app::readOdometryCsv), fed the same bytes: any bytes
// either read or fail with a morepucks::Error naming the line and column; every snapshot read has
// at least one robot, camera snapshots hold only camera rows and the estimator's only its own.
#include <cstdint>
#include <sstream>
#include <string>

#include "morepucks/app/replay.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  fuzz::expectOnlyProjectErrors([&] {
    std::istringstream in(fuzz::text(data, size));
    std::vector<WorldSnapshot> estimated;
    const auto snapshots = app::readPosesCsv(in, "fuzz-poses.csv", &estimated);
    for (const auto& s : snapshots) {
      fuzz::check(!s.robots.empty());
      for (const auto& r : s.robots) fuzz::check(r.source == PoseSource::camera);
    }
    for (const auto& s : estimated) {
      fuzz::check(!s.robots.empty());
      for (const auto& r : s.robots) fuzz::check(r.source != PoseSource::camera);
    }
  });
  fuzz::expectOnlyProjectErrors([&] {
    std::istringstream in(fuzz::text(data, size));
    for (const auto& [frame, samples] : app::readOdometryCsv(in, "fuzz-odometry.csv")) {
      fuzz::check(!samples.empty());
    }
  });
  return 0;
}
