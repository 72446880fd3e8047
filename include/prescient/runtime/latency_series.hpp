// runtime/latency_series.hpp: a series of durations [s] kept whole and summarised once at the end of a session —
// the one summary type of the robot's report and the operator's (per-stage latencies, tick times, render times).
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

namespace prescient::runtime {

struct LatencySeries {
  std::vector<double> samples;  // non-finite values are not kept
  // allocates as the vector grows: not for the 100 Hz control thread's hot path unless reserved
  void add(double seconds);
  // count, and when there are samples: mean, std (n - 1), min, p50, p90, p95, p99, max
  nlohmann::json to_json() const;
};

}  // namespace prescient::runtime
