// Bounded single-producer / single-consumer lock-free queue: the only way data crosses between the
// real-time thread and the non-RT threads (LCM, telemetry, status).
//
// TryPush never blocks: when the queue is full the item is dropped and counted (dropped()).
// TryPop never blocks. Capacity is a power of two fixed at compile time; storage is inside the
// object (no heap), so construct it before the RT loop starts (e.g. as a member, or with new once).
// Real-time safety: TryPush / TryPop / size / dropped are wait-free, noexcept and allocation-free.
// Exactly one thread may push and exactly one (other) thread may pop.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace svoc::rt {

template <typename T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "items are copied by value on the RT path");

 public:
  // Producer side. False (and counted) if full.
  bool TryPush(const T& v) noexcept {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_cache_ >= Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (h - tail_cache_ >= Capacity) {
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    buf_[h & (Capacity - 1)] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  // Consumer side. False if empty.
  bool TryPop(T* out) noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (t == head_cache_) return false;
    }
    *out = buf_[t & (Capacity - 1)];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  // Either side (approximate while the other side runs).
  std::size_t size() const noexcept {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) -
                                    tail_.load(std::memory_order_acquire));
  }
  bool empty() const noexcept { return size() == 0; }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_relaxed); }
  static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  alignas(64) std::atomic<std::uint64_t> head_{0};  // written by the producer
  std::uint64_t tail_cache_ = 0;                     // producer's view of tail_
  std::atomic<std::uint64_t> dropped_{0};            // written by the producer
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // written by the consumer
  std::uint64_t head_cache_ = 0;                     // consumer's view of head_
  alignas(64) std::array<T, Capacity> buf_{};
};

}  // namespace svoc::rt
