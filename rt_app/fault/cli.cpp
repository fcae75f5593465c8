#include "rt_app/fault/cli.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <CLI/CLI.hpp>
#include <svoc_lcm/grid_event_t.hpp>

#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_url.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/control/setpoints.hpp"
#include "rt_app/fault/bench.hpp"
#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/plan.hpp"
#include "rt_app/fault/scpi_profile.hpp"
#include "rt_app/fault/target.hpp"
#include "rt_app/fault/units.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/security/auth_config.hpp"

namespace svoc::fault {
namespace fs = std::filesystem;
namespace io_channels = io::lcm_channels;
namespace {

constexpr const char* kExitCodes =
    "\nExit codes: 0 ok; 1 target or communication error; 2 bad input, malformed scenario or bench\n"
    "limit violation (nothing sent). Real targets need --arm; --dry-run prints exactly what would be sent.\n"
    "Target options (--target, --host, --port, --device, --profile, --bench, --arm, --dry-run): svoc-fault --help\n";

struct Options {
  std::string target = "virtual";
  std::string host, device, profile, bench, config, scenarios, timeout = "2s";
  int port = 0, baud = 0;
  bool host_given = false, device_given = false;  // --host / --device on the command line (even if empty)
  bool arm = false, dry_run = false, no_follow = false;
  // sag
  std::string phases, residual, for_, ramp = "0ms", jump, freq, at = "now";
  // clear
  std::string clear_phases = "abc";
  // run / show
  std::string scenario, name;
  // setpoint (setpoint_scenario: the microgrid scenario the bench runs, for inverter k's rating)
  std::string p_total, q_total, p_phase, q_phase, setpoint_scenario;
  // command authentication (docs/HIL.md "Security")
  std::string key_file, keygen_path;
  // a microgrid inverter (1..kMaxInverters) for setpoint / reset / run's setpoints; 0: the single-inverter channels
  int inverter = 0;
};

struct Nominal {
  double v_rms = 50.0, hz = 50.0;
};

std::array<bool, 3> Phases(const std::string& arg, const std::string& s) {
  std::array<bool, 3> p{};
  if (!sim::ParsePhases(s, &p)) {
    throw InputError("argument " + arg + ": \"" + s + "\" is not a phase set (allowed: a, b, c, ab, bc, ca, abc)");
  }
  return p;
}

// What svoc-fault uses of the parameter table: [plant] grid_v_rms / grid_hz / ts_s, [controller]
// s_rated_va, the [hil] buses and [security]. The file is loaded by the one loader every program uses
// (app::LoadParameterTable): every table present validated, the cross-table checks made, so
// svoc-fault never accepts a file svoc-rt or svoc-plant refuses.
struct PlantTable {
  Nominal nominal;
  double s_rated_va = 1000.0;
  double ts_s = 50e-6;
  std::string control_url = "udpm://239.255.76.67:7667?ttl=0", ops_url = "udpm://239.255.76.67:7668?ttl=0";
  bool allow_lan = false;
  security::SecurityConfig security;  // [security] (optional table; defaults as in config/svoc.toml)
};
PlantTable ReadSvocToml(const std::string& path) {
  try {
    const app::ParameterTable p = app::LoadParameterTable(path);
    PlantTable t;
    t.nominal.v_rms = p.plant.params.grid_v_rms;
    t.nominal.hz = p.plant.params.grid_hz;
    t.s_rated_va = p.controller.s_rated_va;
    t.ts_s = p.plant.params.ts_s;
    if (p.has_hil) {  // the canonical URLs (one parser: io_drivers/lcm/lcm_url.hpp), as every process gets them
      t.allow_lan = p.hil.allow_lan;
      t.control_url = p.hil.control_url;
      t.ops_url = p.hil.ops_url;
    }
    if (p.has_security) t.security = p.security;
    return t;
  } catch (const config::ConfigError& e) {
    throw InputError(e.what());
  }
}

std::string ProfilePath(const std::string& data_dir, const std::string& profile) {
  if (profile.find('/') != std::string::npos || profile.ends_with(".toml")) return profile;
  return data_dir + "/config/scpi/" + profile + ".toml";
}

std::vector<fs::path> ScenarioDirs(const Options& o) {
  return {fs::path(o.scenarios) / "paper", fs::path(o.scenarios) / "presets"};
}

std::vector<fs::path> ListPresets(const Options& o) {
  std::vector<fs::path> files;
  for (const auto& d : ScenarioDirs(o)) {
    if (!fs::is_directory(d)) continue;
    std::vector<fs::path> here;
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".toml") here.push_back(e.path());
    std::sort(here.begin(), here.end());
    files.insert(files.end(), here.begin(), here.end());
  }
  return files;
}

sim::Scenario LoadNamedScenario(const Options& o, const std::string& name) {
  fs::path file;
  if (name.find('/') != std::string::npos || name.ends_with(".toml")) {
    file = name;
  } else {
    for (const auto& d : ScenarioDirs(o))
      if (fs::exists(d / (name + ".toml"))) file = d / (name + ".toml");
    if (file.empty()) {
      throw InputError("argument SCENARIO: \"" + name + "\" is neither a scenario file nor a preset (`svoc-fault list` shows the presets)");
    }
  }
  try {
    return sim::LoadScenario(file.string());
  } catch (const config::ConfigError& e) {
    throw InputError(std::string("malformed scenario: ") + e.what());
  }
}

class Runner {
 public:
  Runner(Options o, std::ostream& out, std::ostream& err, std::string data_dir)
      : o_(std::move(o)), out_(out), err_(err), data_(std::move(data_dir)) {}

