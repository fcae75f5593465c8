// Byte transports for SCPI: TCP (raw socket, port 5025 by default) and serial (termios raw 8N1).
// Every failure throws TargetError (exit code 1).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace svoc::fault {

// The longest reply line accepted (an *IDN? or a status query is < 200 bytes): more without a line
// end is an error of its own, not a "no reply".
inline constexpr std::size_t kMaxReplyBytes = 4096;

class Link {
 public:
  virtual ~Link() = default;
  virtual void Write(const std::string& bytes) = 0;
  // One reply line without its terminator (LF; a trailing CR is dropped). Throws on timeout / EOF.
  virtual std::string ReadLine(double timeout_s) = 0;
  virtual std::string Describe() const = 0;
};

// The reply framing of ReadLine: if `buf` (bytes received so far) holds a complete line, moves it out
// of `buf` into `line` without its LF (and a trailing CR) and returns true.
bool TakeLine(std::string* buf, std::string* line);

std::unique_ptr<Link> OpenTcp(const std::string& host, int port, double timeout_s);
std::unique_ptr<Link> OpenSerial(const std::string& device, int baud);

}  // namespace svoc::fault
