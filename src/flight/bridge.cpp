#include "slung/flight/bridge.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <thread>
#include <vector>

#include "slung/io/log_csv.hpp"
#include "slung/flight/mavlink.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::flight {
namespace {

namespace mv = slung::mavlink;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Udp {
  int fd = -1;
  sockaddr_in peer{};
  bool has_peer = false;
  ~Udp() {
    if (fd >= 0) close(fd);
  }
  bool open(const std::string& host, int port, bool bind_to) {
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) return false;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) return false;
    timeval tv{0, 1000};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    if (bind_to) return ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    peer = a;
    has_peer = true;
    return true;
  }
  void send(const std::uint8_t* p, std::size_t n) {
    if (has_peer) sendto(fd, p, n, 0, reinterpret_cast<const sockaddr*>(&peer), sizeof peer);
  }
  // non-blocking-ish receive (1 ms timeout); learns the peer from what arrives
  ssize_t recv(std::uint8_t* p, std::size_t n) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t got = recvfrom(fd, p, n, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
    if (got > 0 && !has_peer) {
      peer = from;
      has_peer = true;
    }
    return got;
  }
};

template <typename M>
void send_msg(Udp& u, const M& m, std::uint8_t& seq, std::uint8_t sysid, std::uint8_t compid) {
  std::uint8_t buf[mv::kMaxFrame];
  u.send(buf, mv::encode(m, seq++, sysid, compid, buf));
}

double now_s(Clock::time_point t0, double speedup) {
  return std::chrono::duration<double>(Clock::now() - t0).count() * speedup;
}

// the scenario's flight.* with the command line's overrides
struct Effective {
  bool px4;
  std::uint32_t mode;
  double link_timeout, swing_limit_deg, start_timeout;
};
Effective effective(const Scenario& s, const BridgeOptions& o) {
  Effective e{s.flight.autopilot == FlightParams::Autopilot::kPx4, s.flight.mode_number,
              s.flight.link_timeout, s.flight.swing_limit_deg, s.flight.start_timeout};
  if (o.guided_mode >= 0) e.mode = static_cast<std::uint32_t>(o.guided_mode);
  if (o.link_timeout >= 0) e.link_timeout = o.link_timeout;
  if (o.swing_limit_deg >= 0) e.swing_limit_deg = o.swing_limit_deg;
  if (o.start_timeout >= 0) e.start_timeout = o.start_timeout;
  return e;
}

// PX4 packs its main mode into bits 16..23 of custom_mode; OFFBOARD is 6, POSCTL 3
constexpr std::uint32_t kPx4Offboard = 6u << 16, kPx4Posctl = 3u << 16;
bool commandable(const Effective& e, std::uint32_t custom_mode) {
  return e.px4 ? ((custom_mode >> 16) & 0xFF) == 6 : custom_mode == e.mode;
}

}  // namespace

void parse_udp_address(const std::string& text, bool allow_remote, std::string& host, int& port) {
  const std::string prefix = "udp:";
  const auto colon = text.rfind(':');
  if (text.compare(0, prefix.size(), prefix) != 0 || colon == std::string::npos ||
      colon < prefix.size())
    throw io::ScenarioError(text + ": expected udp:HOST:PORT, e.g. udp:127.0.0.1:14550");
  host = text.substr(prefix.size(), colon - prefix.size());
  try {
    port = std::stoi(text.substr(colon + 1));
  } catch (...) {
    port = -1;
  }
  if (port <= 0 || port > 65535) throw io::ScenarioError(text + ": the port must be in [1, 65535]");
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1)
    throw io::ScenarioError(text + ": '" + host + "' is not an IPv4 address");
  if (!allow_remote && (ntohl(a.s_addr) >> 24) != 127)
    throw io::ScenarioError(
        text + ": not a loopback address (127.x.x.x); pass --allow-remote to leave this machine");
}

