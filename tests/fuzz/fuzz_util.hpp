// Shared helpers of the fuzz harnesses (tests/fuzz): invariant checks that abort (so libFuzzer reports
// a crash and the corpus replay test fails) and a small byte reader (gcc has no FuzzedDataProvider).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#define FUZZ_CHECK(cond, ...)                                                           \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: invariant violated: %s: ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                                \
      std::fprintf(stderr, "\n");                                                       \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)

namespace svoc::fuzz {

// Consumes the fuzz input front to back; past the end every read returns zeros.
class Reader {
 public:
  Reader(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  bool empty() const { return i_ >= n_; }
  std::size_t left() const { return i_ < n_ ? n_ - i_ : 0; }
  std::uint8_t U8() { return i_ < n_ ? d_[i_++] : 0; }
  std::uint16_t U16() { return static_cast<std::uint16_t>(U8() | (U8() << 8)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(U16()) | (static_cast<std::uint32_t>(U16()) << 16); }
  void Bytes(std::uint8_t* out, std::size_t k) {
    for (std::size_t j = 0; j < k; ++j) out[j] = U8();
  }
  std::string Rest() {
    std::string s(reinterpret_cast<const char*>(d_ + (i_ < n_ ? i_ : n_)), left());
    i_ = n_;
    return s;
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

inline bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
inline bool StartsWith(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

}  // namespace svoc::fuzz
