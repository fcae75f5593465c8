#include "rt_app/security/auth.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>

namespace svoc::security {
namespace {

std::string Errno() { return std::strerror(errno); }

std::string Octal(unsigned mode) {
  char b[8];
  std::snprintf(b, sizeof b, "%04o", mode & 07777u);
  return b;
}

int Hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

EVP_MAC* HmacAlgorithm() {
  static EVP_MAC* mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (!mac) throw AuthError("OpenSSL: HMAC not available");
  return mac;
}

// HMAC-SHA256 over the concatenation of up to three parts.
void Hmac3(const std::uint8_t* key, std::size_t key_len, const void* a, std::size_t na, const void* b, std::size_t nb,
           const void* c, std::size_t nc, std::uint8_t out[kMacSize]) {
  EVP_MAC_CTX* ctx = EVP_MAC_CTX_new(HmacAlgorithm());
  if (!ctx) throw AuthError("OpenSSL: EVP_MAC_CTX_new failed");
  char digest[] = "SHA256";
  OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0), OSSL_PARAM_construct_end()};
  std::size_t outl = 0;
  const bool ok = EVP_MAC_init(ctx, key, key_len, params) == 1 &&
                  (na == 0 || EVP_MAC_update(ctx, static_cast<const unsigned char*>(a), na) == 1) &&
                  (nb == 0 || EVP_MAC_update(ctx, static_cast<const unsigned char*>(b), nb) == 1) &&
                  (nc == 0 || EVP_MAC_update(ctx, static_cast<const unsigned char*>(c), nc) == 1) &&
                  EVP_MAC_final(ctx, out, &outl, kMacSize) == 1 && outl == kMacSize;
  EVP_MAC_CTX_free(ctx);
  if (!ok) throw AuthError("OpenSSL: HMAC-SHA256 failed");
}

}  // namespace

Key ParseKey(std::string_view text, const std::string& what) {
  Key k;
  k.file = what;
  int hi = -1;
  bool comment = false, line_start = true;
  for (const char c : text) {
    if (c == '\n') {
      comment = false;
      line_start = true;
      continue;
    }
    if (line_start && c == '#') comment = true;
    line_start = false;
    if (comment || c == ' ' || c == '\t' || c == '\r') continue;
    const int v = Hex(c);
    if (v < 0) {
      throw AuthError(what + ": not a key file: expected hex digits (64..256 of them, e.g. from `svoc-fault keygen`), found " +
                      (c >= 0x20 && c < 0x7f ? std::string("'") + c + "'" : std::string("a binary byte")));
    }
    if (hi < 0) {
      hi = v;
    } else {
      k.bytes.push_back(static_cast<std::uint8_t>(hi << 4 | v));
      hi = -1;
    }
  }
  if (hi >= 0) throw AuthError(what + ": not a key file: odd number of hex digits");
  if (k.bytes.size() < kMinKeyBytes) {
    throw AuthError(what + ": key too short: " + std::to_string(k.bytes.size()) + " bytes, needs at least " +
                    std::to_string(kMinKeyBytes) + " (64 hex digits); make a new one with `svoc-fault keygen`");
  }
  if (k.bytes.size() > kMaxKeyBytes) {
    throw AuthError(what + ": key too long: " + std::to_string(k.bytes.size()) + " bytes, at most " + std::to_string(kMaxKeyBytes));
  }
  bool all_same = true;
  for (const auto b : k.bytes) all_same &= b == k.bytes[0];
  if (all_same) throw AuthError(what + ": not a usable key: every byte is the same");
  return k;
}

Key LoadKeyFile(const std::string& path) {
  // O_NONBLOCK: a FIFO (or a device) in the key file's place must not block the open; it is refused
  // below as "not a regular file". (Symbolic links are followed: the checks apply to the target.)
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) {
    if (errno == ENOENT) {
      throw AuthError(path + ": key file does not exist; create one with `svoc-fault keygen " + path +
                      "` (mode 0600) and give the same file to svoc-rt, svoc-plant and svoc-fault");
    }
    throw AuthError(path + ": cannot open the key file: " + Errno());
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string e = Errno();
    ::close(fd);
    throw AuthError(path + ": cannot stat the key file: " + e);
  }
  auto fail = [&](const std::string& m) {
    ::close(fd);
    throw AuthError(m);
  };
  if (!S_ISREG(st.st_mode)) fail(path + ": the key file is not a regular file");
  if (st.st_uid != ::geteuid()) {
    fail(path + ": the key file is owned by uid " + std::to_string(st.st_uid) + ", not by the running user (uid " +
         std::to_string(::geteuid()) + "): refused");
  }
  if (st.st_mode & 077) {
    fail("UNPROTECTED KEY FILE: permissions " + Octal(st.st_mode) + " for '" + path +
         "' are too open: it must not be accessible by group or others (chmod 600 " + path + "): refused");
  }
  std::string text;
  char buf[1024];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path + ": cannot read the key file: " + Errno());
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > 4096) fail(path + ": not a key file: larger than 4 KiB");
  }
  ::close(fd);
  Key k = ParseKey(text, path);
  OPENSSL_cleanse(text.data(), text.size());
  return k;
}

