#include "rt_app/runtime/process_setup.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace svoc::rt {
namespace {

// Appends item to a comma-separated list. Written as two appends: the shorter
// `list += (list.empty() ? "" : ",") + item` builds a temporary through operator+(const char*, string&&),
// whose inlined insert-at-front GCC 12 at -O3 misreads as an overlapping memcpy
// (a GCC 12 -Wrestrict false positive that fails Release builds with SVOC_WERROR).
void AppendToList(std::string* list, const std::string& item) {
  if (!list->empty()) *list += ',';
  *list += item;
}

void Refuse(RtSetupReport* r, std::uint32_t flag, const char* who, bool loud, const std::string& what) {
  r->degraded |= flag;
  std::string msg = std::string(who) + ": DEGRADED: " + what;
  if (loud) std::fprintf(stderr, "%s\n", msg.c_str());
  r->messages.push_back(std::move(msg));
}

__attribute__((noinline)) void TouchStack(std::size_t bytes) {
  // Touch each page of a VLA-free buffer in chunks so the stack below us is faulted in.
  constexpr std::size_t kChunk = 16 * 1024;
  volatile unsigned char buf[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 4096) buf[i] = 0;
  if (bytes > kChunk) TouchStack(bytes - kChunk);
  buf[0] = buf[kChunk - 1];
}

}  // namespace

RtSetupReport SetupProcess(const RtSetupOptions& o, const char* who, bool loud) {
  RtSetupReport r;
  if (o.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      Refuse(&r, kDegradedMlock, who, loud,
             std::string("mlockall(MCL_CURRENT|MCL_FUTURE) refused: ") + std::strerror(errno) +
                 " (raise RLIMIT_MEMLOCK, e.g. LimitMEMLOCK=infinity, or grant CAP_IPC_LOCK): page faults may stall the loop");
    }
  }
  if (o.prefault_heap_bytes > 0) {
    // Keep freed memory in the heap (no trim, no mmap for big blocks), then touch it once.
    const bool ok = mallopt(M_TRIM_THRESHOLD, -1) == 1 && mallopt(M_MMAP_MAX, 0) == 1;
    auto* p = static_cast<volatile unsigned char*>(std::malloc(o.prefault_heap_bytes));
    if (!ok || !p) {
      Refuse(&r, kDegradedPrefault, who, loud, "heap pre-fault failed (mallopt or malloc)");
    } else {
      const long page = sysconf(_SC_PAGESIZE);
      for (std::size_t i = 0; i < o.prefault_heap_bytes; i += static_cast<std::size_t>(page)) p[i] = 0;
      std::free(const_cast<unsigned char*>(p));
    }
  }
  return r;
}

RtSetupReport SetupThread(const RtSetupOptions& o, const char* who, bool loud) {
  RtSetupReport r;
  if (o.prefault_stack_bytes > 0) TouchStack(o.prefault_stack_bytes);
  if (o.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = o.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc != 0) {
      Refuse(&r, kDegradedFifo, who, loud,
             "SCHED_FIFO priority " + std::to_string(o.fifo_priority) + " refused: " + std::strerror(rc) +
                 " (raise RLIMIT_RTPRIO, e.g. LimitRTPRIO=" + std::to_string(o.fifo_priority) +
                 ", or grant CAP_SYS_NICE): the loop runs under SCHED_OTHER");
    } else {
      int pol = 0;
      sched_param got{};
      if (pthread_getschedparam(pthread_self(), &pol, &got) != 0 || pol != SCHED_FIFO ||
          got.sched_priority != o.fifo_priority) {
        Refuse(&r, kDegradedFifo, who, loud, "SCHED_FIFO accepted but not in effect");
      }
    }
  }
  if (!o.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : o.cpus) {
      if (c >= 0 && c < CPU_SETSIZE) CPU_SET(c, &set);
    }
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc != 0) {
      std::string list;
      for (int c : o.cpus) AppendToList(&list, std::to_string(c));
      Refuse(&r, kDegradedAffinity, who, loud,
             "CPU affinity {" + list + "} refused: " + std::strerror(rc) + " (CPU offline or outside the cpuset)");
    }
  }
  return r;
}

bool ParseCpuList(const std::string& s, std::vector<int>* out) {
  out->clear();
  if (s.empty()) return true;
  // One CPU number: digits only (no sign, no trailing text), at most CPU_SETSIZE - 1 (what a
  // cpu_set_t holds). Before, "0-2147483647" looped past INT_MAX (signed overflow) after pushing 2^31
  // entries, and "0-1x" was taken as "0-1" (found while writing tests/fuzz/fuzz_config.cpp).
  auto cpu = [](std::string t, int* c) {
    t.erase(0, t.find_first_not_of(" \t"));  // spaces around a number are fine ("0, 1")
    t.erase(t.find_last_not_of(" \t") + 1);
    if (t.empty() || t.size() > 4) return false;
    int v = 0;
    for (const char ch : t) {
      if (ch < '0' || ch > '9') return false;
      v = v * 10 + (ch - '0');
    }
    if (v >= CPU_SETSIZE) return false;
    *c = v;
    return true;
  };
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    const auto dash = tok.find('-');
    int a = 0, b = 0;
    if (dash == std::string::npos) {
      if (!cpu(tok, &a)) return false;
      b = a;
    } else if (!cpu(tok.substr(0, dash), &a) || !cpu(tok.substr(dash + 1), &b) || b < a) {
      return false;
    }
    for (int c = a; c <= b; ++c) out->push_back(c);
  }
  return !out->empty();
}

std::string DescribeDegraded(std::uint32_t f) {
  if (f == 0) return "none";
  std::string s;
  auto add = [&](std::uint32_t bit, const char* n) {
    if (f & bit) AppendToList(&s, n);
  };
  add(kDegradedMlock, "mlock");
  add(kDegradedFifo, "fifo");
  add(kDegradedAffinity, "affinity");
  add(kDegradedPrefault, "prefault");
  return s;
}

MemoryUse ReadMemoryUse() {
  MemoryUse m;
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) m.rss_kb = std::atoll(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) m.rss_peak_kb = std::atoll(line.c_str() + 6);
  }
  return m;
}

std::uint64_t ReadMemAvailableBytes() {
  std::ifstream f("/proc/meminfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("MemAvailable:", 0) == 0) return static_cast<std::uint64_t>(std::atoll(line.c_str() + 13)) * 1024;
  }
  return 0;
}

}  // namespace svoc::rt
