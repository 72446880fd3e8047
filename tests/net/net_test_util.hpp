// net/net_test_util.hpp: shared constants of the net tests.
#pragma once

#include <cstdint>

namespace prescient::net::testing {

constexpr std::int64_t kMs = 1'000'000;  // one millisecond in the nanoseconds the link's clocks count

}  // namespace prescient::net::testing
