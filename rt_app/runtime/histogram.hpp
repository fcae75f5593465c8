// cyclictest-style latency histogram: 1 us bins from 0 to kBins-1 us plus an overflow bin, with
// count, min, max and sum. One writer (the RT thread) and any number of readers (status, report):
// bins are relaxed atomics written with load+store by the single writer, so readers see a
// consistent-enough snapshot without locks. Negative samples (clock jitter) count in bin 0.
// Real-time safety: Add() is wait-free, noexcept, allocation-free. Percentile() is O(kBins) and
// allocation-free (fine at 10 Hz on a non-RT thread). CyclictestText() is NOT real-time safe.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

namespace svoc::rt {

class LatencyHistogram {
 public:
  static constexpr int kBins = 10000;  // 0 .. 9999 us; larger values land in the overflow bin

  void Add(std::int64_t ns) noexcept {
    const std::int64_t us = ns <= 0 ? 0 : ns / 1000;
    if (us >= kBins) {
      Bump(overflow_);
    } else {
      Bump(bins_[static_cast<std::size_t>(us)]);
    }
    Bump(count_);
    sum_ns_.store(sum_ns_.load(std::memory_order_relaxed) + ns, std::memory_order_relaxed);
    if (ns < min_ns_.load(std::memory_order_relaxed)) min_ns_.store(ns, std::memory_order_relaxed);
    if (ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(ns, std::memory_order_relaxed);
  }
  void Clear() noexcept {
    for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
    overflow_.store(0);
    count_.store(0);
    sum_ns_.store(0);
    min_ns_.store(std::numeric_limits<std::int64_t>::max());
    max_ns_.store(std::numeric_limits<std::int64_t>::min());
  }

  std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  std::uint64_t bin(int us) const noexcept { return bins_[static_cast<std::size_t>(us)].load(std::memory_order_relaxed); }
  std::uint64_t overflow() const noexcept { return overflow_.load(std::memory_order_relaxed); }
  std::int64_t min_ns() const noexcept { return count() ? min_ns_.load(std::memory_order_relaxed) : 0; }
  std::int64_t max_ns() const noexcept { return count() ? max_ns_.load(std::memory_order_relaxed) : 0; }
  double mean_ns() const noexcept {
    const auto n = count();
    return n ? static_cast<double>(sum_ns_.load(std::memory_order_relaxed)) / static_cast<double>(n) : 0.0;
  }
  // Upper edge (ns) of the 1 us bin that holds the q-quantile (q in [0, 1]); the overflow bin
  // reports max_ns(). 0 if empty. Same convention as reading cyclictest's histogram.
  std::int64_t PercentileNs(double q) const noexcept {
    const std::uint64_t n = count();
    if (n == 0) return 0;
    const double target = q * static_cast<double>(n);
    std::uint64_t acc = 0;
    for (int us = 0; us < kBins; ++us) {
      acc += bin(us);
      if (static_cast<double>(acc) >= target && acc > 0) return static_cast<std::int64_t>(us + 1) * 1000;
    }
    return max_ns();
  }
  // cyclictest -h format: "%06d %06llu" per non-empty bin, then "# Total:", "# Min/Avg/Max Latencies"
  // and "# Histogram Overflows" lines (NOT real-time safe).
  std::string CyclictestText() const {
    std::string out;
    char line[64];
    auto add = [&](const char* fmt, auto... v) {
      std::snprintf(line, sizeof line, fmt, v...);
      out += line;
    };
    for (int us = 0; us < kBins; ++us) {
      if (bin(us)) add("%06d %06llu\n", us, static_cast<unsigned long long>(bin(us)));
    }
    add("# Total: %09llu\n", static_cast<unsigned long long>(count()));
    add("# Min Latencies: %05lld\n", static_cast<long long>(min_ns() / 1000));
    add("# Avg Latencies: %05lld\n", static_cast<long long>(mean_ns() / 1000));
    add("# Max Latencies: %05lld\n", static_cast<long long>(max_ns() / 1000));
    add("# Histogram Overflows: %05llu\n", static_cast<unsigned long long>(overflow()));
    return out;
  }

 private:
  static void Bump(std::atomic<std::uint64_t>& a) noexcept {
    a.store(a.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  std::array<std::atomic<std::uint64_t>, kBins> bins_{};
  std::atomic<std::uint64_t> overflow_{0}, count_{0};
  std::atomic<std::int64_t> sum_ns_{0};
  std::atomic<std::int64_t> min_ns_{std::numeric_limits<std::int64_t>::max()};
  std::atomic<std::int64_t> max_ns_{std::numeric_limits<std::int64_t>::min()};
};

}  // namespace svoc::rt