int sitl(const Scenario& input, const BridgeOptions& o) {
  std::string host;
  int port = 0;
  parse_udp_address(o.address, o.allow_remote, host, port);
  Scenario s = input;
  s.plant_type = PlantType::kAttitudeLoop;  // set-points in, attitude loop out
  finalize(s);
  Udp udp;
  if (!udp.open(host, port, true)) throw io::OutputError(o.address + ": cannot listen there");
  udp.has_peer = false;
  const double dt = 1.0 / s.simulation.control_rate;
  const int substeps = std::max(
      1, static_cast<int>(std::lround(s.simulation.plant_rate / s.simulation.control_rate)));
  VehicleModel vehicle(s, dt / substeps);
  const double k_f = thrust_coefficient(s.attitude);
  AttitudeSetpoint hover;
  hover.yaw = s.yaw;
  hover.thrust_force = s.system.total_mass() * s.system.gravity;
  AttitudeSetpoint sp = hover;
  double last_sp = -1e9, first_sp = -1e9;
  const Effective e = effective(input, o);
  bool offboard = !e.px4;  // ArduPilot: GUIDED from the start
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const double duration = (o.duration > 0 ? o.duration : s.simulation.duration) + 5.0;
  std::uint8_t seq = 0, rx[2048];
  mv::Parser parser;
  const auto t0 = Clock::now();
  for (std::size_t k = 0; !g_stop && static_cast<double>(k) * dt < duration; ++k) {
    const double t = static_cast<double>(k) * dt;
    std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(t / o.speedup)));
    // what the companion computer sent
    for (ssize_t n; (n = udp.recv(rx, sizeof rx)) > 0;)
      for (ssize_t i = 0; i < n; ++i) {
        bool got = parser.push(rx[i]);
        while (got) {
          if (parser.frame().msgid == mv::SetAttitudeTarget::kId) {
            mv::SetAttitudeTarget m;
            mv::unpack(parser.frame().payload.data(), m);
            const Eigen::Quaterniond q(m.q[0], m.q[1], m.q[2], m.q[3]);
            const Vec3 rpy = euler_zyx(q.normalized());
            sp.roll = rpy.x();
            sp.pitch = rpy.y();
            sp.yaw = rpy.z();
            sp.thrust = std::clamp(static_cast<double>(m.thrust), 0.0, 1.0);
            sp.thrust_force = sp.thrust * k_f;
            if (first_sp < -1e8) first_sp = t;
            last_sp = t;
          }
          got = parser.poll();
        }
      }
    // before the first set-point the vehicle holds its position (GUIDED's position hold);
    // once set-points stop for 1 s, it holds level at hover thrust (GUIDED's attitude timeout)
    // (PX4: the operator switches to OFFBOARD once set-points have streamed for 1 s)
    if (e.px4 && !offboard && first_sp > -1e8 && t - first_sp >= 1.0) offboard = true;
    if (offboard && last_sp > -1e8)
      vehicle.advance(Vec3::Zero(), t - last_sp > 1.0 ? hover : sp, substeps);
    // the state out: position and velocity, attitude, the load encoders, a heartbeat
    const PlantState& x = vehicle.plant();
    const Vec3 rpy = euler_zyx(vehicle.attitude().q_NB);
    const Vec3& w = vehicle.attitude().omega_B;
    const auto ms = static_cast<std::uint32_t>(t * 1000.0);
    send_msg(udp,
             mv::LocalPositionNed{ms, static_cast<float>(x.p_N.x()), static_cast<float>(x.p_N.y()),
                                  static_cast<float>(x.p_N.z()), static_cast<float>(x.v_N.x()),
                                  static_cast<float>(x.v_N.y()), static_cast<float>(x.v_N.z())},
             seq, 1, 1);
    send_msg(udp,
             mv::Attitude{ms, static_cast<float>(rpy.x()), static_cast<float>(rpy.y()),
                          static_cast<float>(rpy.z()), static_cast<float>(w.x()),
                          static_cast<float>(w.y()), static_cast<float>(w.z())},
             seq, 1, 1);
    const LoadAngles a = load_angles(x);
    mv::DebugVect enc;
    enc.time_usec = static_cast<std::uint64_t>(t * 1e6);
    enc.x = static_cast<float>(a.phi);
    enc.y = static_cast<float>(a.theta);
    std::copy_n("LOAD_ANG", 8, enc.name.begin());
    send_msg(udp, enc, seq, 1, 1);
    if (k % static_cast<std::size_t>(s.simulation.control_rate) == 0)
      send_msg(udp,
               e.px4 ? mv::Heartbeat{offboard ? kPx4Offboard : kPx4Posctl, 2, 12, 0x89, 4, 3}
                     : mv::Heartbeat{e.mode, 2, 3, 0x89, 4, 3},
               seq, 1, 1);
  }
  return 0;
}

