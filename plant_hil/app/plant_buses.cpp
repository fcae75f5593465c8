#include "plant_hil/app/plant_buses.hpp"

#include <poll.h>

#include <cstdio>

#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "io_drivers/lcm/lcm_url.hpp"
#include "plant_hil/app/grid_event_msg.hpp"
#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/security/verified_message.hpp"

namespace svoc::plant_app {
namespace ch = io::lcm_channels;

CommandLatency Percentiles(const rt::LatencyHistogram& h) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1e3; };
  return {h.count(), us(h.PercentileNs(0.5)), us(h.PercentileNs(0.99)), us(h.PercentileNs(0.999)), us(h.max_ns())};
}

bool PlantBuses::Open(const std::vector<std::string>& own_channels, std::string* error) {
  io::LcmUrl control, ops;
  std::string why;
  if (!io::ParseLcmUrl(o_.control_url, &control, &why) || !control.network()) {
    *error = "control bus \"" + o_.control_url + "\": " + (why.empty() ? "must be a udpm:// bus" : why);
    return false;
  }
  bus_ = std::make_unique<lcm::LCM>(control.text);
  bus_rx_ = std::make_unique<io::UdpmReceiver>(control);
  meas_tx_ = std::make_unique<io::UdpmSender>(control);
  if (!bus_->good() || !bus_rx_->Open(&why) || !meas_tx_->Open(&why)) {
    *error = "LCM: cannot open " + control.text + " (no multicast route? run under scripts/netns.sh) " + why;
    return false;
  }
  if (!own_channels.empty() && !bus_rx_->DropInKernel(own_channels, &why)) {
    *error = why;
    return false;
  }
  if (!o_.ops_url.empty()) {
    if (!io::ParseLcmUrl(o_.ops_url, &ops, &why)) {
      *error = "ops bus \"" + o_.ops_url + "\": " + why;
      return false;
    }
    ops_ = std::make_unique<lcm::LCM>(ops.text);
    if (!ops_->good()) {
      *error = "LCM: cannot open the ops bus " + ops.text;
      return false;
    }
    if (ops.network()) {
      ops_rx_ = std::make_unique<io::UdpmReceiver>(ops);
      if (!ops_rx_->Open(&why)) {
        *error = why;
        return false;
      }
    }
  }
  if (o_.auth.key) {
    verifier_ = std::make_unique<security::Verifier>(o_.auth.key, o_.auth.replay_window_s, security::UtimeNow());
    signer_ = std::make_unique<security::Signer>(o_.auth.key);
  } else if (o_.auth.require_auth) {
    *error = "[security] require_auth = true but no key is loaded (key file " + o_.auth.key_file +
             "): create one with `svoc-fault keygen`, or give --key-file / $SVOC_KEY_FILE";
    return false;
  }
  return true;
}

std::uint64_t PlantBuses::fragments_dropped() const {
  return bus_rx_->stats().fragments_dropped + (ops_rx_ ? ops_rx_->stats().fragments_dropped : 0);
}

void PlantBuses::Pump(int timeout_ms) {
  pollfd fds[2] = {{bus_rx_->fd(), POLLIN, 0}, {ops_rx_ ? ops_rx_->fd() : -1, POLLIN, 0}};
  if (::poll(fds, 2, timeout_ms) <= 0) return;
  if (fds[0].revents & POLLIN) bus_rx_->Poll();
  if (fds[1].revents & POLLIN) ops_rx_->Poll();
}

void PlantBuses::PublishAck(const svoc_lcm::grid_event_ack_t& ack) { bus_->publish(ch::kGridEventAck, &ack); }

