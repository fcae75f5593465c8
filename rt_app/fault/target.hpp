// Targets of svoc-fault: where a Plan's events go.
//   virtual      grid-event messages over LCM to svoc-plant, acknowledged by the plant
//   scpi-tcp     a programmable AC source over raw TCP (port 5025 by default)
//   scpi-serial  the same over a serial line (termios raw 8N1)
// Every method throws TargetError (exit 1) for target / communication errors.
#pragma once

#include <atomic>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "rt_app/fault/link.hpp"
#include "rt_app/fault/plan.hpp"
#include "rt_app/fault/scpi_profile.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "rt_app/security/auth.hpp"

namespace svoc::fault {

class Target {
 public:
  virtual ~Target() = default;
  // Who is there; for SCPI the *IDN? reply, checked against the profile (nothing else is sent before).
  virtual std::string Identify() = 0;
  // Plays the plan in real time (start delay, then each event at its time), with progress on `progress`.
  virtual void SendEvents(const Plan& plan, std::ostream& progress) = 0;
  // What the grid emulator / source is doing now.
  virtual std::string Status() = 0;
};

// Set from the SIGINT / SIGTERM / SIGHUP / SIGQUIT handler: a running plan stops, and the SCPI
// target restores nominal (abort + restore). InterruptSignal() is the signal's number.
std::atomic<bool>& InterruptFlag();
std::atomic<int>& InterruptSignal();
// "interrupted by SIGTERM" (the TargetError text of an interrupted plan).
std::string InterruptedText();

using LinkFactory = std::function<std::unique_ptr<Link>()>;

class ScpiTarget : public Target {
 public:
  ScpiTarget(ScpiProfile profile, LinkFactory connect, double v_nom, double f_nom, double timeout_s);
  // An open-ended amplitude change is ended by the source itself after this long (CompileScpi).
  void set_open_hold_s(double s) { open_hold_s_ = s; }
  std::string Identify() override;
  void SendEvents(const Plan& plan, std::ostream& progress) override;
  std::string Status() override;
  // A step of grid events went out (even if it then failed): the bench's rate history keeps it.
  bool sent_events() const { return sent_any_; }

 private:
  void Connect();
  // Sends one line; reads and returns the reply of a query ("" for a command).
  std::string Send(const std::string& line);
  void Sync();
  std::string Recover() noexcept;  // abort + restore nominal, reconnecting if needed; returns a report

  ScpiProfile p_;
  LinkFactory connect_;
  std::unique_ptr<Link> link_;
  double v_nom_, f_nom_, timeout_s_;
  bool identified_ = false;
  bool sent_any_ = false;
  double open_hold_s_ = 0.0;
};

struct VirtualOptions {
  std::string control_url = "udpm://239.255.76.67:7667?ttl=0";  // [hil] control_url
  std::string ops_url = "udpm://239.255.76.67:7668?ttl=0";      // [hil] ops_url
  double ts_s = 50e-6;       // the plant's sample time, [plant] ts_s
  double timeout_s = 2.0;    // heartbeat / acknowledgement timeout
  bool follow = true;        // after the acks, follow the plant's heartbeat until every event is applied
  std::shared_ptr<const security::Key> key;  // signs every grid event and setpoint; null: unsigned
  // The svoc-rt setpoints and resets go to: the single-inverter channels, or a microgrid inverter's
  // (svoc-fault --inverter k: SVOC_SETPOINT_k, SVOC_RESET_k, their acks, SVOC_STATUS_RT_k).
  io::lcm_channels::InverterChannels inv;
  std::string rt_name = "svoc-rt";  // how messages name it ("svoc-rt of inverter 2")
};

// grid_event_t over LCM to svoc-plant (acknowledged), setpoint_t to svoc-rt (acknowledged), status
// from the plant's heartbeat. See virtual_target.cpp.
class VirtualTarget : public Target {
 public:
  explicit VirtualTarget(VirtualOptions o);
  ~VirtualTarget() override;
  std::string Identify() override;
  void SendEvents(const Plan& plan, std::ostream& progress) override;
  std::string Status() override;
  // reset_t to svoc-rt; returns what its reset_ack_t said. TargetError if refused or unanswered.
  std::string ResetController();
  // A microgrid's grid breaker (grid_event_t.breaker: BREAKER_OPEN = island, BREAKER_RECONNECT =
  // close through the plant's synchronism check) at the plant's sample now + at_s (0: the next
  // one); waits for the plant's answer, which comes when it reaches that sample. Returns the
  // answer; TargetError if refused (the reason: out of sync with the reading, no breaker, auth) or
  // unanswered.
  std::string Breaker(std::int8_t action, double at_s);

 private:
  struct Bus;
  Bus& bus();
  void SendEventsImpl(const Plan& plan, std::ostream& progress,
                      std::vector<std::pair<std::int64_t, std::int64_t>>* sent);
  VirtualOptions o_;
  std::unique_ptr<Bus> bus_;
};

bool IsQuery(const std::string& line);
// A reply as shown in errors, status and progress: control bytes (NUL, CR, ESC, ...), DEL and every
// byte >= 0x80 as \xNN, so that a garbled answer can neither cut the message short nor drive the
// terminal (C1 controls, a broken UTF-8 sequence).
std::string Printable(const std::string& reply);

}  // namespace svoc::fault
