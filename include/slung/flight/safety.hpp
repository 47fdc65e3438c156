#pragma once
// The flight bridge's safety logic as pure functions of what has arrived: whether commanding
// may start, and whether it must stop. No socket, no clock: testable on its own (as PX4
// keeps its failsafe logic apart from its drivers).

#include <array>
#include <cstddef>
#include <cstdint>

#include "slung/core/types.hpp"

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
  kBadState,             ///< position/attitude data kept arriving but were rejected (implausible)
  kBadLoad,              ///< load-angle data kept arriving but were rejected
  kHeartbeatLost,        ///< no HEARTBEAT from the vehicle within the heartbeat timeout
  kModeChange,           ///< the vehicle left the commanded mode (GUIDED / OFFBOARD)
  kRefusedNoHeartbeat,   ///< no HEARTBEAT from the vehicle before the start timeout
  kRefusedMode,          ///< the vehicle is not in the commanded mode
  kRefusedNoData,        ///< no position, attitude and load-angle data before the start timeout
  kRefusedFarFromStart,  ///< the vehicle is not at simulation.initial.position
  kImuTimeout,           ///< IMU samples older than the link timeout (estimator.type imu)
  kBadImu,               ///< IMU samples kept arriving but were rejected
  kRefusedNoImu,         ///< no position, attitude and IMU data before the start timeout
  kRefusedParams,        ///< --read-params: a parameter unanswered, or a value slung cannot fly
  kRefusedTakeoff,       ///< --sitl-takeoff: not armed and at the take-off height in time
  /// a stream the flight needs arrived once but is not arriving now: its latest sample older
  /// than the link timeout, or fewer than flight.start_min_rate samples over the last second
  kRefusedStaleData,
  kLoopOverrun,  ///< the control loop fell flight.max_late_periods behind its schedule
  /// the vehicle's HEARTBEAT does not say armed (MAV_MODE_FLAG_SAFETY_ARMED) with its custom
  /// mode in force (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED): nothing to command
  kRefusedNotArmed,
  kDisarmed,  ///< the vehicle reported itself disarmed in flight
};
/// The text of fly.json's stop_reason ("completed", "link lost (no state)", ...).
const char* to_string(StopReason reason);
/// The exit code of `slung fly`: 0 completed, 3 refused to start, 4 stopped early.
int exit_code(StopReason reason);

/// Arrival times of the latest accepted data [s] on the flight clock (negative: never), and
/// whether samples were rejected since (implausible data are dropped, not used).
struct LinkTimes {
  double state = -1e9, attitude = -1e9, load = -1e9;
  bool state_rejected = false, load_rejected = false;
  double imu = -1e9;  ///< HIGHRES_IMU
  bool imu_rejected = false;
  double load_arrived = -1e9;  ///< the latest load-angle sample that arrived, accepted or not
};

/// The arrival times of one stream's latest samples, to count those of the last second: a
/// ring of kCapacity times (a count saturates there). No allocation.
class RecentArrivals {
 public:
  static constexpr std::size_t kCapacity = 256;
  void add(double t);
  /// Samples that arrived in (t - window, t] [s].
  std::size_t count(double t, double window = 1.0) const;
  /// Move every time by -dt [s] (a new clock that reads 0 where the old one read dt).
  void shift(double dt);

 private:
  std::array<double, kCapacity> t_{};
  std::size_t head_ = 0, n_ = 0;
};

/// How late a stamped sample arrives, from the vehicle's own stamps (time_boot_ms,
/// time_usec): its age when it arrives is (arrival - stamp) less the least of that seen so
/// far (the link's fastest delivery), so a backlog of old samples read late counts as old,
/// not as fresh. A sample with the stamp of the one before is a repeat (not new data); one
/// stamped before it is out of order (or the vehicle rebooted).
class SampleClock {
 public:
  enum class Verdict : unsigned char { kNew, kRepeat, kBackwards };
  /// arrival on the flight clock [s], stamp on the vehicle's [s]; lag [s] set for kNew
  Verdict take(double arrival, double stamp, double& lag);
  /// The arrivals on a new clock that reads 0 where the old one read dt [s].
  void shift(double dt) {
    min_offset_ -= dt;
    last_arrival_ -= dt;
  }
  static constexpr double kDriftRate = 1e-3;  ///< [s/s] clock rate difference tolerated

 private:
  bool started_ = false;
  double last_stamp_ = 0.0, min_offset_ = 0.0, last_arrival_ = 0.0;
};

/// Samples of each stream over the last second: accepted ones, and for the load angles also
/// every sample that arrived (a grounded payload's fix arrives but is refused as slack).
struct StreamCounts {
  std::size_t state = 0, attitude = 0, load = 0, load_arrived = 0, imu = 0;
};

struct SafetyLimits {
  double link_timeout = 0.5;       ///< [s]
  double swing_limit_deg = 45.0;   ///< [deg]
  double heartbeat_timeout = 3.0;  ///< [s]
  /// which streams the flight needs: the load angles (encoders) for estimator.type
  /// encoders, the IMU for the swing estimator (imu, imu+encoders)
  bool need_load_angles = true;
  bool need_imu = false;
  /// [1/s] samples each needed stream must have delivered over the last second to start
  double start_min_rate = 5.0;
};

/// In flight at time t [s]: kNone, or why commanding must stop now. Data older than the link
/// timeout stop it; the reason says whether they stopped arriving or arrived unusable.
StopReason check_flight(double t, const LinkTimes& times, double swing_deg, bool interrupted,
                        const SafetyLimits& limits);

/// The vehicle in flight: kHeartbeatLost once its last HEARTBEAT [s] is older than the
/// heartbeat timeout, kModeChange once it reports another mode than the commanded one.
StopReason check_vehicle(double t, double last_heartbeat, bool commandable_mode,
                         const SafetyLimits& limits);

