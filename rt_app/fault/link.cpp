#include "rt_app/fault/link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/target.hpp"

namespace svoc::fault {
namespace {

std::string Errno() { return std::strerror(errno); }

class FdLink : public Link {
 public:
  FdLink(int fd, std::string what, bool socket) : fd_(fd), what_(std::move(what)), socket_(socket) {}
  ~FdLink() override {
    if (fd_ >= 0) ::close(fd_);
  }
  FdLink(const FdLink&) = delete;
  FdLink& operator=(const FdLink&) = delete;

  void Write(const std::string& bytes) override {
    std::size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = socket_ ? ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL)
                                : ::write(fd_, bytes.data() + off, bytes.size() - off);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN) {
          pollfd p{fd_, POLLOUT, 0};
          ::poll(&p, 1, 1000);
          continue;
        }
        throw TargetError(what_ + ": write failed: " + Errno() + " (connection lost?)");
      }
      off += static_cast<std::size_t>(n);
    }
  }

  std::string ReadLine(double timeout_s) override {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      std::string line;
      if (TakeLine(&buf_, &line)) return line;
      if (buf_.size() > kMaxReplyBytes) {
        const std::string head = buf_.substr(0, 40);
        buf_.clear();
        throw TargetError(what_ + ": reply longer than " + std::to_string(kMaxReplyBytes) + " bytes without a line end (" +
                          Printable(head) + "...): not an answer of this profile's instrument");
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        if (!buf_.empty()) {
          throw TargetError(what_ + ": incomplete reply within " + std::to_string(timeout_s) + " s (" +
                            std::to_string(buf_.size()) + " bytes, no line end: \"" + Printable(buf_.substr(0, 40)) + "\")");
        }
        throw TargetError(what_ + ": no reply within " + std::to_string(timeout_s) + " s");
      }
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>(left.count()));
      if (r < 0 && errno != EINTR) throw TargetError(what_ + ": poll failed: " + Errno());
      if (r <= 0) continue;
      char tmp[512];
      const ssize_t n = ::read(fd_, tmp, sizeof tmp);
      if (n == 0) throw TargetError(what_ + ": connection closed by the target");
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        throw TargetError(what_ + ": read failed: " + Errno() + " (connection lost?)");
      }
      buf_.append(tmp, static_cast<std::size_t>(n));
    }
  }

  std::string Describe() const override { return what_; }

 private:
  int fd_;
  std::string what_;
  bool socket_;
  std::string buf_;
};

speed_t Baud(int baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: throw InputError("argument --baud: " + std::to_string(baud) + " is not a standard rate (1200 .. 921600)");
  }
}

}  // namespace

bool TakeLine(std::string* buf, std::string* line) {
  const auto nl = buf->find('\n');
  if (nl == std::string::npos) return false;
  *line = buf->substr(0, nl);
  buf->erase(0, nl + 1);
  if (!line->empty() && line->back() == '\r') line->pop_back();
  return true;
}

std::unique_ptr<Link> OpenTcp(const std::string& host, int port, double timeout_s) {
  const std::string what = "scpi-tcp " + host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int g = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
  if (g != 0) throw TargetError(what + ": cannot resolve host: " + gai_strerror(g));
  std::string err = "no address";
  for (addrinfo* a = res; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      err = Errno();
      continue;
    }
    // Non-blocking connect with a timeout, then back to blocking.
    const int fl = ::fcntl(fd, F_GETFL);
    ::fcntl(fd, F_SETFL, fl | O_NONBLOCK);
    int rc = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc < 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      rc = ::poll(&p, 1, static_cast<int>(timeout_s * 1000));
      if (rc == 1) {
        int so = 0;
        socklen_t len = sizeof so;
        ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &so, &len);
        rc = so == 0 ? 0 : -1;
        errno = so;
      } else {
        rc = -1;
        errno = ETIMEDOUT;
      }
    }
    if (rc == 0) {
      ::fcntl(fd, F_SETFL, fl);
      int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      ::freeaddrinfo(res);
      return std::make_unique<FdLink>(fd, what, true);
    }
    err = Errno();
    ::close(fd);
  }
  ::freeaddrinfo(res);
  throw TargetError(what + ": cannot connect: " + err);
}

std::unique_ptr<Link> OpenSerial(const std::string& device, int baud) {
  const speed_t speed = Baud(baud);
  const std::string what = "scpi-serial " + device + " @" + std::to_string(baud);
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw TargetError(what + ": cannot open: " + Errno());
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    const std::string e = Errno();
    ::close(fd);
    throw TargetError(what + ": not a terminal: " + e);
  }
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    const std::string e = Errno();
    ::close(fd);
    throw TargetError(what + ": cannot configure (raw 8N1): " + e);
  }
  ::tcflush(fd, TCIOFLUSH);
  return std::make_unique<FdLink>(fd, what, false);
}

}  // namespace svoc::fault
