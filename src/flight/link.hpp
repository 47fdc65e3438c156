#pragma once
// The autopilot's side of fly's loop (a LoopIo): state, attitude, IMU and load angles in over
// MAVLink, every sample checked and aged by the vehicle's own stamps; set-points out, in real
// time on a monotonic clock; heartbeats, stream requests, parameters and commands. sense()
// says no once the safety logic (safety.hpp) stops commanding.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "slung/control/angle_rate_filter.hpp"
#include "slung/flight/bridge.hpp"
#include "slung/flight/dialect.hpp"
#include "slung/io/mavlink.hpp"
#include "slung/flight/payload_fix.hpp"
#include "slung/flight/safety.hpp"
#include "slung/flight/startup.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/safety_bounds.hpp"
#include "slung/sim/simulator.hpp"
#include "transport.hpp"

namespace slung::flight {

// slung's MAVLink ids: the ground-station system (255) with the onboard computer's component
// (MAV_COMP_ID_ONBOARD_COMPUTER, 191), apart from a ground station's usual 255/190
constexpr std::uint8_t kSysid = 255, kCompid = 191;

/// control steps in a second, at least one (a control rate below 1 Hz heartbeats every step)
std::size_t steps_per_second(double rate);
/// [s] since t0, times the speed-up
double now_s(Clock::time_point t0, double speedup);

/// The scenario's flight.* with the command line's overrides, each inside its one
/// definition's range (sim/safety_bounds.hpp) whatever set it; throws ScenarioError.
struct Effective {
  std::uint32_t mode;
  double link_timeout, swing_limit_deg, start_timeout, heartbeat_timeout, max_late_periods,
      start_min_rate;
};
Effective effective(const Scenario& s, const BridgeOptions& o);
/// The custom mode commanded: --mode-number, else flight.mode_number.
std::uint32_t commanded_mode(const Scenario& s, const BridgeOptions& o);

class AutopilotLink final : public LoopIo {
 public:
  AutopilotLink(Socket& udp, mavlink::Parser& parser, std::uint8_t& seq, const Config& config,
                const Effective& e, const AutopilotDialect& dialect, double speedup,
                std::size_t steps, int payload_sysid, bool flat_terrain);

  /// the latest data from the autopilot, stamped with their arrival t [s]; at most
  /// kReadBudgetBytes and kReadTimeShare of a control period each call, so that no peer can
  /// hold the loop here (what is left waits in the socket; a flood then makes the state
  /// stale, and the link timeout stops the flight)
  void drain(double t);
  /// samples of each stream over the last second at t [s]
  StreamCounts counts(double t) const;
  /// what the start-up sees at t [s]
  VehicleView view(double t) const;
  /// carry out one of the start-up's actions (all but kHoverSetpoint)
  void apply(const StartupAction& a);
  /// the flight clock starts at 0 at t0; what arrived during the start phase (stamped on its
  /// clock, which read `start_phase_t` [s] at t0) moves into the flight clock's past, so
  /// that data gone stale during a long start count as stale from the first step
  void start(Clock::time_point t0, double start_phase_t);
  /// the flight clock now [s] (after start())
  double flight_time() const { return now_s(t0_, speedup_); }

  bool sense(StepRecord& rec) override;
  void actuate(StepRecord& rec, bool) override;

  /// as a GCS (type 6): ArduPilot counts heartbeats from sysid MAV_GCS_SYSID (255) for its
  /// GCS failsafe, so a lost companion link is a lost GCS to it
  void heartbeat();
  /// ask for each stream the loop needs that has not arrived yet, at rate_hz
  /// (MAV_CMD_SET_MESSAGE_INTERVAL; ArduPilot sends LOCAL_POSITION_NED and ATTITUDE on a link
  /// only once asked). An autopilot that streams already, or ignores the command, loses nothing
  void request_streams(double rate_hz, bool imu);
  /// PARAM_REQUEST_READ by name, to the vehicle
  void request_param(const char* name);
  void command(std::uint16_t id, std::array<float, 7> p);
  /// a position hold at p [m] NED (position only: type_mask 0x0DF8)
  void position_target(const Vec3& p);
  /// any message, from slung's ids
  template <typename M>
  void send(const M& m) {
    send_msg(udp_, m, seq_, kSysid, kCompid);
  }

  bool armed() const { return armed_; }
  /// armed, its custom mode in force, and that mode the commanded one: a vehicle to command
  bool flying_in_mode() const { return armed_ && custom_mode_on_ && dialect_.commandable(mode_); }
  /// arrival of the vehicle's last HEARTBEAT on the flight clock [s]
  double heartbeat_time() const { return heartbeat_t_; }
  std::size_t payload_fixes() const { return payload_fixes_; }
  std::size_t read_budget_hits() const { return read_budget_hits_; }
  std::size_t repeated_samples() const { return repeats_; }
  std::size_t late_samples() const { return late_; }
  /// --flat-terrain: what was asked and answered, and the height given [m] (NaN: none yet)
  std::size_t terrain_requests() const { return terrain_requests_; }
  std::size_t terrain_answered() const { return terrain_answered_; }
  std::size_t terrain_blocks() const { return terrain_blocks_; }
  double terrain_height() const { return terrain_height_m_; }
  double late_by() const { return late_by_s_; }
  std::size_t stream_requests() const { return stream_requests_; }

