// A raw, non-blocking serial port (termios2): 8N1, no flow control, no line discipline processing,
// standard baud rates via Bnnn and non-standard ones via BOTHER (e.g. 5 000 000). Works on UARTs,
// USB-serial adapters and pseudo-terminals. Open() is not real-time safe; Read()/Write() are
// (non-blocking system calls, no allocation).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace svoc::io {

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort() { Close(); }
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  bool Open(const std::string& device, std::uint32_t baud, std::string* error);
  // Puts an already open tty fd (e.g. a pty) into the same raw mode; takes ownership.
  bool Adopt(int fd, std::uint32_t baud, std::string* error);
  void Close() noexcept;
  bool is_open() const noexcept { return fd_ >= 0; }
  int fd() const noexcept { return fd_; }
  // The baud rate the driver reports back after configuration.
  std::uint32_t actual_baud() const noexcept { return actual_baud_; }
  bool used_bother() const noexcept { return used_bother_; }

  // >= 0 bytes transferred, 0 when nothing is available / the queue is full, -errno on error.
  long Read(std::uint8_t* buf, std::size_t cap) noexcept;
  long Write(const std::uint8_t* buf, std::size_t n) noexcept;
  // Waits up to timeout_ns for input; true if readable.
  bool WaitReadable(std::int64_t timeout_ns) noexcept;
  // The same wait, returning poll()'s revents (0 on timeout): POLLHUP / POLLERR = the other end hung
  // up (a hung-up tty reads 0 bytes, like an idle one in raw mode, and polls ready at once).
  short WaitEvents(std::int64_t timeout_ns) noexcept;

  // Raw-mode configuration of any tty fd (exposed for tests and the board emulator).
  static bool ConfigureRaw(int fd, std::uint32_t baud, std::uint32_t* actual, bool* bother, std::string* error);

 private:
  int fd_ = -1;
  std::uint32_t actual_baud_ = 0;
  bool used_bother_ = false;
};

}  // namespace svoc::io
