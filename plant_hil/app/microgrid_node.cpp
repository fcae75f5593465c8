#include "plant_hil/app/microgrid_node.hpp"


#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/measurement_t.hpp>
#include <svoc_lcm/status_t.hpp>

#include "rt_app/config/config_reader.hpp"
#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"
#include "plant_hil/app/command_guard.hpp"
#include "plant_hil/app/grid_event_msg.hpp"
#include "plant_hil/app/lock_step.hpp"
#include "plant_hil/app/plant_buses.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"
#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/security/run_end.hpp"
#include "plant_hil/playback/microgrid_player.hpp"

namespace svoc::plant_app {
namespace ch = io::lcm_channels;

namespace {

// One inverter's side of the plant: its channels, its board's checks, its answer to this sample.
struct Port {
  int index = 1;  // 1..N
  ch::InverterChannels chan;
  CommandGuard guard{board::kTripCurrentA};
  bool have_cmd = false;
  io::Command cmd{};
  svoc_lcm::measurement_t msg{};  // this sample's measurement (re-sent unchanged on retransmission)
  std::int64_t meas_seq = 0;
  bool peer_ended = false;
  std::int64_t peer_sample = -1;
  std::string peer_why;
  // Inverter k's key: its status verified, the plant's status to it signed (null: unchecked).
  std::unique_ptr<security::Verifier> verifier;
  std::unique_ptr<security::Signer> signer;
  std::string key_file;
  bool trusted = false;          // a status verified with its key arrived
  int key_rejections = 0;        // statuses failing its key before one was verified
  security::Reason last_rejection = security::Reason::kOk;
  // Command latency: from this sample's measurement first sent to this inverter's first answer.
  std::int64_t sent_ns = 0;
  std::unique_ptr<rt::LatencyHistogram> latency = std::make_unique<rt::LatencyHistogram>();
  std::string Name() const { return "svoc-rt of inverter " + std::to_string(index) + " (" + chan.command + ")"; }
};

// A breaker operation received over LCM, applied (and answered) at its sample.
struct BreakerRequest {
  std::int64_t seq = 0;
  std::int8_t action = 0;
  std::uint64_t at = 0;
};

class MicrogridNode {
 public:
  MicrogridNode(const sim::Scenario& sc, const plant::PlantConfig& pc, const PlantNodeOptions& o)
      : o_(o), plant_(sc, pc, o.solver, o.preroll_s), lcm_player_(lcm_sc_), ts_(pc.params.ts_s), buses_(o) {
    n_ = o.steps ? o.steps : static_cast<std::uint64_t>(std::llround(sc.duration_s / ts_));
    const int n = static_cast<int>(sc.microgrid.inverters.size());
    ports_.resize(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      ports_[static_cast<std::size_t>(k)].index = k + 1;
      ports_[static_cast<std::size_t>(k)].chan = ch::ChannelsOf(k + 1, n);
    }
  }
  bool Open();
  void Run(const std::atomic<bool>* stop, const std::atomic<int>* signal);
  PlantSummary& summary() { return sum_; }

 private:
  void OnCommand(Port& p, const std::uint8_t* data, std::size_t size);
  void OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel);
  void OnRtStatus(Port& p, const std::uint8_t* data, std::size_t size, std::string_view channel);
  void ApplyBreakerRequests(std::uint64_t k);
  void AnswerOperatorReconnect(std::uint64_t k);
  void Pump(int timeout_ms) { buses_.Pump(timeout_ms); }
  void Measure();
  void Publish(Port& p);
  void PublishStatus(std::int8_t state);
  void End(app::StopCause cause, const std::string& why);
  // N >= 2 with a key: before sample 0, every inverter's svoc-rt proves its key with a verified status
  // (false: the run ended, refused or stopped).
  bool AwaitInverterKeys(const std::atomic<bool>* stop);
  security::AuthCounts AuthTotals() const;
  // While waiting for sample k's commands: "" or why the run ends now (and *cause).
  std::string Judge(std::uint64_t k, std::int64_t now, std::int64_t waited_since, app::StopCause* cause) const;
  bool AllAnswered() const {
    return std::all_of(ports_.begin(), ports_.end(), [](const Port& p) { return p.have_cmd; });
  }

