// The one interface between the real-time controller process and whatever it drives: the virtual
// plant over LCM, the gate-driver board over SocketCAN (classic / FD) or serial. Chosen by
// configuration, never by #ifdef (ros2_control's read -> update -> write; LinuxCNC's re-wiring).
//
// Open()/Close() are NOT real-time safe (they may allocate, block, spawn threads).
// Read()/Write()/WaitReadable()/stats() ARE real-time safe: noexcept, allocation-free, non-blocking
// (WaitReadable blocks at most `timeout_ns`, for the lock-step clock).
// Each backend splits into a pure codec (bytes <-> these structs, testable without sockets) and a
// thin transport.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "io_drivers/sample_values.hpp"
#include "rt_app/runtime/readable_source.hpp"

namespace svoc::io {

// Plant / board -> controller, one per sample: the sample's values (i_inv_a, v_pcc_v, v_grid_v,
// v_dc_v) and where they come from.
struct Measurement : board::SampleValues {
  std::uint64_t sample = 0;          // the plant's / board's sample counter
  double t_s = 0.0;                  // its sample time, s
  std::uint32_t board_status = 0;    // board status / trip flags (0 from the virtual plant)
  std::int64_t rx_time_ns = 0;       // CLOCK_MONOTONIC receive time (software or hardware stamp)
};

// Bits of Measurement::board_status above the board's 16 (board_protocol.hpp status bits): the
// virtual plant's auxiliary signals in a microgrid run (measurement_t.STATUS_GRID_BREAKER_OPEN /
// STATUS_RESYNC_REQUEST, lcm_types/measurement_t.lcm); a single-inverter plant never sets them.
namespace plant_status {
inline constexpr std::uint32_t kGridBreakerOpen = 1u << 16;  // the grid breaker is open (islanded)
inline constexpr std::uint32_t kResyncRequest = 1u << 17;    // the sync-check relay asks for resynchronisation
}  // namespace plant_status

// Controller -> plant / board, one per sample.
struct Command {
  std::uint64_t sample = 0;             // the measurement sample this command answers
  std::array<double, 3> v_inv_ref_v{};  // leg-voltage reference w.r.t. the dc midpoint, V
  std::array<double, 3> modulation{};   // the same as modulation index, [-1, 1]
  bool gates_enabled = false;
};

struct FrontEndStats {
  std::uint64_t rx = 0, tx = 0;
  std::uint64_t rx_dropped = 0;       // lost before the RT thread saw them (queue full, kernel drop)
  std::uint64_t tx_dropped = 0;       // could not be sent (queue full, ENOBUFS)
  std::uint64_t decode_errors = 0;    // malformed / bad CRC / wrong length
  std::uint64_t counter_gaps = 0;     // sample counter jumped or went backwards
  std::uint64_t fragments_dropped = 0;  // LCM: fragments of a message > 1 datagram, dropped unread
};

class FrontEnd : public rt::ReadableSource {
 public:
  virtual ~FrontEnd() = default;
  virtual bool Open(std::string* error) = 0;
  virtual void Close() = 0;
  // Newest unread measurement, if any (true). Never blocks.
  virtual bool Read(Measurement* m) noexcept = 0;
  // Queues a command for sending. False if it had to be dropped (counted in stats).
  virtual bool Write(const Command& c) noexcept = 0;
  // Waits until Read() would return true or `timeout_ns` passes. False on timeout.
  bool WaitReadable(std::int64_t timeout_ns) noexcept override = 0;
  virtual const FrontEndStats& stats() const noexcept = 0;
  virtual const char* name() const noexcept = 0;
};

}  // namespace svoc::io
