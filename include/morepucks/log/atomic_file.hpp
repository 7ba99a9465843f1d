// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <string_view>

namespace morepucks::log {

/// Writes `content` to `path` atomically: a temporary file beside it is written, synced and renamed,
/// so readers see either the old file, or the complete new one. @throws IoError
void writeFileAtomically(const std::string& path, std::string_view content);

}  // namespace morepucks::log
