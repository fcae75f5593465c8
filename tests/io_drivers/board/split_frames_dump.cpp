// Writes protocol v2's split frames as the codec encodes them, in `candump -l` format, for
// decode_split_frames.py (cantools + svoc_board.dbc) to decode: N references and N measurements with
// deterministic values in each variant (classic group, FD), and after each message a line
//   # <MSG> <field>=<input value> ...     (the physical values before quantisation)
// split_frames_dump OUT_FILE N        Exit 0 ok, 1 a message did not decode, 2 usage.
#include <cstdio>
#include <cstdlib>
#include <initializer_list>

#include "io_drivers/board/core/split_frames.hpp"

namespace {

using namespace svoc::board::core;

constexpr float kKpV = 0.25f;

void PutFrame(std::FILE* out, const SplitFrame& f, int t) {
  std::fprintf(out, "(%d.%06d) vcan0 %03X#%s", 1000 + t / 1000, t % 1000, static_cast<unsigned>(f.id), f.fd ? "#4" : "");
  for (int b = 0; b < f.len; ++b) std::fprintf(out, "%02X", f.data[b]);
  std::fprintf(out, "\n");
}

SplitReference Ref(int k) {
  SplitReference r;
  r.valid_from = 65000u + 97u * static_cast<unsigned>(k);  // crosses the 16-bit wrap
  r.omega_rad_s = 314.159f + 0.37f * static_cast<float>(k);
  for (int x = 0; x < 3; ++x) {
    PhaseReference& p = r.ph[x];
    p.v_re = 70.71f * static_cast<float>(x - 1) + 1.234f * static_cast<float>(k);
    p.v_im = -50.5f + 10.01f * static_cast<float>(x) - 0.5f * static_cast<float>(k);
    p.a_re = 3.3333f * static_cast<float>(x) - 0.0123f * static_cast<float>(k);
    p.a_im = -9.87f + 0.777f * static_cast<float>(k + x);
    p.kp_v_s = kKpV * static_cast<float>((k * 37 + 85 * x) % 256) / 255.0f;
  }
  r.gate_enable = k % 3 != 0;
  return r;
}

SplitMeasurement Meas(int k) {
  SplitMeasurement m;
  m.k = 4294967000u + 35u * static_cast<unsigned>(k);
  for (int x = 0; x < 3; ++x) {
    const float f = static_cast<float>(k), g = static_cast<float>(x);
    m.v_pcc[x] = {70.7f - 3.1f * f + 20.0f * g, -12.34f * g + 0.9f * f};
    m.i_inv[x] = {7.07f - 0.31f * f + 2.0f * g, -1.234f * g + 0.09f * f};
    m.v_grid[x] = {-70.7f + 3.3f * f - 20.5f * g, 12.3f * g - 0.7f * f};
  }
  m.v_dc_v = 200.0f + 0.123f * static_cast<float>(k);
  m.status = static_cast<uint16_t>(0x2001u ^ (static_cast<unsigned>(k) << 1));
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: split_frames_dump OUT_FILE N\n");
    return 2;
  }
  std::FILE* out = std::fopen(argv[1], "w");
  const int n = std::atoi(argv[2]);
  if (out == nullptr || n <= 0) {
    std::fprintf(stderr, "split_frames_dump: cannot write %s or N = %s not > 0\n", argv[1], argv[2]);
    return 2;
  }
  int t = 0;
  for (SplitVariant v : {SplitVariant::kClassic, SplitVariant::kFd}) {
    SplitEncoder enc;
    SplitDecoder dec(kKpV);
    SplitFrame f[kSplitMeasFrames];
    for (int k = 0; k < n; ++k) {
      const SplitReference r = Ref(k);
      const int nr = enc.EncodeReference(r, kKpV, v, f);
      SplitRx rx = SplitRx::kIgnored;
      for (int j = 0; j < nr; ++j) {
        PutFrame(out, f[j], t++);
        rx = dec.OnFrame(f[j], r.valid_from - 40);
      }
      if (rx != SplitRx::kReference) {
        std::fprintf(stderr, "split_frames_dump: reference %d did not decode (%d)\n", k, static_cast<int>(rx));
        return 1;
      }
      std::fprintf(out, "# REF N0=%u OMEGA=%.9g GATE_ENABLE=%d COUNTER=%d", static_cast<unsigned>(r.valid_from & 0xFFFF),
                   static_cast<double>(r.omega_rad_s), r.gate_enable ? 1 : 0, k % 256);
      for (int x = 0; x < 3; ++x) {
        const char ph = static_cast<char>('A' + x);
        const PhaseReference& p = r.ph[x];
        std::fprintf(out, " V_%c_RE=%.9g V_%c_IM=%.9g A_%c_RE=%.9g A_%c_IM=%.9g S_%c=%.9g", ph,
                     static_cast<double>(p.v_re), ph, static_cast<double>(p.v_im), ph, static_cast<double>(p.a_re),
                     ph, static_cast<double>(p.a_im), ph, static_cast<double>(p.kp_v_s / kKpV));
      }
      std::fprintf(out, "\n");
      const SplitMeasurement m = Meas(k);
      const int nm = enc.EncodeMeasurement(m, v, f);
      for (int j = 0; j < nm; ++j) {
        PutFrame(out, f[j], t++);
        rx = dec.OnFrame(f[j]);
      }
      if (rx != SplitRx::kMeasurement) {
        std::fprintf(stderr, "split_frames_dump: measurement %d did not decode (%d)\n", k, static_cast<int>(rx));
        return 1;
      }
      std::fprintf(out, "# MEAS K=%u V_DC=%.9g STATUS=%u COUNTER=%d", m.k, static_cast<double>(m.v_dc_v), m.status,
                   k % 256);
      const char* names[3] = {"V_PCC", "I_INV", "V_GRID"};
      const Phasor* sig[3] = {m.v_pcc, m.i_inv, m.v_grid};
      for (int g = 0; g < 3; ++g)
        for (int x = 0; x < 3; ++x)
          std::fprintf(out, " %s_%c_RE=%.9g %s_%c_IM=%.9g", names[g], 'A' + x, static_cast<double>(sig[g][x].re),
                       names[g], 'A' + x, static_cast<double>(sig[g][x].im));
      std::fprintf(out, "\n");
    }
    if (enc.saturated() != 0 || dec.counters().rejected() != 0) {
      std::fprintf(stderr, "split_frames_dump: %u saturated, %u rejected\n", enc.saturated(), dec.counters().rejected());
      return 1;
    }
  }
  std::fclose(out);
  return 0;
}
