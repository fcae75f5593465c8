#include "rt_app/control/protection.hpp"

#include <sstream>

#include "rt_app/common/names.hpp"

namespace svoc::control {

static_assert(names::kTripCauses.size() == static_cast<std::size_t>(kLastTripCause) + 1,
              "common/names.hpp kTripCauses lists every TripCause in its order");

const char* TripCauseName(TripCause c) noexcept { return names::NameOf(names::kTripCauses, static_cast<int>(c)); }

std::string Describe(const TripInfo& t) {
  if (!t.tripped()) return "not tripped";
  std::ostringstream os;
  os << TripCauseName(t.cause) << " trip";
  const char* unit = "";
  const char* what = "";
  switch (t.cause) {
    case TripCause::kOvercurrent: unit = " A"; what = "|i_inv|"; break;
    case TripCause::kDcUndervoltage: unit = " V"; what = "v_dc"; break;
    case TripCause::kDcOvervoltage: unit = " V"; what = "v_dc"; break;
    case TripCause::kPccOvervoltage: unit = " V peak"; what = "PCC amplitude"; break;
    case TripCause::kLossOfSync: unit = " turns"; what = "slip against the grid"; break;
    case TripCause::kStaleMeasurements: unit = " samples"; what = "consecutive bad samples"; break;
    case TripCause::kMeasurementTimeout: unit = " ms"; what = "time without a measurement"; break;
    case TripCause::kOverrun: unit = " cycles"; what = "consecutive overruns"; break;
    case TripCause::kBoardTrip: unit = ""; what = "board status bits"; break;
    case TripCause::kFrequencyOutOfRange: unit = " Hz"; what = "oscillator frequency"; break;
    case TripCause::kNone: break;
  }
  if (t.what) what = t.what;
  os << ": ";
  if (t.phase >= 0) os << "phase " << static_cast<char>('a' + t.phase) << " ";
  const char* cmp = t.reached ? " reached the limit of " : t.value < t.limit ? " < " : " > ";
  os << what << " = " << t.value << unit << cmp << t.limit << unit << " at sample "
     << t.sample << "; gates disabled, operator reset required";
  return os.str();
}

}  // namespace svoc::control
