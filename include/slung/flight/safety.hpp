#pragma once
// The flight bridge's safety logic as pure functions of what has arrived: whether commanding
// may start, and whether it must stop. No socket, no clock: testable on its own (as PX4
// keeps its failsafe logic apart from its drivers).

#include <cstdint>

namespace slung::flight {

/// Why the bridge does not start or stops commanding.
enum class StopReason : unsigned char {
  kNone,                 ///< carry on
  kCompleted,            ///< the mission's time is up
  kInterrupted,          ///< a signal (Ctrl-C, SIGTERM, SIGHUP)
  kStateTimeout,         ///< position or attitude older than the link timeout
  kLoadTimeout,          ///< load angles older than the link timeout
  kSwingLimit,           ///< the swing beyond the limit
  kDiverged,             ///< the run loop saw a non-finite or runaway state (RunStatus)
  kRefusedNoHeartbeat,   ///< no HEARTBEAT from the vehicle before the start timeout
  kRefusedMode,          ///< the vehicle is not in the commanded mode
  kRefusedNoData,        ///< no position, attitude and load-angle data before the start timeout
  kRefusedFarFromStart,  ///< the vehicle is not at simulation.initial.position
};
/// The text of fly.json's stop_reason ("completed", "link lost (no state)", ...).
const char* to_string(StopReason reason);
/// The exit code of `slung fly`: 0 completed, 3 refused to start, 4 stopped early.
int exit_code(StopReason reason);

/// Arrival times of the latest data [s] on the flight clock (negative: never).
struct LinkTimes {
  double state = -1e9, attitude = -1e9, load = -1e9;
};

struct SafetyLimits {
  double link_timeout = 0.5;      ///< [s]
  double swing_limit_deg = 45.0;  ///< [deg]
};

/// In flight at time t [s]: kNone, or why commanding must stop now.
StopReason check_flight(double t, const LinkTimes& times, double swing_deg, bool interrupted,
                        const SafetyLimits& limits);

/// Before the start: kNone once the vehicle may be commanded; else what is missing (the
/// caller refuses with it once the start timeout has passed).
StopReason check_start(bool have_heartbeat, bool commandable_mode, const LinkTimes& times);

}  // namespace slung::flight
