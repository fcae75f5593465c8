// The one parser of LCM URLs (every tool: svoc-rt, svoc-plant, svoc-fault, the config loaders).
//
// LCM 1.3.1 parses a URL loosely: a repeated option keeps the LAST value (`?ttl=0&ttl=1` sends with
// TTL 1), unknown options are a warning on stderr, an empty URL means $LCM_DEFAULT_URL, a missing
// port means port 0, `010` is octal, `ttl=1x` is 1. A check that reads the URL differently from LCM
// can be bypassed. So a URL is parsed here ONCE, strictly, and LCM is given the canonical text
// rebuilt from the parsed fields (`LcmUrl::text`): what was checked is what LCM uses.
//
// Accepted:
//   udpm://A.B.C.D:PORT[?OPT=VALUE[&OPT=VALUE]]   A.B.C.D a multicast group (224.0.0.0/4), decimal,
//                                                 PORT 1..65535; options ttl (0..255, default 0) and
//                                                 recv_buf_size (bytes, 4096..268435456), each once
//   memq://                                      in-process (nothing on the network), no options
// Everything else (another provider, a unicast address, a repeated / unknown / empty option, a
// second '?', leading zeros, signs, spaces) is refused with the reason.
// NOT real-time safe (allocates); start-up only.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace svoc::io {

struct LcmUrl {
  enum class Provider : std::uint8_t { kUdpm, kMemq };
  Provider provider = Provider::kUdpm;
  std::uint32_t group = 0;  // multicast group, host byte order (udpm)
  std::uint16_t port = 0;   // udpm
  int ttl = 0;              // udpm: multicast TTL (0 = never leaves the host)
  int recv_buf_size = 0;    // udpm: SO_RCVBUF in bytes, 0 = the kernel's default
  std::string text;         // canonical URL, given to LCM

  bool network() const noexcept { return provider == Provider::kUdpm; }
  // The same bus: the same provider and, for udpm, the same group and port (options do not matter:
  // two URLs that differ only in ttl reach the same sockets).
  bool SameBus(const LcmUrl& o) const noexcept {
    return provider == o.provider && (provider == Provider::kMemq || (group == o.group && port == o.port));
  }
  std::string GroupText() const;  // "239.255.76.67"
};

// Parses `url`; false + *error (the reason, without the URL) if it is not one of the forms above.
bool ParseLcmUrl(std::string_view url, LcmUrl* out, std::string* error);

}  // namespace svoc::io