  PlantNodeOptions o_;
  sim::MicrogridScenarioPlant plant_;
  sim::Scenario lcm_sc_;
  sim::GridEventPlayer lcm_player_;
  double ts_ = 50e-6;
  std::uint64_t n_ = 0;
  std::vector<Port> ports_;
  std::deque<BreakerRequest> breaker_q_;
  std::int64_t pending_reconnect_seq_ = -1;  // the operator's reconnection the relay is working on
  PlantBuses buses_;  // the control and ops buses and the bench key (grid events, SVOC_STATUS_PLANT)
  PlantSummary sum_;
  std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  std::uint64_t waiting_for_ = 0, next_free_sample_ = 0;
  const std::atomic<int>* signal_ = nullptr;
};

bool MicrogridNode::Open() {
  // Its own N measurements per step come back on the group: the kernel drops them before the socket.
  std::vector<std::string> own;
  for (const Port& p : ports_) own.push_back(p.chan.measurement);
  if (!buses_.Open(own, &sum_.error)) return false;
  for (std::size_t b = 0; b < ports_.size(); ++b) {
    Port& p = ports_[b];
    std::shared_ptr<const security::Key> key = b < o_.inverter_keys.size() && o_.inverter_keys[b] ? o_.inverter_keys[b] : o_.auth.key;
    if (!key) continue;
    p.verifier = std::make_unique<security::Verifier>(key, o_.auth.replay_window_s, security::UtimeNow());
    p.signer = std::make_unique<security::Signer>(key);
    p.key_file = key->file;
  }
  for (Port& p : ports_) {
    buses_.control_rx().Subscribe(p.chan.command, [this, &p](const std::uint8_t* d, std::size_t n, std::string_view) { OnCommand(p, d, n); });
    if (buses_.ops_rx()) {
      buses_.ops_rx()->Subscribe(p.chan.status_rt,
                         [this, &p](const std::uint8_t* d, std::size_t n, std::string_view c) { OnRtStatus(p, d, n, c); });
    }
  }
  buses_.control_rx().Subscribe(ch::kGridEvent, [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnGridEvent(d, n, c); });
  return true;
}

void MicrogridNode::OnCommand(Port& p, const std::uint8_t* data, std::size_t size) {
  svoc_lcm::command_t m{};
  if (m.decode(data, 0, static_cast<int>(size)) < 0) {
    ++sum_.decode_errors;
    return;
  }
  io::Command c;
  if (!p.guard.Accept(m, &c)) return;
  p.cmd = c;
  if (c.sample == waiting_for_) {
    if (!p.have_cmd) p.latency->Add(rt::MonotonicNs() - p.sent_ns);
    p.have_cmd = true;
  } else {
    ++sum_.stale_commands;
  }
}

// SVOC_GRID_EVENT: grid-emulator events as in the single-inverter plant (PlantBuses::OnGridEvent);
// breaker operations (grid_event_t.breaker) are queued and answered at their sample
// (ApplyBreakerRequests).
void MicrogridNode::OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  buses_.OnGridEvent(data, size, channel, ts_, next_free_sample_, &lcm_sc_, &sum_,
                     [this](const svoc_lcm::grid_event_t& e, svoc_lcm::grid_event_ack_t& ack) {
                       const bool known = e.breaker == svoc_lcm::grid_event_t::BREAKER_OPEN ||
                                          e.breaker == svoc_lcm::grid_event_t::BREAKER_RECONNECT;
                       if (!known || e.at_sample > kMaxGridEventSample) {
                         ack.sample = -1;
                         ack.error = svoc_lcm::grid_event_ack_t::ERROR_OUT_OF_RANGE;
                         ack.reason = !known ? "breaker: " + std::to_string(e.breaker) +
                                                   " is not an operation (1 open, 2 reconnect)"
                                             : "at_sample: out of range";
                         ++sum_.grid_events_rejected;
                         buses_.PublishAck(ack);
                         return;
                       }
                       const std::uint64_t at =
                           e.at_sample < 0 ? next_free_sample_
                                           : std::max<std::uint64_t>(static_cast<std::uint64_t>(e.at_sample), next_free_sample_);
                       breaker_q_.push_back({e.seq, e.breaker, at});
                       std::sort(breaker_q_.begin(), breaker_q_.end(),
                                 [](const BreakerRequest& a, const BreakerRequest& b) { return a.at < b.at; });
                     });  // answered when applied
  sum_.auth = AuthTotals();
}