  bool Real() const { return o_.target != "virtual"; }

  // Loads what the target needs: the nominal values (for V and cycles), bench limits and profile.
  void Prepare() {
    if (Real()) {
      try {
        bench_ = LoadBench(o_.bench);
      } catch (const config::ConfigError& e) {
        throw InputError(std::string("bench config: ") + e.what());
      }
      nominal_ = {bench_->target.nominal_v_rms, bench_->target.nominal_hz};
      const std::string prof = o_.profile.empty() ? bench_->target.profile : o_.profile;
      try {
        profile_ = LoadProfile(ProfilePath(data_, prof));
      } catch (const config::ConfigError& e) {
        throw InputError(std::string("SCPI profile: ") + e.what());
      }
      timeout_s_ = o_.timeout == "2s" ? bench_->target.timeout_s : ParseDurationS("--timeout", o_.timeout, nominal_.hz);
      if (timeout_s_ <= 0) throw InputError("argument --timeout: must be > 0");
      const bool tcp = o_.target == "scpi-tcp";
      const std::string& given = tcp ? o_.host : o_.device;
      if ((tcp ? o_.host_given : o_.device_given) && given.empty()) {
        throw InputError(std::string("argument ") + (tcp ? "--host" : "--device") + ": empty; give the source's " +
                         (tcp ? "network address" : "serial device") + " (an empty value never falls back to " +
                         bench_->limits.file + ")");
      }
      address_ = !given.empty() ? given : tcp ? bench_->target.host : bench_->target.device;
    } else {
      table_ = ReadSvocToml(o_.config);
      nominal_ = table_->nominal;
      err_ << security::LanWarnings("svoc-fault", {{"[hil] control_url", table_->control_url}, {"[hil] ops_url", table_->ops_url}});
      timeout_s_ = ParseDurationS("--timeout", o_.timeout, nominal_.hz);
      if (timeout_s_ <= 0) throw InputError("argument --timeout: must be > 0");
    }
  }

