// The core's per-sample work on a Cortex-M4F, as the board's PWM interrupt would run it, for an
// instruction count under QEMU (tests/io_drivers/board/board_core_m4.sh): 2000 samples of the per-sample
// mode (trips, watchdog, a command every sample, heartbeats) and 2000 of the split (trips, a
// reference every 17 samples, the nine QSGs, the inner loops and the modulator), and the QSG retune
// the main loop does for every reference (the worst case: the reference's omega moves each time). BenchBegin() /
// BenchEnd() bracket each sample's work; the measurement inputs are made outside the brackets.
// CodecBegin() / CodecEnd() bracket the split frame codec's work of each exchange (split_frames.hpp,
// classic variant, the costlier one): decoding the host's 5 reference frames (assembly, CRC, counter,
// n0 widening) and encoding the 6 measurement frames from the QSGs' phasors (quantisation, CRC).
#include <stdint.h>

#include "io_drivers/board/core/board_core.hpp"
#include "io_drivers/board/core/board_qsg.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "io_drivers/board/core/split_loop.hpp"

using namespace svoc::board::core;

extern "C" void SemihostWrite(const char* s);

namespace {
constinit BoardCore g_core{Config{}};
constinit BoardCore g_split_core{Config{}};
constinit SplitLoop g_split{SplitConfig{}};
constinit BoardQsg g_qsg{QsgConfig{}};
constinit SplitEncoder g_host_enc{};   // the host's encoder (outside the brackets)
constinit SplitEncoder g_board_enc{};  // the board's
constinit SplitDecoder g_board_dec{0.25f};
SplitFrame g_rx[kSplitRefFrames];
SplitFrame g_tx[kSplitMeasFrames];
SplitMeasurement g_meas;
volatile uint32_t g_sink;

// The bracket functions: their entry addresses delimit each sample in QEMU's trace.
extern "C" __attribute__((noinline, used)) void BenchBegin(uint32_t mode) { g_sink = mode; }
extern "C" __attribute__((noinline, used)) void BenchEnd(uint32_t mode) { g_sink = mode; }
// The same around the QSG retune, which runs outside the sample interrupt (board_qsg.hpp).
extern "C" __attribute__((noinline, used)) void RetuneBegin(uint32_t mode) { g_sink = mode; }
extern "C" __attribute__((noinline, used)) void RetuneEnd(uint32_t mode) { g_sink = mode; }
// The same around the split frame codec's work of an exchange.
extern "C" __attribute__((noinline, used)) void CodecBegin(uint32_t mode) { g_sink = mode; }
extern "C" __attribute__((noinline, used)) void CodecEnd(uint32_t mode) { g_sink = mode; }

// The exchange's frames: the reference's frames in, the measurement of sample n out. Returns false
// when the reference did not decode.
bool Exchange(uint32_t n, float vdc, uint16_t status) {
  SplitRx r = SplitRx::kIgnored;
  for (const SplitFrame& f : g_rx) r = g_board_dec.OnFrame(f, n);
  SplitMeasurement& m = g_meas;
  m.k = n;
  for (int x = 0; x < 3; ++x) {
    m.i_inv[x] = g_qsg.phasor(x);
    m.v_pcc[x] = g_qsg.phasor(3 + x);
    m.v_grid[x] = g_qsg.phasor(6 + x);
  }
  m.v_dc_v = vdc;
  m.status = status;
  g_sink = static_cast<uint32_t>(g_board_enc.EncodeMeasurement(m, SplitVariant::kClassic, g_tx));
  return r == SplitRx::kReference;
}

struct Inputs {  // a 50 Hz three-phase set from a recursive oscillator (outside the brackets)
  float c = 1.0f, s = 0.0f;
  float i[3], v[3], vdc = 200.0f;
  void Next() {
    const float rc = 0.99995065f, rs = 0.0031415874f;  // e^{j 2 pi 50 * 50 us}
    const float c2 = c * rc - s * rs, s2 = c * rs + s * rc;
    c = c2;
    s = s2;
    const float b = -0.5f * c + 0.8660254f * s, cc = -0.5f * c - 0.8660254f * s;
    v[0] = 70.7f * c; v[1] = 70.7f * b; v[2] = 70.7f * cc;
    i[0] = 8.0f * s; i[1] = 8.0f * (-0.5f * s - 0.8660254f * c); i[2] = 8.0f * (-0.5f * s + 0.8660254f * c);
  }
};

void PerSample(uint32_t n, const Inputs& in) {
  g_core.BeginSample(n, in.i, in.vdc);
  Heartbeat hb;
  FaultReport f;
  if (g_core.HeartbeatDue(&hb)) g_sink = hb.uptime_ms;
  if (g_core.TakeFaultReport(&f)) g_sink = f.sample;
  if (n % 200 == 0) g_core.OnControllerHeartbeat();
  Command c;
  c.sample = n;
  c.ref_raw[0] = static_cast<int16_t>(in.v[0] * 100.0f);
  c.ref_raw[1] = static_cast<int16_t>(in.v[1] * 100.0f);
  c.ref_raw[2] = static_cast<int16_t>(in.v[2] * 100.0f);
  c.gate_enable = true;
  g_core.OnCommand(c);
  const Output& o = g_core.EndSample();
  g_sink = o.gates_enabled ? static_cast<uint32_t>(o.duty[0] * 1000.0f) : 0u;
}

void Split(uint32_t n, const Inputs& in, const SplitReference& ref) {
  g_split_core.BeginSample(n, in.i, in.vdc);
  Heartbeat hb;
  FaultReport f;
  if (g_split_core.HeartbeatDue(&hb)) g_sink = hb.uptime_ms;
  if (g_split_core.TakeFaultReport(&f)) g_sink = f.sample;
  if (n % 200 == 0) g_split_core.OnControllerHeartbeat();
  if (n % 17 == 0) g_split.OnReference(ref);
  g_qsg.Step(in.i, in.v, in.v);  // v_grid: the PCC voltages stand in
  const SplitOutput& o = g_split.Step(n, in.i, in.v, in.vdc);
  if (n % 17 == 0) g_sink = static_cast<uint32_t>(g_qsg.phasor(3).re);  // the exchange's phasors
  const bool gates = o.gate_request && g_split_core.gates_allowed();
  g_sink = gates ? static_cast<uint32_t>(o.duty[0] * 1000.0f) : 0u;
}
}  // namespace

