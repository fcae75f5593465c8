// Authentication of the commands that change the plant or the controller (docs/HIL.md
// "Security"): setpoint_t on SVOC_SETPOINT, grid_event_t on SVOC_GRID_EVENT (and reset_t on
// SVOC_RESET). Measurements, commands, telemetry and status stay unauthenticated (lcm-spy, lcm-logger).
//
// Wire format: every authenticated LCM type ends with the two fields
//     int64_t auth_counter;   // sender's clock, us since the epoch, strictly increasing
//     byte    auth_mac[32];   // HMAC-SHA256, all zero = unsigned
// so the last 40 bytes of its LCM encoding are the counter (big-endian) and the MAC. The MAC is
//     HMAC-SHA256(key, channel || 0x00 || encoding with the 32 MAC bytes set to zero)
// : it covers the type fingerprint, every field including the counter, and the channel name (a
// message signed for one channel is rejected on another). The receiver checks the MAC on the RAW
// bytes before decoding anything (authenticate, then parse), then the counter:
//     stale     |counter - receiver's clock| > window, or the counter is older than the receiver's
//               start (a capture from before a restart is refused even within the window)
//     replayed  counter <= the last counter accepted on that channel (per receiver process)
// Every authenticated type has a fixed size: a message of any other length (truncated, padded) is
// refused as "wrong length" before its bytes are looked at (a zero-padded one would otherwise end in
// 32 zero bytes and read as "unauthenticated").
//
// Key file: the key in hex (64..256 hex digits = 32..128 bytes; whitespace and '#' comment lines
// allowed), mode 0600 or stricter, a regular file owned by the running user. `svoc-fault keygen`
// writes one from getrandom(2).
// NOT real-time safe (allocates); never called on the 20 kHz thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace svoc::security {

inline constexpr std::size_t kMacSize = 32;
inline constexpr std::size_t kMinKeyBytes = 32;
inline constexpr std::size_t kMaxKeyBytes = 128;
inline constexpr std::size_t kTrailerSize = 8 + kMacSize;  // auth_counter + auth_mac, the last two fields

class AuthError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Key {
  std::vector<std::uint8_t> bytes;  // secret: never printed
  std::string file;                 // where it came from (for messages)
};

// Throws AuthError naming the file: missing, not a regular file, not owned by the running user,
// group/other accessible (mode shown, like ssh), unreadable, not hex, shorter than 32 bytes.
Key LoadKeyFile(const std::string& path);
// Parses the hex text of a key file; `what` names it in errors.
Key ParseKey(std::string_view text, const std::string& what);
// Writes a new random key (hex, `bytes` long) with mode 0600; creates missing parent directories
// with mode 0700. Refuses to overwrite an existing file. Throws AuthError.
void WriteKeyFile(const std::string& path, std::size_t bytes = 32);

// HMAC-SHA256 (OpenSSL libcrypto).
void HmacSha256(const std::uint8_t* key, std::size_t key_len, const std::uint8_t* data, std::size_t len,
                std::uint8_t out[kMacSize]);
// The MAC of an encoded authenticated message (its last 32 bytes are taken as zero). len >= 32.
void MacOfEncoded(const Key& key, std::string_view channel, const std::uint8_t* data, std::size_t len,
                  std::uint8_t out[kMacSize]);

enum class Reason : std::int8_t { kOk = 0, kUnauthenticated, kBadMac, kReplayed, kStale, kWrongLength };
// "ok", "unauthenticated", "bad mac", "replayed", "stale", "wrong length"
const char* ReasonName(Reason r);
// The error code of setpoint_ack_t / grid_event_ack_t (/ reset_ack_t): 4 unauthenticated,
// 5 bad mac (and wrong length), 6 replayed, 7 stale (0 for ok).
std::int8_t AckError(Reason r);

std::int64_t UtimeNow();  // CLOCK_REALTIME, us since the epoch