  int Events(const Plan& plan) {
    if (Real()) {
      CheckLimits(plan, bench_->limits, nominal_.hz);
      const auto steps = CompileScpi(*profile_, plan, nominal_.v_rms, nominal_.hz, OpenHold());  // may throw InputError
      if (o_.dry_run) {
        PrintScpiDryRun(plan, steps);
        return kExitOk;
      }
      if (!o_.arm) return NotArmed();
      RateReservation rate = CheckAndRecordRate(
          plan, bench_->limits, std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
      auto t = MakeScpi();
      try {
        const std::string who = t->Identify();
        out_ << "target: " << who << "\n";
        t->SendEvents(plan, out_);
      } catch (const TargetError&) {
        if (!t->sent_events()) rate.Release();  // nothing reached the source: it does not count
        throw;
      }
      return kExitOk;
    }
    if (o_.dry_run) {
      PrintVirtualDryRun(plan);
      return kExitOk;
    }
    auto v = MakeVirtual();
    const std::string who = v->Identify();
    out_ << "target: " << who << "\n";
    v->SendEvents(plan, out_);
    return kExitOk;
  }

  int Status() {
    if (!Real()) {
      auto v = MakeVirtual(false);
      out_ << v->Status();
      return kExitOk;
    }
    if (o_.dry_run) {
      out_ << "dry run: nothing is sent. " << Where() << "\nconnect, then:\n  > " << profile_->identify << "\n";
      for (const auto& l : profile_->status.before) out_ << "  > " << l << "\n";
      for (int x = 0; x < 3; ++x)
        for (const auto& l : profile_->status.per_phase)
          out_ << "  > " << Render(l, {{"phase", profile_->phase_ids[x]}}, "status") << "\n";
      for (const auto& l : profile_->status.after) out_ << "  > " << l << "\n";
      return kExitOk;
    }
    if (!o_.arm) return NotArmed();
    auto t = MakeScpi();
    const std::string who = t->Identify();
    const std::string st = t->Status();
    out_ << "target: " << who << "\n" << st;
    return kExitOk;
  }

  int Setpoint(const PowerSetpoint& sp) {
    if (Real()) {
      throw InputError("setpoint: P*, Q* go to the running controller, which only the virtual target (LCM) "
                       "reaches; an AC source has no controller");
    }
    const SetpointRating rating = RatingOfSetpoint();
    const control::SetpointCheck c = control::ValidateSetpoint(sp, rating.va);
    if (!c.ok()) throw InputError("setpoint: " + control::Describe(c) + " (" + rating.source + ")");
    Plan plan = MakeSetpointPlan(sp, At());
    if (o_.dry_run) {
      PrintVirtualDryRun(plan);
      out_ << "checked against " << rating.source << " = " << rating.va << " VA (S/3 per phase)\n";
      return kExitOk;
    }
    auto v = MakeVirtual();
    v->SendEvents(plan, out_);
    return kExitOk;
  }

  int Reset() {
    if (Real()) {
      throw InputError("reset: a latched trip is cleared in the running controller (svoc-rt), which only the "
                       "virtual target (LCM ops bus) reaches");
    }
    if (o_.dry_run) {
      out_ << "dry run: would publish on " << table_->ops_url << ":\n  " << Channels().reset
           << " reset_t{seq} and wait for " << Channels().reset_ack << "\n" << DescribeSigning() << "\n";
      return kExitOk;
    }
    auto v = MakeVirtual();
    out_ << v->ResetController() << "\n";
    return kExitOk;
  }

  // island / reconnect: the microgrid's grid breaker in svoc-plant (signed like every command).
  int Breaker(std::int8_t action) {
    const char* what = action == svoc_lcm::grid_event_t::BREAKER_OPEN ? "island" : "reconnect";
    if (Real()) {
      throw InputError(std::string(what) + ": the grid breaker is the virtual plant's (svoc-plant running a microgrid "
                       "scenario, --target virtual); an AC source has no breaker to operate");
    }
    if (o_.dry_run) {
      out_ << "dry run: would publish on " << table_->control_url << ":\n  " << io_channels::kGridEvent
           << " grid_event_t{breaker = " << static_cast<int>(action) << " (" << what << "), at_sample = "
           << (At() > 0 ? "S + " + std::to_string(std::llround(At() / table_->ts_s)) : std::string("-1 (next sample)"))
           << "} and wait for " << io_channels::kGridEventAck << "\n" << DescribeSigning() << "\n";
      return kExitOk;
    }
    auto v = MakeVirtual();
    out_ << v->Breaker(action, At()) << "\n";
    return kExitOk;
  }

  // The rating a setpoint is checked against before anything is sent, and where it comes from.
  // setpoint --scenario FILE (the microgrid scenario svoc-plant and every svoc-rt run): inverter k's
  // rating_va, as svoc-rt --inverter k is built from it (k: --inverter, or 1 when FILE has one
  // inverter). Without it: the table's controller.s_rated_va, which is svoc-rt's own rating in a
  // single-inverter run; with --inverter k, inverter k's rating is its scenario's, which svoc-fault
  // then does not know: svoc-rt k checks the setpoint against it and its refusal (over rating) comes
  // back as REJECTED, exit 1.
  struct SetpointRating {
    double va;
    std::string source;
  };
  SetpointRating RatingOfSetpoint() const {
    SetpointRating table{table_->s_rated_va, o_.config + ": controller.s_rated_va"};
    if (o_.inverter != 0 && o_.setpoint_scenario.empty()) {
      table.source += "; inverter " + std::to_string(o_.inverter) +
                      "'s own rating is its scenario's: give --scenario FILE to check against it here, else its svoc-rt does";
    }
    if (o_.setpoint_scenario.empty()) return table;
    sim::Scenario sc;
    try {
      sc = sim::LoadScenario(o_.setpoint_scenario);
    } catch (const config::ConfigError& e) {
      throw InputError(std::string("argument --scenario: ") + e.what() + "; nothing sent");
    }
    const int n = static_cast<int>(sc.microgrid.inverters.size());
    if (!sc.microgrid.present) {
      if (o_.inverter != 0) {
        throw InputError("argument --scenario: " + sc.file + " is not a microgrid scenario (no [microgrid]): --inverter " +
                         std::to_string(o_.inverter) + " needs the microgrid's; nothing sent");
      }
      return table;  // a single-inverter scenario: svoc-rt has the table's rating
    }
    const int k = o_.inverter != 0 ? o_.inverter : (n == 1 ? 1 : 0);
    if (k < 1 || k > n) {
      throw InputError("argument --inverter: " + sc.file + " has " + std::to_string(n) + " inverters: give --inverter 1.." +
                       std::to_string(n) + (o_.inverter != 0 ? " (got " + std::to_string(o_.inverter) + ")" : std::string()) +
                       "; nothing sent");
    }
    return {sc.microgrid.inverters[static_cast<std::size_t>(k - 1)].rating_va,
            sc.file + ": microgrid.inverter[" + std::to_string(k - 1) + "].rating_va (inverter " + std::to_string(k) + ")"};
  }

  double At() const { return ParseOffsetS("--at", o_.at, nominal_.hz); }
  const Nominal& nominal() const { return nominal_; }
  const Options& opt() const { return o_; }

 private:
  // The real target's address (checked before connecting): none at all is an error (the shipped bench
  // file names no address: the operator writes the bench's own). Throws InputError (exit 2, nothing sent).
  const std::string& Address() const {
    if (address_.empty()) {
      const bool tcp = o_.target == "scpi-tcp";
      throw InputError(std::string("no ") + (tcp ? "SCPI host: give --host HOST" : "serial device: give --device DEV") +
                       " or set [target] " + (tcp ? "host" : "device") + " in " + bench_->limits.file + "; nothing sent");
    }
    return address_;
  }

  // An open-ended sag (the bench allows it) is still ended by the source after max_duration_s.
  double OpenHold() const { return bench_->limits.allow_open_ended ? bench_->limits.max_duration_s : 0.0; }

  std::string Where() const {
    std::ostringstream os;
    os << "target " << o_.target << " " << (address_.empty() ? std::string("(no address set)") : address_);
    if (o_.target == "scpi-tcp") {
      os << ":" << (o_.port ? o_.port : bench_->target.port);
    } else {
      os << " @" << (o_.baud ? o_.baud : bench_->target.baud);
    }
    const std::string term = profile_->terminator == "\n" ? "LF" : profile_->terminator == "\r\n" ? "CRLF" : "CR";
    os << ", profile " << profile_->name << " (" << profile_->file << "), every line ends with " << term;
    return os.str();
  }

  int NotArmed() {
    err_ << "svoc-fault: not armed: nothing sent to the real target (" << o_.target
         << "). Add --arm to send, or --dry-run to see exactly what would be sent.\n";
    return kExitInput;
  }

  // The svoc-rt channels setpoints and resets go to (--inverter k: a microgrid's inverter k).
  io_channels::InverterChannels Channels() const {
    return o_.inverter == 0 ? io_channels::InverterChannels{} : io_channels::ChannelsOf(o_.inverter, io_channels::kMaxInverters);
  }

  // The key every command is signed with. require_auth: must load (else exit 2, nothing sent);
  // otherwise used if present, commands unsigned if not.
  std::shared_ptr<const security::Key> Key() const {
    const std::string path = security::ResolveKeyFile(o_.key_file, table_->security);
    try {
      return std::make_shared<const security::Key>(security::LoadKeyFile(path));
    } catch (const security::AuthError& e) {
      if (table_->security.require_auth) {
        throw InputError(std::string("key: ") + e.what() + " (nothing sent; key file: --key-file, $" +
                         security::kKeyFileEnv + " or " + o_.config + ": [security] key_file)");
      }
      return nullptr;
    }
  }

  // One dry-run line: how the commands would be signed.
  std::string DescribeSigning() const {
    const std::string path = security::ResolveKeyFile(o_.key_file, table_->security);
    try {
      (void)security::LoadKeyFile(path);
      return "signed: HMAC-SHA256 with the key " + path + " (auth_counter = publish time in us, auth_mac over channel + message)";
    } catch (const security::AuthError& e) {
      if (!table_->security.require_auth) return "UNSIGNED ([security] require_auth = false; key: " + std::string(e.what()) + ")";
      return std::string("key NOT usable, a real send would be refused: ") + e.what();
    }
  }

  // sends = false: status only, nothing published, no key needed.
  std::unique_ptr<VirtualTarget> MakeVirtual(bool sends = true) {
    VirtualOptions v;
    if (sends) v.key = Key();
    v.control_url = table_->control_url;
    v.ops_url = table_->ops_url;
    v.ts_s = table_->ts_s;
    v.inv = Channels();
    if (o_.inverter != 0) v.rt_name = "svoc-rt of inverter " + std::to_string(o_.inverter) + " (" + v.inv.setpoint + ")";
    v.timeout_s = timeout_s_;
    v.follow = !o_.no_follow;
    return std::make_unique<VirtualTarget>(v);
  }

  std::unique_ptr<ScpiTarget> MakeScpi() {
    LinkFactory f;
    if (o_.target == "scpi-tcp") {
      const std::string host = Address();
      const int port = o_.port ? o_.port : bench_->target.port;
      const double to = timeout_s_;
      f = [host, port, to] { return OpenTcp(host, port, to); };
    } else {
      const std::string dev = Address();
      const int baud = o_.baud ? o_.baud : bench_->target.baud;
      f = [dev, baud] { return OpenSerial(dev, baud); };
    }
    auto t = std::make_unique<ScpiTarget>(*profile_, f, nominal_.v_rms, nominal_.hz, timeout_s_);
    t->set_open_hold_s(OpenHold());
    return t;
  }

  void PrintEvents(const Plan& plan) {
    char start[32];
    std::snprintf(start, sizeof start, "+%.3f s", plan.start_delay_s);
    out_ << "plan " << plan.name << ": start " << (plan.start_delay_s > 0 ? start : "now") << ", " << plan.grid.size()
         << " grid event(s)\n";
    for (const auto& e : plan.grid) out_ << "  " << DescribeEvent(e) << "\n";
    if (plan.initial) out_ << "  initial setpoint " << DescribeSetpoint(*plan.initial) << "\n";
    for (const auto& s : plan.setpoints) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "+%.3f s", s.t_s);
      out_ << "  " << buf << "  setpoint " << DescribeSetpoint(s.sp) << "\n";
    }
  }

