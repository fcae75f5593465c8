// Fuzzes svoc-rt's SVOC_SETPOINT handler path (rt_app/app/rt_node.cpp): setpoint_t::decode (lcm-cpp's
// typed subscription decodes before the handler), app::SetpointFromLcm, Controller::SetSetpoint on
// each controller kind (built from config/svoc.toml). Input: a sequence of messages (ForEachChunk).
// Invariants: the LCM codec round trip; the PowerSetpoint is the message's values bit for bit;
// SetSetpoint agrees with an independent check (finite, sqrt(P^2+Q^2) <= S_rated/3 per phase, first
// offender reported); a rejected setpoint leaves the controller's target unchanged, counts exactly one
// rejection, and its Describe() text names the field (P*_x / Q*_x or the phase); an accepted one
// becomes the target exactly.
#include <array>
#include <memory>
#include <string>

#include <svoc_lcm/setpoint_t.hpp>

#include "rt_app/app/setpoint_msg.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/control/controller.hpp"
#include "tests/fuzz/lcm_fuzz.hpp"

using namespace svoc;

namespace {

struct Ctrls {
  control::ControllerParams p;
  std::array<std::unique_ptr<control::Controller>, 3> c;
};

Ctrls& Get() {
  static Ctrls* k = [] {
    auto* s = new Ctrls;
    s->p = config::LoadControllerParamsFromFile(SVOC_SOURCE_DIR "/config/svoc.toml");
    s->c[0] = control::MakeController(control::ControllerKind::kSvoc, s->p);
    s->c[1] = control::MakeController(control::ControllerKind::kSvocNoEstimator, s->p);
    s->c[2] = control::MakeController(control::ControllerKind::kBaseline, s->p);
    return s;
  }();
  return *k;
}

bool SameBits(const PowerSetpoint& a, const PowerSetpoint& b) {
  return std::memcmp(a.p_w.data(), b.p_w.data(), sizeof a.p_w) == 0 &&
         std::memcmp(a.q_var.data(), b.q_var.data(), sizeof a.q_var) == 0;
}

// The rule of setpoints.hpp, written again: the first non-finite value (phase order, P before Q),
// else the first phase over the rating.
control::SetpointCheck Oracle(const PowerSetpoint& sp, double s_rated) {
  const double lim = s_rated / 3.0;
  for (int x = 0; x < 3; ++x) {
    if (!std::isfinite(sp.p_w[x])) return {control::SetpointError::kNotFinite, x, false, sp.p_w[x], lim};
    if (!std::isfinite(sp.q_var[x])) return {control::SetpointError::kNotFinite, x, true, sp.q_var[x], lim};
  }
  for (int x = 0; x < 3; ++x) {
    const long double s2 = static_cast<long double>(sp.p_w[x]) * sp.p_w[x] + static_cast<long double>(sp.q_var[x]) * sp.q_var[x];
    const long double l2 = static_cast<long double>(lim) * lim;
    // Away from the boundary the verdict must match; within 1e-9 relative of it either is fine.
    if (s2 > l2 * (1 + 1e-9L)) return {control::SetpointError::kOverRating, x, false, 0.0, lim};
    if (s2 > l2 * (1 - 1e-9L)) return {control::SetpointError::kOk, -2, false, 0.0, lim};  // -2: don't care
  }
  return {};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Ctrls& k = Get();
  svoc::fuzz::ForEachChunk(data, size, [&](const std::uint8_t* d, std::size_t n) {
    svoc_lcm::setpoint_t msg{};
    if (!svoc::fuzz::LcmDecodeChecked(d, n, &msg)) return;  // lcm-cpp drops it before the handler
    const PowerSetpoint sp = app::SetpointFromLcm(msg);
    for (int x = 0; x < 3; ++x) {
      FUZZ_CHECK(std::memcmp(&sp.p_w[x], &msg.p_w[x], sizeof(double)) == 0, "p_w[%d]", x);
      FUZZ_CHECK(std::memcmp(&sp.q_var[x], &msg.q_var[x], sizeof(double)) == 0, "q_var[%d]", x);
    }
    const control::SetpointCheck want = Oracle(sp, k.p.s_rated_va);
    for (auto& c : k.c) {
      const PowerSetpoint target = c->telemetry().setpoint_target;
      const std::uint64_t rejected = c->telemetry().rejected_setpoints;
      const control::SetpointCheck chk = c->SetSetpoint(sp);
      const control::Telemetry& t = c->telemetry();
      if (want.phase != -2) {
        FUZZ_CHECK(chk.error == want.error && (chk.ok() || chk.phase == want.phase),
                   "verdict %d phase %d, expected %d phase %d", static_cast<int>(chk.error), chk.phase,
                   static_cast<int>(want.error), want.phase);
      }
      if (chk.ok()) {
        FUZZ_CHECK(SameBits(t.setpoint_target, sp) && t.rejected_setpoints == rejected, "accepted but not the target");
        continue;
      }
      FUZZ_CHECK(SameBits(t.setpoint_target, target), "a rejected setpoint changed the target");
      FUZZ_CHECK(t.rejected_setpoints == rejected + 1, "rejection not counted once");
      FUZZ_CHECK(chk.phase >= 0 && chk.phase <= 2, "phase %d", chk.phase);
      const std::string msg_text = control::Describe(chk);
      const char ph = static_cast<char>('a' + chk.phase);
      const std::string field = chk.error == control::SetpointError::kNotFinite
                                    ? std::string(chk.is_q ? "Q*_" : "P*_") + ph
                                    : std::string("phase ") + ph;
      FUZZ_CHECK(msg_text.find(field) != std::string::npos, "\"%s\" does not name %s", msg_text.c_str(), field.c_str());
    }
  });
  return 0;
}
