// The fixed-memory histogram behind every program's timing figures (hal/linux/record/histogram.hpp):
// quantiles within half a bin of the exact order statistic, signed samples, the exact extremes and
// mean, empty and non-finite input, and a size that does not depend on how many samples it saw.

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "linux/record/histogram.hpp"

namespace cfk::record {
namespace {

/// The sample of rank floor(q (n - 1)), as the histogram defines its quantile.
double exact_quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

/// Half a bin: 10^(0.5 / kBinsPerDecade) - 1 of the magnitude.
const double kHalfBin = std::pow(10.0, 0.5 / Histogram::kBinsPerDecade) - 1.0;

TEST(Histogram, QuantilesOfALogNormalSampleAreWithinHalfABin) {
  std::mt19937_64 rng(3);
  std::lognormal_distribution<double> cycle_us(std::log(300.0), 0.8);  // a cycle time's long tail
  Histogram h;
  std::vector<double> v;
  for (int i = 0; i < 100000; ++i) {
    v.push_back(cycle_us(rng));
    h.add(v.back());
  }
  EXPECT_EQ(h.count(), 100000U);
  EXPECT_EQ(h.min(), *std::min_element(v.begin(), v.end()));
  EXPECT_EQ(h.max(), *std::max_element(v.begin(), v.end()));
  double mean = 0.0;
  for (double x : v) mean += x;
  EXPECT_NEAR(h.mean(), mean / static_cast<double>(v.size()), 1e-9 * mean);
  for (double q : {0.0, 0.01, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    const double want = exact_quantile(v, q);
    EXPECT_NEAR(h.quantile(q), want, kHalfBin * want * 1.0001) << "q = " << q;
  }
}

TEST(Histogram, SignedSamplesKeepTheirOrder) {
  // A period error: early wake-ups are negative, late ones positive, some exactly on time.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> error_us(0.0, 40.0);
  Histogram h;
  std::vector<double> v;
  for (int i = 0; i < 20000; ++i) {
    v.push_back(i % 10 == 0 ? 0.0 : error_us(rng));
    h.add(v.back());
  }
  for (double q : {0.001, 0.05, 0.25, 0.5, 0.75, 0.95, 0.999}) {
    const double want = exact_quantile(v, q);
    EXPECT_NEAR(h.quantile(q), want, kHalfBin * std::fabs(want) * 1.0001 + Histogram::kSmallest) << "q = " << q;
  }
  EXPECT_LT(h.quantile(0.01), 0.0);
  EXPECT_GT(h.quantile(0.99), 0.0);
}

TEST(Histogram, EmptyAndNonFiniteSamples) {
  Histogram h;
  EXPECT_EQ(h.json(), nlohmann::json({{"n", 0}}));
  EXPECT_EQ(h.quantile(0.99), 0.0);
  h.add(std::nan(""));
  h.add(INFINITY);
  h.add(7.0);
  const nlohmann::json j = h.json();
  EXPECT_EQ(j["n"], 1);
  EXPECT_EQ(j["non_finite"], 2);
  EXPECT_EQ(j["min"], 7.0);
  EXPECT_EQ(j["max"], 7.0);
  EXPECT_EQ(j["p99"], 7.0);  // a bin's centre, clamped to the exact extremes
}

TEST(Histogram, OutOfRangeMagnitudesLandInTheEndBinsAndTheExtremesStayExact) {
  Histogram h;
  for (double x : {1e-9, 2e-9, 1e15, 2e15}) h.add(x);  // below kSmallest: the zero bin; above: the top bin
  EXPECT_EQ(h.quantile(0.0), 1e-9);                    // the extremes' ranks are the exact extremes
  EXPECT_EQ(h.quantile(1.0), 2e15);
  EXPECT_EQ(h.quantile(1.0 / 3.0), 1e-9);  // rank 1, the zero bin: its centre 0, clamped to the minimum
  EXPECT_LT(h.quantile(2.0 / 3.0), 1e10);  // rank 2, the top bin: its centre, within the last decade
  EXPECT_GT(h.quantile(2.0 / 3.0), 1e8);
}

// The bins are the object, nothing grows with the samples (a month at 1 kHz is 2.6e9 of them).
static_assert(sizeof(Histogram) < 64 * 1024, "a histogram stays small");

}  // namespace
}  // namespace cfk::record
