// Sends a deterministic sequence of board-protocol frames on a CAN interface (both variants, every
// frame type) for the candump + cantools interoperability test (decode_candump.py recomputes the
// same values).   svoc_can_demo_sender IFACE EXCHANGES
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/can/can_socket.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s IFACE EXCHANGES\n", argv[0]);
    return 2;
  }
  using namespace svoc;
  io::CanSocketConfig c;
  c.ifname = argv[1];
  c.fd = true;
  io::CanSocket s;
  std::string err;
  if (!s.Open(c, &err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  board::CanEncoder enc;
  const int n = std::atoi(argv[2]);
  std::array<board::CanFrame, 4> f{};
  int sent = 0;
  auto send = [&](const board::CanFrame& fr) { sent += s.Send(fr) ? 1 : 0; };
  for (int k = 0; k < n; ++k) {
    board::MeasPayload m;
    m.sample = static_cast<std::uint32_t>(1000 + k);
    for (int p = 0; p < 3; ++p) {
      m.i_inv_a[static_cast<std::size_t>(p)] = 0.5 * k - 3.0 * p;  // multiples of 0.5 A: exact
      m.v_pcc_v[static_cast<std::size_t>(p)] = 10.25 * p - k;
      m.v_grid_v[static_cast<std::size_t>(p)] = -20.5 + 1.5 * k + p;
    }
    m.v_dc_v = 200.0 + k;
    m.status = static_cast<std::uint16_t>(board::status::kGatesEnabled | (k % 2 ? board::status::kTripOcB : 0));
    for (board::Variant v : {board::Variant::kClassic, board::Variant::kFd}) {
      const int nf = enc.EncodeMeasurement(m, v, f.data());
      for (int j = 0; j < nf; ++j) send(f[static_cast<std::size_t>(j)]);
      board::CommandPayload cmd;
      cmd.sample = m.sample;
      cmd.ref = {1.5 * k, -2.25 * k, 50.0};
      cmd.gate_enable = k % 3 != 0;
      enc.EncodeCommand(cmd, v, f.data());
      send(f[0]);
      cmd.mode = board::RefMode::kModulation;
      cmd.ref = {0.01 * k, -0.5, 0.25};
      enc.EncodeCommand(cmd, v, f.data());
      send(f[0]);
    }
    board::HeartbeatPayload hb{board::NodeState::kRunning, board::kProtocolVersion, static_cast<std::uint32_t>(10 * k), 0};
    enc.EncodeHeartbeat(hb, false, f.data());
    send(f[0]);
    enc.EncodeHeartbeat(hb, true, f.data());
    send(f[0]);
  }
  board::FaultPayload fp{board::FaultCode::kHbTimeout, board::status::kTripHbTimeout | board::status::kTripLatched, 4242};
  enc.EncodeFault(fp, f.data());
  send(f[0]);
  std::printf("sent %d frames\n", sent);
  return sent == n * 11 + 1 ? 0 : 1;  // per exchange: 4 + 1 measurement, 4 commands, 2 heartbeats
}
