// net/bench.hpp: the speed benchmarks of the link layer's per-packet paths (run by `prescient bench`).
#pragma once

#include <vector>

#include "prescient/core/bench.hpp"

namespace prescient::net {

// command encode + checked decode (40 references) without and with HMAC-SHA256, the same for a 100-value state
// packet with HMAC, one clock-sync sample into a full 128-sample window, a jitter buffer push + pop with 40
// frames held, one relay fate draw. quick: fewer repetitions (for tests).
std::vector<core::BenchRecord> run_link_benchmarks(bool quick);

}  // namespace prescient::net
