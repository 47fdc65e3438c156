// slung fly: the pieces (transport, link, dialect) built from the scenario and the options,
// the start-up state machine run over the link, then the library's one loop (run_loop over
// the AutopilotLink as its LoopIo), the hand-over, and the files.

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <vector>

#include "link.hpp"
#include "signals.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/core/math.hpp"
#include "slung/flight/bridge.hpp"
#include "slung/flight/dialect.hpp"
#include "slung/flight/safety.hpp"
#include "slung/flight/startup.hpp"
#include "slung/io/log_csv.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "transport.hpp"

namespace slung::flight {
namespace {

namespace mv = slung::mavlink;
using nlohmann::json;

constexpr int kExitRunStatus = 5;  // a flight to its end whose run status is not completed

// what fly keeps from its start to its files
struct Flight {
  Flight(const Scenario& input, const BridgeOptions& options, const std::filesystem::path& out,
         FlyReport& r)
      : o(options), dir(out), report(r), s(input) {}
  const BridgeOptions& o;
  const std::filesystem::path& dir;
  FlyReport& report;
  Scenario s;  ///< as flown: the vehicle's hover thrust, the mission where it started
  std::string host;
  int port = 0;
  bool tcp = false;
  std::unique_ptr<AutopilotDialect> dialect;
  Config config;
  double duration = 0.0;
  Effective e{};
  Clock::time_point t_start;
  Socket udp;
  std::uint8_t seq = 0;
  mv::Parser parser;
  TelemetryRecorder tlog;  ///< flight.tlog: every frame sent and received
  std::optional<AutopilotLink> link;
  std::optional<Startup> startup;
  std::size_t prestart_setpoints = 0;  ///< the level hover set-points before the start
  json start_json, stop_json;
};

HoverLimits hover_limits(const Scenario& s, const AutopilotDialect& dialect) {
  return {dialect.hover_throttle_range(), s.attitude.thrust_min, s.attitude.thrust_max,
          s.system.total_mass()};
}

// what the options ask of the address and the autopilot, checked before anything is opened
void check_options(const Flight& f) {
  const BridgeOptions& o = f.o;
  if (f.tcp && o.listen)
    throw io::ScenarioError(o.address + ": --listen takes udp:HOST:PORT (TCP: --connect)");
  if (o.flat_terrain && !is_loopback(f.host))
    throw io::ScenarioError(o.address +
                            ": --flat-terrain is for a simulated vehicle on this machine only (a "
                            "loopback address): a real vehicle gets its terrain from a ground "
                            "station");
  if (o.sitl_takeoff > 0.0 && !is_loopback(f.host))
    throw io::ScenarioError(o.address +
                            ": --sitl-takeoff is for a simulated vehicle on this machine only "
                            "(a loopback address); on a real vehicle the pilot takes off");
  if (o.sitl_takeoff > 0.0 && !f.dialect->ardupilot_parameters())
    throw io::ScenarioError("--sitl-takeoff: ArduPilot only (flight.autopilot = px4)");
  if (o.read_params && !f.dialect->ardupilot_parameters())
    throw io::ScenarioError("--read-params: ArduPilot's parameters (flight.autopilot = px4)");
  // the hover thrust flown unless the vehicle's replaces it: inside the autopilot's range
  if (const std::string problem =
          check_hover(hover_limits(f.s, *f.dialect), f.s.attitude.hover_thrust,
                      f.s.attitude.hover_thrust, "controller.attitude.hover_thrust");
      !problem.empty())
    throw io::ScenarioError(problem);
}

json params_json(const Startup& st) {
  json j = json::object();
  for (const auto& [name, value] : st.params_reported()) j[name] = value;
  if (st.params_hover_flown()) j["hover_thrust_flown"] = *st.params_hover_flown();
  return j;
}

json takeoff_json(const TakeoffReport& t) {
  if (t.skipped) return {{"skipped", "the vehicle was armed already"}};
  if (!t.settled) return json();
  json j = {{"ground_z_m", t.ground_z_m},
            {"height_m", t.height_m},
            {"done_after_s", t.done_after_s},
            {"settle_s", t.settle_s},
            {"throttle_echoes", t.throttle_echoes}};
  if (t.hover_throttle_measured) j["hover_throttle_measured"] = *t.hover_throttle_measured;
  if (t.mot_thst_hover_after) j["MOT_THST_HOVER_after"] = *t.mot_thst_hover_after;
  if (t.hover_thrust_flown) j["hover_thrust_flown"] = *t.hover_thrust_flown;
  return j;
}

// fly.json, also for a refusal: why, when, and what the link rejected
void write_fly_json(const Flight& f) {
  const FlyReport& report = f.report;
  const AutopilotLink& link = *f.link;
  const BridgeOptions& o = f.o;
  json j;
  j["stop_reason"] = report.stop_reason;
  j["stopped_at_s"] = report.stopped_at;
  j["last_state_at_s"] = report.last_state_at;
  j["setpoints_sent"] = report.setpoints_sent;
  if (f.dialect->hover_setpoints_before_start())
    j["hover_setpoints_before_start"] = f.prestart_setpoints;
  j["speedup"] = o.speedup;
  j["link"] = f.tcp ? "tcp" : "udp";
  if (f.tcp) j["tcp_frames_dropped"] = f.udp.dropped;
  j["tlog"] = {{"file", "flight.tlog"},
               {"frames", f.tlog.tlog.frames()},
               {"left_out", f.tlog.tlog.left_out()}};
  // a refusal flew nothing: no run status to report
  j["run_status"] = report.started ? json(to_string(report.metrics.status)) : json("not started");
  j["vehicle"] = {{"sysid", link.vehicle_sysid()}, {"compid", link.vehicle_compid()}};
  j["ignored_frames_from_others"] = link.foreign();
  j["stream_requests"] = link.stream_requests();
  j["rejected_samples"] = {{"state", link.rejected_state()},
                           {"attitude", link.rejected_attitude()},
                           {"load_angles", link.rejected_load()},
                           {"imu", link.rejected_imu()}};
  if (o.payload_sysid > 0)
    j["payload"] = {{"sysid", o.payload_sysid}, {"fixes", link.payload_fixes()}};
  if (o.flat_terrain)
    j["terrain"] = {{"flat_at_home_altitude_m",
                     std::isfinite(link.terrain_height()) ? json(link.terrain_height()) : json()},
                    {"requests", link.terrain_requests()},
                    {"answered", link.terrain_answered()},
                    {"blocks_sent", link.terrain_blocks()}};
  if (o.read_params) j["vehicle_params"] = params_json(*f.startup);
  if (const json t = takeoff_json(f.startup->takeoff()); !t.is_null()) j["takeoff"] = t;
  if (!f.start_json.is_null()) j["start"] = f.start_json;
  if (!f.stop_json.is_null()) j["on_stop"] = f.stop_json;
  j["read_budget_hits"] = link.read_budget_hits();
  // samples that repeated the one before (same stamp), or that the vehicle's own stamps
  // showed older than the link timeout when read (a backlog), or stamped backwards
  j["repeated_samples"] = link.repeated_samples();
  j["late_samples"] = link.late_samples();
  if (!f.tcp) j["ignored_datagrams_from_other_addresses"] = f.udp.ignored;
  if (report.stop == StopReason::kLoopOverrun) j["late_by_s"] = link.late_by();
  j["loop_jitter_us"] = {{"mean", report.loop_jitter_mean_us},
                         {"p99", report.loop_jitter_p99_us},
                         {"max", report.loop_jitter_max_us}};
  j["loop_compute_us"] = {{"mean", report.loop_compute_mean_us},
                          {"max", report.loop_compute_max_us}};
  io::write_file(f.dir / "fly.json", j.dump(2) + "\n");
}

// flight.tlog: the frames as they went and came (a tlog any ground station reads)
void write_tlog(const Flight& f) {
  f.report.tlog_left_out = f.tlog.tlog.left_out();
  const std::vector<std::uint8_t>& b = f.tlog.tlog.bytes();
  io::write_file(f.dir / "flight.tlog", std::string(b.begin(), b.end()));
}

int refuse(Flight& f, StopReason why, const std::string& text) {
  f.report.stop = why;
  f.report.stop_reason = text;
  f.report.stopped_at = now_s(f.t_start, f.o.speedup) / f.o.speedup;  // the time waited [s]
  write_fly_json(f);
  write_tlog(f);
  return exit_code(why);
}

// the link: TCP (retried until the start timeout; nobody accepting it is a refusal, with a
// fly.json of its own) or UDP. Returns -1, or the exit code of the refusal
int connect(Flight& f) {
  const BridgeOptions& o = f.o;
  FlyReport& report = f.report;
  if (f.tcp) {
    const auto until = f.t_start + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(f.e.start_timeout));
    if (!f.udp.connect_tcp(f.host, f.port, until)) {
      report.stop = g_stop ? StopReason::kInterrupted : StopReason::kRefusedNoHeartbeat;
      report.stop_reason = g_stop ? std::string("interrupted before the start")
                                  : "refused: nothing accepted a connection on " + o.address;
      report.stopped_at = std::chrono::duration<double>(Clock::now() - f.t_start).count();
      io::write_file(f.dir / "fly.json", json{{"stop_reason", report.stop_reason},
                                              {"stopped_at_s", report.stopped_at},
                                              {"link", "tcp"},
                                              {"setpoints_sent", 0}}
                                                 .dump(2) +
                                             "\n");
      return exit_code(report.stop);
    }
  } else if (!f.udp.open(f.host, f.port, o.listen)) {
    throw io::OutputError(o.address +
                          (o.listen ? ": cannot listen there" : ": cannot open a socket"));
  }
  if (o.listen) f.udp.has_peer = false;  // the autopilot's first datagram names it
  return -1;
}

// the start-up over the link until it starts or refuses: heartbeats, stream requests, then
// what the state machine asks for each tick (5 ms apart); returns -1 to start, else the exit
// code of the refusal
int wait_for_start(Flight& f) {
  AutopilotLink& link = *f.link;
  Startup& st = *f.startup;
  const BridgeOptions& o = f.o;
  // the level hover set-point streamed before the start where the dialect needs it
  mv::SetAttitudeTarget hold;
  const Eigen::Quaterniond q = quaternion_zyx(0.0, 0.0, f.s.yaw);
  hold.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
            static_cast<float>(q.z())};
  hold.type_mask = 0x07;
  const bool need_imu = needs_imu(f.config.controller.estimator);
  for (int i = 0;; ++i) {
    if (i % 20 == 0) link.heartbeat();
    if (i % 100 == 0) link.request_streams(f.config.simulation.control_rate, need_imu);
    const double t = now_s(f.t_start, o.speedup);
    link.drain(t);
    const StartupStep step = st.step(i, t, link.view(t), g_stop != 0);
    for (const StartupAction& a : step.actions) {
      if (a.kind != StartupAction::Kind::kHoverSetpoint) {
        link.apply(a);
        continue;
      }
      // to the vehicle whose heartbeat came first
      hold.thrust = static_cast<float>(st.hover_thrust());
      hold.target_system = link.vehicle_sysid();
      hold.target_component = link.vehicle_compid();
      link.send(hold);
      ++f.prestart_setpoints;
    }
    if (step.missing != StopReason::kNone && o.waiting) o.waiting(t / o.speedup, step.missing);
    if (step.outcome == StartupStep::Outcome::kStart) break;
    if (step.outcome == StartupStep::Outcome::kRefuse) return refuse(f, step.refusal, step.text);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  f.s.attitude.hover_thrust = st.hover_thrust();
  // where the mission starts: the scenario's position, or (--start-here) the vehicle's, with
  // its heading
  const Vec3 here = link.measurement().p_N;
  if (o.start_here) {
    const Vec3 shift = start_here(f.s, here, link.measurement().attitude_rpy.z());
    f.start_json = {{"position_m", {here.x(), here.y(), here.z()}},
                    {"moved_by_m", {shift.x(), shift.y(), shift.z()}},
                    {"yaw_deg", f.s.yaw * kRadToDeg}};
  }
  if (const std::string problem = check_start_position(f.s, here, o.start_tolerance);
      !problem.empty())
    return refuse(f, StopReason::kRefusedFarFromStart, problem);
  return -1;
}

void stats(std::vector<double> v, double& mean, double& p99, double& mx) {
  if (v.empty()) return;
  double sum = 0;
  for (double x : v) sum += x;
  mean = sum / static_cast<double>(v.size());
  std::sort(v.begin(), v.end());
  p99 = v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))];
  mx = v.back();
}

