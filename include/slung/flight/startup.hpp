#pragma once
// fly's start-up as a pure state machine: what the link has seen of the vehicle and the time
// in, the messages to send and the verdict (wait, start, refuse with a reason) out. No socket,
// no clock: the --read-params checks, the --sitl-takeoff sequence (mode, arm on fresh data,
// take off, settle, the hover throttle), the start check and --start-here, testable with
// scripted inputs.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "slung/core/types.hpp"
#include "slung/flight/dialect.hpp"
#include "slung/flight/safety.hpp"
#include "slung/sim/safety_bounds.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::flight {

/// The parameters the vehicle reported (PARAM_VALUE), by name; a fixed table (full: ignored).
class ParamValues {
 public:
  static constexpr std::size_t kCapacity = 8;
  bool get(const char* name, double& value) const;
  void set(const std::array<char, 16>& id, double value);
  void forget(const char* name);

 private:
  std::array<std::pair<std::array<char, 16>, double>, kCapacity> entries_{};
  std::size_t n_ = 0;
};

/// The vehicle's last COMMAND_ACK result (MAV_RESULT) for each command; a fixed table.
class CommandAcks {
 public:
  static constexpr std::size_t kCapacity = 8;
  int get(std::uint16_t command) const;  ///< -1 before one
  void set(std::uint16_t command, int result);
  void forget(std::uint16_t command);

 private:
  std::array<std::pair<std::uint16_t, int>, kCapacity> entries_{};
  std::size_t n_ = 0;
};

/// A parameter fly asks for: with --read-params the hover throttle flown, the two that decide
/// what the set-point means, the angle boost (ATC_ANGLE_BOOST from 4.7, ANGLE_BOOST before: one
/// of the two must answer) and GUID_TIMEOUT (reported); with --sitl-takeoff SIM_SPEEDUP, which
/// only a SITL has (a real vehicle behind a loopback router does not answer it)
struct WantedParam {
  const char* name;
  bool required;
  bool for_takeoff;  ///< asked for --sitl-takeoff, not --read-params
};
std::span<const WantedParam> wanted_params();
/// `id` (16 characters, not necessarily terminated) is one of wanted_params()
bool wanted_param(const char* id);

/// What the link has seen of the vehicle at one moment of the start-up.
struct VehicleView {
  bool have_heartbeat = false;                  ///< the vehicle is known (its first HEARTBEAT came)
  std::uint32_t mode = 0xFFFFFFFF;              ///< HEARTBEAT custom_mode
  bool armed = false;                           ///< MAV_MODE_FLAG_SAFETY_ARMED
  bool custom_mode_on = false;                  ///< MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
  LinkTimes times;                              ///< on the start-up clock [s]
  StreamCounts counts;                          ///< samples over the last second
  Vec3 p_N = Vec3::Zero(), v_N = Vec3::Zero();  ///< latest LOCAL_POSITION_NED [m], [m/s]
  ParamValues params;
  CommandAcks acks;
  std::size_t throttle_echoes = 0;  ///< ATTITUDE_TARGET thrusts since the last reset
  double throttle_echo = 0.0;       ///< their mean
};

/// What a hover throttle must satisfy (check_hover).
struct HoverLimits {
  safety::Bound range;  ///< the autopilot's own (AutopilotDialect::hover_throttle_range)
  double thrust_min = 0.0, thrust_max = 1.0;  ///< controller.attitude.thrust_min/max
  double total_mass_kg = 0.0;                 ///< named in the refusal
};
/// A hover throttle fly would fly (read, measured or the scenario's): "" when it may, else why
/// not. Inside the autopilot's range, inside the thrust limits, and within
/// safety::kHoverThrottleFactor of `expected` (the throttle at which the scenario's mass
/// hovers): a vehicle far from it carries another mass or has other motors.
std::string check_hover(const HoverLimits& limits, double expected, double hover,
                        const std::string& what);
/// What --read-params found: "" when the flight may go on, else the refusal's reason
/// (GUID_OPTIONS bit 3, the angle boost 0, then check_hover on MOT_THST_HOVER).
std::string check_params(const HoverLimits& limits, double expected, double hover, double options,
                         double boost);

struct StartupConfig {
  const AutopilotDialect* dialect = nullptr;
  std::string address;          ///< --connect / --listen, named in a refusal
  bool read_params = false;     ///< --read-params
  double sitl_takeoff = 0.0;    ///< --sitl-takeoff height [m]; 0: no take-off
  double start_timeout = 10.0;  ///< [s] of wall time
  double speedup = 1.0;         ///< the start-up clock runs this much faster than the wall's
  SafetyLimits limits;          ///< link timeout, start_min_rate, the streams needed
  HoverLimits hover;
  double control_rate = 50.0;  ///< [Hz] the rate the vehicle's throttle echo is asked at
};

