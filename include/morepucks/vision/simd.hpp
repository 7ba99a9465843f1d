// SPDX-License-Identifier: GPL-3.0-or-later
// Instruction-set paths of the vision hot loops. The build targets baseline x86-64 (SSE2); the
// per-robot colour classification of the localizer also has an AVX2 path, chosen at run time when
// the CPU has it. Both give identical results (same lookup table, same masks and sums).
#pragma once

#include <string_view>

namespace morepucks::vision {

enum class SimdPath {
  baseline,  ///< SSE2 / portable code: runs everywhere
  avx2,      ///< AVX2 table gathers (x86-64 CPUs since about 2013)
};

/// Whether this CPU (and this build) can run `path`.
bool simdPathSupported(SimdPath path);

/// The path used by default: the fastest supported one, unless the environment variable
/// MOREPUCKS_VISION_SIMD is set to `baseline` (or `avx2`, or `auto`).
/// @throws InvalidArgument when MOREPUCKS_VISION_SIMD has another value, or asks for a path this CPU
/// cannot run.
SimdPath defaultSimdPath();

std::string_view toString(SimdPath path);

}  // namespace morepucks::vision
