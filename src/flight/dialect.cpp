#include "slung/flight/dialect.hpp"

#include <stdexcept>

namespace slung::flight {
namespace {

struct DialectEntry {
  FlightParams::Autopilot autopilot;
  std::unique_ptr<AutopilotDialect> (*make)(std::uint32_t mode_number);
};
// one line per autopilot
constexpr DialectEntry kDialects[] = {
    {FlightParams::Autopilot::kArduPilot, make_ardupilot_dialect},
    {FlightParams::Autopilot::kPx4, make_px4_dialect},
};

}  // namespace

std::unique_ptr<AutopilotDialect> make_dialect(FlightParams::Autopilot autopilot,
                                               std::uint32_t mode_number) {
  for (const DialectEntry& d : kDialects)
    if (d.autopilot == autopilot) return d.make(mode_number);
  throw std::logic_error("flight.autopilot: no dialect registered");
}

}  // namespace slung::flight