void PlantBuses::OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel, double ts_s,
                             std::uint64_t next_free_sample, sim::Scenario* lcm_sc, PlantSummary* sum,
                             const BreakerHandler& on_breaker) {
  svoc_lcm::grid_event_ack_t ack{};
  ack.utime = io::UtimeNow();
  app::HandleVerified<svoc_lcm::grid_event_t>(
      verifier_.get(), auth_log_, {"svoc-plant", "grid event", "nothing applied"}, channel, data, size,
      &sum->decode_errors,
      [&](std::int64_t seq, std::int8_t error) {
        ack.seq = seq;
        ack.accepted = false;
        ack.sample = -1;
        ack.error = error;
        PublishAck(ack);
      },
      [&](const svoc_lcm::grid_event_t& e) {
        ack.seq = e.seq;
        if (e.breaker != svoc_lcm::grid_event_t::BREAKER_NONE) {
          on_breaker(e, ack);
          return;
        }
        const GridEventCheck chk = ApplyGridEvent(e, ts_s, next_free_sample, lcm_sc, sum, &ack);
        if (!o_.quiet) {
          if (chk.ok()) {
            std::fprintf(stderr, "svoc-plant: grid event seq %lld accepted for sample %llu\n", static_cast<long long>(e.seq),
                         static_cast<unsigned long long>(ack.sample));
          } else {
            std::fprintf(stderr, "svoc-plant: grid event seq %lld rejected: %s\n", static_cast<long long>(e.seq),
                         chk.Describe().c_str());
          }
        }
        PublishAck(ack);
      });
}

app::PeerStatus PlantBuses::JudgeRtStatus(security::Verifier* verifier, const std::uint8_t* data, std::size_t size,
                                          std::string_view channel, PlantSummary* sum) {
  const app::PeerStatus p = app::JudgePeerStatus(verifier, channel, data, size);
  if (p.Trusted()) return p;
  if (!p.decoded) ++sum->decode_errors;
  if (p.auth != security::Reason::kOk) {
    auth_log_.Print(security::DescribeRejection("svoc-plant", "status", p.decoded, std::string(channel), p.auth, data, size,
                                                p.decoded ? p.st.seq : -1, "ignored"));
  }
  return p;
}

svoc_lcm::status_t PlantBuses::Status(const PlantSummary& sum, std::int8_t state, std::uint64_t sample, double ts_s) {
  svoc_lcm::status_t st{};
  st.utime = io::UtimeNow();
  st.seq = status_seq_++;
  st.role = svoc_lcm::status_t::ROLE_PLANT;
  st.state = state;
  st.degraded = static_cast<std::int32_t>(sum.degraded);
  st.clock = o_.lockstep ? svoc_lcm::status_t::CLOCK_LOCKSTEP : svoc_lcm::status_t::CLOCK_WALLCLOCK;
  st.sample = static_cast<std::int64_t>(sample);
  st.t_s = static_cast<double>(sample) * ts_s;
  st.cycles = static_cast<std::int64_t>(sum.steps);
  st.rx = static_cast<std::int64_t>(sum.steps);
  st.duplicates = static_cast<std::int64_t>(sum.retransmits);
  st.decode_errors = static_cast<std::int64_t>(sum.decode_errors);
  st.grid_events_applied = static_cast<std::int64_t>(sum.grid_events_applied);
  st.grid_events_rejected = static_cast<std::int64_t>(sum.grid_events_rejected);
  st.auth_rejected_unauthenticated = static_cast<std::int64_t>(sum.auth.unauthenticated);
  st.auth_rejected_bad_mac = static_cast<std::int64_t>(sum.auth.bad_mac);
  st.auth_rejected_replayed = static_cast<std::int64_t>(sum.auth.replayed);
  st.auth_rejected_stale = static_cast<std::int64_t>(sum.auth.stale);
  st.lcm_fragments_dropped = static_cast<std::int64_t>(fragments_dropped());
  st.stop_cause = static_cast<std::int8_t>(sum.stop);
  st.stop_signal = sum.stop_signal;
  const rt::MemoryUse mu = rt::ReadMemoryUse();
  st.rss_kb = mu.rss_kb;
  st.rss_peak_kb = mu.rss_peak_kb;
  return st;
}

void PlantBuses::PublishStatus(svoc_lcm::status_t* st) {
  if (!ops_) return;
  if (signer_) signer_->Sign(ch::kStatusPlant, st);
  ops_->publish(ch::kStatusPlant, st);
}

}  // namespace svoc::plant_app
