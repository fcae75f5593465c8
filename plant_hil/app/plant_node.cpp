#include "plant_node.hpp"

#include <poll.h>
#include <pthread.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/measurement_t.hpp>
#include <svoc_lcm/status_t.hpp>

#include "grid_event_msg.hpp"
#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "runtime/cyclic_runner.hpp"
#include "runtime/process_setup.hpp"
#include "security/auth.hpp"
#include "sim/scenario_player.hpp"

namespace svoc::plant_app {
namespace ch = io::lcm_channels;

namespace {

// Receives commands and grid events (LCM thread = the plant's only thread).
struct Handlers {
  lcm::LCM* lcm = nullptr;
  std::uint64_t waiting_for = 0;  // the sample whose command we wait for
  bool have_cmd = false;          // lock-step: a command for waiting_for arrived
  io::Command cmd{};              // newest command (wall clock: any sample)
  bool any_cmd = false;
  double ts_s = 50e-6;
  sim::Scenario* lcm_events = nullptr;
  std::uint64_t next_free_sample = 0;  // LCM events apply at >= this sample
  PlantSummary* sum = nullptr;
  bool quiet = false;
  security::Verifier* verifier = nullptr;  // null: require_auth = false
  security::RateLimitedLog auth_log;

  void OnCommand(const lcm::ReceiveBuffer* rb, const std::string&) {
    svoc_lcm::command_t m{};
    io::Command c;
    if (m.decode(rb->data, 0, rb->data_size) < 0 || !io::FromLcm(m, &c)) {
      ++sum->decode_errors;
      return;
    }
    cmd = c;
    any_cmd = true;
    if (c.sample == waiting_for) {
      have_cmd = true;
    } else {
      ++sum->stale_commands;  // answer to an older (retransmitted) measurement
    }
  }