  void PrintScpiDryRun(const Plan& plan, const std::vector<ScpiStep>& steps) {
    out_ << "dry run: nothing is sent. " << Where() << "\n";
    PrintEvents(plan);
    out_ << "bench limits (" << bench_->limits.file << "): ok\n";
    out_ << "would connect, then send:\n";
    out_ << "  > " << profile_->identify << "    (reply must match /" << profile_->idn_pattern
         << "/, else nothing else is sent)\n";
    for (const auto& st : steps) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "at +%.3f s: ", plan.start_delay_s + st.t_s);
      out_ << buf << st.label << "\n";
      for (const auto& l : st.lines) out_ << "  > " << l << "\n";
      if (!profile_->sync_query.empty())
        out_ << "  > " << profile_->sync_query << "    (reply must be " << profile_->sync_reply << ")\n";
    }
    if (!plan.setpoints.empty()) out_ << "note: the plan's controller setpoints are not sent to an AC source\n";
  }

  void PrintVirtualDryRun(const Plan& plan) {
    out_ << "dry run: nothing is sent. target virtual: LCM " << table_->control_url << " (grid events) and "
         << table_->ops_url << " (setpoints); nominal " << nominal_.v_rms << " V, " << nominal_.hz << " Hz, Ts "
         << table_->ts_s << " s (" << o_.config << ")\n";
    PrintEvents(plan);
    out_ << DescribeSigning() << "\n";
    out_ << "would read the plant's sample S from " << io_channels::kStatusPlant << ", then publish:\n";
    for (const auto& e : plan.grid) {
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "  %s grid_event_t{at_sample = S + %lld, phases = [%d, %d, %d], clear = %d, has_residual = %d, "
                    "residual_pu = %g, has_phase_jump = %d, phase_jump_deg = %g, has_frequency = %d, frequency_hz = %g, "
                    "ramp_s = %g}\n",
                    io_channels::kGridEvent, static_cast<long long>(std::llround((plan.start_delay_s + e.t_s) / table_->ts_s)),
                    e.phases[0], e.phases[1], e.phases[2], e.clear, e.residual_pu.has_value(), e.residual_pu.value_or(0.0),
                    e.phase_jump_deg.has_value(), e.phase_jump_deg.value_or(0.0), e.frequency_hz.has_value(),
                    e.frequency_hz.value_or(0.0), e.ramp_s);
      out_ << buf;
    }
    std::vector<std::pair<double, PowerSetpoint>> sps;
    if (plan.name == "setpoint" && plan.initial) sps.emplace_back(plan.start_delay_s, *plan.initial);
    for (const auto& sp : plan.setpoints) sps.emplace_back(plan.start_delay_s + sp.t_s, sp.sp);
    for (const auto& [t, sp] : sps) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "  at +%.3f s: %s setpoint_t{p_w = [%g, %g, %g], q_var = [%g, %g, %g]}\n", t,
                    Channels().setpoint.c_str(), sp.p_w[0], sp.p_w[1], sp.p_w[2], sp.q_var[0], sp.q_var[1], sp.q_var[2]);
      out_ << buf;
    }
  }

  Options o_;
  std::ostream& out_;
  std::ostream& err_;
  std::string data_;  // the data folder (config/scpi/ profiles)
  std::optional<Bench> bench_;
  std::optional<ScpiProfile> profile_;
  std::optional<PlantTable> table_;
  Nominal nominal_;
  double timeout_s_ = 2.0;
  std::string address_;  // real target: host or device
};

