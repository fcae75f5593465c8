// The virtual target: grid_event_t over LCM to svoc-plant (control bus), acknowledged by
// grid_event_ack_t; setpoints as setpoint_t to svoc-rt (ops bus), acknowledged by setpoint_ack_t;
// status from the plant's status_t heartbeat (ops bus). Channel names: io_drivers/lcm/lcm_channels.hpp.
//
// Grid events are scheduled in PLANT time: the tool reads the plant's current sample from its
// heartbeat and sends every event with at_sample = that sample + (start delay + t) / Ts, so a plan
// plays with the plant's timing (exact in lock-step, whatever the wall-clock speed of the HIL).
// Setpoints carry no sample: they are sent at their wall-clock time.
#include <poll.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <ostream>
#include <sstream>
#include <thread>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/reset_ack_t.hpp>
#include <svoc_lcm/reset_t.hpp>
#include <svoc_lcm/setpoint_ack_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>
#include <svoc_lcm/status_t.hpp>

#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "rt_app/common/names.hpp"
#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/target.hpp"
#include "rt_app/security/auth.hpp"

namespace svoc::fault {
namespace ch = io::lcm_channels;
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t UtimeNow() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const char* StateName(int s) {
  switch (s) {
    case 0: return "starting";
    case 1: return "running";
    case 2: return "SAFE (tripped / gates off)";
    case 3: return "finished";
    case 4: return "FAILED";
    default: return "unknown";
  }
}

// Ack error codes 4..7: the receiver's authentication check (docs/HIL.md "Security").
const char* AuthRejection(int e) {
  switch (e) {
    case 4: return "unauthenticated: the command carried no MAC (is svoc-fault using the key file?)";
    case 5: return "bad MAC: signed with a different key than the receiver's (or tampered)";
    case 6: return "replayed: auth_counter not above the last accepted one (another sender with this key, clock stepped back?)";
    case 7: return "stale: auth_counter outside the receiver's replay window (clocks out of sync?)";
    default: return "unknown error";
  }
}

const char* GridError(int e) {
  switch (e) {
    case 1: return "no phase selected";
    case 2: return "value out of range / not finite";
    case 3: return "queue full";
    case 8: return "svoc-plant has no grid breaker (it runs a single-inverter scenario)";
    case 9: return "out of synchronism";
    default: return AuthRejection(e);
  }
}

// One bus or two: compared by group and port (lcm_url.hpp), not as strings.
bool SeparateBuses(const std::string& control, const std::string& ops) {
  io::LcmUrl c, p;
  if (!io::ParseLcmUrl(control, &c, nullptr) || !io::ParseLcmUrl(ops, &p, nullptr)) return control != ops;
  return !c.SameBus(p);
}

// Decodes a received message into *m; a malformed one is counted and reported once per 10 s (never the
// unlimited "error -1 decoding ..." lines of LCM's typed handlers).
template <typename M>
bool DecodeOrCount(const std::uint8_t* data, std::size_t size, std::string_view channel, M* m, long* errors) {
  if (m->decode(data, 0, static_cast<int>(size)) >= 0) return true;
  static security::RateLimitedLog log(1, 10.0);
  ++*errors;
  log.Print("svoc-fault: undecodable message on " + std::string(channel) + " (" + std::to_string(size) + " bytes, " +
            std::to_string(*errors) + " so far): ignored");
  return false;
}

// A receiver on `url` (the project's bounded udpm path); on the control bus it has the kernel drop
// the 20 kHz measurement/command exchange, which would otherwise flood its socket and lose acks.
std::unique_ptr<io::UdpmReceiver> OpenReceiver(const std::string& url, bool control_bus) {
  io::LcmUrl u;
  std::string why;
  if (!io::ParseLcmUrl(url, &u, &why) || !u.network()) {
    throw TargetError("virtual: the LCM bus " + url + " must be udpm://" + (why.empty() ? "" : ": " + why));
  }
  auto rx = std::make_unique<io::UdpmReceiver>(u);
  std::vector<std::string> exchange{ch::kMeasurement, ch::kCommand};  // and every microgrid inverter's
  for (int k = 1; k <= ch::kMaxInverters; ++k) {
    const ch::InverterChannels c = ch::ChannelsOf(k, ch::kMaxInverters);
    exchange.push_back(c.measurement);
    exchange.push_back(c.command);
  }
  if (!rx->Open(&why) || (control_bus && !rx->DropInKernel(exchange, &why))) {
    throw TargetError("virtual: cannot receive on " + url + ": " + why);
  }
  return rx;
}

}  // namespace

