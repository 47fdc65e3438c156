#include "link.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <thread>

#include "signals.hpp"
#include "slung/core/math.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::flight {

namespace mv = slung::mavlink;

std::size_t steps_per_second(double rate) {
  return static_cast<std::size_t>(std::max(1.0, std::round(rate)));
}

double now_s(Clock::time_point t0, double speedup) {
  return std::chrono::duration<double>(Clock::now() - t0).count() * speedup;
}

namespace {

// each one inside its one definition's range (sim/safety_bounds.hpp), whatever set it: the
// CLI and the scenario check them already, and a program calling fly() is held to the same
void check_bound(const safety::Bound& b, double v, const char* option) {
  if (!b.contains(v))
    throw io::ScenarioError(std::string(option) + " = " + std::to_string(v) +
                            " is outside the allowed range " + (b.lo_open ? "(" : "[") +
                            std::to_string(b.lo) + ", " + std::to_string(b.hi) +
                            (b.hi_open ? ")" : "]") + " [" + b.unit + "]: " + b.why);
}

GeoFix geo(const mv::GlobalPositionInt& g) {
  GeoFix x;
  x.lat_deg = 1e-7 * g.lat;
  x.lon_deg = 1e-7 * g.lon;
  x.alt_m = 1e-3 * g.alt;
  x.v_N = Vec3(0.01 * g.vx, 0.01 * g.vy, 0.01 * g.vz);
  x.t_s = 1e-3 * g.time_boot_ms;
  return x;
}

}  // namespace

std::uint32_t commanded_mode(const Scenario& s, const BridgeOptions& o) {
  return o.guided_mode >= 0 ? static_cast<std::uint32_t>(o.guided_mode) : s.flight.mode_number;
}

Effective effective(const Scenario& s, const BridgeOptions& o) {
  Effective e{commanded_mode(s, o),   s.flight.link_timeout,      s.flight.swing_limit_deg,
              s.flight.start_timeout, s.flight.heartbeat_timeout, s.flight.max_late_periods,
              s.flight.start_min_rate};
  if (o.link_timeout >= 0) e.link_timeout = o.link_timeout;
  if (o.swing_limit_deg >= 0) e.swing_limit_deg = o.swing_limit_deg;
  if (o.start_timeout >= 0) e.start_timeout = o.start_timeout;
  check_bound(safety::kLinkTimeout, e.link_timeout, "link timeout (flight.link_timeout)");
  check_bound(safety::kSwingLimit, e.swing_limit_deg, "swing limit (flight.swing_limit_deg)");
  check_bound(safety::kStartTimeout, e.start_timeout, "start timeout (flight.start_timeout)");
  check_bound(safety::kHeartbeatTimeout, e.heartbeat_timeout, "flight.heartbeat_timeout");
  check_bound(safety::kMaxLatePeriods, e.max_late_periods, "flight.max_late_periods");
  check_bound(safety::kStartMinRate, e.start_min_rate, "flight.start_min_rate");
  return e;
}

AutopilotLink::AutopilotLink(Socket& udp, mv::Parser& parser, std::uint8_t& seq,
                             const Config& config, const Effective& e,
                             const AutopilotDialect& dialect, double speedup, std::size_t steps,
                             int payload_sysid, bool flat_terrain)
    : udp_(udp),
      parser_(parser),
      seq_(seq),
      config_(config),
      dialect_(dialect),
      limits_{e.link_timeout,
              e.swing_limit_deg,
              e.heartbeat_timeout,
              needs_load_angles(config.controller.estimator),
              needs_imu(config.controller.estimator),
              e.start_min_rate},
      speedup_(speedup),
      read_time_budget_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(kReadTimeShare * config.control_period / speedup))),
      late_limit_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(e.max_late_periods * config.control_period / speedup))),
      rates_(config.sensors.encoders.rate_filter_cutoff, config.control_period),
      payload_sysid_(payload_sysid),
      flat_terrain_(flat_terrain) {
  jitter_.reserve(steps + 1);
  compute_.reserve(steps + 1);
}

