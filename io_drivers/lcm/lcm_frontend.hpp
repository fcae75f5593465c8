// The LCM front end: svoc-rt <-> the virtual plant (svoc-plant) over LCM udpm, the first backend of
// io_drivers/frontend.hpp. Measurements (measurement_t on SVOC_MEAS) arrive through the bounded
// receive path (udpm_receiver.hpp: never LCM's, which allocates whatever a forged fragment header
// claims); commands (command_t on SVOC_CMD) leave through the allocation-free send path
// (udpm_sender.hpp: never lcm::LCM::publish, which allocates and locks). The URL is parsed once
// (lcm_url.hpp); a malformed one fails Open().
//
// Two ways to run the I/O ([rt] lcm_io):
//   * thread: Open() starts one non-RT I/O thread. It receives, decodes, stamps the receive time
//     (CLOCK_MONOTONIC) and pushes each measurement into a bounded SPSC queue, then signals an
//     eventfd; it drains the command queue and sends whenever the RT thread signals (eventfd) that a
//     command is queued. The RT thread only touches the queues and the eventfds. A lock-step
//     exchange crosses four thread wake-ups (plant -> I/O -> RT -> I/O -> plant).
//   * inline: no I/O thread; the RT thread receives in Read()/WaitReadable() and sends in Write()
//     itself (one recv/poll/sendto each, allocation-free): two wake-ups per exchange, as in a plain
//     ping-pong. The RT thread then pays the socket system calls (a few us each).
//
// Read() returns the newest queued measurement; older queued ones are dropped and counted
// (rx_dropped). counter_gaps counts measurements whose sample counter is neither the previous one
// (retransmission) nor the previous + 1.
// Open()/Close() NOT real-time safe. Read/Write/WaitReadable/stats real-time safe; stats() must be
// called from the RT (consumer) thread only.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "io_drivers/frontend.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "rt_app/runtime/spsc_queue.hpp"

namespace svoc::io {

class UdpmReceiver;
class UdpmSender;

struct LcmFrontEndOptions {
  std::string url = lcm_channels::kDefaultControlUrl;
  std::string measurement_channel = lcm_channels::kMeasurement;
  std::string command_channel = lcm_channels::kCommand;
  int io_fifo_priority = 0;   // SCHED_FIFO priority of the I/O thread; 0 = leave SCHED_OTHER
  std::vector<int> io_cpus;   // pin the I/O thread; empty = don't
  bool inline_io = false;     // true: no I/O thread, the RT thread receives and sends (see above)
  // Channels the kernel drops before they reach the socket (UdpmReceiver::DropInKernel): a microgrid
  // run's svoc-rt does not wake for the other inverters' exchange nor for the commands. Empty: none.
  std::vector<std::string> drop_in_kernel;
};

class LcmFrontEnd final : public FrontEnd {
 public:
  explicit LcmFrontEnd(LcmFrontEndOptions o);
  ~LcmFrontEnd() override;
  bool Open(std::string* error) override;
  void Close() override;
  bool Read(Measurement* m) noexcept override;
  bool Write(const Command& c) noexcept override;
  bool WaitReadable(std::int64_t timeout_ns) noexcept override;
  const FrontEndStats& stats() const noexcept override;
  const char* name() const noexcept override { return opt_.inline_io ? "lcm (inline i/o)" : "lcm (i/o thread)"; }
  // Degradation flags of the I/O thread's setup (runtime/process_setup.hpp); valid after Open().
  std::uint32_t io_degraded() const noexcept { return io_degraded_.load(); }

 private:
  struct TxItem {
    Command c;
  };
  void IoLoop();
  void OnMeasurement(const std::uint8_t* data, std::size_t size);
  void PublishQueued();
  bool Send(const Command& c) noexcept;

  LcmFrontEndOptions opt_;
  std::unique_ptr<UdpmSender> sender_;      // SVOC_CMD
  std::unique_ptr<UdpmReceiver> receiver_;  // SVOC_MEAS
  std::thread io_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint32_t> io_degraded_{0};
  int rx_efd_ = -1, tx_efd_ = -1;
  rt::SpscQueue<Measurement, 64> rx_q_;
  rt::SpscQueue<TxItem, 64> tx_q_;
  // I/O-thread counters (read by stats()).
  std::atomic<std::uint64_t> rx_{0}, tx_{0}, decode_errors_{0}, counter_gaps_{0}, publish_errors_{0};
  std::int64_t last_rx_sample_ = -1;
  double last_rx_t_s_ = 0.0;
  std::int64_t tx_seq_ = 0;
  // RT-thread counters.
  std::uint64_t superseded_ = 0;
  mutable FrontEndStats snapshot_{};
};

}  // namespace svoc::io