// Signs outgoing messages. The counter is the wall clock in us, bumped by 1 when the clock did not
// advance (strictly increasing within the process; a restarted sender continues from its clock).
class Signer {
 public:
  explicit Signer(std::shared_ptr<const Key> key) : key_(std::move(key)) {}
  std::int64_t NextCounter();
  template <typename M>
  void Sign(std::string_view channel, M* msg) {
    SignWithCounter(channel, msg, NextCounter());
  }
  template <typename M>
  void SignWithCounter(std::string_view channel, M* msg, std::int64_t counter) {
    msg->auth_counter = counter;
    std::memset(msg->auth_mac, 0, kMacSize);
    const int n = msg->getEncodedSize();
    buf_.resize(static_cast<std::size_t>(n));
    msg->encode(buf_.data(), 0, n);
    MacOfEncoded(*key_, channel, buf_.data(), buf_.size(), reinterpret_cast<std::uint8_t*>(msg->auth_mac));
  }
  const Key& key() const { return *key_; }

 private:
  std::shared_ptr<const Key> key_;
  std::int64_t last_ = 0;
  std::vector<std::uint8_t> buf_;
};

struct AuthCounts {  // rejections by reason, and accepted messages (wrong length counts as bad_mac)
  std::uint64_t ok = 0, unauthenticated = 0, bad_mac = 0, replayed = 0, stale = 0;
  std::uint64_t rejected() const { return unauthenticated + bad_mac + replayed + stale; }
};

// Checks incoming messages of one receiver process. Single-threaded Check(); counts() may be read
// from another thread (relaxed atomics).
class Verifier {
 public:
  // start_us: when this receiver started (its clock, UtimeNow()); counters before it are stale.
  Verifier(std::shared_ptr<const Key> key, double window_s, std::int64_t start_us);
  // `data`, `len`: the raw LCM encoding as received on `channel`; now_us: the receiver's clock.
  // expected_len: the encoded size of the channel's (fixed-size) type; 0 = not checked.
  Reason Check(std::string_view channel, const std::uint8_t* data, std::size_t len, std::int64_t now_us,
               std::size_t expected_len = 0);
  // The same, for raw bytes that must be an M (what every receiver calls).
  template <typename M>
  Reason CheckAs(std::string_view channel, const std::uint8_t* data, std::size_t len, std::int64_t now_us) {
    static const std::size_t kLen = static_cast<std::size_t>(M{}.getEncodedSize());
    return Check(channel, data, len, now_us, kLen);
  }
  template <typename M>
  Reason CheckMessage(std::string_view channel, const M& msg, std::int64_t now_us) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(b.data(), 0, static_cast<int>(b.size()));
    return Check(channel, b.data(), b.size(), now_us);
  }
  AuthCounts counts() const;
  std::int64_t window_us() const { return window_us_; }
  // The counter of an encoded authenticated message (big-endian int64 before the MAC); 0 if too short.
  static std::int64_t CounterOf(const std::uint8_t* data, std::size_t len);

 private:
  std::shared_ptr<const Key> key_;
  std::int64_t window_us_;
  std::int64_t start_us_;
  std::map<std::string, std::int64_t, std::less<>> last_;  // last accepted counter per channel
  std::atomic<std::uint64_t> n_[5] = {};
};

// At most `burst` lines per `interval_s` on stderr; the rest are counted and the next printed line
// says how many were suppressed (a flood of forged commands cannot fill the log).
// The one stderr line for a rejected command, e.g. "svoc-rt: setpoint on SVOC_SETPOINT REJECTED: bad mac
// (auth_counter 1765..., seq 3); nothing applied". `what` names the message if it decoded, else
// "message".
std::string DescribeRejection(const char* who, const char* what, bool decoded, const std::string& channel, Reason r,
                              const std::uint8_t* data, std::size_t len, std::int64_t seq, const char* consequence);

class RateLimitedLog {
 public:
  explicit RateLimitedLog(int burst = 5, double interval_s = 10.0) : burst_(burst), interval_ns_(static_cast<std::int64_t>(interval_s * 1e9)) {}
  // Returns true if printed.
  bool Print(const std::string& line);
  std::uint64_t suppressed_total() const { return suppressed_total_; }

 private:
  int burst_;
  std::int64_t interval_ns_;
  std::int64_t window_start_ns_ = -1;
  int in_window_ = 0;
  std::uint64_t suppressed_ = 0, suppressed_total_ = 0;
};

}  // namespace svoc::security