void AutopilotLink::drain(double t) {
  const auto until = Clock::now() + read_time_budget_;
  std::size_t bytes = 0;
  for (ssize_t n; (n = udp_.recv(rx_, sizeof rx_)) > 0;) {
    bytes += static_cast<std::size_t>(n);
    for (ssize_t i = 0; i < n; ++i) {
      bool got = parser_.push(rx_[i]);
      while (got) {
        if (udp_.recorder) udp_.recorder->add(parser_.raw(), parser_.raw_length());
        take(parser_.frame(), t);
        got = parser_.poll();
      }
    }
    if (bytes >= kReadBudgetBytes || Clock::now() >= until) {
      ++read_budget_hits_;
      break;
    }
  }
}

StreamCounts AutopilotLink::counts(double t) const {
  return {state_w_.count(t), attitude_w_.count(t), load_w_.count(t), load_arrived_w_.count(t),
          imu_w_.count(t)};
}

VehicleView AutopilotLink::view(double t) const {
  VehicleView v;
  v.have_heartbeat = have_heartbeat_;
  v.mode = mode_;
  v.armed = armed_;
  v.custom_mode_on = custom_mode_on_;
  v.times = times_;
  v.counts = counts(t);
  v.p_N = m_.p_N;
  v.v_N = m_.v_N;
  v.params = params_;
  v.acks = acks_;
  v.throttle_echoes = echo_n_;
  v.throttle_echo = echo_n_ > 0 ? echo_sum_ / static_cast<double>(echo_n_) : 0.0;
  return v;
}

void AutopilotLink::apply(const StartupAction& a) {
  switch (a.kind) {
    case StartupAction::Kind::kRequestParam:
      request_param(a.param);
      break;
    case StartupAction::Kind::kCommand:
      command(a.command, a.args);
      break;
    case StartupAction::Kind::kForgetParam:
      params_.forget(a.param);
      break;
    case StartupAction::Kind::kForgetAck:
      acks_.forget(a.command);
      break;
    case StartupAction::Kind::kResetThrottleEcho:
      echo_sum_ = 0.0, echo_n_ = 0;
      break;
    case StartupAction::Kind::kHoverSetpoint:
      break;  // the caller's: it holds the set-point
  }
}

void AutopilotLink::start(Clock::time_point t0, double start_phase_t) {
  t0_ = t0;
  times_.state -= start_phase_t;
  times_.attitude -= start_phase_t;
  times_.load -= start_phase_t;
  times_.imu -= start_phase_t;
  times_.load_arrived -= start_phase_t;
  for (RecentArrivals* w : {&state_w_, &attitude_w_, &load_w_, &load_arrived_w_, &imu_w_})
    w->shift(start_phase_t);
  for (SampleClock* c : {&state_clock_, &attitude_clock_, &imu_clock_, &load_clock_})
    c->shift(start_phase_t);
  heartbeat_t_ -= start_phase_t;
  load_arrival_t_ -= start_phase_t;
  used_arrival_t_ -= start_phase_t;
  vehicle_fix_at_ -= start_phase_t;
}