  const Measurement& measurement() const { return m_; }
  const LinkTimes& times() const { return times_; }
  bool have_heartbeat() const { return have_heartbeat_; }
  std::uint32_t mode() const { return mode_; }
  std::uint8_t vehicle_sysid() const { return vehicle_sysid_; }
  std::uint8_t vehicle_compid() const { return vehicle_compid_; }
  /// frames from another system or component than the vehicle's, and rejected samples
  std::size_t foreign() const { return foreign_; }
  std::size_t rejected_state() const { return rejected_state_; }
  std::size_t rejected_attitude() const { return rejected_attitude_; }
  std::size_t rejected_load() const { return rejected_load_; }
  std::size_t rejected_imu() const { return rejected_imu_; }
  const SafetyLimits& limits() const { return limits_; }
  StopReason stop() const { return stop_; }
  std::size_t setpoints() const { return setpoints_; }
  const std::vector<double>& jitter() const { return jitter_; }
  const std::vector<double>& compute() const { return compute_; }

 private:
  void take(const mavlink::Frame& f, double t);
  bool take_first_heartbeat(const mavlink::Frame& f);
  void take_payload_fix(const mavlink::Frame& f, double t);
  void take_heartbeat(const mavlink::Frame& f, double t);
  void take_state(const mavlink::Frame& f, double t);
  void take_attitude(const mavlink::Frame& f, double t);
  void take_imu(const mavlink::Frame& f, double t);
  void take_vehicle_fix(const mavlink::Frame& f, double t);
  void take_throttle_echo(const mavlink::Frame& f);
  void take_param(const mavlink::Frame& f);
  void take_ack(const mavlink::Frame& f);
  void take_load_angles(const mavlink::Frame& f, double t);
  bool on_time(SampleClock& clock, double t, std::uint64_t stamp, double unit, bool& rejected);
  static void reject(std::size_t& count, bool& rejected);
  static void accept(double& latest, RecentArrivals& window, bool& rejected, double t);
  void answer_terrain(const mavlink::TerrainRequest& r, double t);
  void take_load(double phi, double theta, std::uint64_t stamp_us, bool fix, double t);
  void load_arrived(double t);
  void update_load_rates();
  void message_interval(std::uint32_t msgid, double rate_hz);

  static constexpr std::uint8_t kMavTypeGcs = 6;
  static constexpr std::uint8_t kMavAutopilotInvalid = 8;
  // what one drain() reads at most: bytes (at 50 Hz, 1.6 MB/s, twenty times a full ArduPilot
  // stream) and a share of the control period
  static constexpr std::size_t kReadBudgetBytes = 32768;
  static constexpr double kReadTimeShare = 0.25;
  static constexpr int kTerrainPerSecond = 10;
  // a payload fix further from the configured cable length than this fraction is not on a
  // taut cable of it (slack, grounded, or a wrong fix); one whose stamp is further than
  // kMaxFixGap [s] from the vehicle's latest fix is not compared with it
  static constexpr double kCableSlack = 0.25;
  static constexpr double kMaxFixGap = 0.2;

  Socket& udp_;
  mavlink::Parser& parser_;
  std::uint8_t& seq_;
  const Config& config_;
  const AutopilotDialect& dialect_;
  SafetyLimits limits_;
  PlausibleLimits plausible_;
  std::uint8_t vehicle_sysid_ = 0, vehicle_compid_ = 0;
  double heartbeat_t_ = -1e9;
  std::size_t foreign_ = 0, rejected_state_ = 0, rejected_attitude_ = 0, rejected_load_ = 0,
              rejected_imu_ = 0;
  double speedup_;
  Clock::duration read_time_budget_, late_limit_;
  std::size_t read_budget_hits_ = 0;
  double late_by_s_ = 0.0;
  RecentArrivals state_w_, attitude_w_, load_w_, load_arrived_w_, imu_w_;
  SampleClock state_clock_, attitude_clock_, imu_clock_, load_clock_;
  std::size_t repeats_ = 0, late_ = 0;  // samples that repeated the last, or came too late
  AngleRateFilter rates_;
  bool have_angles_ = false, load_new_ = false, have_load_stamp_ = false, imu_new_ = false;
  std::uint64_t load_stamp_us_ = 0, used_stamp_us_ = 0;  // the vehicle's sample stamps [us]
  bool load_stamped_ = true;           // the last sample's stamp moved on from the one before
  bool load_stamps_advanced_ = false;  // the source's stamps have moved on at least once
  double load_arrival_t_ = 0.0, used_arrival_t_ = 0.0;  // their arrival on the flight clock
  float last_load_x_ = 0.0f, last_load_y_ = 0.0f;
  Measurement m_;
  LinkTimes times_;
  double yaw_ = 0.0;
  std::uint32_t mode_ = 0xFFFFFFFF;
  std::size_t stream_requests_ = 0;
  bool have_heartbeat_ = false;
  StopReason stop_ = StopReason::kNone;
  std::size_t setpoints_ = 0;
  Clock::time_point t0_, woke_;
  std::vector<double> jitter_, compute_;
  std::uint8_t rx_[2048];
  int payload_sysid_ = 0;
  GeoFix vehicle_fix_;
  double vehicle_fix_at_ = -1e9;  // its arrival on the flight clock
  bool have_vehicle_fix_ = false;
  std::size_t payload_fixes_ = 0;
  bool flat_terrain_ = false;
  double home_alt_m_ = 0.0, terrain_window_t_ = -1e9,
         terrain_height_m_ = std::numeric_limits<double>::quiet_NaN();
  int terrain_window_n_ = 0;
  std::size_t terrain_requests_ = 0, terrain_answered_ = 0, terrain_blocks_ = 0;
  bool armed_ = false, custom_mode_on_ = false;
  double echo_sum_ = 0.0;
  std::size_t echo_n_ = 0;
  ParamValues params_;
  CommandAcks acks_;
};

}  // namespace slung::flight
