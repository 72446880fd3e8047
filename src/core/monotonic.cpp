// core/monotonic.cpp
#include "prescient/core/monotonic.hpp"

#include <time.h>

namespace prescient::core {

namespace {
constexpr std::int64_t kNsPerS = 1'000'000'000;
}  // namespace

std::int64_t monotonic_now_ns() {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * kNsPerS + t.tv_nsec;
}

bool sleep_until_monotonic_ns(std::int64_t deadline_ns) {
  if (deadline_ns < 0) deadline_ns = 0;
  timespec t{};
  t.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  t.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  // clock_nanosleep returns the error number itself (EINTR on a signal), not through errno
  return ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == 0;
}

}  // namespace prescient::core
