// A histogram of non-negative integer values (latencies and ages in µs)
// for percentiles over a whole run in fixed memory: exact below 1024, then
// 512 buckets per power of two (relative error at most 1/1024 at the
// bucket's middle). Values from 2^34 up share the last bucket; the maximum
// is kept exactly.
//
// Real-time contract: add() is noexcept, constant-time and never allocates
// (the counts are allocated once, at construction).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

namespace teleop::process {

class Histogram {
 public:
  Histogram() : counts_(kBuckets, 0) {}

  void add(std::uint64_t value) noexcept {
    ++counts_[bucket(value)];
    ++count_;
    max_ = std::max(max_, value);
  }

  std::uint64_t count() const noexcept { return count_; }
  std::uint64_t max() const noexcept { return max_; }

  // The nearest-rank p-quantile (0 < p ≤ 1): the value below or at which
  // ⌈p·count⌉ of the values lie, as its bucket's middle (exact below 1024),
  // never above the maximum. 0 when empty.
  double percentile(double p) const noexcept {
    if (count_ == 0) return 0.0;
    const double clamped = std::clamp(p, 0.0, 1.0);
    const auto rank = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(count_))));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      seen += counts_[b];
      if (seen >= rank) return std::min(middle(b), static_cast<double>(max_));
    }
    return static_cast<double>(max_);
  }

 private:
  static constexpr std::uint64_t kLinear = 1024;  // exact below this
  static constexpr int kSubBits = 9;              // 512 buckets per octave
  static constexpr int kTopOctave = 34;           // values ≥ 2^34 clamp into the last bucket
  static constexpr std::size_t kBuckets =
      kLinear + static_cast<std::size_t>(kTopOctave - 10) * (std::size_t{1} << kSubBits);

  static std::size_t bucket(std::uint64_t v) noexcept {
    if (v < kLinear) return static_cast<std::size_t>(v);
    const int octave = 63 - std::countl_zero(v);  // ≥ 10
    if (octave >= kTopOctave) return kBuckets - 1;
    const int shift = octave - kSubBits;
    const auto sub = static_cast<std::size_t>((v >> shift) - (std::uint64_t{1} << kSubBits));
    return kLinear + static_cast<std::size_t>(octave - 10) * (std::size_t{1} << kSubBits) + sub;
  }

  static double middle(std::size_t b) noexcept {
    if (b < kLinear) return static_cast<double>(b);
    const std::size_t i = b - kLinear;
    const int octave = 10 + static_cast<int>(i >> kSubBits);
    const int shift = octave - kSubBits;
    const std::uint64_t lower = ((std::uint64_t{1} << kSubBits) + (i & ((1u << kSubBits) - 1)))
                                << shift;
    return static_cast<double>(lower) + 0.5 * static_cast<double>(std::uint64_t{1} << shift);
  }

  std::vector<std::uint32_t> counts_;
  std::uint64_t count_ = 0;
  std::uint64_t max_ = 0;
};

}  // namespace teleop::process
