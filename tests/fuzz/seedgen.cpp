// Writes the seed corpora of tests/fuzz/corpus/ (run by hand after a protocol / message change:
//   build/tests/fuzz/fuzz_seedgen tests/fuzz/corpus
// ): valid frames from the real encoders, LCM encodings of valid and invalid messages, copies of the
// parameter table, the scenarios and the SCPI replies the profiles expect, and unit strings.
#include <array>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/measurement_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "io_drivers/board/serial_codec.hpp"

namespace fs = std::filesystem;
using namespace svoc::board;
using Bytes = std::vector<std::uint8_t>;

namespace {

fs::path g_root;

void Put(const std::string& fuzzer, const std::string& name, const Bytes& b) {
  const fs::path dir = g_root / fuzzer;
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
void PutText(const std::string& fuzzer, const std::string& name, const std::string& s) { Put(fuzzer, name, Bytes(s.begin(), s.end())); }

// fuzz_can_codec's frame format: [selector = index of the id][flags 0x02 = right length][data].
constexpr std::array<std::uint32_t, 12> kIds{id::kBoardFault, id::kCtrlHeartbeat, id::kBoardHeartbeat, id::kCmdVref,
                                             id::kCmdMod,     id::kCmdVrefFd,     id::kCmdModFd,       id::kMeasCurrent,
                                             id::kMeasVpcc,   id::kMeasVgrid,     id::kMeasStatus,     id::kMeasFd};
void AppendFrame(Bytes* out, const CanFrame& f) {
  std::uint8_t sel = 0;
  for (std::size_t k = 0; k < kIds.size(); ++k)
    if (kIds[k] == f.id) sel = static_cast<std::uint8_t>(k);
  out->push_back(sel);
  out->push_back(0x02);
  out->insert(out->end(), f.data.begin(), f.data.begin() + f.len);
}

MeasPayload Meas(std::uint32_t k) {
  MeasPayload m;
  m.sample = k;
  m.i_inv_a = {1.5, -0.75, -0.75};
  m.v_pcc_v = {70.7, -35.3, -35.3};
  m.v_grid_v = {70.0, -35.0, -35.0};
  m.v_dc_v = 400.0;
  m.status = status::kGatesEnabled;
  return m;
}

void Can() {
  CanEncoder e;
  std::array<CanFrame, 4> f{};
  Bytes b;
  for (std::uint32_t k = 0; k < 3; ++k) {
    e.EncodeMeasurement(Meas(k), Variant::kFd, f.data());
    AppendFrame(&b, f[0]);
  }
  Put("fuzz_can_codec", "meas_fd_x3", b);
  b.clear();
  for (std::uint32_t k = 0; k < 2; ++k) {
    e.EncodeMeasurement(Meas(k), Variant::kClassic, f.data());
    for (const auto& fr : f) AppendFrame(&b, fr);
  }
  Put("fuzz_can_codec", "meas_classic_x2", b);
  b.clear();
  CommandPayload c;
  c.ref = {10.0, -5.0, -5.0};
  c.gate_enable = true;
  for (Variant v : {Variant::kClassic, Variant::kFd}) {
    for (RefMode m : {RefMode::kVoltage, RefMode::kModulation}) {
      c.mode = m;
      if (m == RefMode::kModulation) c.ref = {0.5, -0.25, -0.25};
      e.EncodeCommand(c, v, f.data());
      AppendFrame(&b, f[0]);
    }
  }
  Put("fuzz_can_codec", "commands", b);
  b.clear();
  HeartbeatPayload h;
  h.state = NodeState::kRunning;
  h.uptime_ms = 1000;
  e.EncodeHeartbeat(h, true, f.data());
  AppendFrame(&b, f[0]);
  e.EncodeHeartbeat(h, false, f.data());
  AppendFrame(&b, f[0]);
  FaultPayload fp{FaultCode::kOvercurrent, status::kTripOcA, 1234};
  e.EncodeFault(fp, f.data());
  AppendFrame(&b, f[0]);
  AppendFrame(&b, f[0]);  // repeated counter: rejected
  Put("fuzz_can_codec", "heartbeat_fault_repeat", b);

  // fuzz_can_error: [can_id LE][len][data]
  auto err = [](std::uint32_t cid, std::uint8_t len, Bytes data) {
    Bytes o{static_cast<std::uint8_t>(cid), static_cast<std::uint8_t>(cid >> 8), static_cast<std::uint8_t>(cid >> 16),
            static_cast<std::uint8_t>(cid >> 24), len};
    o.insert(o.end(), data.begin(), data.end());
    return o;
  };
  Put("fuzz_can_error", "bus_off", err(0x20000040, 8, {0, 0, 0, 0, 0, 0, 0, 0}));
  Put("fuzz_can_error", "crtl_passive_cnt", err(0x20000204, 8, {0, 0x30, 0, 0, 0, 0, 130, 140}));
  Put("fuzz_can_error", "short", err(0x20000204, 2, {0, 0x04}));
}

void Serial() {
  SerialEncoder e;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  Bytes b;
  auto add = [&](std::size_t n) { b.insert(b.end(), w.begin(), w.begin() + static_cast<long>(n)); };
  for (std::uint32_t k = 0; k < 5; ++k) add(e.EncodeMeasurement(Meas(k), w.data()));
  Put("fuzz_serial_codec", "meas_x5", b);
  b.clear();
  CommandPayload c;
  c.ref = {10.0, -5.0, -5.0};
  add(e.EncodeCommand(c, w.data()));
  c.mode = RefMode::kModulation;
  c.ref = {0.5, -0.25, -0.25};
  add(e.EncodeCommand(c, w.data()));
  HeartbeatPayload h;
  add(e.EncodeHeartbeat(h, false, w.data()));
  add(e.EncodeHeartbeat(h, true, w.data()));
  add(e.EncodeFault(FaultPayload{FaultCode::kDcOvervoltage, status::kTripDcOv, 99}, w.data()));
  Put("fuzz_serial_codec", "cmd_hb_fault", b);
  b = {0x12, 0x34, 0x00};  // garbage, then a valid frame
  add(e.EncodeMeasurement(Meas(7), w.data()));
  Put("fuzz_serial_codec", "garbage_then_meas", b);
}

template <class Msg>
void AppendLcm(Bytes* out, const Msg& m) {
  const int n = m.getEncodedSize();
  Bytes buf(static_cast<std::size_t>(n));
  m.encode(buf.data(), 0, n);
  out->push_back(static_cast<std::uint8_t>(n));
  out->push_back(static_cast<std::uint8_t>(n >> 8));
  out->insert(out->end(), buf.begin(), buf.end());
}

void Lcm() {
  {
    Bytes b;
    svoc_lcm::measurement_t m{};
    for (int k = 0; k < 3; ++k) {
      m.seq = k;
      m.sample = k;
      m.t_s = k * 50e-6;
      m.v_dc_v = 400.0;
      m.i_inv_a[0] = 1.0;
      AppendLcm(&b, m);
    }
    m.sample = -1;  // rejected by FromLcm
    AppendLcm(&b, m);
    Put("fuzz_lcm_measurement", "three_and_negative", b);
  }
  {
    Bytes b;
    svoc_lcm::command_t c{};
    c.sample = 5;
    c.v_inv_ref_v[0] = 10.0;
    c.modulation[0] = 0.05;
    c.gates_enabled = 1;
    AppendLcm(&b, c);
    c.sample = -3;
    AppendLcm(&b, c);
    Put("fuzz_lcm_command", "ok_and_negative", b);
  }
  {
    Bytes b;
    svoc_lcm::setpoint_t s{};
    s.seq = 1;
    for (int x = 0; x < 3; ++x) s.p_w[x] = 100.0;
    AppendLcm(&b, s);
    s.seq = 2;
    s.q_var[1] = 1e9;  // over rating
    AppendLcm(&b, s);
    s.seq = 3;
    s.q_var[1] = 0.0;
    s.p_w[2] = std::numeric_limits<double>::quiet_NaN();
    AppendLcm(&b, s);
    Put("fuzz_lcm_setpoint", "ok_over_nan", b);
  }
  {
    Bytes b;
    svoc_lcm::grid_event_t g{};
    g.seq = 1;
    g.at_sample = 100;
    g.phases[0] = 1;
    g.has_residual = 1;
    g.residual_pu = 0.1;
    g.ramp_s = 0.0;
    AppendLcm(&b, g);
    g.seq = 2;
    g.at_sample = -1;
    g.has_residual = 0;
    g.clear = 1;
    AppendLcm(&b, g);
    g.seq = 3;
    g.clear = 0;
    g.has_frequency = 1;
    g.frequency_hz = 60.0;  // out of range
    AppendLcm(&b, g);
    g.seq = 4;
    g.frequency_hz = 49.0;
    g.has_phase_jump = 1;
    g.phase_jump_deg = 30.0;
    g.phases[1] = g.phases[2] = 1;
    g.ramp_s = 0.5;
    AppendLcm(&b, g);
    Put("fuzz_lcm_grid_event", "sag_clear_bad_freq_jump", b);
    b.clear();  // found by the fuzzer: two events near sample 2^56 queued out of order
    g = svoc_lcm::grid_event_t{};
    g.phases[0] = 1;
    g.has_residual = 1;
    g.residual_pu = 0.5;
    g.at_sample = 72057594037928036LL;
    AppendLcm(&b, g);
    g.at_sample = 72057594037928030LL;
    AppendLcm(&b, g);
    Put("fuzz_lcm_grid_event", "regress_far_future_order", b);
  }
}

void Copies(const fs::path& src) {
  fs::create_directories(g_root / "fuzz_config");
  fs::copy_file(src / "config/svoc.toml", g_root / "fuzz_config/svoc.toml", fs::copy_options::overwrite_existing);
  std::ifstream in(src / "config/svoc.toml");
  const std::string toml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string t = toml;
    const auto at = t.find(from);
    if (at != std::string::npos) t.replace(at, from.size(), to);
    PutText("fuzz_config", name, t);
  };
  variant("svoc_cpu_range.toml", "\ncpus = \"0\"", "\ncpus = \"0-3,5\"");
  // found while writing fuzz_config: a CPU range up to INT_MAX (2^31 entries, then signed overflow)
  variant("regress_cpu_range_overflow.toml", "\ncpus = \"0\"", "\ncpus = \"0-2147483647\"");
  fs::create_directories(g_root / "fuzz_scenario");
  for (const char* sub : {"paper", "presets", "hil"}) {
    for (const auto& e : fs::directory_iterator(src / "scenarios" / sub)) {
      if (e.path().extension() != ".toml") continue;
      fs::copy_file(e.path(), g_root / "fuzz_scenario" / (std::string(sub) + "_" + e.path().filename().string()),
                    fs::copy_options::overwrite_existing);
    }
  }
}

void Scpi() {
  // [profile][op][read size] + replies. Profiles: 0 ametek_ci, 1 chroma_61800, 2 pacific_power.
  const std::array<std::string, 3> idn{"AMETEK Programmable Power,CSW5550,12345,1.0", "Chroma ATE,61845,000123,1.02",
                                       "Pacific Power Source,3120AMX,1234,UPC-32 v4.1"};
  for (std::uint8_t p = 0; p < 3; ++p) {
    for (std::uint8_t op = 0; op < 5; ++op) {
      std::string s{static_cast<char>(p), static_cast<char>(op), static_cast<char>(op * 13)};
      s += idn[p] + "\r\n";
      for (int k = 0; k < 12; ++k) s += (op == 1 ? "50.0\n" : "1\n");
      PutText("fuzz_scpi", "p" + std::to_string(p) + "_op" + std::to_string(op), s);
    }
  }
  PutText("fuzz_scpi", "wrong_idn", std::string("\x01\x00\x05", 3) + "Keysight,AC6800\n");
  // found by the fuzzer: a NUL in the *IDN? reply cut the error message short
  PutText("fuzz_scpi", "regress_idn_nul", std::string("\x01\x00\x05", 3) + std::string("Chroma ATE,618\0 61845\n", 22));
  PutText("fuzz_scpi", "bad_sync", std::string("\x02\x02\x07", 3) + idn[2] + "\n0\n1\n1\n1\n1\n1\n1\n");
}

void Units() {
  const std::vector<std::pair<int, std::string>> u{
      {0, "10%"},  {0, "0.1pu"}, {0, "23V"},  {1, "3cyc"},   {1, "500ms"}, {1, "2 s"},    {2, "-30deg"},
      {3, "49.5Hz"}, {4, "now"}, {4, "+20ms"}, {5, "1.5kW"}, {6, "-300var"}, {7, "1e3 V"}, {1, "1.5cycles"},
      {4, "+20msHz"}};  // the last one found by the fuzzer: the error dropped the "+"
  int k = 0;
  for (const auto& [sel, text] : u) PutText("fuzz_units", "u" + std::to_string(k++), std::string(1, static_cast<char>(sel)) + text);
}

}  // namespace