// The breaker operations due at sample k, before its measurement: open at once (each pole at its
// current zero, as a scenario's open); reconnect through the synchronism check on the reading of
// the sample before (the scenario's [microgrid.sync_check] windows): closed if every window holds,
// else refused with the reading. Each answered on SVOC_GRID_EVENT_ACK, the reason also on stderr.
void MicrogridNode::ApplyBreakerRequests(std::uint64_t k) {
  while (!breaker_q_.empty() && breaker_q_.front().at <= k) {
    const BreakerRequest r = breaker_q_.front();
    breaker_q_.pop_front();
    svoc_lcm::grid_event_ack_t ack{};
    ack.utime = io::UtimeNow();
    ack.seq = r.seq;
    ack.sample = static_cast<std::int64_t>(k);
    ack.t_s = static_cast<double>(k) * ts_;
    const sim::SyncCheck& sync = plant_.sync_check();
    ack.sync_valid = sync.reading().valid;
    ack.df_hz = sync.reading().df_hz;
    ack.dphi_deg = sync.reading().dphi_deg;
    ack.dv_pct = sync.reading().dv_pct;
    plant::MicrogridPlant& mg = plant_.plant();
    const bool closed = mg.BreakerClosed();
    const char* what = r.action == svoc_lcm::grid_event_t::BREAKER_OPEN ? "island" : "reconnect";
    if (r.action == svoc_lcm::grid_event_t::BREAKER_OPEN) {
      plant_.CancelOperatorReconnect("cancelled: the operator opened the breaker (island seq " + std::to_string(r.seq) + ")");
      AnswerOperatorReconnect(k);
      ack.accepted = true;
      ack.reason = mg.OpenBreaker() ? "opened (each pole at its current zero)" : "unchanged: the breaker was open";
    } else if (closed) {
      ack.accepted = true;
      ack.reason = "unchanged: the breaker was closed";
    } else if (plant_.RequestReconnect()) {
      pending_reconnect_seq_ = r.seq;
      std::fprintf(stderr, "svoc-plant: reconnect seq %lld at sample %llu: the inverters resynchronise; the breaker closes "
                   "when the sync check has held for %g s, the request is refused after %g s\n",
                   static_cast<long long>(r.seq), static_cast<unsigned long long>(k), plant_.sync_check().spec().hold_s,
                   plant_.sync_check().spec().operator_timeout_s);
      continue;  // answered when the relay decides (AnswerOperatorReconnect)
    } else {
      ack.error = svoc_lcm::grid_event_ack_t::ERROR_OUT_OF_SYNC;
      ack.reason = "refused: a reconnection is already pending (seq " + std::to_string(pending_reconnect_seq_) + ")";
    }
    ack.breaker_closed = mg.BreakerClosed();
    if (ack.accepted) {
      ++sum_.grid_events_applied;
    } else {
      ++sum_.grid_events_rejected;
    }
    std::fprintf(stderr, "svoc-plant: %s seq %lld at sample %llu (t = %.4f s): %s\n", what, static_cast<long long>(r.seq),
                 static_cast<unsigned long long>(k), ack.t_s, ack.reason.c_str());
    buses_.PublishAck(ack);
  }
}

