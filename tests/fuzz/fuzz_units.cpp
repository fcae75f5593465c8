// Fuzzes svoc-fault's command-line quantity parser (rt_app/fault/units.cpp): residual ("10%", "0.1pu",
// "23V"), durations ("3cyc", "500ms", "2s"), angles, frequencies, offsets ("now", "+20ms"), powers.
// Input: [function selector][text...].
// Invariants: the only exception is InputError, whose message starts with "argument <name>: " and
// quotes the text; a parsed value is finite and inside the documented range of its function; parsing
// is deterministic.
#include <string>

#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/units.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc::fault;
using svoc::fuzz::InRange;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  svoc::fuzz::Reader in(data, size);
  const int which = in.U8() % 8;
  std::string text = in.Rest();
  text = text.substr(0, text.find('\0'));  // a command-line argument ends at its NUL
  static const char* const kArg[8] = {"RESIDUAL", "--for", "--jump", "--freq", "--at", "--p", "--q", "--quantity"};
  auto run = [&]() -> double {
    switch (which) {
      case 0: return ParseResidualPu(kArg[0], text, 50.0);
      case 1: return ParseDurationS(kArg[1], text, 50.0);
      case 2: return ParseAngleDeg(kArg[2], text);
      case 3: return ParseFrequencyHz(kArg[3], text);
      case 4: return ParseOffsetS(kArg[4], text, 50.0);
      case 5: return ParsePowerW(kArg[5], text);
      case 6: return ParseReactiveVar(kArg[6], text);
      default: {
        const Quantity q = ParseQuantity(kArg[7], text, {"V", "cycles", "%"});
        FUZZ_CHECK(q.unit == "V" || q.unit == "cycles" || q.unit == "%", "unit \"%s\"", q.unit.c_str());
        return q.value;
      }
    }
  };
  double v = 0.0;
  try {
    v = run();
  } catch (const InputError& e) {
    const std::string m = e.what();
    const std::string head = std::string("argument ") + kArg[which] + ": \"";
    FUZZ_CHECK(svoc::fuzz::StartsWith(m, head), "error does not name the argument: %s", m.c_str());
    FUZZ_CHECK(m.compare(head.size(), text.size(), text) == 0, "error does not quote the text: %s", m.c_str());
    return 0;
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "not an InputError: %s", e.what());
  }
  static const double kLo[8] = {0.0, 0.0, -180.0, 45.0, 0.0, -1e5, -1e5, -1e308};
  static const double kHi[8] = {1.2, 3600.0, 180.0, 55.0, 3600.0, 1e5, 1e5, 1e308};
  FUZZ_CHECK(InRange(v, kLo[which], kHi[which]), "function %d: \"%s\" -> %g", which, text.c_str(), v);
  FUZZ_CHECK(run() == v, "not deterministic");
  return 0;
}