int CmdList(const Options& o, std::ostream& out, std::ostream& err) {
  int rc = kExitOk;
  std::string group;
  for (const auto& f : ListPresets(o)) {
    const std::string g = f.parent_path().filename().string();
    if (g != group) {
      out << (g == "paper" ? "paper cases (scenarios/paper):\n" : "presets (scenarios/presets):\n");
      group = g;
    }
    try {
      const sim::Scenario sc = sim::LoadScenario(f.string());
      char buf[64];
      std::snprintf(buf, sizeof buf, "  %-28s ", sc.name.c_str());
      out << buf << sc.description << "\n";
    } catch (const config::ConfigError& e) {
      err << "svoc-fault: malformed scenario: " << e.what() << "\n";
      rc = kExitInput;
    }
  }
  return rc;
}

int CmdShow(const Options& o, std::ostream& out) {
  const sim::Scenario sc = LoadNamedScenario(o, o.name);
  out << sc.name << " (" << sc.file << ")\n  " << sc.description << "\n  duration " << sc.duration_s << " s\n";
  out << "  initial setpoint " << DescribeSetpoint(sc.initial) << "\n";
  for (const auto& s : sc.setpoints) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "+%.3f s", s.t_s);
    out << "  " << buf << "  setpoint " << DescribeSetpoint(s.sp) << "\n";
  }
  for (const auto& e : sc.grid) out << "  " << DescribeEvent(e) << (e.label.empty() ? "" : "   (" + e.label + ")") << "\n";
  return kExitOk;
}