  void OnGridEvent(const lcm::ReceiveBuffer* rb, const std::string& channel) {
    svoc_lcm::grid_event_t e{};
    svoc_lcm::grid_event_ack_t ack{};
    ack.utime = io::UtimeNow();
    const bool decoded = e.decode(rb->data, 0, rb->data_size) >= 0;
    // Authenticate the raw bytes before anything of the message is used.
    if (verifier) {
      const auto* data = static_cast<const std::uint8_t*>(rb->data);
      const auto size = static_cast<std::size_t>(rb->data_size);
      const security::Reason r = verifier->Check(channel, data, size, security::UtimeNow());
      if (r != security::Reason::kOk) {
        ack.seq = decoded ? e.seq : -1;
        ack.accepted = false;
        ack.sample = -1;
        ack.error = security::AckError(r);
        sum->auth = verifier->counts();
        lcm->publish(ch::kGridEventAck, &ack);
        auth_log.Print(security::DescribeRejection("svoc-plant", "grid event", decoded, channel, r, data, size, ack.seq, "nothing applied"));
        return;
      }
      sum->auth = verifier->counts();
    }
    if (!decoded) {
      ++sum->decode_errors;
      return;
    }
    ack.seq = e.seq;
    const GridEventCheck chk = ApplyGridEvent(e, ts_s, next_free_sample, lcm_events, sum, &ack);
    if (!quiet) {
      if (chk.ok()) {
        std::fprintf(stderr, "svoc-plant: grid event seq %lld accepted for sample %llu\n",
                     static_cast<long long>(e.seq), static_cast<unsigned long long>(ack.sample));
      } else {
        std::fprintf(stderr, "svoc-plant: grid event seq %lld rejected: %s\n", static_cast<long long>(e.seq),
                     chk.Describe().c_str());
      }
    }
    lcm->publish(ch::kGridEventAck, &ack);
  }
};

}  // namespace

PlantSummary RunPlantNode(const sim::Scenario& sc, const plant::PlantParams& pp, const PlantNodeOptions& o,
                          const std::atomic<bool>* stop) {
  PlantSummary sum;
  rt::RtSetupOptions so;
  so.lock_memory = o.fifo_priority > 0;
  so.fifo_priority = o.fifo_priority;
  so.cpus = o.cpus;
  sum.degraded = rt::SetupProcess(so, "svoc-plant").degraded | rt::SetupThread(so, "svoc-plant").degraded;

  sim::ScenarioPlant plant(sc, pp, o.solver, o.preroll_s);
  sim::Scenario lcm_sc;  // grid events received over LCM
  sim::GridEventPlayer lcm_player(lcm_sc);
  const double ts = plant.ts_s();
  const std::uint64_t n = o.steps ? o.steps : static_cast<std::uint64_t>(std::llround(sc.duration_s / ts));

  lcm::LCM bus(o.control_url);
  if (!bus.good()) {
    sum.error = "LCM: cannot open " + o.control_url + " (no multicast route? run under scripts/netns.sh)";
    return sum;
  }
  std::unique_ptr<lcm::LCM> ops;
  if (!o.ops_url.empty()) {
    ops = std::make_unique<lcm::LCM>(o.ops_url);
    if (!ops->good()) {
      sum.error = "LCM: cannot open the ops bus " + o.ops_url;
      return sum;
    }
  }
  std::unique_ptr<security::Verifier> verifier;
  if (o.auth.key) {
    verifier = std::make_unique<security::Verifier>(o.auth.key, o.auth.replay_window_s);
  } else if (o.auth.require_auth && security::IsNetworkUrl(o.control_url)) {
    sum.error = "[security] require_auth = true but no key is loaded (key file " + o.auth.key_file +
                "): create one with `svoc-fault keygen`, or give --key-file / $SVOC_KEY_FILE";
    return sum;
  }
  Handlers h;
  h.verifier = verifier.get();
  h.lcm = &bus;
  h.ts_s = ts;
  h.lcm_events = &lcm_sc;
  h.sum = &sum;
  h.quiet = o.quiet;
  bus.subscribe(ch::kCommand, &Handlers::OnCommand, &h);
  bus.subscribe(ch::kGridEvent, &Handlers::OnGridEvent, &h);

  std::int64_t meas_seq = 0, status_seq = 0;
  svoc_lcm::measurement_t mm{};
  io::Measurement meas;
  auto publish_meas = [&](const plant::PlantMeasurements& pm) {
    meas.sample = pm.sample;
    meas.t_s = pm.t_s;
    meas.i_inv_a = pm.i_inv_a;
    meas.v_pcc_v = pm.v_pcc_v;
    meas.v_grid_v = pm.v_grid_v;
    meas.v_dc_v = pm.v_dc_v;
    io::ToLcm(meas, meas_seq++, &mm);
    bus.publish(ch::kMeasurement, &mm);
  };
  auto status = [&](std::int8_t state) {
    if (!ops) return;
    svoc_lcm::status_t st{};
    st.utime = io::UtimeNow();
    st.seq = status_seq++;
    st.role = 2;
    st.state = state;
    st.degraded = static_cast<std::int32_t>(sum.degraded);
    st.clock = o.lockstep ? 0 : 1;
    st.sample = static_cast<std::int64_t>(plant.sample());
    st.t_s = static_cast<double>(plant.sample()) * ts;
    st.cycles = static_cast<std::int64_t>(sum.steps);
    st.rx = static_cast<std::int64_t>(sum.steps);
    st.tx = meas_seq;
    st.duplicates = static_cast<std::int64_t>(sum.retransmits);
    st.decode_errors = static_cast<std::int64_t>(sum.decode_errors);
    st.grid_events_applied = static_cast<std::int64_t>(sum.grid_events_applied);
    st.grid_events_rejected = static_cast<std::int64_t>(sum.grid_events_rejected);
    st.auth_rejected_unauthenticated = static_cast<std::int64_t>(sum.auth.unauthenticated);
    st.auth_rejected_bad_mac = static_cast<std::int64_t>(sum.auth.bad_mac);
    st.auth_rejected_replayed = static_cast<std::int64_t>(sum.auth.replayed);
    st.auth_rejected_stale = static_cast<std::int64_t>(sum.auth.stale);
    const rt::MemoryUse mu = rt::ReadMemoryUse();
    st.rss_kb = mu.rss_kb;
    st.rss_peak_kb = mu.rss_peak_kb;
    ops->publish(ch::kStatusPlant, &st);
  };
  auto measure = [&]() {
    const double t = static_cast<double>(plant.sample()) * ts;
    lcm_player.Apply(t, plant.plant().grid());
    return plant.Measure();
  };
  auto stopped = [&] { return stop && stop->load(); };

  const auto wall0 = std::chrono::steady_clock::now();
  std::int64_t next_status_ns = rt::MonotonicNs();
  status(1);
  if (o.lockstep) {
    const std::int64_t give_up_ns = static_cast<std::int64_t>(o.give_up_s * 1e9);
    while (plant.sample() < n && !stopped()) {
      const std::uint64_t k = plant.sample();
      h.waiting_for = k;
      h.have_cmd = false;
      h.next_free_sample = k + 1;
      publish_meas(measure());
      std::int64_t waited_since = rt::MonotonicNs();
      std::int64_t resend_at = waited_since + o.retransmit_ms * 1'000'000;
      while (!h.have_cmd && !stopped()) {
        const std::int64_t now = rt::MonotonicNs();
        if (now >= resend_at) {
          if (now - waited_since > give_up_ns) {
            sum.error = "svoc-rt did not answer sample " + std::to_string(k) + " for " + std::to_string(o.give_up_s) + " s";
            status(4);
            return sum;
          }
          ++sum.retransmits;
          publish_meas(measure());  // same sample again (no events are due twice)
          resend_at = now + o.retransmit_ms * 1'000'000;
        }
        const int ms = static_cast<int>(std::max<std::int64_t>(1, (resend_at - now) / 1'000'000));
        bus.handleTimeout(ms);
      }
      if (!h.have_cmd) break;
      const plant::StepStatus st = plant.Step({h.cmd.v_inv_ref_v, h.cmd.gates_enabled});
      if (st != plant::StepStatus::kOk) {
        sum.error = "t=" + std::to_string(static_cast<double>(k) * ts) + " s: plant step failed: " + plant::ToString(st);
        status(4);
        return sum;
      }
      ++sum.steps;
      if ((sum.steps & 255) == 0) {
        const std::int64_t now = rt::MonotonicNs();
        if (now >= next_status_ns) {
          status(1);
          next_status_ns = now + 100'000'000;
        }
      }
    }
  } else {
    pollfd fd{bus.getFileno(), POLLIN, 0};
    bool cmd_stale = false;
    std::int64_t deadline = rt::MonotonicNs();
    publish_meas(measure());
    while (plant.sample() < n && !stopped()) {
      deadline += o.period_ns;
      timespec tsd{static_cast<time_t>(deadline / 1'000'000'000), static_cast<long>(deadline % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &tsd, nullptr);
      h.next_free_sample = plant.sample() + 1;
      while (::poll(&fd, 1, 0) > 0) bus.handle();
      // Command watchdog, as on the gate-driver board: the command answering measurement k is due
      // before step k; after cmd_miss_limit samples without one the gates are off (not latched: the
      // next fresh command, from a restarted svoc-rt that synchronises with its gates off, re-enables
      // them) and measurement_t.board_status says CMD_TIMEOUT.
      const std::uint64_t k_now = plant.sample();
      const bool stale = !h.any_cmd || k_now >= h.cmd.sample + static_cast<std::uint64_t>(o.cmd_miss_limit);
      if (stale && h.any_cmd) {
        if (!cmd_stale) ++sum.cmd_timeouts;
        ++sum.cmd_timeout_samples;
      }
      cmd_stale = stale && h.any_cmd;
      meas.board_status = cmd_stale ? board::status::kTripCmdTimeout : 0u;
      const plant::PlantInputs in = !stale ? plant::PlantInputs{h.cmd.v_inv_ref_v, h.cmd.gates_enabled}
                                           : plant::PlantInputs{{0.0, 0.0, 0.0}, false};
      if (plant.Step(in) != plant::StepStatus::kOk) {
        sum.error = "plant step failed";
        status(4);
        return sum;
      }
      ++sum.steps;
      publish_meas(measure());
      const std::int64_t now = rt::MonotonicNs();
      if (now >= next_status_ns) {
        status(1);
        next_status_ns = now + 100'000'000;
      }
    }
  }
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  sum.ok = plant.sample() >= n;
  if (!sum.ok && sum.error.empty()) sum.error = "stopped at sample " + std::to_string(plant.sample());
  for (int i = 0; i < 3; ++i) status(sum.ok ? 3 : 4);  // end of run (repeated: udp)
  return sum;
}

}  // namespace svoc::plant_app
