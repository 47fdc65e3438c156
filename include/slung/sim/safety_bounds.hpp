#pragma once
// One definition of each flight-safety bound. The scenario's fields (io/scenario_yaml), the
// options of `slung fly` (apps) and the bridge's checks of what the vehicle reports
// (flight/bridge) all take their ranges from here, so that no path can set a value that
// another refuses: a link timeout of 1e9 s is refused as a field exactly as as an option.

#include <cmath>

namespace slung::safety {

/// A closed or half-open range of one safety setting, with the field it bounds.
struct Bound {
  const char* field;  ///< the scenario field (or the vehicle parameter) it bounds
  const char* unit;
  double lo, hi;
  bool lo_open, hi_open;
  const char* why;  ///< one line: what the range protects
  constexpr bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
};

/// Data older than this stop commanding. 2 s at 10 m/s is 20 m flown on a stale state; the
/// autopilots' own offboard losses are 1 s (PX4 COM_OF_LOSS_T) and 3 s (ArduPilot
/// GUID_TIMEOUT), and the one of slung must act before theirs.
inline constexpr Bound kLinkTimeout{"flight.link_timeout",
                                    "s",
                                    0.0,
                                    2.0,
                                    true,
                                    false,
                                    "commanding on a state older than 2 s flies the vehicle blind"};
/// The vehicle's HEARTBEAT older than this stops commanding.
inline constexpr Bound kHeartbeatTimeout{
    "flight.heartbeat_timeout",
    "s",
    0.0,
    10.0,
    true,
    false,
    "a vehicle silent for 10 s may have rebooted or changed hands"};
/// The swing beyond this stops commanding; above 80 deg the cable is nearly horizontal and
/// the load-angle plausibility limit (90 deg) is reached before the stop could act.
inline constexpr Bound kSwingLimit{"flight.swing_limit_deg",
                                   "deg",
                                   0.0,
                                   80.0,
                                   true,
                                   false,
                                   "a swing limit must act before the cable is horizontal"};
/// How long fly waits for the vehicle before refusing.
inline constexpr Bound kStartTimeout{"flight.start_timeout",
                                     "s",
                                     0.0,
                                     3600.0,
                                     true,
                                     false,
                                     "an hour is the longest wait for a vehicle"};
/// Before arming or taking over, every stream the flight needs must have delivered at least
/// this many accepted samples [1/s] over the last second (a payload's GNSS streams at 10 Hz).
inline constexpr Bound kStartMinRate{"flight.start_min_rate",
                                     "Hz",
                                     0.0,
                                     1000.0,
                                     true,
                                     false,
                                     "a stream slower than this is not arriving"};
/// Control periods the loop may fall behind its schedule before it stops (its deadline
/// watchdog): at 50 Hz, 5 periods are 0.1 s without a set-point.
inline constexpr Bound kMaxLatePeriods{
    "flight.max_late_periods",
    "-",
    1.0,
    50.0,
    false,
    false,
    "a loop that falls this far behind is no longer controlling the vehicle"};
/// The attitude loop's tilt limit: ArduPilot's ANGLE_MAX allows at most 80 deg.
inline constexpr Bound kMaxTilt{
    "controller.attitude.max_tilt_deg",       "deg", 0.0, 80.0, true, false,
    "ArduPilot's ANGLE_MAX is at most 80 deg"};
/// Normalized thrust limits.
inline constexpr Bound kThrustMin{
    "controller.attitude.thrust_min", "-", 0.0, 1.0, false, true, "a normalized thrust"};
inline constexpr Bound kThrustMax{
    "controller.attitude.thrust_max", "-", 0.0, 1.0, true, false, "a normalized thrust"};
/// The hover throttle ArduCopter can hold: AP_MOTORS_THST_HOVER_MIN and _MAX of
/// AP_MotorsMulticopter.h, to which get_throttle_hover() constrains MOT_THST_HOVER.
inline constexpr Bound kHoverThrottleArduPilot{
    "MOT_THST_HOVER",
    "-",
    0.125,
    0.6875,
    false,
    false,
    "ArduCopter constrains its hover throttle to [0.125, 0.6875]"};
/// PX4's MPC_THR_HOVER range.
inline constexpr Bound kHoverThrottlePx4{
    "MPC_THR_HOVER", "-", 0.1, 0.8, false, false, "PX4's MPC_THR_HOVER is in [0.1, 0.8]"};
/// A hover throttle read from the vehicle (or measured in its hover) must lie within this
/// factor of the scenario's controller.attitude.hover_thrust, the throttle at which the
/// scenario's mass (m_c + m_L) g hovers. Battery sag and a wrong motor model move it by
/// 10-20 %; a factor 1.5 off means another mass or other motors than the scenario says,
/// and every set-point's thrust would be off by as much.
inline constexpr double kHoverThrottleFactor = 1.5;

}  // namespace slung::safety