// the flight: the same controller and loop as `slung run`, over the link; the log kept in
// memory (records) and written after the loop, so that nothing in the loop touches the disk
void fly_mission(Flight& f, const Config& flown, std::vector<StepRecord>& records) {
  AutopilotLink& link = *f.link;
  FlyReport& report = f.report;
  FlightController controller(flown.controller);
  ClosedLoop loop(controller, link, flown.control_period, flown.steps);
  records.reserve(flown.steps + 1);
  link.start(Clock::now(), now_s(f.t_start, f.o.speedup));
  report.started = true;
  report.metrics = run_loop(loop, flown.analysis, [&](const StepRecord& r) {
    records.push_back(r);
    if (f.o.progress) f.o.progress(r.t, r.waypoint_index, swing_angle(r.plant) * kRadToDeg);
  });
  // the link's stop, else the run loop's (a diverged measured state), else completed
  if (link.stop() != StopReason::kNone)
    report.stop = link.stop();
  else if (report.metrics.status == RunStatus::kDiverged)
    report.stop = StopReason::kDiverged;
  else
    report.stop = StopReason::kCompleted;
  report.stop_reason = to_string(report.stop);
  if (report.stop == StopReason::kDiverged)
    report.stop_reason += std::string(" (") + report.metrics.status_reason + ")";
  if (report.stop == StopReason::kCompleted)
    report.stopped_at = static_cast<double>(flown.steps) * flown.control_period;
  else if (report.stop == StopReason::kDiverged)
    report.stopped_at = report.metrics.status_time_s;
  else
    report.stopped_at = loop.record().t;
  // the real-time factor of what was flown, not of the whole mission (a flight stopped at its
  // first step flew 0 s, not the mission's duration in a millisecond)
  report.metrics.realtime_factor =
      report.metrics.wall_time_s > 0.0 ? report.stopped_at / report.metrics.wall_time_s : 0.0;
  report.last_state_at = std::min(link.times().state, link.times().attitude);
  report.setpoints_sent = link.setpoints();
  double unused = 0;
  stats(link.jitter(), report.loop_jitter_mean_us, report.loop_jitter_p99_us,
        report.loop_jitter_max_us);
  stats(link.compute(), report.loop_compute_mean_us, unused, report.loop_compute_max_us);
}