std::array<double, 3> PerPhase(const std::string& arg, const std::string& s, bool reactive) {
  std::array<double, 3> v{};
  std::stringstream ss(s);
  std::string item;
  int n = 0;
  while (std::getline(ss, item, ',')) {
    if (n >= 3) break;
    v[n++] = reactive ? ParseReactiveVar(arg, item) : ParsePowerW(arg, item);
  }
  if (n != 3 || std::count(s.begin(), s.end(), ',') != 2) {
    throw InputError("argument " + arg + ": \"" + s + "\": expected three comma-separated values for phases a,b,c (e.g. " +
                     (reactive ? "100var,0var,0var" : "200W,200W,200W") + ")");
  }
  return v;
}

// The first word of the command line that is neither an option nor an option's value, if it is not
// a subcommand: "unknown subcommand ..." (CLI11 alone says "A subcommand is required"). "" otherwise.
std::string UnknownSubcommand(const CLI::App& app, const std::vector<std::string>& args) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("-", 0) == 0) {
      const CLI::Option* opt = a.find('=') == std::string::npos ? app.get_option_no_throw(a) : nullptr;
      if (opt && opt->get_type_size() > 0) ++i;  // its value
      continue;
    }
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      if (sub->check_name(a)) return "";
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    return "unknown subcommand \"" + a + "\" (allowed: " + names + ", fault; svoc-fault --help)";
  }
  return "";
}

// Parses the command line: nothing (go on), or the exit code (--help: 0; malformed: 2, nothing sent).
std::optional<int> Parse(CLI::App& app, const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  std::vector<std::string> argv_s{"svoc-fault"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<const char*> argv;
  for (const auto& s : argv_s) argv.push_back(s.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::CallForHelp& e) {  // --help (per subcommand too): exit 0
    (void)app.exit(e, out, err);
    return kExitOk;
  } catch (const CLI::CallForAllHelp& e) {
    (void)app.exit(e, out, err);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    const std::string unknown = UnknownSubcommand(app, args);
    if (!unknown.empty()) {
      err << "svoc-fault: " << unknown << "\n";
    } else {
      (void)app.exit(e, out, err);
    }
    return kExitInput;
  }
  return std::nullopt;
}

// keygen: a new key where --key-file / $SVOC_KEY_FILE / [security] key_file say (never overwrites one).
int CmdKeygen(const Options& o, std::ostream& out) {
  const std::string path = !o.keygen_path.empty() ? security::ExpandHome(o.keygen_path)
                                                  : security::ResolveKeyFile(o.key_file, ReadSvocToml(o.config).security);
  try {
    security::WriteKeyFile(path);
  } catch (const security::AuthError& e) {
    throw InputError(std::string("keygen: ") + e.what());
  }
  out << "wrote a new 32-byte key to " << path << " (mode 0600). svoc-rt, svoc-plant and svoc-fault must all use "
      << "this file: --key-file, $" << security::kKeyFileEnv << " or [security] key_file\n";
  return kExitOk;
}

// sag: the event's arguments from the command line (units relative to the target's nominal V and f).
SagArgs SagFromOptions(const Options& o, const Runner& r) {
  const Nominal& nominal = r.nominal();
  SagArgs a;
  a.phases = Phases("PHASES", o.phases);
  if (!o.residual.empty()) a.residual_pu = ParseResidualPu("RESIDUAL", o.residual, nominal.v_rms);
  if (!o.for_.empty()) a.for_s = ParseDurationS("--for", o.for_, nominal.hz);
  a.ramp_s = ParseDurationS("--ramp", o.ramp, nominal.hz);
  if (!o.jump.empty()) a.jump_deg = ParseAngleDeg("--jump", o.jump);
  if (!o.freq.empty()) a.frequency_hz = ParseFrequencyHz("--freq", o.freq);
  a.at_s = r.At();
  return a;
}

// setpoint: totals (--p / --q, split equally) or per phase (--p-phase / --q-phase), not both.
PowerSetpoint SetpointFromOptions(const Options& o) {
  const bool total = !o.p_total.empty() || !o.q_total.empty();
  const bool per = !o.p_phase.empty() || !o.q_phase.empty();
  if (total && per) throw InputError("setpoint: give --p/--q (totals) or --p-phase/--q-phase, not both");
  if (!total && !per) throw InputError("setpoint: give --p/--q (totals, e.g. --p 600W) or --p-phase/--q-phase");
  PowerSetpoint sp;
  if (total) {
    return PowerSetpoint::Total(o.p_total.empty() ? 0.0 : ParsePowerW("--p", o.p_total),
                                         o.q_total.empty() ? 0.0 : ParseReactiveVar("--q", o.q_total));
  }
  if (!o.p_phase.empty()) {
    const auto v = PerPhase("--p-phase", o.p_phase, false);
    sp.p_w = {v[0], v[1], v[2]};
  }
  if (!o.q_phase.empty()) {
    const auto v = PerPhase("--q-phase", o.q_phase, true);
    sp.q_var = {v[0], v[1], v[2]};
  }
  return sp;
}

}  // namespace