struct VirtualTarget::Bus {
  explicit Bus(const VirtualOptions& o) : control(o.control_url), ops_own(SeparateBuses(o.control_url, o.ops_url)) {
    if (o.key) signer = std::make_unique<security::Signer>(o.key);
    if (!control.good()) throw TargetError("virtual: cannot open the LCM control bus " + o.control_url);
    if (ops_own) {
      ops = std::make_unique<lcm::LCM>(o.ops_url);
      if (!ops->good()) throw TargetError("virtual: cannot open the LCM ops bus " + o.ops_url);
    }
    // Publishing goes through LCM (never subscribed: its receive thread never starts); receiving
    // through the project's bounded path.
    control_rx = OpenReceiver(o.control_url, true);
    if (ops_own) ops_rx = OpenReceiver(o.ops_url, false);
    io::UdpmReceiver& orx = ops_own ? *ops_rx : *control_rx;
    control_rx->Subscribe(ch::kGridEventAck, [this](const std::uint8_t* d, std::size_t n, std::string_view c) {
      OnAck<svoc_lcm::grid_event_ack_t, &Bus::grid_acks>(d, n, c);
    });
    orx.Subscribe(ch::kStatusPlant, [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnStatus(d, n, c); });
    orx.Subscribe(o.inv.setpoint_ack, [this](const std::uint8_t* d, std::size_t n, std::string_view c) {
      OnAck<svoc_lcm::setpoint_ack_t, &Bus::sp_acks>(d, n, c);
    });
    orx.Subscribe(o.inv.reset_ack, [this](const std::uint8_t* d, std::size_t n, std::string_view c) {
      OnAck<svoc_lcm::reset_ack_t, &Bus::reset_acks>(d, n, c);
    });
    orx.Subscribe(o.inv.status_rt, [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnStatusRt(d, n, c); });
  }
  // An acknowledgement, kept by its seq.
  template <typename M, std::map<std::int64_t, M> Bus::*Into>
  void OnAck(const std::uint8_t* data, std::size_t size, std::string_view channel) {
    M m{};
    if (DecodeOrCount(data, size, channel, &m, &decode_errors)) (this->*Into)[m.seq] = m;
  }
  void OnStatusRt(const std::uint8_t* data, std::size_t size, std::string_view channel) {
    svoc_lcm::status_t m{};
    if (!DecodeOrCount(data, size, channel, &m, &decode_errors)) return;
    status_rt = m;
    have_status_rt = true;
  }
  lcm::LCM& Ops() { return ops_own ? *ops : control; }
  // Signs (when a key is loaded) and publishes.
  template <typename M>
  int Publish(lcm::LCM& bus, const char* channel, M* m) {
    if (signer) signer->Sign(channel, m);
    return bus.publish(channel, m);
  }

  void OnStatus(const std::uint8_t* data, std::size_t size, std::string_view channel) {
    svoc_lcm::status_t m{};
    if (!DecodeOrCount(data, size, channel, &m, &decode_errors)) return;
    status = m;
    have_status = true;
    ++status_count;
  }
  // Handles messages for up to `ms` milliseconds (returns early once something was handled).
  void Pump(int ms) {
    pollfd fds[2] = {{control_rx->fd(), POLLIN, 0}, {ops_rx ? ops_rx->fd() : -1, POLLIN, 0}};
    if (::poll(fds, 2, std::max(1, ms)) <= 0) return;
    if (fds[0].revents & POLLIN) control_rx->Poll();
    if (fds[1].revents & POLLIN) ops_rx->Poll();
  }
  // Waits for a fresh status_t (one received after the call).
  const svoc_lcm::status_t& FreshStatus(double timeout_s) {
    const long n0 = status_count;
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (status_count == n0) {
      if (Clock::now() > end) {
        throw TargetError("virtual: no heartbeat from svoc-plant (" + std::string(ch::kStatusPlant) + ") within " +
                          std::to_string(timeout_s).substr(0, 4) + " s: is svoc-plant running on this LCM bus?");
      }
      if (InterruptFlag().load()) throw TargetError(InterruptedText());
      Pump(20);
    }
    return status;
  }