int main() {
  Inputs in;
  for (uint32_t n = 0; n < 2000; ++n) {
    in.Next();
    BenchBegin(1);
    PerSample(n, in);
    BenchEnd(1);
  }
  in = Inputs{};
  bool codec_ok = true;
  SplitReference ref;
  ref.omega_rad_s = 314.159f;
  ref.gate_enable = true;
  for (int x = 0; x < 3; ++x) ref.ph[x] = PhaseReference{70.7f, 0.0f, 5.0f, 1.0f, 0.25f};
  for (uint32_t n = 0; n < 2000; ++n) {
    in.Next();
    ref.valid_from = n;
    if (n % 17 == 0) ref.omega_rad_s = (n / 17) % 2 ? 314.0f : 314.3f;  // a retune at every reference
    if (g_qsg.NeedsRetune(ref.omega_rad_s)) {  // the main loop's work when a reference moved omega
      RetuneBegin(3);
      g_qsg.Retune(ref.omega_rad_s);
      RetuneEnd(3);
    }
    BenchBegin(2);
    Split(n, in, ref);
    BenchEnd(2);
    if (n % 17 == 0) {
      g_host_enc.EncodeReference(ref, 0.25f, SplitVariant::kClassic, g_rx);  // the host's work
      CodecBegin(4);
      codec_ok = Exchange(n, in.vdc, g_split_core.status()) && codec_ok;
      CodecEnd(4);
    }
  }
  const bool bad = g_core.latched() || g_split_core.latched() || g_split.stale() || !codec_ok ||
                   g_board_dec.counters().rejected() != 0 || g_board_enc.saturated() != 0;
  SemihostWrite(bad ? "bench: tripped, stale or a frame rejected\n" : "bench: ok\n");
  return bad ? 1 : 0;
}