void WriteKeyFile(const std::string& path, std::size_t bytes) {
  if (bytes < kMinKeyBytes || bytes > kMaxKeyBytes) throw AuthError("key size must be 32..128 bytes");
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.has_parent_path() && !fs::exists(p.parent_path())) {
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
    if (ec) throw AuthError(p.parent_path().string() + ": cannot create the directory: " + ec.message());
    fs::permissions(p.parent_path(), fs::perms::owner_all, ec);
  }
  std::vector<std::uint8_t> key(bytes);
  std::size_t got = 0;
  while (got < bytes) {
    const ssize_t n = ::getrandom(key.data() + got, bytes - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw AuthError(std::string("getrandom failed: ") + Errno());
    }
    got += static_cast<std::size_t>(n);
  }
  std::string text = "# svoc-hil command authentication key (HMAC-SHA256), docs/HIL.md \"Security\". Keep it secret.\n";
  static const char* kDigits = "0123456789abcdef";
  for (const auto b : key) {
    text += kDigits[b >> 4];
    text += kDigits[b & 15];
  }
  text += '\n';
  OPENSSL_cleanse(key.data(), key.size());
  // Atomic: the key is written whole to a temporary file in the same directory, synced, then linked
  // to its name (link() never overwrites: EEXIST). A full disk or a crash leaves either no key file or
  // a complete one, never an empty one that blocks the next keygen.
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::string name = ".";  // built by appends: GCC 12 -O3 takes "." + string for an overlapping memcpy (-Wrestrict)
  name += p.filename().string() + ".XXXXXX";
  std::string tmp = (dir / name).string();
  const int fd = ::mkostemp(tmp.data(), O_CLOEXEC);  // mode 0600
  if (fd < 0) {
    OPENSSL_cleanse(text.data(), text.size());
    throw AuthError(path + ": cannot create the key file: " + Errno());
  }
  auto fail = [&](const std::string& what) {
    const std::string e = Errno();
    ::close(fd);
    ::unlink(tmp.c_str());
    OPENSSL_cleanse(text.data(), text.size());
    throw AuthError(path + ": " + what + ": " + e + "; no key file written");
  };
  ::fchmod(fd, 0600);  // whatever the umask
  std::size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = ENOSPC;
      fail("write failed");
    }
    off += static_cast<std::size_t>(n);
  }
  OPENSSL_cleanse(text.data(), text.size());
  if (::fsync(fd) != 0) fail("write failed");
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw AuthError(path + ": write failed: " + Errno() + "; no key file written");
  }
  if (::link(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    if (e == EEXIST) throw AuthError(path + ": exists; not overwritten (delete it first to make a new key)");
    errno = e;
    throw AuthError(path + ": cannot create the key file: " + Errno());
  }
  ::unlink(tmp.c_str());
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    (void)::fsync(dfd);  // the new name on disk too
    ::close(dfd);
  }
}

void HmacSha256(const std::uint8_t* key, std::size_t key_len, const std::uint8_t* data, std::size_t len,
                std::uint8_t out[kMacSize]) {
  Hmac3(key, key_len, data, len, nullptr, 0, nullptr, 0, out);
}

void MacOfEncoded(const Key& key, std::string_view channel, const std::uint8_t* data, std::size_t len,
                  std::uint8_t out[kMacSize]) {
  static const std::uint8_t kZero[kMacSize] = {};
  // channel || 0x00, then the encoding without its MAC, then 32 zero bytes in its place.
  std::string head(channel);
  head.push_back('\0');
  const std::size_t body = len >= kMacSize ? len - kMacSize : 0;
  Hmac3(key.bytes.data(), key.bytes.size(), head.data(), head.size(), data, body, kZero, kMacSize, out);
}

const char* ReasonName(Reason r) {
  switch (r) {
    case Reason::kOk: return "ok";
    case Reason::kUnauthenticated: return "unauthenticated";
    case Reason::kBadMac: return "bad mac";
    case Reason::kReplayed: return "replayed";
    case Reason::kStale: return "stale";
    case Reason::kWrongLength: return "wrong length";
  }
  return "unknown";
}