  lcm::LCM control;
  bool ops_own;
  std::unique_ptr<lcm::LCM> ops;
  std::unique_ptr<io::UdpmReceiver> control_rx, ops_rx;
  std::map<std::int64_t, svoc_lcm::grid_event_ack_t> grid_acks;
  std::map<std::int64_t, svoc_lcm::setpoint_ack_t> sp_acks;
  std::map<std::int64_t, svoc_lcm::reset_ack_t> reset_acks;
  svoc_lcm::status_t status_rt{};
  bool have_status_rt = false;
  std::unique_ptr<security::Signer> signer;
  svoc_lcm::status_t status{};
  bool have_status = false;
  long status_count = 0;
  long decode_errors = 0;
};

VirtualTarget::VirtualTarget(VirtualOptions o) : o_(std::move(o)) {}
VirtualTarget::~VirtualTarget() = default;

VirtualTarget::Bus& VirtualTarget::bus() {
  if (!bus_) bus_ = std::make_unique<Bus>(o_);
  return *bus_;
}

std::string VirtualTarget::Identify() {
  const auto& s = bus().FreshStatus(o_.timeout_s);
  char buf[200];
  std::snprintf(buf, sizeof buf, "svoc-plant on %s: %s, %s, sample %lld (t = %.3f s)", o_.control_url.c_str(),
                StateName(s.state), s.clock == 0 ? "lock-step" : "wall clock", static_cast<long long>(s.sample), s.t_s);
  return buf;
}

std::string VirtualTarget::Status() {
  const auto& s = bus().FreshStatus(o_.timeout_s);
  std::ostringstream os;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "svoc-plant: %s, %s, sample %lld (t = %.3f s), grid events applied %lld, rejected %lld, "
                "rejected by authentication %lld (unauthenticated %lld, bad MAC %lld, replayed %lld, stale %lld), overruns %lld%s\n",
                StateName(s.state), s.clock == 0 ? "lock-step" : "wall clock", static_cast<long long>(s.sample), s.t_s,
                static_cast<long long>(s.grid_events_applied), static_cast<long long>(s.grid_events_rejected),
                static_cast<long long>(s.auth_rejected_unauthenticated + s.auth_rejected_bad_mac + s.auth_rejected_replayed +
                                       s.auth_rejected_stale),
                static_cast<long long>(s.auth_rejected_unauthenticated), static_cast<long long>(s.auth_rejected_bad_mac),
                static_cast<long long>(s.auth_rejected_replayed), static_cast<long long>(s.auth_rejected_stale),
                static_cast<long long>(s.overruns), s.tripped ? ", TRIPPED" : "");
  os << buf;
  return os.str();
}

void VirtualTarget::SendEvents(const Plan& plan, std::ostream& progress) {
  std::vector<std::pair<std::int64_t, std::int64_t>> sent;  // (seq, requested sample)
  try {
    SendEventsImpl(plan, progress, &sent);
  } catch (const TargetError& e) {
    if (sent.empty()) throw TargetError(std::string(e.what()) + "; nothing had been sent");
    // Restore nominal: a clear of all phases at the next sample.
    std::string report;
    try {
      svoc_lcm::grid_event_t m{};
      m.utime = UtimeNow();
      m.seq = UtimeNow();
      m.at_sample = -1;
      m.phases[0] = m.phases[1] = m.phases[2] = 1;
      m.clear = 1;
      Bus& b = bus();
      if (b.Publish(b.control, ch::kGridEvent, &m) != 0) throw TargetError("LCM publish failed");
      const auto end = Clock::now() + std::chrono::duration<double>(o_.timeout_s);
      while (!b.grid_acks.count(m.seq)) {
        if (Clock::now() > end) throw TargetError("no acknowledgement");
        b.Pump(10);
      }
      report = b.grid_acks[m.seq].accepted ? "restored nominal: clear abc acknowledged by svoc-plant"
                                           : "COULD NOT restore nominal: svoc-plant rejected the clear";
    } catch (const std::exception& r) {
      report = std::string("COULD NOT restore nominal (") + r.what() + "): run `svoc-fault clear abc`";
    }
    throw TargetError(std::string(e.what()) + "; " + report);
  }
}