bool AutopilotLink::sense(StepRecord& rec) {
  const auto due = t0_ + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(rec.t / speedup_));
  std::this_thread::sleep_until(due);
  woke_ = Clock::now();
  jitter_.push_back(std::chrono::duration<double, std::micro>(woke_ - due).count());
  // the deadline watchdog: a loop this far behind its schedule no longer controls the
  // vehicle (the set-points it would send are late by as much)
  if (woke_ - due > late_limit_ && stop_ == StopReason::kNone) {
    stop_ = StopReason::kLoopOverrun;
    late_by_s_ = std::chrono::duration<double>(woke_ - due).count();
    return false;
  }
  drain(rec.t);
  // the swing the limit applies to: the encoders', or the swing estimator's of the last
  // step (the record carries the flight controller's last command)
  if (stop_ != StopReason::kNone) return false;  // actuate() stopped it (the swing limit)
  const bool estimated = limits_.need_imu;
  const double swing = swing_angle(estimated ? rec.estimate.load : m_.load) * kRadToDeg;
  stop_ = check_step(rec.t, times_, swing, g_stop != 0, heartbeat_t_, dialect_.commandable(mode_),
                     armed_ && custom_mode_on_, limits_);
  if (stop_ != StopReason::kNone) return false;
  m_.load_new = load_new_;  // a new encoder sample since the last step
  m_.imu_new = imu_new_;
  imu_new_ = false;
  update_load_rates();
  // without encoders (estimator.type imu) the load angles are not measured; with them the
  // safety stop has already checked that they are fresh
  m_.load_valid = rec.t - times_.load <= limits_.link_timeout;
  m_.imu_valid = rec.t - times_.imu <= limits_.link_timeout;
  rec.measured = m_;
  rec.plant = plant_state_from_angles(m_.p_N, m_.v_N, estimated ? rec.estimate.load : m_.load);
  rec.load = estimated ? rec.estimate.load : m_.load;
  rec.has_truth = false;  // what the vehicle reports, not the truth
  return true;
}

// load-angle rates by the shared filtered differentiation, over the interval between the
// vehicle's own sample stamps: arrival times jitter (a step may find no new sample, or two),
// and differencing on the flight clock would turn that into rate spikes. A step without a new
// sample keeps the rates. A source that does not stamp is differenced over arrival times (two
// samples in one step: the filter waits for the next)
void AutopilotLink::update_load_rates() {
  if (load_new_) {
    const Vec2 angles(m_.load.phi, m_.load.theta);
    if (!have_angles_) {
      rates_.reset(angles);
      have_angles_ = true;
      used_stamp_us_ = load_stamp_us_;
      used_arrival_t_ = load_arrival_t_;
    } else {
      const double dt = load_stamped_ ? 1e-6 * static_cast<double>(load_stamp_us_ - used_stamp_us_)
                                      : load_arrival_t_ - used_arrival_t_;
      if (rates_.update(angles, dt)) {
        used_stamp_us_ = load_stamp_us_;
        used_arrival_t_ = load_arrival_t_;
      }
    }
    load_new_ = false;
  }
  m_.load.phi_dot = rates_.rates()(0);
  m_.load.theta_dot = rates_.rates()(1);
}

void AutopilotLink::actuate(StepRecord& rec, bool) {
  // the swing limit again on this step's estimate (and fresh encoders with imu+encoders),
  // before its set-point goes out: sense() checked the last step's
  if (limits_.need_imu) {
    const StopReason swing =
        check_setpoint_swing(swing_angle(rec.estimate.load) * kRadToDeg, rec.measured.load_valid,
                             swing_angle(rec.measured.load) * kRadToDeg, limits_);
    if (swing != StopReason::kNone) {
      stop_ = swing;
      return;  // no set-point: the next sense() stops the flight
    }
  }
  rec.applied_force_N = rec.control.force_N;
  rec.attitude_rpy = Vec3(rec.attitude.roll, rec.attitude.pitch, yaw_);
  // the set-point: attitude quaternion and normalized thrust, body rates ignored
  mv::SetAttitudeTarget out;
  out.time_boot_ms = static_cast<std::uint32_t>(rec.t * 1000.0);
  const Eigen::Quaterniond q =
      quaternion_zyx(rec.attitude.roll, rec.attitude.pitch, rec.attitude.yaw);
  out.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
           static_cast<float>(q.z())};
  out.thrust = static_cast<float>(rec.attitude.thrust);
  out.target_system = vehicle_sysid_;
  out.target_component = vehicle_compid_;
  out.type_mask = 0x07;
  send(out);
  ++setpoints_;
  if (rec.k % steps_per_second(config_.simulation.control_rate) == 0) heartbeat();
  compute_.push_back(std::chrono::duration<double, std::micro>(Clock::now() - woke_).count());
}

