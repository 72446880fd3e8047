// generate/random_test.cpp: the portable random stream and seed derivation.
#include "prescient/generate/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace prescient::generate {
namespace {

TEST(Random, UsesTheStandardMt19937_64Stream) {
  // uniform() is the top 53 bits of std::mt19937_64's draws, whose sequence the C++ standard fixes
  std::mt19937_64 reference(42);
  Random rng(42);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(rng.uniform(), static_cast<double>(reference() >> 11) * 0x1.0p-53);
  }
  // the 10000th draw of a default-seeded engine is the standard's check value
  std::mt19937_64 standard;
  standard.discard(9999);
  EXPECT_EQ(standard(), 9981545732273789042ULL);
}

TEST(Random, SameSeedSameNumbers) {
  Random a(7), b(7), c(8);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    differs = differs || x != c.normal();
  }
  EXPECT_TRUE(differs);
}

TEST(Random, NormalHasUnitMomentsAndUniformStaysInRange) {
  Random rng(2023);
  const int n = 200000;
  double sum = 0.0, sq = 0.0, quad = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    sum += x, sq += x * x, quad += x * x * x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.01);
  EXPECT_NEAR(quad / n, 3.0, 0.05);  // Gaussian kurtosis
  for (int i = 0; i < 10000; ++i) {
    const double u = rng.uniform(), a = rng.log_uniform(0.8, 1.25);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    EXPECT_GE(a, 0.8 - 1e-12);
    EXPECT_LE(a, 1.25 + 1e-12);
  }
}

TEST(DeriveSeed, DependsOnTheSeedAndTheLabel) {
  EXPECT_EQ(derive_seed(1, "goals/train/bottle_table/1"), derive_seed(1, "goals/train/bottle_table/1"));
  EXPECT_NE(derive_seed(1, "goals/train/bottle_table/1"), derive_seed(1, "goals/train/bottle_table/2"));
  EXPECT_NE(derive_seed(1, "goals/train/bottle_table/1"), derive_seed(2, "goals/train/bottle_table/1"));
}

}  // namespace
}  // namespace prescient::generate
