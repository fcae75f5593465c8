#include "io_drivers/lcm/lcm_url.hpp"

#include <vector>

namespace svoc::io {
namespace {

// A decimal number without sign, spaces or leading zeros, in [lo, hi]; false otherwise.
bool Decimal(std::string_view s, long long lo, long long hi, long long* v) {
  if (s.empty() || s.size() > 10 || (s.size() > 1 && s[0] == '0')) return false;
  long long n = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return false;
    n = n * 10 + (c - '0');
  }
  if (n < lo || n > hi) return false;
  *v = n;
  return true;
}

bool Fail(std::string* error, std::string msg) {
  if (error) *error = std::move(msg);
  return false;
}

bool ParseGroup(std::string_view s, std::uint32_t* group, std::string* error) {
  std::uint32_t g = 0;
  int parts = 0;
  while (true) {
    const auto dot = s.find('.');
    long long octet = 0;
    if (!Decimal(s.substr(0, dot), 0, 255, &octet)) {
      return Fail(error, "the group \"" + std::string(s) + "\" is not a dotted-decimal IPv4 address (e.g. 239.255.76.67)");
    }
    g = g << 8 | static_cast<std::uint32_t>(octet);
    ++parts;
    if (dot == std::string_view::npos) break;
    s = s.substr(dot + 1);
  }
  if (parts != 4) return Fail(error, "the group is not a dotted-decimal IPv4 address of 4 parts (e.g. 239.255.76.67)");
  if ((g >> 28) != 0xE) return Fail(error, "the group is not a multicast address (224.0.0.0 .. 239.255.255.255)");
  *group = g;
  return true;
}

bool ParseOptions(std::string_view s, LcmUrl* u, std::string* error) {
  bool have_ttl = false, have_rbuf = false;
  while (true) {
    const auto amp = s.find('&');
    const std::string_view kv = s.substr(0, amp);
    const auto eq = kv.find('=');
    if (kv.empty() || eq == std::string_view::npos || eq == 0 || eq + 1 == kv.size()) {
      return Fail(error, "option \"" + std::string(kv) + "\" is not NAME=VALUE");
    }
    const std::string_view key = kv.substr(0, eq), val = kv.substr(eq + 1);
    long long n = 0;
    if (key == "ttl") {
      if (have_ttl) return Fail(error, "option ttl is given twice (LCM would use the last one)");
      if (!Decimal(val, 0, 255, &n)) return Fail(error, "ttl \"" + std::string(val) + "\" is not a decimal number 0..255");
      u->ttl = static_cast<int>(n);
      have_ttl = true;
    } else if (key == "recv_buf_size") {
      if (have_rbuf) return Fail(error, "option recv_buf_size is given twice (LCM would use the last one)");
      if (!Decimal(val, 4096, 268435456, &n)) {
        return Fail(error, "recv_buf_size \"" + std::string(val) + "\" is not a decimal number of bytes 4096..268435456");
      }
      u->recv_buf_size = static_cast<int>(n);
      have_rbuf = true;
    } else {
      return Fail(error, "unknown option \"" + std::string(key) + "\" (allowed: ttl, recv_buf_size)");
    }
    if (amp == std::string_view::npos) return true;
    s = s.substr(amp + 1);
  }
}

}  // namespace

std::string LcmUrl::GroupText() const {
  return std::to_string(group >> 24) + "." + std::to_string(group >> 16 & 255) + "." + std::to_string(group >> 8 & 255) +
         "." + std::to_string(group & 255);
}

bool ParseLcmUrl(std::string_view url, LcmUrl* out, std::string* error) {
  LcmUrl u;
  if (url == "memq://") {
    u.provider = LcmUrl::Provider::kMemq;
    u.text = "memq://";
    *out = u;
    return true;
  }
  if (url.empty()) return Fail(error, "empty (LCM would fall back to $LCM_DEFAULT_URL); name the bus, e.g. udpm://239.255.76.67:7667?ttl=0");
  if (url.rfind("udpm://", 0) != 0) {
    return Fail(error, "not an LCM URL this project uses: udpm://GROUP:PORT?ttl=N (multicast) or memq:// (in-process)");
  }
  std::string_view rest = url.substr(7);
  const auto q = rest.find('?');
  const std::string_view hostport = rest.substr(0, q);
  const auto colon = hostport.find(':');
  if (colon == std::string_view::npos) return Fail(error, "no port: udpm://GROUP:PORT (LCM would use port 0)");
  if (!ParseGroup(hostport.substr(0, colon), &u.group, error)) return false;
  long long port = 0;
  if (!Decimal(hostport.substr(colon + 1), 1, 65535, &port)) {
    return Fail(error, "the port \"" + std::string(hostport.substr(colon + 1)) + "\" is not a decimal number 1..65535");
  }
  u.port = static_cast<std::uint16_t>(port);
  if (q != std::string_view::npos) {
    const std::string_view opts = rest.substr(q + 1);
    if (opts.find('?') != std::string_view::npos) return Fail(error, "a second '?' (options are joined with '&')");
    if (!ParseOptions(opts, &u, error)) return false;
  }
  u.text = "udpm://" + u.GroupText() + ":" + std::to_string(u.port) + "?ttl=" + std::to_string(u.ttl);
  if (u.recv_buf_size) u.text += "&recv_buf_size=" + std::to_string(u.recv_buf_size);
  *out = u;
  return true;
}

}  // namespace svoc::io