void AutopilotLink::heartbeat() { send(mv::Heartbeat{0, 6, 8, 0, 4, 3}); }

void AutopilotLink::request_streams(double rate_hz, bool imu) {
  if (!have_heartbeat_) return;
  auto ask = [&](std::uint32_t msgid) {
    message_interval(msgid, rate_hz);
    ++stream_requests_;
  };
  if (times_.state < -1e8) ask(mv::LocalPositionNed::kId);
  if (times_.attitude < -1e8) ask(mv::Attitude::kId);
  if (imu && times_.imu < -1e8) ask(mv::HighresImu::kId);
  if ((payload_sysid_ > 0 || flat_terrain_) && !have_vehicle_fix_) ask(mv::GlobalPositionInt::kId);
}

void AutopilotLink::request_param(const char* name) {
  if (!have_heartbeat_) return;
  mv::ParamRequestRead r;
  r.target_system = vehicle_sysid_;
  r.target_component = vehicle_compid_;
  std::memcpy(r.param_id.data(), name, strnlen(name, r.param_id.size()));
  send(r);
}

void AutopilotLink::command(std::uint16_t id, std::array<float, 7> p) {
  mv::CommandLong c;
  c.command = id;
  c.param = p;
  c.target_system = vehicle_sysid_;
  c.target_component = vehicle_compid_;
  send(c);
}

void AutopilotLink::position_target(const Vec3& p) {
  mv::SetPositionTargetLocalNed m;
  m.x = static_cast<float>(p.x());
  m.y = static_cast<float>(p.y());
  m.z = static_cast<float>(p.z());
  m.type_mask = 0x0DF8;
  m.target_system = vehicle_sysid_;
  m.target_component = vehicle_compid_;
  send(m);
}

// MAV_CMD_SET_MESSAGE_INTERVAL (511): the message at rate_hz (the interval in us)
void AutopilotLink::message_interval(std::uint32_t msgid, double rate_hz) {
  command(511, {static_cast<float>(msgid), static_cast<float>(1e6 / rate_hz), 0, 0, 0, 0, 0});
}

// one frame: the vehicle is the system whose HEARTBEAT came first from an autopilot (not a
// ground station, nor a component without one: ArduPilot's simulated slung payload is
// system 2, component 35, autopilot MAV_AUTOPILOT_INVALID, and its HEARTBEAT and all-zero
// ATTITUDE are forwarded on every link); everything from elsewhere is ignored, and every
// sample is checked before it is used
void AutopilotLink::take(const mv::Frame& f, double t) {
  if (f.msgid == mv::Heartbeat::kId && !have_heartbeat_ && !take_first_heartbeat(f)) return;
  // the payload's own fix (--payload-sysid; any component)
  if (payload_sysid_ > 0 && f.sysid == payload_sysid_ && f.msgid == mv::GlobalPositionInt::kId &&
      (!have_heartbeat_ || f.sysid != vehicle_sysid_)) {
    take_payload_fix(f, t);
    return;
  }
  if (!have_heartbeat_ || f.sysid != vehicle_sysid_ || f.compid != vehicle_compid_) {
    ++foreign_;
    return;
  }
  switch (f.msgid) {
    case mv::Heartbeat::kId:
      return take_heartbeat(f, t);
    case mv::LocalPositionNed::kId:
      return take_state(f, t);
    case mv::Attitude::kId:
      return take_attitude(f, t);
    case mv::HighresImu::kId:
      return take_imu(f, t);
    case mv::GlobalPositionInt::kId:
      return take_vehicle_fix(f, t);
    case mv::TerrainRequest::kId:
      if (flat_terrain_) {
        mv::TerrainRequest r;
        mv::unpack(f.payload.data(), r);
        answer_terrain(r, t);
      }
      return;
    case mv::AttitudeTarget::kId:
      return take_throttle_echo(f);
    case mv::ParamValue::kId:
      return take_param(f);
    case mv::CommandAck::kId:
      return take_ack(f);
    case mv::DebugVect::kId:
      if (payload_sysid_ == 0) take_load_angles(f, t);
      return;
    default:
      return;
  }
}

