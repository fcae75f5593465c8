// The one way an authenticated command is taken off a bus (docs/HIL.md "Security"), used by
// svoc-rt for SVOC_SETPOINT and SVOC_RESET and by svoc-plant for SVOC_GRID_EVENT:
//   1. the raw bytes are authenticated (verifier null: require_auth = false, unchecked) and decoded;
//   2. not authentic: `reject(seq, error)` is called (the caller acks with reset/setpoint/grid-event
//      ack error = security::AckError(reason); seq echoed only so the sender can match it), the
//      rejection is logged (rate limited), and nothing else happens;
//   3. authentic but undecodable: counted in `*decode_errors`, nothing else;
//   4. otherwise `accept(msg)`.
// NOT real-time safe (decodes, logs); service / LCM threads only.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>

#include "rt_app/security/auth.hpp"

namespace svoc::app {

struct VerifiedOrigin {
  const char* who;          // "svoc-rt"
  const char* what;         // "setpoint"
  const char* consequence;  // "nothing applied"
};

template <class Msg, class Counter, class Reject, class Accept>
void HandleVerified(security::Verifier* verifier, security::RateLimitedLog& log, const VerifiedOrigin& origin,
                    std::string_view channel, const std::uint8_t* data, std::size_t size, Counter* decode_errors,
                    Reject&& reject, Accept&& accept) {
  Msg msg{};
  const bool decoded = msg.decode(data, 0, static_cast<int>(size)) >= 0;
  if (verifier) {
    const security::Reason r = verifier->CheckAs<Msg>(channel, data, size, security::UtimeNow());
    if (r != security::Reason::kOk) {
      const std::int64_t seq = decoded ? msg.seq : -1;
      reject(seq, security::AckError(r));
      log.Print(security::DescribeRejection(origin.who, origin.what, decoded, std::string(channel), r, data, size, seq,
                                            origin.consequence));
      return;
    }
  }
  if (!decoded) {
    ++*decode_errors;
    return;
  }
  accept(msg);
}

}  // namespace svoc::app
