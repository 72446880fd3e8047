// generate/random.hpp: the generator's seeded random stream, identical on every platform and standard library.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

namespace prescient::generate {

// std::mt19937_64 (its output sequence is fixed by the C++ standard) with distributions written here, because
// std::uniform_real_distribution and std::normal_distribution are implementation-defined:
//   uniform()  = (top 53 bits of one draw) * 2^-53, in [0, 1)
//   normal()   = Box-Muller: u1, u2 uniform, r = sqrt(-2 ln(1 - u1)), values r cos(2 pi u2) then r sin(2 pi u2)
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  // in [0, 1)
  double uniform();
  // in [lo, hi)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // standard normal
  double normal();
  // mean + std * normal()
  double normal(double mean, double std) { return mean + std * normal(); }
  // exp(uniform(ln lo, ln hi)): a speed factor as likely to halve as to double a duration
  double log_uniform(double lo, double hi);

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// a seed for a named sub-stream: SplitMix64 (Steele, Lea, Flood 2014) of seed XOR the 64-bit FNV-1a hash of label
std::uint64_t derive_seed(std::uint64_t seed, std::string_view label);

}  // namespace prescient::generate
