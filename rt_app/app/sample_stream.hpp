// How svoc-rt's loop judges a measurement's sample counter against its stream (docs/HIL.md
// "Measurement watchdog and streams"). Pure, allocation-free, noexcept: real-time safe.
#pragma once

#include <cstdint>

namespace svoc::app {

enum class SampleVerdict : std::uint8_t {
  kNewStream,    // the first measurement of a stream (start, or after the watchdog fired): stepped
  kNext,         // newer than the last one stepped, by at most `restart` samples: stepped
  kRepeat,       // not newer, by at most `restart` (retransmitted, reordered, stuck): through the controller
  kJumpedBack,   // more than `restart` behind: a sender that restarted faster than the watchdog: trip
  kJumpedAhead,  // more than `restart` ahead: implausible (one forged packet, e.g. sample 2^62): refused,
                 // counted, never stepped, so neither the scenario's schedule nor the stream nor the
                 // controller's counters move; a sender that really jumped stays unanswered until the
                 // watchdog starts a new stream
};

// new_stream: no stream yet, or the watchdog declared it lost. have_last / last: the last sample
// stepped in this stream. Samples are < 2^63 (LCM int64 >= 0), restart <= 1e9: no overflow.
inline SampleVerdict ClassifySample(bool new_stream, bool have_last, std::uint64_t last, std::uint64_t sample,
                                    std::uint64_t restart) noexcept {
  if (new_stream) return SampleVerdict::kNewStream;
  if (!have_last) return SampleVerdict::kNext;
  if (sample + restart < last) return SampleVerdict::kJumpedBack;
  if (sample > last && sample - last > restart) return SampleVerdict::kJumpedAhead;
  return sample <= last ? SampleVerdict::kRepeat : SampleVerdict::kNext;
}

}  // namespace svoc::app
