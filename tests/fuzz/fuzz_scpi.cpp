// Fuzzes svoc-fault's handling of what a grid emulator answers (rt_app/fault/target.cpp ScpiTarget,
// link.cpp TakeLine): the input is the byte stream the source sends back, served in reads of a fuzzed
// size through an in-memory Link, while ScpiTarget runs Identify (*IDN? against the profile's
// pattern), Status (queries) or SendEvents (a step / frequency change / clear at t = 0, each step
// followed by the profile's sync query) with one of the profiles of config/scpi/.
// Input: [profile][operation][read size][reply bytes...].
// Invariants: only TargetError / InputError come out, with a non-empty message; every line written is
// exactly one line plus the profile's terminator; nothing but the identify query is ever written
// before a reply that matches the profile's *IDN? pattern; a failed identification names the profile
// and wrote nothing else; replies quoted in errors, status and progress have their control bytes
// escaped (fault::Printable); a wrong sync answer names the sync query; a failure after the source was
// changed reports the recovery (restored / COULD NOT restore).
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/link.hpp"
#include "rt_app/fault/plan.hpp"
#include "rt_app/fault/scpi_profile.hpp"
#include "rt_app/fault/target.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc;

namespace {

std::vector<fault::ScpiProfile>& Profiles() {
  static auto* v = [] {
    auto* p = new std::vector<fault::ScpiProfile>;
    for (const char* n : {"ametek_ci", "chroma_61800", "pacific_power"})
      p->push_back(fault::LoadProfile(std::string(SVOC_SOURCE_DIR "/config/scpi/") + n + ".toml"));
    return p;
  }();
  return *v;
}

struct Wire {  // shared by every connection of one run (a reconnect continues the same stream)
  std::string stream;
  std::size_t pos = 0, chunk = 1;
  std::vector<std::string> written;  // lines as written, with terminator
  std::vector<std::string> replies;  // reply to written[i] ("" if none was read)
  int connects = 0;
};

class FakeLink : public fault::Link {
 public:
  explicit FakeLink(Wire* w) : w_(w) {}
  void Write(const std::string& bytes) override {
    w_->written.push_back(bytes);
    w_->replies.emplace_back();
  }
  std::string ReadLine(double) override {
    for (;;) {
      std::string line;
      if (fault::TakeLine(&buf_, &line)) {
        FUZZ_CHECK(line.find('\n') == std::string::npos, "a reply line holds LF");
        if (!w_->replies.empty()) w_->replies.back() = line;
        return line;
      }
      if (w_->pos >= w_->stream.size()) throw fault::TargetError("fake: no reply within 1 s");
      const std::size_t n = std::min(w_->chunk, w_->stream.size() - w_->pos);
      buf_.append(w_->stream, w_->pos, n);
      w_->pos += n;
    }
  }
  std::string Describe() const override { return "fake"; }

 private:
  Wire* w_;
  std::string buf_;
};

bool Has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  svoc::fuzz::Reader in(data, size);
  const fault::ScpiProfile& p = Profiles()[in.U8() % Profiles().size()];
  const int op = in.U8() % 5;
  Wire w;
  w.chunk = 1 + in.U8() % 64;
  w.stream = in.Rest();
  fault::ScpiTarget target(p, [&w] { ++w.connects; return std::make_unique<FakeLink>(&w); }, 230.0, 50.0, 1.0);

  std::string error, shown;
  bool input_error = false;
  std::ostringstream progress;
  try {
    if (op == 0) {
      const std::string idn = target.Identify();
      FUZZ_CHECK(std::regex_search(idn, std::regex(p.idn_pattern, std::regex::ECMAScript | std::regex::icase)),
                 "identified \"%s\" against %s", idn.c_str(), p.idn_pattern.c_str());
    } else if (op == 1) {
      shown = target.Status();
    } else {
      fault::Plan plan;
      if (op == 2) {
        fault::SagArgs a;
        a.phases = {true, false, false};
        a.residual_pu = 0.5;
        plan = fault::MakeSagPlan(a);
      } else if (op == 3) {
        fault::SagArgs a;
        a.phases = {true, true, true};
        a.frequency_hz = 49.5;
        plan = fault::MakeSagPlan(a);
      } else {
        plan = fault::MakeClearPlan({true, true, true}, 0.0, 0.0);
      }
      target.SendEvents(plan, progress);
    }
  } catch (const fault::TargetError& e) {
    error = e.what();
  } catch (const fault::InputError& e) {
    error = e.what();
    input_error = true;
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "not a TargetError / InputError: %s", e.what());
  }

  // Every write is one line with the profile's terminator.
  for (const auto& l : w.written) {
    FUZZ_CHECK(l.size() > p.terminator.size() && l.compare(l.size() - p.terminator.size(), p.terminator.size(),
                                                           p.terminator) == 0,
               "line without terminator");
    const std::string body = l.substr(0, l.size() - p.terminator.size());
    FUZZ_CHECK(body.find('\n') == std::string::npos && body.find('\r') == std::string::npos, "a line holds LF/CR");
  }
  // Nothing but *IDN? before a matching identification.
  const std::regex idn_re(p.idn_pattern, std::regex::ECMAScript | std::regex::icase);
  bool identified = false;
  for (std::size_t i = 0; i < w.written.size(); ++i) {
    const bool is_idn = w.written[i] == p.identify + p.terminator;
    FUZZ_CHECK(is_idn || identified, "\"%s\" written before the source was identified", w.written[i].c_str());
    if (is_idn) identified = std::regex_search(w.replies[i], idn_re);
  }
  // Replies are shown with control bytes escaped: nothing cuts a message short or drives the terminal.
  for (const std::string* t : {&error, &shown}) {
    for (const char ch : *t) {
      const auto u = static_cast<unsigned char>(ch);
      FUZZ_CHECK(u == '\n' || (u >= 0x20 && u != 0x7F), "control byte 0x%02X in \"%s\"", u, fault::Printable(*t).c_str());
    }
  }
  const std::string prog = progress.str();
  for (const char ch : prog) FUZZ_CHECK(ch == '\n' || static_cast<unsigned char>(ch) >= 0x20, "control byte in the progress");
  if (error.empty()) return 0;
  FUZZ_CHECK(!input_error || w.written.empty() || op >= 2, "InputError after writing");
  // Classified by the message's head, which the reply (quoted inside) cannot forge.
  const std::string idn_head = "fake: " + p.identify + " answered \"";
  const std::string sync_head = "fake: " + p.sync_query + " answered \"";
  if (svoc::fuzz::StartsWith(error, idn_head)) {
    FUZZ_CHECK(Has(error, "which does not match the profile " + p.name) && Has(error, p.file),
               "identification error names no profile: %s", error.c_str());
    FUZZ_CHECK(!w.written.empty() && w.written.back() == p.identify + p.terminator, "wrote after a failed *IDN?");
  } else if (svoc::fuzz::StartsWith(error, "fake: ") && Has(error, " answered \"")) {
    FUZZ_CHECK(!p.sync_query.empty() && svoc::fuzz::StartsWith(error, sync_head), "answer error names no query: %s",
               error.c_str());
  }
  // SendEvents: once a step was sent, a failure reports the recovery.
  if (op >= 2 && !input_error && Has(progress.str(), "...") && !Has(error, "nothing had been sent yet")) {
    FUZZ_CHECK(Has(error, "restored nominal") || Has(error, "COULD NOT restore"), "no recovery report: %s",
               error.c_str());
  }
  return 0;
}
