#pragma once
// What differs between the autopilots the flight bridge speaks to: the mode it commands in,
// the hold it hands the vehicle over with, the range of its hover throttle, what it needs
// before the start, and how slung sitl plays it. One interface, one part per autopilot
// (dialect_ardupilot.cpp, dialect_px4.cpp), each registered by one line in dialect.cpp.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "slung/io/mavlink.hpp"
#include "slung/sim/safety_bounds.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::flight {

/// The hand-over's hold where the vehicle is.
struct HoldCommand {
  /// false: a position target (SET_POSITION_TARGET_LOCAL_NED, position only), which the
  /// autopilot applies in the commanded mode only; true: a mode change (DO_SET_MODE with
  /// `set_mode`), sent only once a HEARTBEAT after the stop still reports the commanded mode
  bool mode_change = false;
  std::array<float, 7> set_mode{};
  const char* sent = "";  ///< fly.json's on_stop.sent
};

class AutopilotDialect {
 public:
  virtual ~AutopilotDialect() = default;
  /// the vehicle's HEARTBEAT custom_mode is the one slung commands in
  virtual bool commandable(std::uint32_t custom_mode) const = 0;
  /// the commanded mode in a refusal: "OFFBOARD", "the guided mode 4"
  virtual std::string commanded_mode_name() const = 0;
  /// the custom_mode the take-off asks for (DO_SET_MODE), where the dialect takes off
  virtual std::uint32_t guided_mode() const = 0;
  /// --read-params and --sitl-takeoff speak this autopilot's parameters and commands
  virtual bool ardupilot_parameters() const = 0;
  /// the autopilot's own range for its hover throttle (MOT_THST_HOVER, MPC_THR_HOVER)
  virtual const safety::Bound& hover_throttle_range() const = 0;
  /// level hover set-points stream while fly waits to start (the mode needs them first)
  virtual bool hover_setpoints_before_start() const = 0;
  virtual HoldCommand hold() const = 0;
  /// slung sitl: its HEARTBEAT, in the commanded mode or not
  virtual mavlink::Heartbeat sitl_heartbeat(bool commandable) const = 0;
  /// slung sitl: in the commanded mode from the start (else once set-points streamed 1 s)
  virtual bool sitl_commandable_at_start() const = 0;
};

/// The dialect of flight.autopilot; `mode_number` is flight.mode_number (or --mode-number).
std::unique_ptr<AutopilotDialect> make_dialect(FlightParams::Autopilot autopilot,
                                               std::uint32_t mode_number);

/// The parts (dialect.cpp registers each).
std::unique_ptr<AutopilotDialect> make_ardupilot_dialect(std::uint32_t mode_number);
std::unique_ptr<AutopilotDialect> make_px4_dialect(std::uint32_t mode_number);

}  // namespace slung::flight
