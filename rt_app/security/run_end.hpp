// How svoc-rt and svoc-plant end a run and tell each other (docs/HIL.md "Ending a run").
//
// Each process says why its run ended (stdout: "<who>: run ended: <why>"; status_t.stop_cause /
// stop_signal in its last status, state 3 finished / 4 failed, sent 3 times). Each also ends its own
// run when the PEER announces the end of its run, within ~100 ms instead of waiting for a timeout:
// but only on an announcement it can trust. status_t is unauthenticated LCM like anything else on the
// bus, so it is signed like the commands (security/auth.hpp) and an end is accepted only from a
// status that verifies with the bench key (require_auth = false: unchecked, as for the commands),
// comes from the peer's role, and is fresh (replay window, not from before this process started).
// Anything else is rejected, counted (status_t.auth_rejected_*) and changes nothing.
// NOT real-time safe (allocates); service / LCM threads only.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include <svoc_lcm/status_t.hpp>

#include "rt_app/security/auth.hpp"

namespace svoc::app {

// status_t.stop_cause.
enum class StopCause : std::int8_t {
  kNone = 0,        // still running
  kEnd = 1,         // the scenario's end / --steps reached
  kPeer = 2,        // the peer announced the end of its run
  kSignal = 3,      // SIGINT / SIGTERM / SIGHUP
  kPeerSilent = 4,  // the peer went silent (lock-step stalls / give-up time)
  kFailed = 5,      // this process failed (plant step, refused to drive hardware)
};

inline const char* StopCauseName(StopCause c) {
  switch (c) {
    case StopCause::kNone: return "still running";
    case StopCause::kEnd: return "the scenario's end";
    case StopCause::kPeer: return "the peer announced the end of its run";
    case StopCause::kSignal: return "a signal";
    case StopCause::kPeerSilent: return "the peer went silent";
    case StopCause::kFailed: return "a failure";
  }
  return "?";
}

// "SIGTERM" etc.
inline std::string SignalName(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

inline const char* StateName(std::int8_t state) {
  switch (state) {
    case 3: return "finished";
    case 4: return "failed";
    default: return "running";
  }
}

// A peer's status_t as received (raw bytes), judged.
struct PeerStatus {
  bool decoded = false;
  security::Reason auth = security::Reason::kOk;  // kOk also when unchecked (no verifier)
  svoc_lcm::status_t st{};
  bool Trusted() const { return decoded && auth == security::Reason::kOk; }
  // The peer announced the end of its run (a trusted status of `role` with state finished / failed).
  bool Ended(std::int8_t role) const { return Trusted() && st.role == role && (st.state == svoc_lcm::status_t::STATE_FINISHED || st.state == svoc_lcm::status_t::STATE_FAILED); }
  // "svoc-plant announced the end of its run (finished at sample 20000: the scenario's end)".
  std::string Describe(const char* peer) const {
    std::string s = std::string(peer) + " announced the end of its run (" + StateName(st.state) + " at sample " +
                    std::to_string(st.sample);
    const auto cause = static_cast<StopCause>(st.stop_cause);
    if (cause != StopCause::kNone) {
      s += std::string(": ") + StopCauseName(cause);
      if (cause == StopCause::kSignal) s += " " + SignalName(st.stop_signal);
    }
    return s + ")";
  }
};

// Authenticate (verifier null: unchecked), then decode.
// A microgrid run with N >= 2, each inverter's channels with their own key: before the run's first
// sample, this many of the peer's statuses failing the key (bad mac / unsigned) with none verified
// mean the peer holds another key for that inverter, and the run is refused at once, naming it
// (svoc-plant on SVOC_STATUS_RT_k, svoc-rt on SVOC_STATUS_PLANT_k). A forged status among verified
// ones, or after the first sample, is only logged, as always.
inline constexpr int kKeyMismatchStatuses = 3;

inline PeerStatus JudgePeerStatus(security::Verifier* verifier, std::string_view channel, const std::uint8_t* data,
                                  std::size_t len) {
  PeerStatus p;
  if (verifier) p.auth = verifier->CheckAs<svoc_lcm::status_t>(channel, data, len, security::UtimeNow());
  p.decoded = p.st.decode(data, 0, static_cast<int>(len)) >= 0;
  return p;
}

}  // namespace svoc::app