std::int8_t AckError(Reason r) {
  if (r == Reason::kOk) return 0;
  if (r == Reason::kWrongLength) return AckError(Reason::kBadMac);
  return static_cast<std::int8_t>(3 + static_cast<int>(r));
}

std::int64_t UtimeNow() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::int64_t Signer::NextCounter() {
  const std::int64_t now = UtimeNow();
  last_ = now > last_ ? now : last_ + 1;
  return last_;
}

Verifier::Verifier(std::shared_ptr<const Key> key, double window_s, std::int64_t start_us)
    : key_(std::move(key)), window_us_(static_cast<std::int64_t>(window_s * 1e6)), start_us_(start_us) {
  if (!key_) throw AuthError("Verifier: no key");
}

std::int64_t Verifier::CounterOf(const std::uint8_t* data, std::size_t len) {
  if (len < kTrailerSize) return 0;
  std::uint64_t v = 0;
  for (std::size_t i = len - kTrailerSize; i < len - kMacSize; ++i) v = v << 8 | data[i];
  return static_cast<std::int64_t>(v);
}

Reason Verifier::Check(std::string_view channel, const std::uint8_t* data, std::size_t len, std::int64_t now_us,
                       std::size_t expected_len) {
  auto done = [&](Reason r) {
    n_[r == Reason::kWrongLength ? static_cast<int>(Reason::kBadMac) : static_cast<int>(r)].fetch_add(1, std::memory_order_relaxed);
    return r;
  };
  // Not the type's fixed size (truncated, padded): refused before anything else is read.
  if (expected_len != 0 && len != expected_len) return done(Reason::kWrongLength);
  // Shorter than fingerprint + trailer: cannot be a signed message of ours.
  if (len < 8 + kTrailerSize) return done(Reason::kBadMac);
  const std::uint8_t* mac = data + len - kMacSize;
  bool zero = true;
  for (std::size_t i = 0; i < kMacSize; ++i) zero &= mac[i] == 0;
  if (zero) return done(Reason::kUnauthenticated);
  std::uint8_t want[kMacSize];
  MacOfEncoded(*key_, channel, data, len, want);
  if (CRYPTO_memcmp(want, mac, kMacSize) != 0) return done(Reason::kBadMac);
  const std::int64_t counter = CounterOf(data, len);
  // Outside the window first (an old capture, whatever this process has seen), then the replay check.
  const std::int64_t d = counter - now_us;
  if (d > window_us_ || d < -window_us_ || counter < start_us_) return done(Reason::kStale);
  auto it = last_.find(channel);
  if (it != last_.end() && counter <= it->second) return done(Reason::kReplayed);
  if (it == last_.end()) {
    last_.emplace(std::string(channel), counter);
  } else {
    it->second = counter;
  }
  return done(Reason::kOk);
}

AuthCounts Verifier::counts() const {
  AuthCounts c;
  c.ok = n_[0].load(std::memory_order_relaxed);
  c.unauthenticated = n_[1].load(std::memory_order_relaxed);
  c.bad_mac = n_[2].load(std::memory_order_relaxed);
  c.replayed = n_[3].load(std::memory_order_relaxed);
  c.stale = n_[4].load(std::memory_order_relaxed);
  return c;
}

bool RateLimitedLog::Print(const std::string& line) {
  const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  if (window_start_ns_ < 0 || now - window_start_ns_ >= interval_ns_) {
    window_start_ns_ = now;
    in_window_ = 0;
  }
  if (in_window_ >= burst_) {
    ++suppressed_;
    ++suppressed_total_;
    return false;
  }
  ++in_window_;
  if (suppressed_) {
    std::fprintf(stderr, "%s (%llu similar messages suppressed before this one)\n", line.c_str(),
                 static_cast<unsigned long long>(suppressed_));
    suppressed_ = 0;
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  return true;
}

std::string DescribeRejection(const char* who, const char* what, bool decoded, const std::string& channel, Reason r,
                              const std::uint8_t* data, std::size_t len, std::int64_t seq, const char* consequence) {
  char line[256];
  std::snprintf(line, sizeof line, "%s: %s on %s REJECTED: %s (auth_counter %lld, seq %lld); %s", who,
                decoded ? what : "message", channel.c_str(), ReasonName(r),
                static_cast<long long>(Verifier::CounterOf(data, len)), static_cast<long long>(seq), consequence);
  return line;
}

}  // namespace svoc::security
