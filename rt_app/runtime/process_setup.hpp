// Real-time process and thread setup: mlockall, pre-faulted heap and stack, SCHED_FIFO, CPU
// affinity. Every step that the system refuses is reported LOUDLY (stderr, "DEGRADED: ...") and
// recorded as a flag; the app puts the flags into every status message and, unless told to accept a
// degraded run, refuses to drive real hardware.
// NOT real-time safe: call at start-up (process) and at the start of the RT thread (thread).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace svoc::rt {

// Degradation flags (status_t.degraded).
enum DegradedFlag : std::uint32_t {
  kDegradedNone = 0,
  kDegradedMlock = 1u << 0,     // mlockall refused (RLIMIT_MEMLOCK / CAP_IPC_LOCK)
  kDegradedFifo = 1u << 1,      // SCHED_FIFO refused (RLIMIT_RTPRIO / CAP_SYS_NICE)
  kDegradedAffinity = 1u << 2,  // CPU affinity refused or CPU not available
  kDegradedPrefault = 1u << 3,  // heap / stack pre-fault failed
};

struct RtSetupOptions {
  bool lock_memory = true;                 // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_heap_bytes = 0;     // touch this much heap, kept by glibc (no trim / mmap)
  std::size_t prefault_stack_bytes = 0;    // touch this much of the calling thread's stack
  int fifo_priority = 0;                   // SCHED_FIFO priority 1..99 for the calling thread; 0 = don't
  std::vector<int> cpus;                   // pin the calling thread to these CPUs; empty = don't
};

struct RtSetupReport {
  std::uint32_t degraded = kDegradedNone;
  std::vector<std::string> messages;       // one line per refusal (already printed if `loud`)
  bool ok() const { return degraded == kDegradedNone; }
};

// Process-wide part: mlockall and heap pre-fault. `who` prefixes the messages ("svoc-rt").
RtSetupReport SetupProcess(const RtSetupOptions& o, const char* who, bool loud = true);
// Calling-thread part: stack pre-fault, SCHED_FIFO, affinity. Call first thing in the RT thread.
RtSetupReport SetupThread(const RtSetupOptions& o, const char* who, bool loud = true);

// "1,3" or "0-2" -> {1,3} / {0,1,2}; false if malformed (CPU numbers are 0 .. CPU_SETSIZE - 1).
bool ParseCpuList(const std::string& s, std::vector<int>* out);
std::string DescribeDegraded(std::uint32_t flags);  // "mlock,fifo" or "none"

// Resident set size and its peak (VmRSS / VmHWM), KiB; 0 if unreadable. NOT real-time safe
// (reads /proc); call from the status thread.
struct MemoryUse {
  std::int64_t rss_kb = 0;
  std::int64_t rss_peak_kb = 0;
};
MemoryUse ReadMemoryUse();
// MemAvailable of /proc/meminfo in bytes (what can be allocated without swapping); 0 if unknown.
std::uint64_t ReadMemAvailableBytes();

}  // namespace svoc::rt
