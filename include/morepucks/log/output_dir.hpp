// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

namespace morepucks::log {

/// Creates (with parents) and returns a fresh folder `<parent>/<stem>-YYYYmmdd-HHMMSS[-k]` that did
/// not exist before, so a second run never overwrites the first. @throws IoError
std::string createUniqueRunDir(const std::string& parent, const std::string& stem);

/// Creates `dir` (with parents) if needed. Fails when `dir` exists and already holds `marker_file`
/// (the output of an earlier run), unless `overwrite`. @throws IoError
void prepareOutputDir(const std::string& dir, const std::string& marker_file, bool overwrite);

}  // namespace morepucks::log