// the first HEARTBEAT from an autopilot names the vehicle; false: a ground station's or one
// without an autopilot (ignored)
bool AutopilotLink::take_first_heartbeat(const mv::Frame& f) {
  mv::Heartbeat h;
  mv::unpack(f.payload.data(), h);
  if (h.type == kMavTypeGcs || h.autopilot == kMavAutopilotInvalid) {
    ++foreign_;
    return false;
  }
  vehicle_sysid_ = f.sysid;
  vehicle_compid_ = f.compid;
  have_heartbeat_ = true;
  return true;
}

// the load angles from the payload's fix against the vehicle's latest, stamped with the
// payload's time: the vehicle's fix must be fresh (arrived within the link timeout) and at
// most kMaxFixGap from the payload's stamp; the offset a taut cable of the configured
// length, within kCableSlack
void AutopilotLink::take_payload_fix(const mv::Frame& f, double t) {
  mv::GlobalPositionInt g;
  mv::unpack(f.payload.data(), g);
  ++payload_fixes_;
  load_arrived(t);
  LoadAngles a;
  Vec3 r;
  const double L = config_.vehicle.system.load.length;
  if (!have_vehicle_fix_ || !(t - vehicle_fix_at_ <= limits_.link_timeout) ||
      !payload_offset(vehicle_fix_, geo(g), kMaxFixGap, r) ||
      !load_angles_from_offset(r, (1.0 - kCableSlack) * L, (1.0 + kCableSlack) * L, a))
    return reject(rejected_load_, times_.load_rejected);
  take_load(a.phi, a.theta, static_cast<std::uint64_t>(g.time_boot_ms) * 1000u, true, t);
}

void AutopilotLink::take_heartbeat(const mv::Frame& f, double t) {
  mv::Heartbeat h;
  mv::unpack(f.payload.data(), h);
  mode_ = h.custom_mode;
  armed_ = (h.base_mode & 0x80) != 0;           // MAV_MODE_FLAG_SAFETY_ARMED
  custom_mode_on_ = (h.base_mode & 0x01) != 0;  // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
  have_heartbeat_ = true;
  heartbeat_t_ = t;
}

void AutopilotLink::take_state(const mv::Frame& f, double t) {
  mv::LocalPositionNed p;
  mv::unpack(f.payload.data(), p);
  if (!on_time(state_clock_, t, p.time_boot_ms, 1e-3, times_.state_rejected)) return;
  const Vec3 p_N(p.x, p.y, p.z), v_N(p.vx, p.vy, p.vz);
  const bool have_last = times_.state > -1.0;
  if (!plausible_state(p_N, v_N, have_last ? &m_.p_N : nullptr, t - times_.state, plausible_))
    return reject(rejected_state_, times_.state_rejected);
  m_.p_N = p_N;
  m_.v_N = v_N;
  accept(times_.state, state_w_, times_.state_rejected, t);
}

void AutopilotLink::take_attitude(const mv::Frame& f, double t) {
  mv::Attitude a;
  mv::unpack(f.payload.data(), a);
  if (!on_time(attitude_clock_, t, a.time_boot_ms, 1e-3, times_.state_rejected)) return;
  if (!plausible_attitude(a.roll, a.pitch, a.yaw))
    return reject(rejected_attitude_, times_.state_rejected);
  yaw_ = a.yaw;
  m_.attitude_rpy = Vec3(a.roll, a.pitch, a.yaw);
  times_.attitude = t;
  attitude_w_.add(t);
}

