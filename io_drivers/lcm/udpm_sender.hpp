// The allocation-free, lock-free send path of LCM udpm messages, for a real-time thread.
//
// Why not lcm::LCM::publish: LCM 1.3.1's C++ publish() allocates the encode buffer on every call
// (new uint8_t[size]) and its udpm provider takes a mutex (transmit_lock) around each send. Neither
// belongs on the 20 kHz thread. This sender writes the same datagram LCM writes for a message that
// fits one datagram ("LC02": magic, sequence number, channel name + NUL, payload; the form
// udpm_receiver.hpp and every LCM receiver accept) from one buffer allocated at Open(), with one
// sendto(). Messages that would need fragments are refused (false), never split: every message it
// sends is < 1 KB (the limit is LCM's: 1400 bytes of channel name + payload).
//
// Open()/Close() NOT real-time safe. Publish()/Send() real-time safe (no allocation, no lock, no
// throw); one thread at a time.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "io_drivers/lcm/lcm_url.hpp"

namespace svoc::io {

class UdpmSender {
 public:
  explicit UdpmSender(LcmUrl url);
  ~UdpmSender();
  UdpmSender(const UdpmSender&) = delete;
  UdpmSender& operator=(const UdpmSender&) = delete;

  // A socket that sends to the bus's group with its TTL (multicast loop on, like LCM). False +
  // *error with the reason.
  bool Open(std::string* error);
  void Close();

  // Encodes an lcm-gen message straight into the datagram after the header and sends it.
  // False (nothing sent) if the message does not fit one datagram or sendto() failed.
  template <class Msg>
  bool Publish(const char* channel, const Msg& m) noexcept {
    std::size_t off = 0;
    if (!Header(channel, &off)) return false;
    const int n = m.encode(buf_.data() + off, 0, static_cast<int>(buf_.size() - off));
    if (n < 0) return false;
    return SendDatagram(off + static_cast<std::size_t>(n));
  }
  // The same for an already encoded payload.
  bool Send(const char* channel, const std::uint8_t* payload, std::size_t size) noexcept;

  std::uint64_t sent() const noexcept { return sent_; }
  std::uint64_t errors() const noexcept { return errors_; }

 private:
  bool Header(const char* channel, std::size_t* payload_offset) noexcept;
  bool SendDatagram(std::size_t size) noexcept;
  LcmUrl url_;
  int fd_ = -1;
  sockaddr_in dest_{};
  std::uint32_t seq_ = 0;
  std::vector<std::uint8_t> buf_;
  std::uint64_t sent_ = 0, errors_ = 0;
};

}  // namespace svoc::io
