// Small helpers shared by the tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "convexstitch/core/rng.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch::test {

// A per-case seed derived from a suite seed and the case index, printed by SCOPED_TRACE.
inline std::uint64_t CaseSeed(std::uint64_t suite_seed, int case_index) {
  return DeriveSeed(suite_seed, static_cast<std::uint64_t>(case_index));
}
inline std::string SeedTrace(std::uint64_t seed) { return "seed " + std::to_string(seed); }

// True in the ASan/UBSan build (CONVEXSTITCH_SANITIZE, tests/CMakeLists.txt), where the code
// under test runs ~10x slower. A slow test may then shrink its sizes or loop counts (e.g. a
// coarser metric grid), never its properties: every assertion stays, and the full sizes run in
// every other build.
#ifdef CONVEXSTITCH_SANITIZER_BUILD
inline constexpr bool kSanitizerBuild = true;
#else
inline constexpr bool kSanitizerBuild = false;
#endif

}  // namespace convexstitch::test