/// One control step in flight at time t [s]: check_flight, then check_vehicle, then
/// kDisarmed unless the vehicle reports itself armed with its custom mode in force.
StopReason check_step(double t, const LinkTimes& times, double swing_deg, bool interrupted,
                      double last_heartbeat, bool commandable_mode, bool armed_in_mode,
                      const SafetyLimits& limits);

/// The swing limit on this step's load estimate before its set-point goes out (estimator.type
/// imu, imu+encoders; check_flight saw the last step's): the larger of the estimate's swing
/// and, when they are fresh, the encoders' [deg]. kSwingLimit beyond the limit or on a NaN.
StopReason check_setpoint_swing(double estimate_deg, bool encoders_fresh, double encoders_deg,
                                const SafetyLimits& limits);

/// The stops after which the vehicle is still slung's to hand over (a hold is sent): the
/// mission's end, the swing limit, divergence, a signal, stale or bad load or IMU data, a
/// loop overrun. After a mode change the pilot has it; with the link, the state or the
/// heartbeat lost a hold at a stale position could be far off; a disarmed vehicle holds nothing.
bool hands_over(StopReason reason);

/// What the vehicle is left with when commanding stops.
enum class HandOver : unsigned char {
  kHold,          ///< a position hold where the vehicle is
  kNoHoldAsked,   ///< --no-hold
  kNotOurs,       ///< the stop hands the vehicle to the pilot or the autopilot's failsafe
  kLeftMode,      ///< the vehicle left the commanded mode (or no heartbeat after the stop)
  kNoFreshState,  ///< the last state is too old or was refused since (or the link closed)
};
/// What is known when commanding stops, on the flight clock.
struct HandOverState {
  bool hold_on_stop = true;  ///< false: --no-hold
  StopReason stop = StopReason::kNone;
  bool flying_in_mode = false;  ///< armed, custom mode in force, in the commanded mode
  /// the hold is a mode change (PX4): only once a HEARTBEAT after the stop says OFFBOARD
  bool needs_heartbeat_after_stop = false;
  bool heartbeat_after_stop = false;
  double state_age = 1e9;       ///< [s] since the last accepted state sample
  bool state_rejected = false;  ///< a state sample was refused since
  bool link_closed = false;     ///< TCP: the autopilot closed the connection
};
/// [s] the oldest state a hold is placed at: half a second is metres behind a moving vehicle
inline constexpr double kHoldAge = 0.25;
/// The hand-over: kHold only for a stop that hands_over(), with the vehicle in the mode and
/// its state fresh (no older than the link timeout and kHoldAge, none refused since).
HandOver hand_over(const HandOverState& state, const SafetyLimits& limits);
/// The hand-over waits for a HEARTBEAT after the stop (up to 1.5 s): a mode-change hold that
/// would be sent.
bool hand_over_waits(const HandOverState& state);

/// Bounds of what a vehicle can report; a sample outside them is dropped and counted.
struct PlausibleLimits {
  double position_m = 1.0e4;   ///< |p| from the local origin [m]
  double speed_mps = 100.0;    ///< |v| [m/s], and the speed a position jump may imply
  double jump_margin_m = 5.0;  ///< [m] allowed on top of speed x time between samples
  double load_angle_rad = 1.5707963267948966;  ///< |phi_L|, |theta_L| below 90 deg
  double specific_force_mps2 = 160.0;  ///< |f| of an IMU sample (16 g, an accelerometer's range)
  double rate_radps = 35.0;            ///< |w| of an IMU sample (2000 deg/s, a gyro's range)
};

/// A HIGHRES_IMU sample is usable: finite, within the sensors' ranges.
bool plausible_imu(const Vec3& specific_force_B, const Vec3& rate_B, const PlausibleLimits& limits);

/// A LOCAL_POSITION_NED sample is usable: finite, within the bounds, and (given the last
/// accepted position `last_p_N` from `dt` [s] earlier, dt >= 0) no jump beyond
/// speed_mps dt + jump_margin_m.
bool plausible_state(const Vec3& p_N, const Vec3& v_N, const Vec3* last_p_N, double dt,
                     const PlausibleLimits& limits);
/// An ATTITUDE sample: finite roll, pitch in [-pi, pi] and yaw in [-2 pi, 2 pi] [rad].
bool plausible_attitude(double roll, double pitch, double yaw);
/// Load angles [rad]: finite and below load_angle_rad.
bool plausible_load(double phi, double theta, const PlausibleLimits& limits);

/// Before the start at time t [s]: kNone once the vehicle may be commanded; else what is
/// missing (the caller refuses with it once the start timeout has passed). Every stream the
/// flight needs (`needs`: need_load_angles, need_imu) must be fresh, not just have arrived
/// once: its latest accepted sample within the link timeout, and at least start_min_rate
/// accepted samples over the last second (`last_second`). `stream`, if given, is set to the
/// name of the stream that fails ("state", "attitude", "load angles", "IMU").
StopReason check_start(double t, bool have_heartbeat, bool commandable_mode, const LinkTimes& times,
                       const StreamCounts& last_second, const SafetyLimits& needs,
                       const char** stream = nullptr);

/// Before arming (--sitl-takeoff): the same freshness, without the mode (the take-off sets it)
/// and with the load angles counted as they arrive, accepted or not (a payload resting on the
/// ground is refused as slack until the cable lifts it, but its fixes must be arriving).
StopReason check_before_arming(double t, bool have_heartbeat, const LinkTimes& times,
                               const StreamCounts& last_second, const SafetyLimits& needs,
                               const char** stream = nullptr);

}  // namespace slung::flight