/// One message the start-up wants sent (or a piece of the link's memory it consumed).
struct StartupAction {
  enum class Kind : unsigned char {
    kRequestParam,       ///< PARAM_REQUEST_READ `param`
    kCommand,            ///< COMMAND_LONG `command` with `args`
    kForgetParam,        ///< drop the reported value of `param` (it is read again)
    kForgetAck,          ///< drop the last COMMAND_ACK of `command`
    kResetThrottleEcho,  ///< restart the mean of the vehicle's throttle
    kHoverSetpoint,      ///< a level set-point at the hover thrust (hover_setpoints_before_start)
  };
  Kind kind;
  const char* param = nullptr;
  std::uint16_t command = 0;
  std::array<float, 7> args{};
};

struct StartupStep {
  enum class Outcome : unsigned char { kWait, kStart, kRefuse };
  Outcome outcome = Outcome::kWait;
  std::vector<StartupAction> actions;  ///< to send now, in this order
  /// what the start still waits for (kNone when the start check was not reached, or passed)
  StopReason missing = StopReason::kNone;
  StopReason refusal = StopReason::kNone;  ///< kRefuse: why (its exit code)
  std::string text;                        ///< kRefuse: fly.json's stop_reason
};

/// The --sitl-takeoff's account (fly.json's takeoff).
struct TakeoffReport {
  bool skipped = false;  ///< the vehicle was armed already
  bool settled = false;  ///< climbed and settled: the fields below are set
  double ground_z_m = 0.0, height_m = 0.0, done_after_s = 0.0, settle_s = 0.0;
  std::size_t throttle_echoes = 0;
  std::optional<double> hover_throttle_measured, mot_thst_hover_after, hover_thrust_flown;
};

class Startup {
 public:
  enum class Takeoff : unsigned char { kMode, kArm, kClimb, kSettle, kDone };
  /// [s] the settle in the vehicle's own hold: the swing decays, the throttle is measured
  static constexpr double kSettleTime = 10.0;
  /// [s] after the take-off the data must be fresh within this (times the speed-up)
  static constexpr double kHandOverWait = 3.0;

  /// `hover_thrust`: the scenario's controller.attitude.hover_thrust (flown unless the
  /// vehicle's replaces it)
  Startup(StartupConfig config, double hover_thrust);

  /// One tick (`tick` counts them from 0) at t [s] on the start-up clock (the vehicle's time:
  /// wall time times the speed-up), after the link has taken what arrived.
  StartupStep step(int tick, double t, VehicleView vehicle, bool interrupted);

  double hover_thrust() const { return hover_thrust_; }  ///< the one to fly
  Takeoff phase() const { return phase_; }
  /// --read-params: what the vehicle reported of the parameters asked, once answered
  const std::vector<std::pair<std::string, double>>& params_reported() const { return reported_; }
  /// --read-params: the hover thrust flown, once the parameters allowed the flight
  const std::optional<double>& params_hover_flown() const { return params_hover_flown_; }
  const TakeoffReport& takeoff() const { return takeoff_; }

 private:
  bool asked(const WantedParam& w) const;
  std::string missing_params(const VehicleView& v) const;
  bool read_params(int tick, double t, const VehicleView& v, StartupStep& out);
  bool take_off(double t, VehicleView& v, StartupStep& out);
  bool settle(double t, VehicleView& v, StartupStep& out);
  void check(double t, const VehicleView& v, bool interrupted, StartupStep& out);
  std::string refusal_text(StopReason why, const char* stream, const VehicleView& v) const;
  bool refuse(StartupStep& out, StopReason why, std::string text) const;
  void command(StartupStep& out, std::uint16_t id, std::array<float, 7> args) const;

  StartupConfig c_;
  double hover_thrust_;
  bool params_done_;
  double params_answered_at_ = -1.0;
  Takeoff phase_;
  double ground_z_ = 0.0, steady_since_ = -1.0, last_ask_ = -1e9, settle_from_ = 0.0;
  bool rereading_ = false;
  StopReason prearm_ = StopReason::kNone;  // the freshness before arming
  const char* prearm_stream_ = nullptr;    // and the stream that failed it
  double takeoff_done_at_;
  std::vector<std::pair<std::string, double>> reported_;
  std::optional<double> params_hover_flown_;
  TakeoffReport takeoff_;
};

/// --start-here: the mission moves onto the vehicle's position `here_N` [m] and heading `yaw`
/// [rad] (the waypoints with simulation.initial.position). Returns the shift [m].
Vec3 start_here(Scenario& s, const Vec3& here_N, double yaw);
/// The vehicle must start within `tolerance` [m] of simulation.initial.position: "" when it
/// does, else the refusal (kRefusedFarFromStart).
std::string check_start_position(const Scenario& s, const Vec3& here_N, double tolerance);

}  // namespace slung::flight