int fly(const Scenario& input, const BridgeOptions& o, const std::filesystem::path& dir,
        FlyReport& report) {
  std::string host;
  int port = 0;
  parse_udp_address(o.address, o.allow_remote, host, port);
  Scenario s = input;
  finalize(s);
  Udp udp;
  if (!udp.open(host, port, false)) throw io::OutputError(o.address + ": cannot open a socket");
  io::prepare_output_directory(dir);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::uint8_t seq = 0, rx[2048];
  mv::Parser parser;

  // the latest state from the autopilot, with its arrival time
  Measurement m;
  double t_pos = -1e9, t_att = -1e9, t_load = -1e9, yaw = 0.0;
  std::uint32_t mode = 0xFFFFFFFF;
  bool have_heartbeat = false;
  Vec2 prev_angles = Vec2::Zero(), rates = Vec2::Zero();
  bool have_angles = false;
  const double dt = 1.0 / s.simulation.control_rate;
  const double alpha =
      std::exp(-2.0 * 3.141592653589793 * s.sensors.encoders.rate_filter_cutoff * dt);
  auto drain = [&](double t) {
    for (ssize_t n; (n = udp.recv(rx, sizeof rx)) > 0;)
      for (ssize_t i = 0; i < n; ++i) {
        bool got = parser.push(rx[i]);
        while (got) {
          const mv::Frame& f = parser.frame();
          if (f.msgid == mv::Heartbeat::kId) {
            mv::Heartbeat h;
            mv::unpack(f.payload.data(), h);
            mode = h.custom_mode;
            have_heartbeat = true;
          } else if (f.msgid == mv::LocalPositionNed::kId) {
            mv::LocalPositionNed p;
            mv::unpack(f.payload.data(), p);
            m.p_N = Vec3(p.x, p.y, p.z);
            m.v_N = Vec3(p.vx, p.vy, p.vz);
            t_pos = t;
          } else if (f.msgid == mv::Attitude::kId) {
            mv::Attitude a;
            mv::unpack(f.payload.data(), a);
            yaw = a.yaw;
            t_att = t;
          } else if (f.msgid == mv::DebugVect::kId) {
            mv::DebugVect d;
            mv::unpack(f.payload.data(), d);
            if (std::string(d.name.data(), 8) == "LOAD_ANG") {
              m.load.phi = d.x;
              m.load.theta = d.y;
              t_load = t;
            }
          }
          got = parser.poll();
        }
      }
  };
  auto heartbeat = [&] { send_msg(udp, mv::Heartbeat{0, 6, 8, 0, 4, 3}, seq, 255, 190); };  // a GCS

  // refuse to start unless the vehicle is in the commanded mode, with state, at the start;
  // for PX4, stream hover set-points meanwhile (OFFBOARD needs them before the switch)
  const Effective e = effective(s, o);
  const auto t_start = Clock::now();
  mv::SetAttitudeTarget hold;
  {
    const Eigen::Quaterniond q = quaternion_zyx(0.0, 0.0, s.yaw);
    hold.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
              static_cast<float>(q.z())};
    hold.thrust = static_cast<float>(s.attitude.hover_thrust);
    hold.target_system = hold.target_component = 1;
    hold.type_mask = 0x07;
  }
  for (int i = 0;; ++i) {
    if (i % 20 == 0) heartbeat();
    const double t = now_s(t_start, o.speedup);
    drain(t);
    if (e.px4 && i % 4 == 0) send_msg(udp, hold, seq, 255, 190);
    if (have_heartbeat && commandable(e, mode) && t_pos > -1 && t_load > -1 && t_att > -1) break;
    if (t > e.start_timeout * o.speedup || g_stop) {
      report.stop_reason =
          !have_heartbeat ? "refused: no heartbeat from " + o.address
          : !commandable(e, mode)
              ? "refused: the vehicle is in custom mode " + std::to_string(mode) +
                    (e.px4 ? ", not OFFBOARD" : ", not the guided mode " + std::to_string(e.mode))
              : "refused: no position, attitude and load-angle data";
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if ((m.p_N - s.initial.position_N).norm() > o.start_tolerance) {
    report.stop_reason = "refused: the vehicle is " +
                         std::to_string((m.p_N - s.initial.position_N).norm()) +
                         " m from simulation.initial.position";
    return 3;
  }

  FlightController controller(s);
  controller.reset();
  MetricsAccumulator acc(s.route.waypoints.back(), s.route.waypoints.size(), s.analysis);
  io::CsvLogWriter log(dir / "log.csv");
  const double duration = o.duration > 0 ? o.duration : s.simulation.duration;
  const auto steps = static_cast<std::size_t>(std::llround(duration / dt));
  std::vector<double> jitter, compute;
  jitter.reserve(steps + 1);
  compute.reserve(steps + 1);
  StepRecord rec;
  report.stop_reason = "completed";
  const auto t0 = Clock::now();
  std::size_t k = 0;
  for (; k <= steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const auto due = t0 + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(t / o.speedup));
    std::this_thread::sleep_until(due);
    const auto woke = Clock::now();
    jitter.push_back(std::chrono::duration<double, std::micro>(woke - due).count());
    drain(t);
    // safety: stale data, swing, or a signal -> stop commanding
    if (g_stop)
      report.stop_reason = "interrupted";
    else if (t - t_pos > e.link_timeout || t - t_att > e.link_timeout)
      report.stop_reason = "link lost (no state)";
    else if (t - t_load > e.link_timeout)
      report.stop_reason = "link lost (no load angles)";
    if (report.stop_reason != "completed") break;
    // load-angle rates by filtered differentiation
    const Vec2 angles(m.load.phi, m.load.theta);
    if (have_angles) rates = alpha * rates + (1.0 - alpha) * (angles - prev_angles) / dt;
    prev_angles = angles;
    have_angles = true;
    m.load.phi_dot = rates(0);
    m.load.theta_dot = rates(1);
    m.load_valid = true;
    const double swing =
        std::acos(std::clamp(std::cos(m.load.phi) * std::cos(m.load.theta), -1.0, 1.0)) *
        57.29577951308232;
    if (swing > e.swing_limit_deg) {
      report.stop_reason = "swing limit";
      break;
    }
    rec.k = k;
    rec.t = t;
    rec.measured = m;
    rec.plant = plant_state_from_angles(m.p_N, m.v_N, m.load);
    rec.load = m.load;
    controller.step(t, m, rec);
    rec.attitude.yaw = s.yaw;
    rec.applied_force_N = rec.control.force_N;
    rec.attitude_rpy = Vec3(rec.attitude.roll, rec.attitude.pitch, yaw);
    // the set-point: attitude quaternion and normalized thrust, body rates ignored
    mv::SetAttitudeTarget out;
    out.time_boot_ms = static_cast<std::uint32_t>(t * 1000.0);
    const Eigen::Quaterniond q =
        quaternion_zyx(rec.attitude.roll, rec.attitude.pitch, rec.attitude.yaw);
    out.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
             static_cast<float>(q.z())};
    out.thrust = static_cast<float>(rec.attitude.thrust);
    out.target_system = 1;
    out.target_component = 1;
    out.type_mask = 0x07;
    send_msg(udp, out, seq, 255, 190);
    ++report.setpoints_sent;
    if (k % static_cast<std::size_t>(s.simulation.control_rate) == 0) heartbeat();
    acc.add(rec);
    log.write(rec);
    controller.advance(rec.target_N);
    compute.push_back(std::chrono::duration<double, std::micro>(Clock::now() - woke).count());
  }
  report.stopped_at = std::min(static_cast<double>(k), static_cast<double>(steps)) * dt;
  report.last_state_at = std::min(t_pos, t_att);
  log.close();
  report.metrics = acc.finish(mean_wind_force(s));
  auto stats = [](std::vector<double> v, double& mean, double& p99, double& mx) {
    if (v.empty()) return;
    double sum = 0;
    for (double x : v) sum += x;
    mean = sum / static_cast<double>(v.size());
    std::sort(v.begin(), v.end());
    p99 = v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))];
    mx = v.back();
  };
  double dummy = 0;
  stats(jitter, report.loop_jitter_mean_us, report.loop_jitter_p99_us, report.loop_jitter_max_us);
  stats(compute, report.loop_compute_mean_us, dummy, report.loop_compute_max_us);
  std::ofstream(dir / "summary.json") << io::summary_json(s, report.metrics);
  std::ofstream(dir / "fly.json") << "{\n  \"stop_reason\": \"" << report.stop_reason
                                  << "\",\n  \"stopped_at_s\": " << report.stopped_at
                                  << ",\n  \"last_state_at_s\": " << report.last_state_at
                                  << ",\n  \"setpoints_sent\": " << report.setpoints_sent
                                  << ",\n  \"speedup\": " << o.speedup
                                  << ",\n  \"loop_jitter_us\": {\"mean\": "
                                  << report.loop_jitter_mean_us
                                  << ", \"p99\": " << report.loop_jitter_p99_us
                                  << ", \"max\": " << report.loop_jitter_max_us
                                  << "},\n  \"loop_compute_us\": {\"mean\": "
                                  << report.loop_compute_mean_us
                                  << ", \"max\": " << report.loop_compute_max_us << "}\n}\n";
  return report.stop_reason == "completed" ? 0 : 4;
}

}  // namespace slung::flight
