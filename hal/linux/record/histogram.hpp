#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <nlohmann/json.hpp>

/// A sample's figures in fixed memory, for a program that runs for months: count, exact minimum,
/// mean and maximum, and quantiles from logarithmic bins (kBinsPerDecade per decade: a quantile is
/// its bin's centre, within half a bin, 0.6 %, of the true one's magnitude). Signed samples (a period
/// error) fall in mirrored bins. Header-only host code; add() never allocates.

namespace cfk::record {

class Histogram {
 public:
  static constexpr int kBinsPerDecade = 200;
  static constexpr int kDecades = 12;        ///< magnitudes from kSmallest to kSmallest x 10^12
  static constexpr double kSmallest = 1e-3;  ///< below this magnitude a sample counts as 0
  static constexpr int kSide = kBinsPerDecade * kDecades;

  void add(double x) noexcept {
    if (!std::isfinite(x)) {
      ++non_finite_;
      return;
    }
    min_ = n_ == 0 ? x : std::min(min_, x);
    max_ = n_ == 0 ? x : std::max(max_, x);
    ++n_;
    sum_ += x;
    ++bins_[static_cast<std::size_t>(index(x))];
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return n_; }
  [[nodiscard]] double min() const noexcept { return min_; }
  [[nodiscard]] double max() const noexcept { return max_; }
  [[nodiscard]] double mean() const noexcept { return n_ == 0 ? 0.0 : sum_ / static_cast<double>(n_); }

  /// The sample of rank floor(q (n - 1)) in ascending order: the exact minimum or maximum at the
  /// ends, otherwise its bin's centre (clamped to them); 0 when empty.
  [[nodiscard]] double quantile(double q) const noexcept {
    if (n_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(n_ - 1));
    if (rank == 0) return min_;
    if (rank == n_ - 1) return max_;
    std::uint64_t seen = 0;
    for (int i = 0; i < kBins; ++i) {
      seen += bins_[static_cast<std::size_t>(i)];
      if (seen > rank) return std::clamp(centre(i), min_, max_);
    }
    return max_;
  }

  /// {"n", "min", "mean", "p50", "p99", "max"} (whatever unit the samples are in); {"n": 0} when
  /// empty; "non_finite" when some samples were NaN or infinite (they are in no other figure).
  [[nodiscard]] nlohmann::json json() const {
    nlohmann::json j{{"n", n_}};
    if (n_ > 0) {
      j["min"] = min_;
      j["mean"] = mean();
      j["p50"] = quantile(0.5);
      j["p99"] = quantile(0.99);
      j["max"] = max_;
    }
    if (non_finite_ > 0) j["non_finite"] = non_finite_;
    return j;
  }

 private:
  // Bins 0 .. kSide-1: negative magnitudes, largest first; kSide: zero; kSide+1 ..: positive, smallest first.
  static constexpr int kBins = 2 * kSide + 1;

  static int magnitude_bin(double m) noexcept {
    const int b = static_cast<int>(std::floor(std::log10(m / kSmallest) * kBinsPerDecade));
    return std::clamp(b, 0, kSide - 1);
  }
  static int index(double x) noexcept {
    if (std::fabs(x) < kSmallest) return kSide;
    return x > 0.0 ? kSide + 1 + magnitude_bin(x) : kSide - 1 - magnitude_bin(-x);
  }
  static double centre(int i) noexcept {
    if (i == kSide) return 0.0;
    const int b = i > kSide ? i - kSide - 1 : kSide - 1 - i;
    const double m = kSmallest * std::pow(10.0, (b + 0.5) / kBinsPerDecade);
    return i > kSide ? m : -m;
  }

  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t n_ = 0, non_finite_ = 0;
  double sum_ = 0.0, min_ = 0.0, max_ = 0.0;
};

}  // namespace cfk::record
