#include "rt_app/fault/target.hpp"

#include <chrono>
#include <cstring>
#include <cstdio>
#include <ostream>
#include <regex>
#include <sstream>
#include <thread>

#include "rt_app/fault/errors.hpp"

namespace svoc::fault {

std::atomic<bool>& InterruptFlag() {
  static std::atomic<bool> flag{false};
  return flag;
}

std::atomic<int>& InterruptSignal() {
  static std::atomic<int> sig{0};
  return sig;
}

std::string InterruptedText() {
  const int sig = InterruptSignal().load();
  const char* abbrev = sig > 0 ? sigabbrev_np(sig) : nullptr;
  return abbrev ? std::string("interrupted by SIG") + abbrev : std::string("interrupted");
}

std::string Printable(const std::string& reply) {
  std::string out;
  out.reserve(reply.size());
  for (const char ch : reply) {
    const auto u = static_cast<unsigned char>(ch);
    if (u < 0x20 || u >= 0x7F) {  // control bytes, DEL and every non-ASCII byte (no raw UTF-8 / escapes)
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", u);
      out += b;
    } else {
      out += ch;
    }
  }
  return out;
}

bool IsQuery(const std::string& line) {
  const std::string head = line.substr(0, line.find(' '));
  return !head.empty() && head.back() == '?';
}

namespace {

// Sleeps until `t`, in slices, so that an interrupt stops the wait.
void SleepUntil(std::chrono::steady_clock::time_point t) {
  while (std::chrono::steady_clock::now() < t) {
    if (InterruptFlag().load()) throw TargetError(InterruptedText());
    const auto left = t - std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(left, std::chrono::milliseconds(10)));
  }
  if (InterruptFlag().load()) throw TargetError(InterruptedText());
}

}  // namespace

ScpiTarget::ScpiTarget(ScpiProfile profile, LinkFactory connect, double v_nom, double f_nom, double timeout_s)
    : p_(std::move(profile)), connect_(std::move(connect)), v_nom_(v_nom), f_nom_(f_nom), timeout_s_(timeout_s) {}

void ScpiTarget::Connect() {
  if (!link_) link_ = connect_();
}

std::string ScpiTarget::Send(const std::string& line) {
  Connect();
  link_->Write(line + p_.terminator);
  if (!IsQuery(line)) return "";
  return link_->ReadLine(timeout_s_);
}

void ScpiTarget::Sync() {
  if (p_.sync_query.empty()) return;
  const std::string r = Send(p_.sync_query);
  if (r != p_.sync_reply) {
    throw TargetError(link_->Describe() + ": " + p_.sync_query + " answered \"" + Printable(r) + "\", expected \"" + p_.sync_reply + "\"");
  }
}

std::string ScpiTarget::Identify() {
  const std::string idn = Send(p_.identify);
  if (!std::regex_search(idn, std::regex(p_.idn_pattern, std::regex::ECMAScript | std::regex::icase))) {
    throw TargetError(link_->Describe() + ": " + p_.identify + " answered \"" + Printable(idn) + "\", which does not match the " +
                      "profile " + p_.name + " (pattern \"" + p_.idn_pattern + "\", " + p_.file +
                      "); nothing else was sent");
  }
  identified_ = true;
  return idn;
}

std::string ScpiTarget::Recover() noexcept {
  const auto lines = RestoreLines(p_, v_nom_, f_nom_);
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      if (attempt == 1) {
        link_.reset();
        Connect();
        (void)Identify();
      }
      for (const auto& l : lines) (void)Send(l);
      Sync();
      return "restored nominal on all phases (" + std::to_string(lines.size()) + " lines: abort + restore" +
             (attempt == 1 ? ", after reconnecting" : "") + ")";
    } catch (const std::exception& e) {
      if (attempt == 1) {
        return std::string("COULD NOT restore nominal (") + e.what() +
               "): CHECK THE SOURCE, restore it by hand or with `svoc-fault clear abc --arm`";
      }
    }
  }
  return "COULD NOT restore nominal";
}

void ScpiTarget::SendEvents(const Plan& plan, std::ostream& progress) {
  const auto steps = CompileScpi(p_, plan, v_nom_, f_nom_, open_hold_s_);
  if (!identified_) (void)Identify();
  if (!plan.setpoints.empty() || (plan.initial && plan.name != "setpoint")) {
    progress << "note: the plan's controller setpoints are not sent (an AC source has no controller)\n";
  }
  const auto t0 = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                          std::chrono::duration<double>(plan.start_delay_s));
  std::size_t k = 0;
  try {
    double busy_until = 0.0;
    for (k = 0; k < steps.size(); ++k) {
      const ScpiStep& st = steps[k];
      SleepUntil(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(st.t_s)));
      char head[64];
      std::snprintf(head, sizeof head, "[+%.3f s] %zu/%zu ", st.t_s, k + 1, steps.size());
      progress << head << st.label << " ... " << std::flush;
      sent_any_ = true;
      for (const auto& l : st.lines) {
        const std::string r = Send(l);
        if (IsQuery(l)) progress << "\n    " << l << " -> " << Printable(r);
      }
      Sync();
      progress << "ok\n" << std::flush;
      busy_until = std::max(busy_until, st.t_s + st.busy_s);
    }
    const double end = std::max(plan.end_s, busy_until);
    if (end > 0.0) {
      SleepUntil(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(end)));
      char tail[64];
      std::snprintf(tail, sizeof tail, "[+%.3f s] done\n", end);
      progress << tail;
    }
  } catch (const TargetError& e) {
    progress << "FAILED\n";
    std::string msg = std::string(e.what()) + " (at step " + std::to_string(k + 1) + "/" + std::to_string(steps.size()) + ")";
    if (sent_any_) {
      msg += "; " + Recover();
    } else {
      msg += "; nothing had been sent yet";
    }
    throw TargetError(msg);
  }
}

std::string ScpiTarget::Status() {
  if (!identified_) (void)Identify();
  std::vector<std::string> lines;
  std::map<std::string, std::string> once{{"v_nom", ""}, {"f_nom", ""}, {"f", ""}, {"program", std::to_string(p_.program)}};
  for (const auto& t : p_.status.before) lines.push_back(Render(t, once, p_.file + ": ops.status.before"));
  for (int x = 0; x < 3; ++x) {
    auto c = once;
    c["phase"] = p_.phase_ids[x];
    for (const auto& t : p_.status.per_phase) lines.push_back(Render(t, c, p_.file + ": ops.status.per_phase"));
  }
  for (const auto& t : p_.status.after) lines.push_back(Render(t, once, p_.file + ": ops.status.after"));
  std::ostringstream os;
  for (const auto& l : lines) {
    const std::string r = Send(l);
    if (IsQuery(l)) os << l << " -> " << Printable(r) << "\n";
  }
  return os.str();
}

}  // namespace svoc::fault
