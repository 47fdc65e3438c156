#pragma once
// The flight bridge over MAVLink v2 (UDP or TCP): `slung fly` runs slung's FlightController against
// an autopilot (attitude + normalized thrust set-points, SET_ATTITUDE_TARGET), and `slung sitl`
// puts slung's VehicleModel behind a MAVLink endpoint that answers like ArduCopter in GUIDED
// for these messages, so the two can be flown against each other on one machine. The parts:
// the transport and the link (src/flight/transport.hpp, link.hpp), the autopilot dialects
// (dialect.hpp), the start-up state machine (startup.hpp) and the safety logic (safety.hpp).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "slung/analysis/metrics.hpp"
#include "slung/flight/safety.hpp"

namespace slung::flight {

struct BridgeOptions {
  std::string address = "udp:127.0.0.1:14550";  ///< udp:HOST:PORT, or tcp:HOST:PORT for fly
  bool allow_remote = false;                    ///< otherwise only loopback addresses are accepted
  /// fly: listen on `address` and take the autopilot from the first datagram (ArduPilot's
  /// `--serialN udpclient:HOST:PORT` sends to it) rather than send to it
  bool listen = false;
  double speedup = 1.0;  ///< run the clock this many times faster (testing only)
  // the scenario's flight.* unless set (>= 0) here
  double link_timeout = -1.0;     ///< [s] stop commanding when state or encoder data are older
  double swing_limit_deg = -1.0;  ///< stop commanding beyond this swing
  double start_timeout = -1.0;    ///< [s] wait this long for the vehicle in the commanded mode
  long long guided_mode = -1;     ///< ArduPilot custom_mode that allows commanding
  double start_tolerance =
      2.0;                ///< [m] the vehicle must start this close to simulation.initial.position
  double duration = 0.0;  ///< [s] 0 = simulation.duration
  /// fly: the mission starts where the vehicle is when commanding starts: the waypoints move
  /// with simulation.initial.position onto its LOCAL_POSITION_NED, and the yaw held is its
  /// heading (ATTITUDE yaw) rather than the scenario's; the start tolerance is then moot
  bool start_here = false;
  /// fly, ArduPilot: read MOT_THST_HOVER (the hover thrust flown), GUID_OPTIONS (bit 3,
  /// thrust as thrust, required), ATC_ANGLE_BOOST (must be 0) and GUID_TIMEOUT from the
  /// vehicle (PARAM_REQUEST_READ) before the start; refuses when they do not allow the flight
  bool read_params = false;
  /// fly, ArduPilot SITL only (> 0, loopback links only): set the guided mode, arm and take
  /// off to this height [m] above where it armed, and start once it holds there
  double sitl_takeoff = 0.0;
  /// fly: what it sends when it stops commanding while the vehicle is still in the
  /// commanded mode with fresh state (completed, swing limit, diverged, interrupted, stale or
  /// bad load data): a position hold at the last measured position (ArduPilot GUIDED:
  /// SET_POSITION_TARGET_LOCAL_NED; PX4: AUTO.LOITER), or nothing
  bool hold_on_stop = true;
  /// fly: take the load angles from this MAVLink system's GLOBAL_POSITION_INT (a payload with
  /// its own GNSS, as ArduPilot's simulated slung payload, system 2) against the vehicle's
  /// GLOBAL_POSITION_INT, in place of DEBUG_VECT LOAD_ANG; 0 = off
  int payload_sysid = 0;
  /// fly, loopback links only: answer the vehicle's TERRAIN_REQUEST with flat terrain at its
  /// home altitude (from its GLOBAL_POSITION_INT: alt - relative_alt), as a ground station
  /// would (ArduPilot's simulated slung payload needs terrain data); at most 10 requests a
  /// second are answered
  bool flat_terrain = false;
  /// sitl: serve the load-angle encoders (DEBUG_VECT LOAD_ANG); false: a vehicle without a
  /// payload sensor, flown with estimator.type imu (HIGHRES_IMU is always served)
  bool load_sensor = true;
  /// called each control step of the flight with the flight time [s], the active waypoint
  /// and the swing [deg]; it runs in the control loop, so it must not block (the CLI's
  /// progress line only stores the numbers)
  std::function<void(double t, std::size_t waypoint, double swing_deg)> progress;
  /// called while waiting for the vehicle before the start, with the time waited [s] and
  /// what is still missing (a refusal's reason: no heartbeat, not in the mode, no data)
  std::function<void(double waited, StopReason missing)> waiting;
};

/// Parse udp:HOST:PORT; throws ScenarioError naming the address.
void parse_udp_address(const std::string& text, bool allow_remote, std::string& host, int& port);
/// Parse udp:HOST:PORT or tcp:HOST:PORT (`tcp` set for the latter); throws ScenarioError.
void parse_address(const std::string& text, bool allow_remote, std::string& host, int& port,
                   bool& tcp);
/// The host of a parsed address is a loopback address (127.x.x.x).
bool is_loopback(const std::string& host);

struct FlyReport {
  StopReason stop = StopReason::kNone;
  std::string stop_reason;  ///< "completed", "link lost (...)", "swing limit", "interrupted", ...
  double stopped_at = 0.0;  ///< [s] flight time when commanding stopped
  double last_state_at = 0.0;  ///< [s] flight time the last state message arrived
  std::size_t setpoints_sent = 0;
  bool started = false;  ///< the flight began (false: refused or interrupted before it)
  double loop_jitter_mean_us = 0.0, loop_jitter_p99_us = 0.0, loop_jitter_max_us = 0.0;
  double loop_compute_mean_us = 0.0, loop_compute_max_us = 0.0;
  std::size_t tlog_left_out = 0;  ///< frames flight.tlog had no room for (its memory was full)
  RunMetrics metrics;             ///< from the measured state
};

/// Fly the scenario's mission; writes DIR/log.csv and DIR/summary.json. Returns the exit
/// code: 0 completed, 3 refused to start, 4 stopped early (the reason in the report), 5
/// flown to its end but its run status is not completed (unstable, swing_exceeded,
/// saturated, faulted: summary.json and fly.json's run_status say which).
int fly(const Scenario& scenario, const BridgeOptions& options, const std::filesystem::path& dir,
        FlyReport& report);

/// Serve a simulated vehicle until duration (+5 s) or a signal; returns 0.
int sitl(const Scenario& scenario, const BridgeOptions& options);

}  // namespace slung::flight