// The operator's reconnection once the relay (or a cancellation) has decided it: its ack, the reason
// also on stderr.
void MicrogridNode::AnswerOperatorReconnect(std::uint64_t k) {
  const std::optional<sim::OperatorReconnectOutcome> o = plant_.TakeOperatorOutcome();
  if (!o) return;
  svoc_lcm::grid_event_ack_t ack{};
  ack.utime = io::UtimeNow();
  ack.seq = pending_reconnect_seq_;
  ack.sample = static_cast<std::int64_t>(k);
  ack.t_s = static_cast<double>(k) * ts_;
  ack.sync_valid = o->sync.valid;
  ack.df_hz = o->sync.df_hz;
  ack.dphi_deg = o->sync.dphi_deg;
  ack.dv_pct = o->sync.dv_pct;
  ack.accepted = o->closed;
  if (o->closed) {
    ack.reason = "closed after resynchronisation: " + o->detail;
    ++sum_.grid_events_applied;
  } else {
    ack.error = svoc_lcm::grid_event_ack_t::ERROR_OUT_OF_SYNC;
    char within[64];
    std::snprintf(within, sizeof within, "refused: not in sync within %g s: ", plant_.sync_check().spec().operator_timeout_s);
    const bool cancelled = o->detail.rfind("cancelled", 0) == 0 || o->detail.rfind("refused", 0) == 0;
    ack.reason = cancelled ? o->detail : within + o->detail;
    ++sum_.grid_events_rejected;
  }
  ack.breaker_closed = plant_.plant().BreakerClosed();
  std::fprintf(stderr, "svoc-plant: reconnect seq %lld at sample %llu (t = %.4f s): %s\n", static_cast<long long>(ack.seq),
               static_cast<unsigned long long>(k), ack.t_s, ack.reason.c_str());
  buses_.PublishAck(ack);
}

security::AuthCounts MicrogridNode::AuthTotals() const {
  security::AuthCounts t = buses_.verifier() ? buses_.verifier()->counts() : security::AuthCounts{};
  for (const Port& p : ports_) {
    if (!p.verifier) continue;
    const security::AuthCounts c = p.verifier->counts();
    t.ok += c.ok;
    t.unauthenticated += c.unauthenticated;
    t.bad_mac += c.bad_mac;
    t.replayed += c.replayed;
    t.stale += c.stale;
  }
  return t;
}

// SVOC_STATUS_RT_k, checked with inverter k's key.
void MicrogridNode::OnRtStatus(Port& p, const std::uint8_t* data, std::size_t size, std::string_view channel) {
  const app::PeerStatus s = buses_.JudgeRtStatus(p.verifier.get(), data, size, channel, &sum_);
  sum_.auth = AuthTotals();
  if (!s.Trusted()) {
    if (!p.trusted && (s.auth == security::Reason::kBadMac || s.auth == security::Reason::kUnauthenticated)) {
      ++p.key_rejections;
      p.last_rejection = s.auth;
    }
    return;
  }
  p.trusted = true;
  if (s.Ended(svoc_lcm::status_t::ROLE_RT) && !p.peer_ended) {
    p.peer_ended = true;
    p.peer_sample = s.st.sample;
    p.peer_why = s.Describe(p.Name().c_str());
  }
}

// Sample k's events (LCM grid events, breaker requests, then the scenario's), its measurement once,
// and what each inverter's board sends: its branch, the grid-side voltage while the breaker is open,
// the breaker and resync signals in board_status.
void MicrogridNode::Measure() {
  const std::uint64_t k = plant_.sample();
  lcm_player_.Apply(static_cast<double>(k) * ts_, plant_.plant().grid());
  ApplyBreakerRequests(k);
  const plant::NetworkMeasurements m = plant_.Measure();
  AnswerOperatorReconnect(k);
  std::uint32_t aux = 0;
  if (!m.breaker_closed) aux |= io::plant_status::kGridBreakerOpen;
  if (plant_.resync_requested()) aux |= io::plant_status::kResyncRequest;
  for (std::size_t b = 0; b < ports_.size(); ++b) {
    Port& p = ports_[b];
    const plant::PlantMeasurements& pm = m.branch[b];
    io::Measurement meas;
    meas.sample = pm.sample;
    meas.t_s = pm.t_s;
    meas.values() = pm.values();
    if (!m.breaker_closed) meas.v_grid_v = m.v_grid_side_v;
    meas.board_status = p.guard.BoardStatus(pm.i_inv_a) | aux;
    io::ToLcm(meas, 0, &p.msg);
  }
}

void MicrogridNode::Publish(Port& p) {
  p.msg.seq = p.meas_seq++;
  p.msg.utime = io::UtimeNow();
  if (!buses_.meas_tx().Publish(p.chan.measurement.c_str(), p.msg)) ++sum_.publish_errors;
}

