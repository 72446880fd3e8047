// runtime/latency_series.cpp
#include "prescient/runtime/latency_series.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace prescient::runtime {

void LatencySeries::add(double seconds) {
  if (std::isfinite(seconds)) samples.push_back(seconds);
}

nlohmann::json LatencySeries::to_json() const {
  nlohmann::json j;
  j["count"] = samples.size();
  if (samples.empty()) return j;
  std::vector<double> v = samples;
  std::sort(v.begin(), v.end());
  double mean = 0.0;
  for (const double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double var = 0.0;
  for (const double x : v) var += (x - mean) * (x - mean);
  const auto q = [&](double p) { return v[static_cast<std::size_t>(std::lround(p * static_cast<double>(v.size() - 1)))]; };
  j["mean"] = mean;
  j["std"] = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0;
  j["min"] = v.front();
  j["p50"] = q(0.5);
  j["p90"] = q(0.9);
  j["p95"] = q(0.95);
  j["p99"] = q(0.99);
  j["max"] = v.back();
  return j;
}

}  // namespace prescient::runtime
