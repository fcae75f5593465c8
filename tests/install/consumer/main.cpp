// Links the installed controller core and board codecs: controller names, setpoint validation (rating
// per phase S_rated / 3) and a CAN FD command frame encoded and decoded. Exit 0 only if all agree.
#include <cmath>
#include <cstdio>
#include <string_view>

#include "io_drivers/board/can_codec.hpp"
#include "rt_app/control/controller.hpp"
#include "rt_app/control/setpoints.hpp"

int main() {
  using namespace svoc;
  int failures = 0;
  auto expect = [&](bool ok, const char* what) {
    if (!ok) {
      std::fprintf(stderr, "consumer: FAILED: %s\n", what);
      ++failures;
    }
  };
  control::ControllerKind k{};
  expect(control::ParseControllerKind("baseline", &k) && k == control::ControllerKind::kBaseline, "parse \"baseline\"");
  expect(std::string_view(control::ControllerKindName(control::ControllerKind::kSvoc)) == "svoc", "name of kSvoc");
  // 1500 VA rated: 500 VA per phase. 600 W total is 200 W per phase (inside); 1800 W is 600 W (outside).
  expect(control::ValidateSetpoint(control::PowerSetpoint::Total(600.0, 0.0), 1500.0).ok(), "600 W accepted");
  const control::SetpointCheck over = control::ValidateSetpoint(control::PowerSetpoint::Total(1800.0, 0.0), 1500.0);
  expect(over.error == control::SetpointError::kOverRating, "1800 W refused as over the rating");
  expect(!control::ValidateSetpoint(control::PowerSetpoint::Total(std::nan(""), 0.0), 1500.0).ok(), "NaN refused");

  board::CommandPayload cmd;
  cmd.sample = 123456;
  cmd.ref = {10.0, -20.0, 30.0};
  cmd.gate_enable = true;
  board::CanEncoder enc;
  board::CanFrame frame;
  enc.EncodeCommand(cmd, board::Variant::kFd, &frame);
  board::CanDecoder dec;
  board::Decoded d;
  expect(dec.Decode(frame, &d) == board::DecodeResult::kOk, "FD command decodes");
  expect(d.kind == board::MsgKind::kCommand && d.cmd.sample == 123456 && d.cmd.gate_enable, "command fields");
  for (int x = 0; x < 3; ++x) {
    expect(std::abs(d.cmd.ref[x] - cmd.ref[x]) <= board::scale::kVoltageV, "reference within one step of the codec");
  }
  if (failures == 0) std::printf("consumer: ok\n");
  return failures == 0 ? 0 : 1;
}