// --inverter K: "" if usable, else why (K outside 1..kMaxInverters, or a command that is not one inverter's).
std::string CheckInverter(int k, bool per_inverter, const CLI::App& app) {
  if (k < 1 || k > io_channels::kMaxInverters) {
    return "--inverter: " + std::to_string(k) + " is not an inverter: allowed 1.." +
           std::to_string(io_channels::kMaxInverters) + " (a microgrid HIL's inverter; leave it out for a single-inverter run); nothing sent";
  }
  if (!per_inverter) {
    const auto subs = app.get_subcommands();
    return "--inverter: `" + (subs.empty() ? std::string("?") : subs.front()->get_name()) +
           "` is not one inverter's command (--inverter goes with setpoint, reset and run's setpoints; grid events, "
           "island, reconnect and status are svoc-plant's, shared by every inverter); nothing sent";
  }
  return "";
}

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err, const std::string& data_dir) {
  Options o;
  o.bench = data_dir + "/config/bench.toml";
  o.config = data_dir + "/config/svoc.toml";
  o.scenarios = data_dir + "/scenarios";

  CLI::App app{"svoc-fault: inject grid events (sags, faults, phase jumps, frequency changes) into the virtual grid\n"
               "emulator (svoc-plant over LCM) or a real programmable AC source (SCPI over TCP or serial).",
               "svoc-fault"};
  app.footer(std::string(kExitCodes) + "\nThe defaults of --bench, --config, --scenarios and the SCPI profiles come from the "
             "data folder " + data_dir + " (installed: <prefix>/share/svoc-hil; from the build tree: the source tree).");
  app.require_subcommand(1);
  app.fallthrough();
  app.add_option("--target", o.target, "virtual (LCM to svoc-plant), scpi-tcp or scpi-serial")
      ->check(CLI::IsMember({"virtual", "scpi-tcp", "scpi-serial"}))
      ->capture_default_str();
  app.add_option("--host", o.host, "SCPI host (default: config/bench.toml [target] host)");
  app.add_option("--port", o.port, "SCPI TCP port (default: bench.toml, usually 5025)")->check(CLI::Range(1, 65535));
  app.add_option("--device", o.device, "serial device (default: bench.toml [target] device)");
  app.add_option("--baud", o.baud, "serial baud rate (default: bench.toml)")->check(CLI::Range(1200, 921600));
  app.add_option("--profile", o.profile, "SCPI vendor profile: a name in config/scpi/ (chroma_61800, pacific_power, "
                                         "ametek_ci) or a .toml path (default: bench.toml)");
  app.add_option("--bench", o.bench, "bench limits and target (config/bench.toml)")->capture_default_str();
  app.add_option("--config", o.config, "parameter table, for the virtual target's nominal V, f and rating")->capture_default_str();
  app.add_option("--scenarios", o.scenarios, "scenario directory with paper/ and presets/")->capture_default_str();
  app.add_option("--timeout", o.timeout, "reply / acknowledgement timeout (ms, s; SCPI default: bench.toml timeout_s)")->capture_default_str();
  app.add_flag("--arm", o.arm, "really send to a real (SCPI) target; without it nothing is sent");
  app.add_flag("--dry-run", o.dry_run, "print exactly what would be sent, send nothing");
  app.add_option("--key-file", o.key_file, "virtual: the key grid events and setpoints are signed with (default: $SVOC_KEY_FILE, "
                                           "else [security] key_file of --config)");
  app.add_option("--inverter", o.inverter, "virtual: setpoint, reset and a run's setpoints go to inverter K (1..4) of a "
                 "microgrid HIL (svoc-rt --inverter K: SVOC_SETPOINT_K, SVOC_RESET_K), signed with --key-file (that "
                 "inverter's key); default: the single-inverter channels");
  app.add_flag("--no-follow", o.no_follow, "virtual: return after the acknowledgements, do not follow the plant "
                                          "until every event is applied");

  auto* sag = app.add_subcommand("sag", "sag or fault on a phase set: residual voltage, for a duration or until cleared");
  sag->alias("fault");
  sag->footer(kExitCodes);
  sag->add_option("PHASES", o.phases, "a, b, c, ab, bc, ca or abc")->required();
  sag->add_option("RESIDUAL", o.residual, "residual voltage: 0.1pu, 5V (rms) or 10% of nominal, in [0, 1.2] pu");
  sag->add_option("--for", o.for_, "duration (ms, s, cycles) from the onset to the clear; absent: until `clear`");
  sag->add_option("--ramp", o.ramp, "linear ramp of the onset (and of the clear) (ms, s, cycles)")->capture_default_str();
  sag->add_option("--jump", o.jump, "relative phase jump, deg in [-180, 180] (e.g. 30deg)");
  sag->add_option("--freq", o.freq, "new frequency, Hz in [45, 55] (e.g. 49.5Hz)");
  sag->add_option("--at", o.at, "start: now, or an offset +2s / +500ms / +10cycles")->capture_default_str();

  auto* clear = app.add_subcommand("clear", "back to nominal amplitude and frequency");
  clear->footer(kExitCodes);
  clear->add_option("PHASES", o.clear_phases, "a, b, c, ab, bc, ca or abc")->capture_default_str();
  clear->add_option("--ramp", o.ramp, "linear ramp back to nominal (ms, s, cycles)")->capture_default_str();
  clear->add_option("--at", o.at, "start: now, or an offset +2s")->capture_default_str();

  auto* run = app.add_subcommand("run", "play a scenario file or preset (the offline simulator's format), with progress");
  run->footer(kExitCodes);
  run->add_option("SCENARIO", o.scenario, "a scenario .toml file, or a preset name (see `list`)")->required();
  run->add_option("--at", o.at, "start: now, or an offset +2s")->capture_default_str();

  auto* list = app.add_subcommand("list", "list the presets: the paper cases, IEC 61000-4-34 class 3 dips, LVRT matrix");
  list->footer(kExitCodes);
  auto* show = app.add_subcommand("show", "show one preset's events");
  show->footer(kExitCodes);
  show->add_option("NAME", o.name, "preset name (see `list`) or scenario file")->required();

  auto* status = app.add_subcommand("status", "what the grid emulator / AC source is doing now");
  status->footer(kExitCodes);

  auto* setp = app.add_subcommand("setpoint", "change P*, Q* of the running controller (total or per phase)");
  setp->footer(kExitCodes);
  setp->add_option("--p", o.p_total, "total P*, split equally (W, kW), e.g. 600W");
  setp->add_option("--q", o.q_total, "total Q*, split equally (var, kvar)");
  setp->add_option("--p-phase", o.p_phase, "P* per phase a,b,c, e.g. 200W,100W,300W");
  setp->add_option("--q-phase", o.q_phase, "Q* per phase a,b,c, e.g. 0var,50var,0var");
  setp->add_option("--at", o.at, "start: now, or an offset +2s")->capture_default_str();
  setp->add_option("--scenario", o.setpoint_scenario, "the microgrid scenario the bench runs: P*, Q* are checked against "
                   "inverter K's rating_va (--inverter K) before sending; without it against [controller] s_rated_va");

  auto* reset = app.add_subcommand("reset", "operator reset of svoc-rt's latched trip (protection, measurement "
                                   "timeout, overrun): the controller synchronises again, then enables the gates");
  reset->footer(kExitCodes);
  auto* island = app.add_subcommand("island", "open the microgrid's grid breaker (svoc-plant running a microgrid scenario): "
                                   "the inverters carry the island's load on their own");
  island->footer(kExitCodes);
  island->add_option("--at", o.at, "when: now, or an offset in plant time +2s / +500ms / +10cycles")->capture_default_str();
  auto* reconnect = app.add_subcommand("reconnect", "close the grid breaker through svoc-plant's synchronism check (ANSI "
                                      "25): the inverters resynchronise and the breaker closes once |df|, |dphi| and "
                                      "|dV| have held inside their windows; refused, with the reading, if not within "
                                      "the scenario's operator_timeout_s");
  reconnect->footer(kExitCodes);
  reconnect->add_option("--at", o.at, "when: now, or an offset in plant time +2s")->capture_default_str();
  auto* keygen = app.add_subcommand("keygen", "write a new random command-authentication key (hex, mode 0600); never "
                                             "overwrites one");
  keygen->footer(kExitCodes);
  keygen->add_option("PATH", o.keygen_path, "where (default: --key-file, else $SVOC_KEY_FILE, else [security] key_file)");

  if (const std::optional<int> rc = Parse(app, args, out, err)) return *rc;
  o.host_given = app.count("--host") > 0;
  o.device_given = app.count("--device") > 0;
  if (app.count("--inverter") > 0) {
    if (const std::string why = CheckInverter(o.inverter, *setp || *reset || *run, app); !why.empty()) {
      err << "svoc-fault: " << why << "\n";
      return kExitInput;
    }
  }

  try {
    if (*list) return CmdList(o, out, err);
    if (*show) return CmdShow(o, out);
    if (*keygen) return CmdKeygen(o, out);

    Runner r(o, out, err, data_dir);
    r.Prepare();
    const double hz = r.nominal().hz;
    if (*sag) return r.Events(MakeSagPlan(SagFromOptions(o, r)));
    if (*clear) {
      return r.Events(MakeClearPlan(Phases("PHASES", o.clear_phases), ParseDurationS("--ramp", o.ramp, hz), r.At()));
    }
    if (*run) {
      const sim::Scenario sc = LoadNamedScenario(o, o.scenario);
      out << "scenario " << sc.name << " (" << sc.file << "): " << sc.description << "\n";
      return r.Events(PlanFromScenario(sc, r.At()));
    }
    if (*status) return r.Status();
    if (*reset) return r.Reset();
    if (*island) return r.Breaker(svoc_lcm::grid_event_t::BREAKER_OPEN);
    if (*reconnect) return r.Breaker(svoc_lcm::grid_event_t::BREAKER_RECONNECT);
    if (*setp) return r.Setpoint(SetpointFromOptions(o));
    return kExitInput;
  } catch (const FaultError& e) {
    err << "svoc-fault: " << e.what() << "\n";
    return e.exit_code();
  } catch (const config::ConfigError& e) {
    err << "svoc-fault: " << e.what() << "\n";
    return kExitInput;
  } catch (const std::exception& e) {
    err << "svoc-fault: " << e.what() << "\n";
    return kExitTarget;
  }
}

}  // namespace svoc::fault
