#include "safeform/core/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace safeform {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42);
  Rng b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.uniform(0.0, 1.0), b.uniform(0.0, 1.0));
}

TEST(Rng, DerivedStreamsDifferAndRepeat) {
  Rng a = Rng::derive(7, 0);
  Rng b = Rng::derive(7, 1);
  Rng a_again = Rng::derive(7, 0);
  int equal = 0;
  for (int i = 0; i < 100; ++i) {
    const double va = a.uniform(0.0, 1.0);
    equal += va == b.uniform(0.0, 1.0) ? 1 : 0;
    EXPECT_EQ(va, a_again.uniform(0.0, 1.0));
  }
  EXPECT_EQ(equal, 0);
}

TEST(Rng, UniformIntCoversRangeInclusive) {
  Rng rng(3);
  std::vector<int> counts(5, 0);
  for (int i = 0; i < 5000; ++i) {
    const auto v = rng.uniform_int(-2, 2);
    ASSERT_GE(v, -2);
    ASSERT_LE(v, 2);
    ++counts[static_cast<std::size_t>(v + 2)];
  }
  for (int c : counts) EXPECT_GT(c, 800);  // expected 1000 each
}

TEST(Rng, NormalMomentsMatch) {
  Rng rng(11);
  const int count = 200000;
  double sum = 0.0;
  double sum2 = 0.0;
  for (int i = 0; i < count; ++i) {
    const double v = rng.normal(1.5, 0.5);
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / count;
  const double variance = sum2 / count - mean * mean;
  EXPECT_NEAR(mean, 1.5, 0.01);
  EXPECT_NEAR(std::sqrt(variance), 0.5, 0.01);
}

TEST(Rng, BernoulliFrequency) {
  Rng rng(5);
  int hits = 0;
  for (int i = 0; i < 100000; ++i) hits += rng.bernoulli(0.25) ? 1 : 0;
  EXPECT_NEAR(hits / 100000.0, 0.25, 0.01);
  EXPECT_FALSE(rng.bernoulli(0.0));
  EXPECT_TRUE(rng.bernoulli(1.0));
}

}  // namespace
}  // namespace safeform