void VirtualTarget::SendEventsImpl(const Plan& plan, std::ostream& progress,
                                   std::vector<std::pair<std::int64_t, std::int64_t>>* sent_out) {
  Bus& b = bus();
  const std::int64_t seq0 = UtimeNow();  // unique enough across invocations
  std::int64_t seq = seq0;
  auto& sent = *sent_out;

  if (!plan.grid.empty()) {
    const svoc_lcm::status_t s = b.FreshStatus(o_.timeout_s);
    if (s.state >= 2) throw TargetError(std::string("virtual: svoc-plant is ") + StateName(s.state) + "; nothing sent");
    const std::int64_t base = s.sample + static_cast<std::int64_t>(std::llround(plan.start_delay_s / o_.ts_s));
    for (const sim::GridEvent& e : plan.grid) {
      svoc_lcm::grid_event_t m{};
      m.utime = UtimeNow();
      m.seq = ++seq;
      m.at_sample = base + static_cast<std::int64_t>(std::llround(e.t_s / o_.ts_s));
      for (int x = 0; x < 3; ++x) m.phases[x] = e.phases[x];
      m.clear = e.clear;
      m.has_residual = e.residual_pu.has_value();
      m.residual_pu = e.residual_pu.value_or(0.0);
      m.has_phase_jump = e.phase_jump_deg.has_value();
      m.phase_jump_deg = e.phase_jump_deg.value_or(0.0);
      m.has_frequency = e.frequency_hz.has_value();
      m.frequency_hz = e.frequency_hz.value_or(0.0);
      m.ramp_s = e.ramp_s;
      if (b.Publish(b.control, ch::kGridEvent, &m) != 0) throw TargetError("virtual: LCM publish failed");
      sent.emplace_back(m.seq, m.at_sample);
    }
    // Acknowledgements.
    const auto end = Clock::now() + std::chrono::duration<double>(o_.timeout_s);
    for (std::size_t k = 0; k < sent.size(); ++k) {
      while (!b.grid_acks.count(sent[k].first)) {
        if (Clock::now() > end) {
          throw TargetError("virtual: no acknowledgement from svoc-plant for event " + std::to_string(k + 1) + " (" +
                            DescribeEvent(plan.grid[k]) + ") within " + std::to_string(o_.timeout_s).substr(0, 4) +
                            " s (" + std::to_string(k) + " of " + std::to_string(sent.size()) + " acknowledged)");
        }
        b.Pump(10);
      }
      const auto& a = b.grid_acks[sent[k].first];
      char buf[400];
      if (!a.accepted) {
        std::snprintf(buf, sizeof buf, "virtual: svoc-plant REJECTED event %zu (%s): error %d, %s", k + 1,
                      DescribeEvent(plan.grid[k]).c_str(), a.error, GridError(a.error));
        throw TargetError(buf);
      }
      std::snprintf(buf, sizeof buf, "event %zu/%zu acknowledged: %s -> plant sample %lld (t = %.4f s)\n", k + 1,
                    sent.size(), DescribeEvent(plan.grid[k]).c_str(), static_cast<long long>(a.sample), a.t_s);
      progress << buf << std::flush;
      sent[k].second = a.sample;
    }
  }

  // Setpoints at their wall-clock times; grid-event progress from the heartbeat meanwhile.
  struct Sp { double t; PowerSetpoint sp; };
  std::vector<Sp> sps;
  if (plan.name == "setpoint" && plan.initial) sps.push_back({0.0, *plan.initial});
  for (const auto& s : plan.setpoints) sps.push_back({s.t_s, s.sp});
  const auto t0 = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(plan.start_delay_s));
  for (const Sp& s : sps) {
    while (Clock::now() < t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s.t))) {
      if (InterruptFlag().load()) throw TargetError(InterruptedText());
      b.Pump(10);
    }
    svoc_lcm::setpoint_t m{};
    m.utime = UtimeNow();
    m.seq = ++seq;
    for (int x = 0; x < 3; ++x) {
      m.p_w[x] = s.sp.p_w[x];
      m.q_var[x] = s.sp.q_var[x];
    }
    if (b.Publish(b.Ops(), o_.inv.setpoint.c_str(), &m) != 0) throw TargetError("virtual: LCM publish failed");
    const auto end = Clock::now() + std::chrono::duration<double>(o_.timeout_s);
    while (!b.sp_acks.count(m.seq)) {
      if (Clock::now() > end) {
        throw TargetError("virtual: no acknowledgement from " + o_.rt_name + " for the setpoint " + DescribeSetpoint(s.sp));
      }
      b.Pump(10);
    }
    const auto& a = b.sp_acks[m.seq];
    char buf[256];
    if (!a.accepted) {
      if (a.error >= 4) {
        std::snprintf(buf, sizeof buf, "virtual: %s REJECTED the setpoint %s: error %d, %s", o_.rt_name.c_str(),
                      DescribeSetpoint(s.sp).c_str(), a.error, AuthRejection(a.error));
      } else if (a.error == svoc_lcm::setpoint_ack_t::ERROR_OVER_RATING && a.phase >= 0 && a.phase < 3) {
        std::snprintf(buf, sizeof buf, "virtual: %s REJECTED the setpoint %s: error %d, over its rating: phase %c |S| = %.1f VA > "
                      "%.1f VA (its S_rated / 3); nothing changed", o_.rt_name.c_str(), DescribeSetpoint(s.sp).c_str(), a.error,
                      static_cast<char>('a' + a.phase), a.value, a.limit_va);
      } else {
        std::snprintf(buf, sizeof buf, "virtual: %s REJECTED the setpoint %s: error %d (phase %d, value %g, limit %g VA)",
                      o_.rt_name.c_str(), DescribeSetpoint(s.sp).c_str(), a.error, a.phase, a.value, a.limit_va);
      }
      throw TargetError(buf);
    }
    std::snprintf(buf, sizeof buf, "setpoint acknowledged by %s at sample %lld: %s\n", o_.rt_name.c_str(),
                  static_cast<long long>(a.sample), DescribeSetpoint(s.sp).c_str());
    progress << buf << std::flush;
  }

  // Progress: wait until the plant has passed every event's sample.
  if (!sent.empty() && o_.follow) {
    std::size_t next = 0;
    auto last_progress = Clock::now();
    std::int64_t last_sample = -1;
    while (next < sent.size()) {
      const auto& s = b.FreshStatus(o_.timeout_s);
      if (s.sample != last_sample) {
        last_sample = s.sample;
        last_progress = Clock::now();
      }
      while (next < sent.size() && s.sample >= sent[next].second) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "[plant t = %.3f s] %zu/%zu applied: %s\n", static_cast<double>(sent[next].second) * o_.ts_s,
                      next + 1, sent.size(), DescribeEvent(plan.grid[next]).c_str());
        progress << buf << std::flush;
        ++next;
      }
      if (next < sent.size() && s.state >= 3) {
        throw TargetError(std::string("virtual: svoc-plant ") + StateName(s.state) + " before event " +
                          std::to_string(next + 1) + " was applied");
      }
      if (Clock::now() - last_progress > std::chrono::duration<double>(o_.timeout_s)) {
        throw TargetError("virtual: svoc-plant is not advancing (stalled?)");
      }
    }
  }
}

