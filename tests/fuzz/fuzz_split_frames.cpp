// Fuzzes protocol v2's split-frame decoder (io_drivers/board/core/split_frames.*): a stream of CAN /
// CAN FD frames through one SplitDecoder (classic group assembly and the counters carry state).
// Input: frames, each [selector][flags][len?][data...]: selector % 14 picks one of the split ids (or a
// v1 heartbeat id); flags bit 0 = FD, bit 1 = "length right for the id" (else the next byte % 65 is
// the length), bits 2-7 advance the receiver's sample counter.
// Invariants, per frame:
//  - each rejected frame increments exactly one rejection counter by one and rejected() by one;
//    accepted / pending / ignored frames leave rejected() unchanged;
//  - a decoded reference / measurement is finite and inside the scaling ranges, n0 within 2^15 of now;
//  - round trip: re-encoding a decoded message and decoding that with a fresh decoder gives the same
//    values (the quantisation is idempotent), in both variants.
#include <array>
#include <cmath>
#include <initializer_list>

#include "io_drivers/board/core/split_frames.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc::board::core;
using svoc::fuzz::InRange;

namespace {

constexpr float kKpV = 0.25f;
constexpr std::array<std::uint32_t, 14> kIds{0x140, 0x141, 0x142, 0x143, 0x144, 0x148, 0x150,
                                             0x151, 0x152, 0x153, 0x154, 0x155, 0x158, 0x091};

bool IsFd(std::uint32_t id) { return id == split_id::kRefFd || id == split_id::kMeasFd; }

void CheckReference(const SplitReference& r, std::uint64_t now) {
  FUZZ_CHECK(InRange(r.omega_rad_s, 0.0, 655.35 + 1e-3), "omega %g", static_cast<double>(r.omega_rad_s));
  const std::uint64_t d = r.valid_from > now ? r.valid_from - now : now - r.valid_from;
  FUZZ_CHECK(d <= 32768, "n0 %llu vs now %llu", static_cast<unsigned long long>(r.valid_from),
             static_cast<unsigned long long>(now));
  for (const PhaseReference& p : r.ph) {
    for (float v : {p.v_re, p.v_im}) FUZZ_CHECK(InRange(v, -327.671, 327.671), "V* %g", static_cast<double>(v));
    for (float a : {p.a_re, p.a_im}) FUZZ_CHECK(InRange(a, -65.5341, 65.5341), "A %g", static_cast<double>(a));
    FUZZ_CHECK(InRange(p.kp_v_s, 0.0, kKpV * 1.000001), "kp_v_s %g", static_cast<double>(p.kp_v_s));
  }
}

void CheckMeasurement(const SplitMeasurement& m) {
  FUZZ_CHECK(InRange(m.v_dc_v, 0.0, 655.351), "v_dc %g", static_cast<double>(m.v_dc_v));
  for (int x = 0; x < 3; ++x) {
    for (const Phasor& p : {m.v_pcc[x], m.v_grid[x]})
      FUZZ_CHECK(InRange(p.re, -327.671, 327.671) && InRange(p.im, -327.671, 327.671), "voltage phasor");
    FUZZ_CHECK(InRange(m.i_inv[x].re, -65.5341, 65.5341) && InRange(m.i_inv[x].im, -65.5341, 65.5341), "current");
  }
}

bool SameRef(const SplitReference& a, const SplitReference& b) {
  bool same = a.valid_from == b.valid_from && a.omega_rad_s == b.omega_rad_s && a.gate_enable == b.gate_enable;
  for (int x = 0; x < 3; ++x)
    same = same && a.ph[x].v_re == b.ph[x].v_re && a.ph[x].v_im == b.ph[x].v_im && a.ph[x].a_re == b.ph[x].a_re &&
           a.ph[x].a_im == b.ph[x].a_im && a.ph[x].kp_v_s == b.ph[x].kp_v_s;
  return same;
}
bool SameMeas(const SplitMeasurement& a, const SplitMeasurement& b) {
  bool same = a.k == b.k && a.v_dc_v == b.v_dc_v && a.status == b.status;
  for (int x = 0; x < 3; ++x)
    same = same && a.v_pcc[x].re == b.v_pcc[x].re && a.v_pcc[x].im == b.v_pcc[x].im && a.i_inv[x].re == b.i_inv[x].re &&
           a.i_inv[x].im == b.i_inv[x].im && a.v_grid[x].re == b.v_grid[x].re && a.v_grid[x].im == b.v_grid[x].im;
  return same;
}

SplitRx DecodeFresh(const SplitFrame* f, int n, std::uint64_t now, SplitDecoder* d) {
  SplitRx r = SplitRx::kIgnored;
  for (int j = 0; j < n; ++j) r = d->OnFrame(f[j], now);
  return r;
}

void RoundTrip(const SplitDecoder& dec, SplitRx r, std::uint64_t now) {
  for (SplitVariant v : {SplitVariant::kClassic, SplitVariant::kFd}) {
    SplitEncoder enc;
    SplitFrame f[kSplitMeasFrames];
    SplitDecoder fresh(kKpV);
    if (r == SplitRx::kReference) {
      const int n = enc.EncodeReference(dec.reference(), kKpV, v, f);
      FUZZ_CHECK(DecodeFresh(f, n, now, &fresh) == SplitRx::kReference, "re-encoded reference not decoded");
      FUZZ_CHECK(SameRef(fresh.reference(), dec.reference()), "reference round trip differs");
    } else {
      const int n = enc.EncodeMeasurement(dec.measurement(), v, f);
      FUZZ_CHECK(DecodeFresh(f, n, now, &fresh) == SplitRx::kMeasurement, "re-encoded measurement not decoded");
      FUZZ_CHECK(SameMeas(fresh.measurement(), dec.measurement()), "measurement round trip differs");
    }
    FUZZ_CHECK(enc.saturated() == 0, "a decoded value saturated on re-encoding");
  }
}

std::uint32_t Counter(const SplitRxCounters& c, SplitRx r) {
  switch (r) {
    case SplitRx::kBadLength: return c.bad_length;
    case SplitRx::kOutOfGroup: return c.out_of_group;
    case SplitRx::kCrc: return c.crc;
    case SplitRx::kRepeated: return c.repeated;
    case SplitRx::kBadCounter: return c.bad_counter;
    default: return 0;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  svoc::fuzz::Reader in(data, size);
  SplitDecoder dec(kKpV);
  std::uint64_t now = 60000;
  while (!in.empty()) {
    SplitFrame f;
    f.id = kIds[in.U8() % kIds.size()];
    const std::uint8_t flags = in.U8();
    f.fd = (flags & 1) != 0;
    const int right = IsFd(f.id) ? kSplitFdLen : kSplitClassicLen;
    f.len = static_cast<std::uint8_t>((flags & 2) ? right : in.U8() % 65);
    in.Bytes(f.data, f.len);
    now += flags >> 2;
    const SplitRxCounters before = dec.counters();
    const SplitRx r = dec.OnFrame(f, now);
    const SplitRxCounters& after = dec.counters();
    const bool rejected = r == SplitRx::kBadLength || r == SplitRx::kOutOfGroup || r == SplitRx::kCrc ||
                          r == SplitRx::kRepeated || r == SplitRx::kBadCounter;
    if (rejected) {
      FUZZ_CHECK(after.rejected() == before.rejected() + 1, "rejection not counted once");
      FUZZ_CHECK(Counter(after, r) == Counter(before, r) + 1, "rejection counted under another class");
    } else {
      FUZZ_CHECK(after.rejected() == before.rejected(), "an accepted frame changed rejected()");
    }
    if (r == SplitRx::kReference) {
      CheckReference(dec.reference(), now);
      RoundTrip(dec, r, now);
    } else if (r == SplitRx::kMeasurement) {
      CheckMeasurement(dec.measurement());
      RoundTrip(dec, r, now);
    }
  }
  return 0;
}
