// What the lock-step clock (cyclic_runner.hpp) waits on: an input that becomes readable, such as a
// front end's measurement queue (io_drivers/frontend.hpp implements it). The runtime knows nothing
// else of the front ends. Real-time safe: blocks at most `timeout_ns`.
#pragma once

#include <cstdint>

namespace svoc::rt {

class ReadableSource {
 public:
  virtual ~ReadableSource() = default;
  // Waits until an input is readable or `timeout_ns` passes. False on timeout.
  virtual bool WaitReadable(std::int64_t timeout_ns) noexcept = 0;
};

}  // namespace svoc::rt