// the hand-over (safety.hpp's hand_over): a hold where the vehicle is, while it is still in
// the mode with fresh state; otherwise nothing (the pilot, or the autopilot's own timeout,
// has it). All on the flight clock. A mode-change hold (PX4) is sent only when a heartbeat
// that came after the stop still reports the mode (waited for up to 1.5 s)
void hand_over(Flight& f) {
  AutopilotLink& link = *f.link;
  const double stopped = link.flight_time();
  link.drain(stopped);
  const HoldCommand hold = f.dialect->hold();
  HandOverState h;
  h.hold_on_stop = f.o.hold_on_stop;
  h.stop = f.report.stop;
  h.needs_heartbeat_after_stop = hold.mode_change;
  if (hand_over_waits(h))
    while (link.heartbeat_time() <= stopped && link.flight_time() - stopped < 1.5 * f.o.speedup &&
           !f.udp.closed) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      link.drain(link.flight_time());
    }
  h.state_age = link.flight_time() - link.times().state;
  h.state_rejected = link.times().state_rejected;
  h.flying_in_mode = link.flying_in_mode();
  h.heartbeat_after_stop = link.heartbeat_time() > stopped;
  h.link_closed = f.udp.closed;
  switch (hand_over(h, link.limits())) {
    case HandOver::kNoHoldAsked:
      f.stop_json = {{"sent", "nothing"}, {"why", "--no-hold"}};
      return;
    case HandOver::kNotOurs:
      f.stop_json = {
          {"sent", "nothing"},
          {"why", "the stop hands the vehicle to the pilot or the autopilot's own failsafe"}};
      return;
    case HandOver::kLeftMode:
      f.stop_json = {{"sent", "nothing"},
                     {"why",
                      "the vehicle left the commanded mode (or no heartbeat after the stop said "
                      "it had not)"}};
      return;
    case HandOver::kNoFreshState:
      f.stop_json = {{"sent", "nothing"},
                     {"why", "no fresh state (" + std::to_string(h.state_age) +
                                 " s old or refused; a hold needs 0.25 s or less)"}};
      return;
    case HandOver::kHold:
      break;
  }
  const Vec3 p = link.measurement().p_N;
  for (int k = 0; k < 3; ++k) {
    if (hold.mode_change)
      link.command(176, hold.set_mode);  // MAV_CMD_DO_SET_MODE
    else
      link.position_target(p);
    f.udp.flush();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  f.stop_json = {{"sent", hold.sent}, {"position_m", {p.x(), p.y(), p.z()}}};
}