// fuzz_split_frames's frame format: [selector = index of the id][flags: bit 0 FD, bit 1 right length,
// bits 2-7 sample advance][data].
void AppendSplit(Bytes* out, const svoc::board::core::SplitFrame& f) {
  constexpr std::array<std::uint32_t, 13> kSplitIds{0x140, 0x141, 0x142, 0x143, 0x144, 0x148, 0x150,
                                                    0x151, 0x152, 0x153, 0x154, 0x155, 0x158};
  std::uint8_t sel = 0;
  for (std::size_t k = 0; k < kSplitIds.size(); ++k)
    if (kSplitIds[k] == f.id) sel = static_cast<std::uint8_t>(k);
  out->push_back(sel);
  out->push_back(static_cast<std::uint8_t>((f.fd ? 1 : 0) | 2 | (7 << 2)));
  out->insert(out->end(), f.data, f.data + f.len);
}

void Split() {
  namespace c = svoc::board::core;
  for (c::SplitVariant v : {c::SplitVariant::kClassic, c::SplitVariant::kFd}) {
    c::SplitEncoder e;
    c::SplitFrame f[c::kSplitMeasFrames];
    Bytes b;
    for (std::uint32_t k = 0; k < 3; ++k) {
      c::SplitReference r;
      r.valid_from = 60040 + 7 * k;
      r.omega_rad_s = 314.16f;
      for (auto& p : r.ph) p = {70.7f, -10.0f, 5.0f, 1.0f, 0.2f};
      r.gate_enable = true;
      for (int j = 0, n = e.EncodeReference(r, 0.25f, v, f); j < n; ++j) AppendSplit(&b, f[j]);
      c::SplitMeasurement m;
      m.k = 60033 + 7 * k;
      m.v_dc_v = 200.0f;
      for (int x = 0; x < 3; ++x) {
        m.v_pcc[x] = {70.0f, -1.0f};
        m.v_grid[x] = {70.0f, -1.0f};
        m.i_inv[x] = {7.0f, 0.5f};
      }
      for (int j = 0, n = e.EncodeMeasurement(m, v, f); j < n; ++j) AppendSplit(&b, f[j]);
    }
    Put("fuzz_split_frames", v == c::SplitVariant::kFd ? "fd_x3" : "classic_x3", b);
  }
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seedgen <corpus dir>\n");
    return 2;
  }
  g_root = argv[1];
  Can();
  Split();
  Serial();
  Lcm();
  Copies(SVOC_SOURCE_DIR);
  Scpi();
  Units();
  std::printf("seeds written to %s\n", argv[1]);
  return 0;
}
