// termios2 lives in <asm/termbits.h>, which cannot be combined with glibc's <termios.h>: this file
// uses only the kernel interface.
#include "io_drivers/serial/serial_port.hpp"

#include <asm/termbits.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace svoc::io {

namespace {

struct StdRate {
  std::uint32_t baud;
  unsigned cflag;
};
constexpr StdRate kStdRates[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
    {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
    {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
    {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
    {4000000, B4000000},
};

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

bool SerialPort::ConfigureRaw(int fd, std::uint32_t baud, std::uint32_t* actual, bool* bother, std::string* error) {
  struct termios2 t {};
  if (ioctl(fd, TCGETS2, &t) != 0) {
    if (error) *error = Errno("TCGETS2");
    return false;
  }
  // cfmakeraw(), by hand.
  t.c_iflag &= ~static_cast<tcflag_t>(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON | IXOFF | IXANY);
  t.c_oflag &= ~static_cast<tcflag_t>(OPOST);
  t.c_lflag &= ~static_cast<tcflag_t>(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS | CBAUD | (CBAUD << IBSHIFT));
  t.c_cflag |= CS8 | CREAD | CLOCAL;
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  unsigned code = 0;
  for (const StdRate& r : kStdRates) {
    if (r.baud == baud) code = r.cflag;
  }
  *bother = code == 0;
  if (*bother) code = BOTHER;  // non-standard rate: the exact value in c_ispeed / c_ospeed
  t.c_cflag |= code | (code << IBSHIFT);
  t.c_ispeed = baud;
  t.c_ospeed = baud;
  if (ioctl(fd, TCSETS2, &t) != 0) {
    if (error) *error = Errno("TCSETS2");
    return false;
  }
  struct termios2 back {};
  if (ioctl(fd, TCGETS2, &back) != 0) {
    if (error) *error = Errno("TCGETS2");
    return false;
  }
  *actual = back.c_ospeed;
  return true;
}

bool SerialPort::Open(const std::string& device, std::uint32_t baud, std::string* error) {
  Close();
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (error) *error = Errno(("open " + device).c_str());
    return false;
  }
  return Adopt(fd, baud, error);
}

bool SerialPort::Adopt(int fd, std::uint32_t baud, std::string* error) {
  Close();
  const int fl = fcntl(fd, F_GETFL);
  if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) {
    if (error) *error = Errno("fcntl O_NONBLOCK");
    ::close(fd);
    return false;
  }
  if (!ConfigureRaw(fd, baud, &actual_baud_, &used_bother_, error)) {
    ::close(fd);
    return false;
  }
  fd_ = fd;
  return true;
}

void SerialPort::Close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

long SerialPort::Read(std::uint8_t* buf, std::size_t cap) noexcept {
  const ssize_t n = ::read(fd_, buf, cap);
  if (n >= 0) return n;
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
  return -errno;
}

long SerialPort::Write(const std::uint8_t* buf, std::size_t n) noexcept {
  const ssize_t w = ::write(fd_, buf, n);
  if (w >= 0) return w;
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
  return -errno;
}

bool SerialPort::WaitReadable(std::int64_t timeout_ns) noexcept {
  struct pollfd p {fd_, POLLIN, 0};
  const struct timespec ts {static_cast<time_t>(timeout_ns / 1000000000), static_cast<long>(timeout_ns % 1000000000)};
  return ::ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & POLLIN);
}

short SerialPort::WaitEvents(std::int64_t timeout_ns) noexcept {
  struct pollfd p {fd_, POLLIN, 0};
  const struct timespec ts {static_cast<time_t>(timeout_ns / 1000000000), static_cast<long>(timeout_ns % 1000000000)};
  return ::ppoll(&p, 1, &ts, nullptr) > 0 ? p.revents : 0;
}

}  // namespace svoc::io
