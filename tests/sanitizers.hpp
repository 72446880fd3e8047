// tests/sanitizers.hpp: whether this test binary is instrumented (AddressSanitizer or ThreadSanitizer, e.g. the
// sanitizer build of scripts/test.sh). Instrumented code runs several times slower, so timed tests play shorter
// slices and assert nothing on speed.
#pragma once

namespace prescient::tests {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

}  // namespace prescient::tests
