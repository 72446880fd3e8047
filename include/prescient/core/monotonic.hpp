// core/monotonic.hpp: the one clock every real-time loop of prescient paces itself on, CLOCK_MONOTONIC (the clock
// std::chrono::steady_clock and net::SteadyClock read on Linux).
#pragma once

#include <cstdint>

namespace prescient::core {

// the current CLOCK_MONOTONIC time [ns]
std::int64_t monotonic_now_ns();

// sleeps until CLOCK_MONOTONIC reads deadline_ns (clock_nanosleep with TIMER_ABSTIME: a loop's deadlines do not
// drift with the time it spends working); false when a signal cut the sleep short (the caller checks its stop flag
// and sleeps again). A deadline in the past returns at once.
bool sleep_until_monotonic_ns(std::int64_t deadline_ns);

}  // namespace prescient::core