void AutopilotLink::take_imu(const mv::Frame& f, double t) {
  mv::HighresImu h;
  mv::unpack(f.payload.data(), h);
  if (!on_time(imu_clock_, t, h.time_usec, 1e-6, times_.imu_rejected)) return;
  const Vec3 f_B(h.xacc, h.yacc, h.zacc), w_B(h.xgyro, h.ygyro, h.zgyro);
  // the accelerometer and gyro fields must be there (bits 0..5) and plausible
  if ((h.fields_updated & 0x3F) != 0x3F || !plausible_imu(f_B, w_B, plausible_))
    return reject(rejected_imu_, times_.imu_rejected);
  m_.specific_force_B = f_B;
  m_.rate_B = w_B;
  imu_new_ = true;
  accept(times_.imu, imu_w_, times_.imu_rejected, t);
}

void AutopilotLink::take_vehicle_fix(const mv::Frame& f, double t) {
  mv::GlobalPositionInt g;
  mv::unpack(f.payload.data(), g);
  vehicle_fix_ = geo(g);
  vehicle_fix_at_ = t;
  have_vehicle_fix_ = true;
  home_alt_m_ = 1e-3 * (static_cast<double>(g.alt) - static_cast<double>(g.relative_alt));
}

// the vehicle's own throttle (ATTITUDE_TARGET's thrust), averaged from the last reset
void AutopilotLink::take_throttle_echo(const mv::Frame& f) {
  mv::AttitudeTarget a;
  mv::unpack(f.payload.data(), a);
  if (std::isfinite(a.thrust) && a.thrust > 0.0f && a.thrust < 1.0f) {
    echo_sum_ += a.thrust;
    ++echo_n_;
  }
}

// kept only for the names fly asks for, so that a vehicle streaming its whole list cannot
// crowd them out
void AutopilotLink::take_param(const mv::Frame& f) {
  mv::ParamValue v;
  mv::unpack(f.payload.data(), v);
  if (wanted_param(v.param_id.data())) params_.set(v.param_id, v.param_value);
}

void AutopilotLink::take_ack(const mv::Frame& f) {
  mv::CommandAck a;
  mv::unpack(f.payload.data(), a);
  acks_.set(a.command, a.result);
}

void AutopilotLink::take_load_angles(const mv::Frame& f, double t) {
  mv::DebugVect d;
  mv::unpack(f.payload.data(), d);
  if (std::string_view(d.name.data(), 8) != "LOAD_ANG") return;
  load_arrived(t);
  take_load(d.x, d.y, d.time_usec, false, t);
}

// a stamped sample against its stream's clock: on time (true), a repeat (the stamp of the
// one before: refreshes nothing), or refused (counted late, and the stream's `rejected` set:
// stamped before the last, or older than the link timeout by the vehicle's own stamps). The
// state and the IMU must be stamped (every autopilot stamps them with its boot time): a sample
// stamped 0 could be a repeat or a backlog that nothing would tell apart, and is refused
bool AutopilotLink::on_time(SampleClock& clock, double t, std::uint64_t stamp, double unit,
                            bool& rejected) {
  double lag = 0.0;
  const SampleClock::Verdict v = stamp == 0 ? SampleClock::Verdict::kBackwards
                                            : clock.take(t, unit * static_cast<double>(stamp), lag);
  if (v == SampleClock::Verdict::kRepeat) {
    ++repeats_;
    return false;
  }
  if (v == SampleClock::Verdict::kBackwards || lag > limits_.link_timeout) {
    ++late_;
    rejected = true;
    return false;
  }
  return true;
}

// a stream's sample taken at t [s]: its latest, counted over the last second, none rejected
// since
void AutopilotLink::accept(double& latest, RecentArrivals& window, bool& rejected, double t) {
  latest = t;
  window.add(t);
  rejected = false;
}

// a sample dropped as implausible: counted, and its stream marked as rejected since
void AutopilotLink::reject(std::size_t& count, bool& rejected) {
  ++count;
  rejected = true;
}