// the files of a flight: log.csv, summary.json, the scenario as flown (so that `slung plot
// DIR` draws the flight as it draws a run), resolved.yaml and fly.json
void write_outputs(const Flight& f, const Config& flown, const std::vector<StepRecord>& records) {
  io::CsvLogWriter log(f.dir / "log.csv");
  for (const StepRecord& r : records) log.write(r);
  log.close();
  io::write_file(f.dir / "summary.json", io::summary_json(f.s, f.report.metrics));
  io::write_file(f.dir / "scenario.yaml", io::scenario_to_yaml(f.s));
  io::write_file(f.dir / "resolved.yaml", io::resolved_to_yaml(flown));
  write_fly_json(f);
  write_tlog(f);
}

}  // namespace

int fly(const Scenario& input, const BridgeOptions& o, const std::filesystem::path& dir,
        FlyReport& report) {
  Flight f(input, o, dir, report);
  parse_address(o.address, o.allow_remote, f.host, f.port, f.tcp);
  f.dialect = make_dialect(f.s.flight.autopilot, commanded_mode(f.s, o));
  check_options(f);
  f.config = resolve(f.s);
  f.duration = o.duration > 0 ? o.duration : f.s.simulation.duration;
  f.config.steps = static_cast<std::size_t>(std::llround(f.duration / f.config.control_period));
  f.config.analysis.duration = f.duration;
  io::prepare_output_directory(dir);
  io::remove_owned(dir, {"log.csv", "summary.json", "fly.json", "scenario.yaml", "resolved.yaml",
                         "flight.tlog"});
  catch_signals();
  f.e = effective(f.s, o);
  if (o.sitl_takeoff > 0.0 && o.start_timeout < 0.0)
    f.e.start_timeout = std::max(f.e.start_timeout, 180.0);  // SITL arms about 40 s after start
  // the telemetry log's memory, for the start and the flight at 40 kB per second of the
  // vehicle's time (the streams slung asks for, both ways, come to about 15 kB/s; SITL's
  // speed-up sends them faster), 64 MB at most
  f.tlog.tlog.reserve(static_cast<std::size_t>(
      std::min(64e6, (f.e.start_timeout * std::max(o.speedup, 1.0) + f.duration + 60.0) * 40e3)));
  f.udp.recorder = &f.tlog;
  // the start phase's clock: the start timeout counts from here, the connection included
  f.t_start = Clock::now();
  if (const int refused = connect(f); refused >= 0) return refused;
  f.link.emplace(f.udp, f.parser, f.seq, f.config, f.e, *f.dialect, o.speedup, f.config.steps,
                 o.payload_sysid, o.flat_terrain);
  f.startup.emplace(StartupConfig{f.dialect.get(), o.address, o.read_params, o.sitl_takeoff,
                                  f.e.start_timeout, o.speedup, f.link->limits(),
                                  hover_limits(f.s, *f.dialect), f.config.simulation.control_rate},
                    f.s.attitude.hover_thrust);
  if (const int refused = wait_for_start(f); refused >= 0) return refused;
  // the flight's controller from the scenario as flown (the vehicle's hover thrust, the
  // moved mission); the link keeps the first resolution (rates, filters: unchanged)
  Config flown = resolve(f.s);
  flown.steps = f.config.steps;
  flown.analysis.duration = f.duration;
  std::vector<StepRecord> records;
  fly_mission(f, flown, records);
  hand_over(f);
  write_outputs(f, flown, records);
  // flown to its end, but its run status says it failed (unstable, swing_exceeded,
  // saturated, faulted): exit 5, as `slung run` does
  if (report.stop == StopReason::kCompleted && report.metrics.status != RunStatus::kCompleted)
    return kExitRunStatus;
  return exit_code(report.stop);
}

}  // namespace slung::flight