std::string VirtualTarget::Breaker(std::int8_t action, double at_s) {
  Bus& b = bus();
  const char* what = action == svoc_lcm::grid_event_t::BREAKER_OPEN ? "island" : "reconnect";
  const svoc_lcm::status_t s = b.FreshStatus(o_.timeout_s);
  if (s.state >= 2) throw TargetError(std::string("virtual: svoc-plant is ") + StateName(s.state) + "; nothing sent");
  svoc_lcm::grid_event_t m{};
  m.utime = UtimeNow();
  m.seq = m.utime;  // unique per call
  m.at_sample = at_s > 0.0 ? s.sample + static_cast<std::int64_t>(std::llround(at_s / o_.ts_s)) : -1;
  m.breaker = action;
  if (b.Publish(b.control, ch::kGridEvent, &m) != 0) throw TargetError("virtual: LCM publish failed");
  // The answer comes when the plant reaches the sample: wait while its heartbeat shows it advancing.
  auto end = Clock::now() + std::chrono::duration<double>(o_.timeout_s);
  std::int64_t last_sample = s.sample;
  while (!b.grid_acks.count(m.seq)) {
    if (b.have_status && b.status.sample != last_sample && b.status.state < 3) {
      last_sample = b.status.sample;
      end = Clock::now() + std::chrono::duration<double>(o_.timeout_s);
    }
    if (Clock::now() > end) {
      throw TargetError(std::string("virtual: no answer from svoc-plant to the ") + what + " within " +
                        std::to_string(o_.timeout_s).substr(0, 4) + " s of its last progress (plant at sample " +
                        std::to_string(last_sample) + ")");
    }
    if (InterruptFlag().load()) throw TargetError(InterruptedText());
    b.Pump(10);
  }
  const auto& a = b.grid_acks[m.seq];
  char buf[700];
  if (!a.accepted) {
    std::snprintf(buf, sizeof buf, "virtual: svoc-plant REFUSED the %s%s: error %d, %s%s%s", what,
                  a.sample >= 0 ? (" at sample " + std::to_string(a.sample)).c_str() : "", a.error, GridError(a.error),
                  a.reason.empty() ? "" : ": ", Printable(a.reason).c_str());
    throw TargetError(buf);
  }
  std::snprintf(buf, sizeof buf, "%s acknowledged by svoc-plant at sample %lld (t = %.4f s): %s; breaker %s", what,
                static_cast<long long>(a.sample), a.t_s, Printable(a.reason).c_str(), a.breaker_closed ? "closed" : "open");
  return buf;
}