// flat terrain at the home altitude for each 4x4 block asked for (the 56 bits of the 8x7
// grid), at most kTerrainPerSecond requests a second (a vehicle that floods requests gets
// no more), once the home altitude is known and fits TERRAIN_DATA's int16 metres
void AutopilotLink::answer_terrain(const mv::TerrainRequest& r, double t) {
  ++terrain_requests_;
  if (t - terrain_window_t_ >= 1.0) {
    terrain_window_t_ = t;
    terrain_window_n_ = 0;
  }
  const double h = std::round(home_alt_m_);
  if (!have_vehicle_fix_ || !(std::abs(h) < 32000.0) || terrain_window_n_ >= kTerrainPerSecond)
    return;
  ++terrain_window_n_;
  ++terrain_answered_;
  terrain_height_m_ = h;
  mv::TerrainData d;
  d.lat = r.lat;
  d.lon = r.lon;
  d.grid_spacing = r.grid_spacing;
  d.data.fill(static_cast<std::int16_t>(h));
  for (std::uint8_t bit = 0; bit < 56; ++bit)
    if ((r.mask >> bit) & 1u) {
      d.gridbit = bit;
      send(d);
      ++terrain_blocks_;
    }
}

// one load-angle sample (LOAD_ANG, or the payload's fix): checked, then the measurement.
// The same stamp: with the same angles a duplicate (ignored); with others, a source that
// does not stamp its samples (time_usec 0 or constant): taken, its rates then over arrival
// times. A fix repeated with the same stamp is a duplicate whatever its angles (the
// vehicle's fix may have moved on in between)
void AutopilotLink::take_load(double phi, double theta, std::uint64_t stamp_us, bool fix,
                              double t) {
  const auto x = static_cast<float>(phi), y = static_cast<float>(theta);
  const bool same_stamp = have_load_stamp_ && stamp_us == load_stamp_us_;
  // a source that stamps nothing (time_usec 0) sends a still load as the same angles
  // again: each sample is new there; with a stamp, the same stamp and angles is a repeat,
  // and once the stamps have advanced, the same stamp is a repeat whatever the angles (a
  // stamp stuck at one value is a frozen source, not an unstamped one)
  if (same_stamp && (fix || (stamp_us != 0 && (load_stamps_advanced_ ||
                                               (x == last_load_x_ && y == last_load_y_))))) {
    ++repeats_;
    return;
  }
  // a stamped sample read late (a backlog behind a flood) is old, whenever it arrives
  if (!same_stamp && stamp_us != 0 && !(have_load_stamp_ && stamp_us < load_stamp_us_)) {
    double lag = 0.0;
    if (load_clock_.take(t, 1e-6 * static_cast<double>(stamp_us), lag) ==
            SampleClock::Verdict::kNew &&
        lag > limits_.link_timeout) {
      ++late_;
      ++rejected_load_;
      times_.load_rejected = true;
      return;
    }
  }
  // a sample stamped before the last one taken is out of order (or the vehicle's clock
  // restarted): refused, so the rates are always taken forward in time
  if (!plausible_load(x, y, plausible_) || (have_load_stamp_ && stamp_us < load_stamp_us_))
    return reject(rejected_load_, times_.load_rejected);
  m_.load.phi = x;
  m_.load.theta = y;
  last_load_x_ = x;
  last_load_y_ = y;
  load_stamped_ = !same_stamp;
  if (have_load_stamp_ && stamp_us > load_stamp_us_) load_stamps_advanced_ = true;
  load_stamp_us_ = stamp_us;
  load_arrival_t_ = t;
  have_load_stamp_ = load_new_ = true;
  times_.load = t;
  times_.load_rejected = false;
  load_w_.add(t);
}

void AutopilotLink::load_arrived(double t) {
  times_.load_arrived = t;
  load_arrived_w_.add(t);
}

}  // namespace slung::flight