void MicrogridNode::PublishStatus(std::int8_t state) {
  if (!buses_.has_ops()) return;
  svoc_lcm::status_t st = buses_.Status(sum_, state, plant_.sample(), ts_);
  std::uint64_t rejected = 0;
  bool tripped = false;
  for (const Port& p : ports_) {
    rejected += p.guard.rejected();
    tripped = tripped || p.guard.latched();
  }
  st.commands_rejected = static_cast<std::int64_t>(rejected);
  st.tripped = tripped;
  buses_.PublishStatus(&st);
  if (ports_.size() < 2) return;
  for (Port& p : ports_) {  // each inverter's copy, signed with its key
    svoc_lcm::status_t own = st;
    if (p.signer) p.signer->Sign(p.chan.status_plant, &own);
    buses_.ops().publish(p.chan.status_plant, &own);
  }
}

void MicrogridNode::End(app::StopCause cause, const std::string& why) {
  plant_.CancelOperatorReconnect("refused: the run ended before the sync check held (" + plant_.sync_check().Describe() + ")");
  AnswerOperatorReconnect(plant_.sample());
  sum_.stop = cause;
  if (cause == app::StopCause::kSignal && signal_) sum_.stop_signal = signal_->load();
  sum_.ok = cause == app::StopCause::kEnd;
  if (!sum_.ok) sum_.error = why;
  for (const Port& p : ports_) {
    sum_.commands_rejected += p.guard.rejected();
    sum_.oc_trips += p.guard.trips();
    sum_.inverter_latency.push_back(Percentiles(*p.latency));
  }
  sum_.fragments_dropped = buses_.fragments_dropped();
  sum_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  for (int i = 0; i < 3; ++i) PublishStatus(sum_.ok ? svoc_lcm::status_t::STATE_FINISHED : svoc_lcm::status_t::STATE_FAILED);
}

std::string MicrogridNode::Judge(std::uint64_t k, std::int64_t now, std::int64_t waited_since, app::StopCause* cause) const {
  const std::int64_t retransmit_ns = o_.retransmit_ms * 1'000'000;
  const std::string where = " (sample " + std::to_string(k) + " of " + std::to_string(n_) + ")";
  for (const Port& p : ports_) {
    // An inverter that announced its end answers nothing more, unless it already had answered k.
    if (!p.have_cmd && p.peer_ended && (p.peer_sample < static_cast<std::int64_t>(k) || now - waited_since > retransmit_ns)) {
      *cause = app::StopCause::kPeer;
      return p.peer_why + " before the scenario's end" + where + ": the run is stopped, every inverter's gates off";
    }
  }
  if (now - waited_since <= static_cast<std::int64_t>(o_.give_up_s * 1e9)) return "";
  std::string silent;
  for (const Port& p : ports_) {
    if (!p.have_cmd) silent += (silent.empty() ? "" : ", ") + p.Name();
  }
  *cause = app::StopCause::kPeerSilent;
  char b[64];
  std::snprintf(b, sizeof b, "%g", o_.give_up_s);
  return silent + " did not answer sample " + std::to_string(k) + " for " + b + " s" + where +
         ": the run is stopped, every inverter's gates off";
}

// Inverter k's svoc-rt signs its status (10 per second) with its key; a status failing inverter k's
// key kKeyMismatchStatuses times with none verified is another key: refused at once, naming the
// inverter (a forger on the ops bus cannot refuse a run whose svoc-rt proves its key). No status at
// all for give_up_s: the silence of the lock-step loop.
bool MicrogridNode::AwaitInverterKeys(const std::atomic<bool>* stop) {
  if (ports_.size() < 2 || !buses_.ops_rx() || std::none_of(ports_.begin(), ports_.end(), [](const Port& p) { return p.verifier != nullptr; })) {
    return true;
  }
  const std::int64_t t0 = rt::MonotonicNs();
  std::int64_t next_status = t0 + 100'000'000;
  for (;;) {
    if (stop && stop->load()) {
      End(app::StopCause::kSignal, "");
      return false;
    }
    bool all = true;
    for (const Port& p : ports_) {
      all = all && (p.trusted || !p.verifier);
      if (p.trusted || p.key_rejections < app::kKeyMismatchStatuses) continue;
      End(app::StopCause::kFailed,
          p.Name() + " refused: its status on " + p.chan.status_rt + " fails inverter " + std::to_string(p.index) +
              "'s key (" + security::ReasonName(p.last_rejection) + ", " + std::to_string(p.key_rejections) +
              " times, none verified; svoc-plant's key for inverter " + std::to_string(p.index) + ": " + p.key_file +
              "): give that svoc-rt inverter " + std::to_string(p.index) + "'s key file (--key-file), or svoc-plant " +
              "--inverter-key " + std::to_string(p.index) + "=FILE; nothing was stepped, every inverter's gates off");
      return false;
    }
    if (all) return true;
    const std::int64_t now = rt::MonotonicNs();
    if (now - t0 > static_cast<std::int64_t>(o_.give_up_s * 1e9)) {
      std::string silent;
      for (const Port& p : ports_) {
        if (!p.trusted) silent += (silent.empty() ? "" : ", ") + p.Name();
      }
      char b[64];
      std::snprintf(b, sizeof b, "%g", o_.give_up_s);
      End(app::StopCause::kPeerSilent, silent + " did not answer sample 0 for " + b +
                                           " s (no status verified with its key): the run is stopped, every inverter's gates off");
      return false;
    }
    if (now >= next_status) {
      PublishStatus(svoc_lcm::status_t::STATE_RUNNING);
      next_status = now + 100'000'000;
    }
    Pump(10);
  }
}