namespace {
const char* TripName(int c) {  // status_t.trip_cause / reset_ack_t.cleared_cause
  return c >= 0 && c < static_cast<int>(names::kTripCauses.size()) ? names::NameOf(names::kTripCauses, c) : "unknown";
}
}  // namespace

std::string VirtualTarget::ResetController() {
  Bus& b = bus();
  // A heartbeat first (<= 0.5 s): says what is being cleared, and that svoc-rt is there at all.
  const auto hb_end = Clock::now() + std::chrono::milliseconds(500);
  while (!b.have_status_rt && Clock::now() < hb_end) b.Pump(20);
  std::string before;
  if (b.have_status_rt) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s before the reset: %s, trip %s (value %g, limit %g, sample %lld)\n",
                  o_.rt_name.c_str(), StateName(b.status_rt.state), TripName(b.status_rt.trip_cause), b.status_rt.trip_value,
                  b.status_rt.trip_limit, static_cast<long long>(b.status_rt.trip_sample));
    before = buf;
  }
  svoc_lcm::reset_t m{};
  m.utime = UtimeNow();
  m.seq = m.utime;  // unique per call
  if (b.Publish(b.Ops(), ch::kReset, &m) != 0) throw TargetError("virtual: LCM publish failed");
  const auto end = Clock::now() + std::chrono::duration<double>(o_.timeout_s);
  while (!b.reset_acks.count(m.seq)) {
    if (Clock::now() > end) {
      throw TargetError(before + "virtual: no acknowledgement from " + o_.rt_name + " for the reset within " +
                        std::to_string(o_.timeout_s).substr(0, 4) + " s: is " + o_.rt_name + " running on " + o_.ops_url + "?");
    }
    if (InterruptFlag().load()) throw TargetError(InterruptedText());
    b.Pump(10);
  }
  const auto& a = b.reset_acks[m.seq];
  char buf[512];
  if (a.accepted) {
    std::snprintf(buf, sizeof buf, "%sreset acknowledged by %s at sample %lld: cleared the %s trip; the controller "
                  "synchronises again, then enables the gates", before.c_str(), o_.rt_name.c_str(), static_cast<long long>(a.sample),
                  TripName(a.cleared_cause));
    return buf;
  }
  const char* why = a.error == svoc_lcm::reset_ack_t::ERROR_NOTHING_TRIPPED ? "nothing was tripped"
                    : a.error == svoc_lcm::reset_ack_t::ERROR_NO_MEASUREMENTS
                        ? "svoc-rt receives no measurements (plant / board down): restart it, then reset"
                    : a.error == svoc_lcm::reset_ack_t::ERROR_QUEUE_FULL ? "svoc-rt's reset queue was full"
                                   : AuthRejection(a.error);
  std::snprintf(buf, sizeof buf, "%svirtual: %s REFUSED the reset: error %d, %s", before.c_str(), o_.rt_name.c_str(), a.error, why);
  throw TargetError(buf);
}

}  // namespace svoc::fault