void MicrogridNode::Run(const std::atomic<bool>* stop, const std::atomic<int>* signal) {
  wall0_ = std::chrono::steady_clock::now();
  signal_ = signal;
  PublishStatus(svoc_lcm::status_t::STATE_RUNNING);
  if (!AwaitInverterKeys(stop)) return;
  const std::int64_t retransmit_ns = o_.retransmit_ms * 1'000'000;
  std::int64_t next_status_ns = rt::MonotonicNs();
  plant::NetworkInputs in{};
  while (plant_.sample() < n_) {
    const std::uint64_t k = plant_.sample();
    waiting_for_ = k;
    next_free_sample_ = k + 1;
    for (Port& p : ports_) p.have_cmd = false;
    Measure();
    for (Port& p : ports_) {
      p.sent_ns = rt::MonotonicNs();
      Publish(p);
    }
    const std::int64_t waited_since = rt::MonotonicNs();
    std::int64_t resend_at = waited_since + retransmit_ns;
    while (!AllAnswered()) {
      if (stop && stop->load()) return End(app::StopCause::kSignal, "");
      const std::int64_t now = rt::MonotonicNs();
      app::StopCause cause = app::StopCause::kNone;
      if (const std::string why = Judge(k, now, waited_since, &cause); !why.empty()) return End(cause, why);
      if (now >= resend_at) {
        ++sum_.retransmits;
        for (Port& p : ports_) {
          if (!p.have_cmd) Publish(p);  // the same sample again
        }
        resend_at = now + retransmit_ns;
      }
      Pump(static_cast<int>(std::clamp<std::int64_t>((resend_at - now) / 1'000'000, 1, 10)));
    }
    for (std::size_t b = 0; b < ports_.size(); ++b) {
      Port& p = ports_[b];
      in.branch[b] = plant::PlantInputs{p.cmd.v_inv_ref_v, p.guard.Gate(p.cmd.gates_enabled)};
    }
    const std::string failed = StepLockStep(plant_, in, ts_, &sum_.steps, &next_status_ns,
                                            [this] { PublishStatus(svoc_lcm::status_t::STATE_RUNNING); });
    if (!failed.empty()) return End(app::StopCause::kFailed, failed);
  }
  End(app::StopCause::kEnd, "");
}

}  // namespace

PlantSummary RunMicrogridPlantNode(const sim::Scenario& sc, const plant::PlantConfig& pc, const PlantNodeOptions& o,
                                   const std::atomic<bool>* stop, const std::atomic<int>* signal) {
  if (!o.lockstep) throw config::ConfigError("svoc-plant: a microgrid scenario runs on the lock-step clock only (--clock lockstep)");
  const std::uint32_t degraded = SetupPlantProcess(o);
  MicrogridNode node(sc, pc, o);
  node.summary().degraded = degraded;
  node.summary().inverters = static_cast<int>(sc.microgrid.inverters.size());
  if (!node.Open()) return node.summary();
  node.Run(stop, signal);
  return node.summary();
}

}  // namespace svoc::plant_app
