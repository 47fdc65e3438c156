#include "slung/flight/bridge.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <thread>
#include <vector>

#include "slung/control/angle_rate_filter.hpp"
#include "slung/core/math.hpp"
#include "slung/flight/mavlink.hpp"
#include "slung/flight/payload_fix.hpp"
#include "slung/flight/safety.hpp"
#include "slung/io/log_csv.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/sim/safety_bounds.hpp"

namespace slung::flight {
namespace {

namespace mv = slung::mavlink;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// every signal that would end the process ends the loop instead, so that the report is written
void catch_signals() {
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(s, on_signal);
}

// one MAVLink link: UDP (a datagram socket that sends to its peer, or listens and learns the
// peer from the first datagram) or TCP (a stream to the autopilot, as SITL's serial ports)
struct Socket {
  int fd = -1;
  bool tcp = false;
  bool closed = false;  ///< TCP: the autopilot closed the connection
  sockaddr_in peer{};
  bool has_peer = false;
  ~Socket() {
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
  // a TCP connection to host:port, retried until `until` (SITL opens its port a moment
  // after it starts); each try waits at most 1 s for the handshake, so that a signal or the
  // deadline is never held up by a host that does not answer. false: nobody accepted it
  bool connect_tcp(const std::string& host, int port, Clock::time_point until) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) return false;
    tcp = true;
    for (;;) {
      fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
      if (fd < 0) return false;
      bool up = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
      if (!up && errno == EINPROGRESS) {
        pollfd pf{fd, POLLOUT, 0};
        int err = 0;
        socklen_t len = sizeof err;
        up = poll(&pf, 1, 1000) == 1 && getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 &&
             err == 0;
      }
      if (up) break;
      close(fd);
      fd = -1;
      if (Clock::now() > until || g_stop) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    peer = a;
    has_peer = true;
    return true;
  }
  void send(const std::uint8_t* p, std::size_t n) {
    if (!has_peer || closed) return;
    if (tcp) {
      // a stream: the tail of a frame the socket did not take goes first next time (a cut
      // frame would cost the autopilot's parser that frame and the next); a frame that does
      // not fit behind what is still pending is dropped and counted, never blocking the loop
      flush();
      if (closed) return;
      if (pending_n_ == 0) {
        const ssize_t sent = ::send(fd, p, n, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
          closed = true;
          return;
        }
        const std::size_t done = sent > 0 ? static_cast<std::size_t>(sent) : 0;
        if (done == n) return;
        p += done;
        n -= done;
      }
      if (pending_n_ + n > pending_.size()) {
        ++dropped;
        return;
      }
      std::memcpy(pending_.data() + pending_n_, p, n);
      pending_n_ += n;
      return;
    }
    sendto(fd, p, n, 0, reinterpret_cast<const sockaddr*>(&peer), sizeof peer);
  }
  void flush() {
    if (pending_n_ == 0) return;
    const ssize_t sent = ::send(fd, pending_.data(), pending_n_, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK) closed = true;
      return;
    }
    const auto done = static_cast<std::size_t>(sent);
    std::memmove(pending_.data(), pending_.data() + done, pending_n_ - done);
    pending_n_ -= done;
  }
  std::size_t dropped = 0;  ///< TCP: frames dropped because the socket would not take them
  std::array<std::uint8_t, 8192> pending_{};
  std::size_t pending_n_ = 0;
  // non-blocking receive. UDP: learns the peer from the first datagram, and from then on
  // takes datagrams from that peer only (others are dropped and counted): one client, one
  // vehicle. TCP: the stream's bytes; a closed stream reads as silence (the link timeouts
  // then stop the flight)
  ssize_t recv(std::uint8_t* p, std::size_t n) {
    if (tcp) {
      if (closed) return 0;
      const ssize_t got = ::recv(fd, p, n, MSG_DONTWAIT);
      if (got == 0) closed = true;
      return got;
    }
    // at most kForeignPerCall datagrams from others per call, so that a flood from another
    // address cannot hold the caller here
    for (int k = 0; k < kForeignPerCall; ++k) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t got =
          recvfrom(fd, p, n, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
      if (got <= 0) return got;
      if (!has_peer) {
        peer = from;
        has_peer = true;
      }
      if (from.sin_addr.s_addr == peer.sin_addr.s_addr && from.sin_port == peer.sin_port)
        return got;
      ++ignored;
    }
    errno = EAGAIN;
    return -1;
  }
  static constexpr int kForeignPerCall = 64;
  std::size_t ignored = 0;  ///< datagrams from another address than the peer
};

template <typename M>
void send_msg(Socket& u, const M& m, std::uint8_t& seq, std::uint8_t sysid, std::uint8_t compid) {
  std::uint8_t buf[mv::kMaxFrame];
  u.send(buf, mv::encode(m, seq++, sysid, compid, buf));
}

// control steps in a second, at least one (a control rate below 1 Hz heartbeats every step)
std::size_t steps_per_second(double rate) {
  return static_cast<std::size_t>(std::max(1.0, std::round(rate)));
}

double now_s(Clock::time_point t0, double speedup) {
  return std::chrono::duration<double>(Clock::now() - t0).count() * speedup;
}

// the scenario's flight.* with the command line's overrides
struct Effective {
  bool px4;
  std::uint32_t mode;
  double link_timeout, swing_limit_deg, start_timeout, heartbeat_timeout, max_late_periods,
      start_min_rate;
};
// each one inside its one definition's range (sim/safety_bounds.hpp), whatever set it: the
// CLI and the scenario check them already, and a program calling fly() is held to the same
void check_bound(const safety::Bound& b, double v, const char* option) {
  if (!b.contains(v))
    throw io::ScenarioError(std::string(option) + " = " + std::to_string(v) +
                            " is outside the allowed range " + (b.lo_open ? "(" : "[") +
                            std::to_string(b.lo) + ", " + std::to_string(b.hi) +
                            (b.hi_open ? ")" : "]") + " [" + b.unit + "]: " + b.why);
}
Effective effective(const Scenario& s, const BridgeOptions& o) {
  Effective e{s.flight.autopilot == FlightParams::Autopilot::kPx4,
              s.flight.mode_number,
              s.flight.link_timeout,
              s.flight.swing_limit_deg,
              s.flight.start_timeout,
              s.flight.heartbeat_timeout,
              s.flight.max_late_periods,
              s.flight.start_min_rate};
  if (o.guided_mode >= 0) e.mode = static_cast<std::uint32_t>(o.guided_mode);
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

// PX4 packs its main mode into bits 16..23 of custom_mode; OFFBOARD is 6, POSCTL 3
// slung's MAVLink ids: the ground-station system (255) with the onboard computer's component
// (MAV_COMP_ID_ONBOARD_COMPUTER, 191), apart from a ground station's usual 255/190
constexpr std::uint8_t kSysid = 255, kCompid = 191;

// the parameters fly asks for: with --read-params the hover throttle flown, the two that
// decide what the set-point means, the angle boost (ATC_ANGLE_BOOST from 4.7, ANGLE_BOOST
// before: one of the two must answer) and GUID_TIMEOUT (reported); with --sitl-takeoff,
// SIM_SPEEDUP, which only a SITL has (a real vehicle behind a loopback router does not answer
// it, and is not taken off)
struct WantedParam {
  const char* name;
  bool required;
  bool for_takeoff;  ///< asked for --sitl-takeoff, not --read-params
};
constexpr WantedParam kWantedParams[] = {
    {"MOT_THST_HOVER", true, false},   {"GUID_OPTIONS", true, false},
    {"ATC_ANGLE_BOOST", false, false}, {"ANGLE_BOOST", false, false},
    {"GUID_TIMEOUT", false, false},    {"SIM_SPEEDUP", true, true}};

constexpr std::uint32_t kPx4Offboard = 6u << 16, kPx4Posctl = 3u << 16;
bool commandable(const Effective& e, std::uint32_t custom_mode) {
  return e.px4 ? ((custom_mode >> 16) & 0xFF) == 6 : custom_mode == e.mode;
}

}  // namespace

bool is_loopback(const std::string& host) {
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

void parse_address(const std::string& text, bool allow_remote, std::string& host, int& port,
                   bool& tcp) {
  tcp = text.compare(0, 4, "tcp:") == 0;
  const auto colon = text.rfind(':');
  if ((!tcp && text.compare(0, 4, "udp:") != 0) || colon == std::string::npos || colon < 4)
    throw io::ScenarioError(text +
                            ": expected udp:HOST:PORT or tcp:HOST:PORT, e.g. udp:127.0.0.1:14550");
  host = text.substr(4, colon - 4);
  // the port: 1 to 5 digits and nothing else (no sign, no space, no trailing text)
  const std::string digits = text.substr(colon + 1);
  port = -1;
  if (!digits.empty() && digits.size() <= 5 &&
      std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    port = std::stoi(digits);
  if (port <= 0 || port > 65535) throw io::ScenarioError(text + ": the port must be in [1, 65535]");
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1)
    throw io::ScenarioError(text + ": '" + host + "' is not an IPv4 address");
  if (!allow_remote && !is_loopback(host))
    throw io::ScenarioError(
        text + ": not a loopback address (127.x.x.x); pass --allow-remote to leave this machine");
}

void parse_udp_address(const std::string& text, bool allow_remote, std::string& host, int& port) {
  bool tcp = false;
  if (text.compare(0, 4, "tcp:") == 0)
    throw io::ScenarioError(text + ": expected udp:HOST:PORT (this end serves UDP only)");
  parse_address(text, allow_remote, host, port, tcp);
}

namespace {

// a set-point this vehicle (1/1) applies: addressed to it, attitude and thrust given and body
// rates ignored (type_mask 0x07, the only form it serves), every number finite, q a rotation
bool acceptable_setpoint(const mv::SetAttitudeTarget& m) {
  if (m.target_system != 1 || (m.target_component != 1 && m.target_component != 0)) return false;
  if ((m.type_mask & 0xC7) != 0x07) return false;
  double norm2 = 0.0;
  for (float c : m.q) {
    if (!std::isfinite(c)) return false;
    norm2 += static_cast<double>(c) * static_cast<double>(c);
  }
  return std::isfinite(m.thrust) && norm2 > 0.25 && norm2 < 2.25;
}

}  // namespace

int sitl(const Scenario& input, const BridgeOptions& o) {
  std::string host;
  int port = 0;
  parse_udp_address(o.address, o.allow_remote, host, port);
  Scenario s = input;
  s.plant_type = PlantType::kAttitudeLoop;  // set-points in, attitude loop out
  const Config config = resolve(s);
  Socket udp;
  if (!udp.open(host, port, true)) throw io::OutputError(o.address + ": cannot listen there");
  udp.has_peer = false;
  const double dt = config.control_period;
  const int substeps = config.vehicle.substeps;
  VehicleModel vehicle(config.vehicle);
  const double k_f = thrust_coefficient(config.controller.attitude);
  AttitudeSetpoint hover;
  hover.yaw = s.yaw;
  hover.thrust_force = s.system.total_mass() * s.system.gravity;
  AttitudeSetpoint sp = hover;
  double last_sp = -1e9, first_sp = -1e9;
  const Effective e = effective(input, o);
  bool offboard = !e.px4;  // ArduPilot: GUIDED from the start
  catch_signals();
  std::size_t refused = 0;  // set-points not applied: not for us, not finite, or a type_mask
                            // this vehicle does not serve
  const double duration = (o.duration > 0 ? o.duration : s.simulation.duration) + 5.0;
  std::uint8_t seq = 0, rx[2048];
  mv::Parser parser;
  const auto t0 = Clock::now();
  for (std::size_t k = 0; !g_stop && static_cast<double>(k) * dt < duration; ++k) {
    const double t = static_cast<double>(k) * dt;
    std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(t / o.speedup)));
    // what the companion computer sent: at most kSitlReadBudget bytes a step, so that a
    // flooding client cannot stop the vehicle's clock
    constexpr std::size_t kSitlReadBudget = 32768;
    std::size_t read = 0;
    for (ssize_t n; read < kSitlReadBudget && (n = udp.recv(rx, sizeof rx)) > 0;
         read += static_cast<std::size_t>(n))
      for (ssize_t i = 0; i < n; ++i) {
        bool got = parser.push(rx[i]);
        while (got) {
          if (parser.frame().msgid == mv::SetAttitudeTarget::kId) {
            mv::SetAttitudeTarget m;
            mv::unpack(parser.frame().payload.data(), m);
            if (!acceptable_setpoint(m)) {
              ++refused;
              got = parser.poll();
              continue;
            }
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
    const auto us = static_cast<std::uint64_t>(std::llround(t * 1e6));
    if (o.load_sensor) {
      const LoadAngles a = load_angles(x);
      mv::DebugVect enc;
      enc.time_usec = us;
      enc.x = static_cast<float>(a.phi);
      enc.y = static_cast<float>(a.theta);
      std::copy_n("LOAD_ANG", 8, enc.name.begin());
      send_msg(udp, enc, seq, 1, 1);
    }
    // the IMU as the autopilot streams it (HIGHRES_IMU): the specific force averaged over
    // the last step and the body rates, body FRD
    const ImuTruth imu = vehicle.imu_truth();
    mv::HighresImu hi;
    hi.time_usec = us;
    hi.xacc = static_cast<float>(imu.specific_force_B.x());
    hi.yacc = static_cast<float>(imu.specific_force_B.y());
    hi.zacc = static_cast<float>(imu.specific_force_B.z());
    hi.xgyro = static_cast<float>(imu.rate_B.x());
    hi.ygyro = static_cast<float>(imu.rate_B.y());
    hi.zgyro = static_cast<float>(imu.rate_B.z());
    hi.fields_updated = 0x3F;
    send_msg(udp, hi, seq, 1, 1);
    if (k % steps_per_second(s.simulation.control_rate) == 0)
      send_msg(udp,
               e.px4 ? mv::Heartbeat{offboard ? kPx4Offboard : kPx4Posctl, 2, 12, 0x89, 4, 3}
                     : mv::Heartbeat{e.mode, 2, 3, 0x89, 4, 3},
               seq, 1, 1);
  }
  if (refused > 0 || udp.ignored > 0)
    std::fprintf(stderr, "sitl: refused %zu set-points, ignored %zu datagrams from other clients\n",
                 refused, udp.ignored);
  return 0;
}

namespace {

// the autopilot's side of the loop: state and load angles in over MAVLink, set-points out,
// in real time on a monotonic clock; sense() says no once the safety logic stops commanding
class AutopilotLink final : public LoopIo {
 public:
  AutopilotLink(Socket& udp, mv::Parser& parser, std::uint8_t& seq, const Config& config,
                const Effective& e, double speedup, std::size_t steps, int payload_sysid,
                bool flat_terrain)
      : udp_(udp),
        parser_(parser),
        seq_(seq),
        config_(config),
        e_(e),
        limits_{e.link_timeout,
                e.swing_limit_deg,
                e.heartbeat_timeout,
                config.controller.estimator.source == LoadAngleSource::kEncoders,
                config.controller.estimator.source != LoadAngleSource::kEncoders,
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

  // the latest data from the autopilot, stamped with their arrival on the flight clock; at
  // most kReadBudgetBytes and kReadTimeShare of a control period each call, so that no peer
  // can hold the loop here (what is left waits in the socket; a flood then makes the state
  // stale, and the link timeout stops the flight)
  void drain(double t) {
    const auto until = Clock::now() + read_time_budget_;
    std::size_t bytes = 0;
    for (ssize_t n; (n = udp_.recv(rx_, sizeof rx_)) > 0;) {
      bytes += static_cast<std::size_t>(n);
      for (ssize_t i = 0; i < n; ++i) {
        bool got = parser_.push(rx_[i]);
        while (got) {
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
  /// samples of each stream over the last second at t [s]
  StreamCounts counts(double t) const {
    return {state_w_.count(t), attitude_w_.count(t), load_w_.count(t), load_arrived_w_.count(t),
            imu_w_.count(t)};
  }

  // the flight clock starts at 0 now; what arrived during the start phase (stamped on its
  // clock, which read `start_phase_t` [s] at this moment) moves into the flight clock's past,
  // so that data gone stale during a long start count as stale from the first step
  void start(Clock::time_point t0, double start_phase_t) {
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
  /// the flight clock now [s] (after start())
  double flight_time() const { return now_s(t0_, speedup_); }

  bool sense(StepRecord& rec) override {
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
    stop_ = check_flight(rec.t, times_, swing, g_stop != 0, limits_);
    if (stop_ == StopReason::kNone)
      stop_ = check_vehicle(rec.t, heartbeat_t_, commandable(e_, mode_), limits_);
    if (stop_ == StopReason::kNone && !(armed_ && custom_mode_on_)) stop_ = StopReason::kDisarmed;
    if (stop_ != StopReason::kNone) return false;
    // load-angle rates by the shared filtered differentiation, over the interval between the
    // vehicle's own sample stamps: arrival times jitter (a step may find no new sample, or
    // two), and differencing on the flight clock would turn that into rate spikes. A step
    // without a new sample keeps the rates. A source that does not stamp is differenced
    // over arrival times (two samples in one step: the filter waits for the next)
    m_.load_new = load_new_;  // a new encoder sample since the last step
    m_.imu_new = imu_new_;
    imu_new_ = false;
    if (load_new_) {
      const Vec2 angles(m_.load.phi, m_.load.theta);
      if (!have_angles_) {
        rates_.reset(angles);
        have_angles_ = true;
        used_stamp_us_ = load_stamp_us_;
        used_arrival_t_ = load_arrival_t_;
      } else {
        const double dt = load_stamped_
                              ? 1e-6 * static_cast<double>(load_stamp_us_ - used_stamp_us_)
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

  void actuate(StepRecord& rec, bool) override {
    // the swing limit again on this step's estimate (and fresh encoders with imu+encoders),
    // before its set-point goes out: sense() checked the last step's
    if (limits_.need_imu) {
      double swing = swing_angle(rec.estimate.load) * kRadToDeg;
      if (rec.measured.load_valid)
        swing = std::max(swing, swing_angle(rec.measured.load) * kRadToDeg);
      if (!(swing <= limits_.swing_limit_deg)) {
        stop_ = StopReason::kSwingLimit;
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
    send_msg(udp_, out, seq_, kSysid, kCompid);
    ++setpoints_;
    if (rec.k % steps_per_second(config_.simulation.control_rate) == 0) heartbeat();
    compute_.push_back(std::chrono::duration<double, std::micro>(Clock::now() - woke_).count());
  }

  // as a GCS (type 6): ArduPilot counts heartbeats from sysid MAV_GCS_SYSID (255) for its GCS
  // failsafe, so a lost companion link is a lost GCS to it
  void heartbeat() { send_msg(udp_, mv::Heartbeat{0, 6, 8, 0, 4, 3}, seq_, kSysid, kCompid); }
  // ask the vehicle for each stream the loop needs that has not arrived yet, at the control
  // rate: MAV_CMD_SET_MESSAGE_INTERVAL (511; ArduPilot sends LOCAL_POSITION_NED and ATTITUDE
  // on a link only once asked). An autopilot that streams already, or ignores the command
  // (slung sitl), loses nothing
  void request_streams(double rate_hz, bool imu) {
    if (!have_heartbeat_) return;
    auto ask = [&](std::uint32_t msgid) {
      message_interval(msgid, rate_hz);
      ++stream_requests_;
    };
    if (times_.state < -1e8) ask(mv::LocalPositionNed::kId);
    if (times_.attitude < -1e8) ask(mv::Attitude::kId);
    if (imu && times_.imu < -1e8) ask(mv::HighresImu::kId);
    if ((payload_sysid_ > 0 || flat_terrain_) && !have_vehicle_fix_)
      ask(mv::GlobalPositionInt::kId);
  }
  // PARAM_REQUEST_READ by name, to the vehicle
  void request_param(const char* name) {
    if (!have_heartbeat_) return;
    mv::ParamRequestRead r;
    r.target_system = vehicle_sysid_;
    r.target_component = vehicle_compid_;
    std::memcpy(r.param_id.data(), name, strnlen(name, r.param_id.size()));
    send_msg(udp_, r, seq_, kSysid, kCompid);
  }
  // the value of a parameter the vehicle reported (PARAM_VALUE), if it did
  bool param(const char* name, double& value) const {
    for (std::size_t i = 0; i < params_n_; ++i)
      if (std::strncmp(params_[i].first.data(), name, 16) == 0) {
        value = params_[i].second;
        return true;
      }
    return false;
  }
  void command(std::uint16_t id, std::array<float, 7> p) {
    mv::CommandLong c;
    c.command = id;
    c.param = p;
    c.target_system = vehicle_sysid_;
    c.target_component = vehicle_compid_;
    send_msg(udp_, c, seq_, kSysid, kCompid);
  }
  // ArduPilot GUIDED's position hold at p [m] NED (position only: velocity, acceleration and
  // yaw ignored, type_mask 0x0DF8)
  void position_target(const Vec3& p) {
    mv::SetPositionTargetLocalNed m;
    m.x = static_cast<float>(p.x());
    m.y = static_cast<float>(p.y());
    m.z = static_cast<float>(p.z());
    m.type_mask = 0x0DF8;
    m.target_system = vehicle_sysid_;
    m.target_component = vehicle_compid_;
    send_msg(udp_, m, seq_, kSysid, kCompid);
  }
  void forget_param(const char* name) {
    for (std::size_t i = 0; i < params_n_; ++i)
      if (std::strncmp(params_[i].first.data(), name, 16) == 0) {
        params_[i] = params_[--params_n_];
        return;
      }
  }
  void forget_ack(std::uint16_t id) {
    for (std::size_t i = 0; i < acks_n_; ++i)
      if (acks_[i].first == id) {
        acks_[i] = acks_[--acks_n_];
        return;
      }
  }
  // the vehicle's own throttle (ATTITUDE_TARGET's thrust), averaged from the last reset
  void ask_throttle_echo(double rate_hz) { message_interval(mv::AttitudeTarget::kId, rate_hz); }
  // MAV_CMD_SET_MESSAGE_INTERVAL (511): the message at rate_hz (the interval in us)
  void message_interval(std::uint32_t msgid, double rate_hz) {
    command(511, {static_cast<float>(msgid), static_cast<float>(1e6 / rate_hz), 0, 0, 0, 0, 0});
  }
  void reset_throttle_echo() { echo_sum_ = 0.0, echo_n_ = 0; }
  std::size_t throttle_echoes() const { return echo_n_; }
  double throttle_echo() const {
    return echo_n_ > 0 ? echo_sum_ / static_cast<double>(echo_n_) : 0.0;
  }
  bool armed() const { return armed_; }
  /// armed, its custom mode in force, and that mode the commanded one: a vehicle to command
  bool flying_in_mode() const { return armed_ && custom_mode_on_ && commandable(e_, mode_); }
  /// arrival of the vehicle's last HEARTBEAT on the flight clock [s]
  double heartbeat_time() const { return heartbeat_t_; }
  /// the result of the vehicle's last COMMAND_ACK for `id` (MAV_RESULT), -1 before one
  int ack(std::uint16_t id) const {
    for (std::size_t i = 0; i < acks_n_; ++i)
      if (acks_[i].first == id) return acks_[i].second;
    return -1;
  }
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
  // one frame: the vehicle is the system whose HEARTBEAT came first from an autopilot (not
  // a ground station, nor a component without one: ArduPilot's simulated slung payload is
  // system 2, component 35, autopilot MAV_AUTOPILOT_INVALID, and its HEARTBEAT and all-zero
  // ATTITUDE are forwarded on every link); everything from elsewhere is ignored, and every
  // sample is checked before it is used
  void take(const mv::Frame& f, double t) {
    if (f.msgid == mv::Heartbeat::kId && !have_heartbeat_) {
      mv::Heartbeat h;
      mv::unpack(f.payload.data(), h);
      if (h.type == kMavTypeGcs || h.autopilot == kMavAutopilotInvalid) {
        ++foreign_;
        return;
      }
      vehicle_sysid_ = f.sysid;
      vehicle_compid_ = f.compid;
      have_heartbeat_ = true;
    }
    // the payload's own fix (--payload-sysid; any component): the load angles against the
    // vehicle's latest fix, stamped with the payload's time
    if (payload_sysid_ > 0 && f.sysid == payload_sysid_ && f.msgid == mv::GlobalPositionInt::kId &&
        (!have_heartbeat_ || f.sysid != vehicle_sysid_)) {
      mv::GlobalPositionInt g;
      mv::unpack(f.payload.data(), g);
      ++payload_fixes_;
      load_arrived(t);
      // the vehicle's fix must be fresh (arrived within the link timeout) and at most
      // kMaxFixGap from the payload's stamp; the offset a taut cable of the configured
      // length, within kCableSlack
      LoadAngles a;
      Vec3 r;
      const double L = config_.vehicle.system.load.length;
      if (!have_vehicle_fix_ || !(t - vehicle_fix_at_ <= limits_.link_timeout) ||
          !payload_offset(vehicle_fix_, geo(g), kMaxFixGap, r) ||
          !load_angles_from_offset(r, (1.0 - kCableSlack) * L, (1.0 + kCableSlack) * L, a)) {
        ++rejected_load_;
        times_.load_rejected = true;
        return;
      }
      take_load(a.phi, a.theta, static_cast<std::uint64_t>(g.time_boot_ms) * 1000u, true, t);
      return;
    }
    if (!have_heartbeat_ || f.sysid != vehicle_sysid_ || f.compid != vehicle_compid_) {
      ++foreign_;
      return;
    }
    if (f.msgid == mv::Heartbeat::kId) {
      mv::Heartbeat h;
      mv::unpack(f.payload.data(), h);
      mode_ = h.custom_mode;
      armed_ = (h.base_mode & 0x80) != 0;           // MAV_MODE_FLAG_SAFETY_ARMED
      custom_mode_on_ = (h.base_mode & 0x01) != 0;  // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
      have_heartbeat_ = true;
      heartbeat_t_ = t;
    } else if (f.msgid == mv::LocalPositionNed::kId) {
      mv::LocalPositionNed p;
      mv::unpack(f.payload.data(), p);
      if (const Timing timing = on_time(state_clock_, t, p.time_boot_ms, 1e-3);
          timing != Timing::kOnTime) {
        times_.state_rejected = times_.state_rejected || timing == Timing::kRefused;
        return;
      }
      const Vec3 p_N(p.x, p.y, p.z), v_N(p.vx, p.vy, p.vz);
      const bool have_last = times_.state > -1.0;
      if (!plausible_state(p_N, v_N, have_last ? &m_.p_N : nullptr, t - times_.state, plausible_)) {
        ++rejected_state_;
        times_.state_rejected = true;
        return;
      }
      m_.p_N = p_N;
      m_.v_N = v_N;
      times_.state = t;
      state_w_.add(t);
      times_.state_rejected = false;
    } else if (f.msgid == mv::Attitude::kId) {
      mv::Attitude a;
      mv::unpack(f.payload.data(), a);
      if (const Timing timing = on_time(attitude_clock_, t, a.time_boot_ms, 1e-3);
          timing != Timing::kOnTime) {
        times_.state_rejected = times_.state_rejected || timing == Timing::kRefused;
        return;
      }
      if (!plausible_attitude(a.roll, a.pitch, a.yaw)) {
        ++rejected_attitude_;
        times_.state_rejected = true;
        return;
      }
      yaw_ = a.yaw;
      m_.attitude_rpy = Vec3(a.roll, a.pitch, a.yaw);
      times_.attitude = t;
      attitude_w_.add(t);
    } else if (f.msgid == mv::HighresImu::kId) {
      mv::HighresImu h;
      mv::unpack(f.payload.data(), h);
      if (const Timing timing = on_time(imu_clock_, t, h.time_usec, 1e-6);
          timing != Timing::kOnTime) {
        times_.imu_rejected = times_.imu_rejected || timing == Timing::kRefused;
        return;
      }
      const Vec3 f_B(h.xacc, h.yacc, h.zacc), w_B(h.xgyro, h.ygyro, h.zgyro);
      // the accelerometer and gyro fields must be there (bits 0..5) and plausible
      if ((h.fields_updated & 0x3F) != 0x3F || !plausible_imu(f_B, w_B, plausible_)) {
        ++rejected_imu_;
        times_.imu_rejected = true;
        return;
      }
      m_.specific_force_B = f_B;
      m_.rate_B = w_B;
      imu_new_ = true;
      times_.imu = t;
      imu_w_.add(t);
      times_.imu_rejected = false;
    } else if (f.msgid == mv::GlobalPositionInt::kId) {
      mv::GlobalPositionInt g;
      mv::unpack(f.payload.data(), g);
      vehicle_fix_ = geo(g);
      vehicle_fix_at_ = t;
      have_vehicle_fix_ = true;
      home_alt_m_ = 1e-3 * (static_cast<double>(g.alt) - static_cast<double>(g.relative_alt));
    } else if (f.msgid == mv::TerrainRequest::kId && flat_terrain_) {
      mv::TerrainRequest r;
      mv::unpack(f.payload.data(), r);
      answer_terrain(r, t);
    } else if (f.msgid == mv::AttitudeTarget::kId) {
      mv::AttitudeTarget a;
      mv::unpack(f.payload.data(), a);
      if (std::isfinite(a.thrust) && a.thrust > 0.0f && a.thrust < 1.0f) {
        echo_sum_ += a.thrust;
        ++echo_n_;
      }
    } else if (f.msgid == mv::ParamValue::kId) {
      // kept only for the names fly asks for, so that a vehicle streaming its whole list
      // cannot crowd them out
      mv::ParamValue v;
      mv::unpack(f.payload.data(), v);
      if (!wanted_param(v.param_id.data())) return;
      std::size_t i = 0;
      while (i < params_n_ && std::strncmp(params_[i].first.data(), v.param_id.data(), 16) != 0)
        ++i;
      if (i == params_n_ && params_n_ < params_.size()) ++params_n_;
      if (i < params_n_) params_[i] = {v.param_id, v.param_value};
    } else if (f.msgid == mv::CommandAck::kId) {
      mv::CommandAck a;
      mv::unpack(f.payload.data(), a);
      std::size_t i = 0;
      while (i < acks_n_ && acks_[i].first != a.command) ++i;
      if (i == acks_n_ && acks_n_ < acks_.size()) ++acks_n_;
      if (i < acks_n_) acks_[i] = {a.command, a.result};
    } else if (f.msgid == mv::DebugVect::kId && payload_sysid_ == 0) {
      mv::DebugVect d;
      mv::unpack(f.payload.data(), d);
      if (std::string_view(d.name.data(), 8) != "LOAD_ANG") return;
      load_arrived(t);
      // the same stamp: with the same angles a duplicate (ignored); with others, a source
      // that does not stamp its samples (time_usec 0 or constant): taken, its rates then
      // over arrival times
      take_load(d.x, d.y, d.time_usec, false, t);
    }
  }

  // a stamped sample against its stream's clock: a repeat (the stamp of the one before:
  // refreshes nothing), refused (counted late: stamped before the last, or older than the
  // link timeout by the vehicle's own stamps), or on time. The state and the IMU must be stamped
  // (every autopilot stamps them with its boot time): a sample stamped 0 could be a repeat or a
  // backlog that nothing would tell apart, and is refused
  enum class Timing : unsigned char { kOnTime, kRepeat, kRefused };
  Timing on_time(SampleClock& clock, double t, std::uint64_t stamp, double unit) {
    double lag = 0.0;
    const SampleClock::Verdict v = stamp == 0
                                       ? SampleClock::Verdict::kBackwards
                                       : clock.take(t, unit * static_cast<double>(stamp), lag);
    if (v == SampleClock::Verdict::kRepeat) {
      ++repeats_;
      return Timing::kRepeat;
    }
    if (v == SampleClock::Verdict::kBackwards || lag > limits_.link_timeout) {
      ++late_;
      return Timing::kRefused;
    }
    return Timing::kOnTime;
  }

  // flat terrain at the home altitude for each 4x4 block asked for (the 56 bits of the 8x7
  // grid), at most kTerrainPerSecond requests a second (a vehicle that floods requests gets
  // no more), once the home altitude is known and fits TERRAIN_DATA's int16 metres
  void answer_terrain(const mv::TerrainRequest& r, double t) {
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
        send_msg(udp_, d, seq_, kSysid, kCompid);
        ++terrain_blocks_;
      }
  }

  static bool wanted_param(const char* id) {
    for (const WantedParam& w : kWantedParams)
      if (std::strncmp(id, w.name, 16) == 0) return true;
    return false;
  }

  static GeoFix geo(const mv::GlobalPositionInt& g) {
    GeoFix x;
    x.lat_deg = 1e-7 * g.lat;
    x.lon_deg = 1e-7 * g.lon;
    x.alt_m = 1e-3 * g.alt;
    x.v_N = Vec3(0.01 * g.vx, 0.01 * g.vy, 0.01 * g.vz);
    x.t_s = 1e-3 * g.time_boot_ms;
    return x;
  }

  // one load-angle sample (LOAD_ANG, or the payload's fix): checked, then the measurement.
  // The same stamp: with the same angles a duplicate (ignored); with others, a source that
  // does not stamp its samples (time_usec 0 or constant): taken, its rates then over arrival
  // times. A fix repeated with the same stamp is a duplicate whatever its angles (the
  // vehicle's fix may have moved on in between)
  void take_load(double phi, double theta, std::uint64_t stamp_us, bool fix, double t) {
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
    if (!plausible_load(x, y, plausible_) || (have_load_stamp_ && stamp_us < load_stamp_us_)) {
      ++rejected_load_;
      times_.load_rejected = true;
      return;
    }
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
  void load_arrived(double t) {
    times_.load_arrived = t;
    load_arrived_w_.add(t);
  }

  static constexpr std::uint8_t kMavTypeGcs = 6;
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
  static constexpr std::uint8_t kMavAutopilotInvalid = 8;

  Socket& udp_;
  mv::Parser& parser_;
  std::uint8_t& seq_;
  const Config& config_;
  const Effective& e_;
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
  std::array<std::pair<std::array<char, 16>, double>, 8> params_{};
  std::size_t params_n_ = 0;
  std::array<std::pair<std::uint16_t, int>, 8> acks_{};
  std::size_t acks_n_ = 0;
};

void stats(std::vector<double> v, double& mean, double& p99, double& mx) {
  if (v.empty()) return;
  double sum = 0;
  for (double x : v) sum += x;
  mean = sum / static_cast<double>(v.size());
  std::sort(v.begin(), v.end());
  p99 = v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))];
  mx = v.back();
}

}  // namespace

namespace {

constexpr std::uint32_t kGuidOptionThrust = 8;  // GUID_OPTIONS bit 3: thrust, not climb rate
constexpr int kExitRunStatus = 5;  // a flight to its end whose run status is not completed

// a hover throttle fly would fly (read, measured or the scenario's): "" when it may, else
// why not. It must lie inside the autopilot's own range for it (ArduCopter constrains
// MOT_THST_HOVER to [0.125, 0.6875]; PX4's MPC_THR_HOVER is in [0.1, 0.8]), inside the
// thrust limits, and within kHoverThrottleFactor of the scenario's hover_thrust (the
// throttle at which its mass hovers): a vehicle far from it carries another mass or has other
// motors, and every set-point's thrust would be off by as much
std::string check_hover(const Scenario& s, double hover, const std::string& what) {
  const safety::Bound& range = s.flight.autopilot == FlightParams::Autopilot::kPx4
                                   ? safety::kHoverThrottlePx4
                                   : safety::kHoverThrottleArduPilot;
  const std::string value = what + " = " + std::to_string(hover);
  if (!range.contains(hover))
    return value + " is outside [" + std::to_string(range.lo) + ", " + std::to_string(range.hi) +
           "]: " + range.why;
  if (!(hover > s.attitude.thrust_min && hover < s.attitude.thrust_max))
    return value + " is outside (" + std::to_string(s.attitude.thrust_min) + ", " +
           std::to_string(s.attitude.thrust_max) + "), controller.attitude.thrust_min/max";
  const double expected = s.attitude.hover_thrust, k = safety::kHoverThrottleFactor;
  if (!(hover >= expected / k && hover <= expected * k))
    return value + " is more than a factor " + std::to_string(k).substr(0, 3) +
           " from controller.attitude.hover_thrust = " + std::to_string(expected) +
           ", the throttle at which the scenario's " +
           std::to_string(s.system.total_mass()).substr(0, 6) +
           " kg hover: the vehicle carries another mass or has other motors than the scenario "
           "says (set controller.attitude.hover_thrust to the vehicle's)";
  return "";
}

// what --read-params found: "" when the flight may go on, else the refusal's reason
std::string check_params(const Scenario& s, double hover, double options, double boost) {
  const auto bits = std::isfinite(options) && options >= 0.0 && options < 4294967296.0
                        ? static_cast<std::uint32_t>(options)
                        : 0u;
  if ((bits & kGuidOptionThrust) == 0)
    return "GUID_OPTIONS = " + std::to_string(bits) +
           " lacks bit 3 (8): ArduCopter would read slung's thrust as a climb rate";
  if (!(boost == 0.0))
    return "ATC_ANGLE_BOOST (ANGLE_BOOST) = " + std::to_string(boost) +
           ": ArduCopter would raise the thrust with the tilt again on top of slung's mapping "
           "(set it to 0)";
  return check_hover(s, hover, "MOT_THST_HOVER");
}

// the stops after which the vehicle is still slung's to hand over (in the mode, with fresh
// state): a hold is sent. After a mode change the pilot has it; with the link or the state
// lost a hold at a stale position could be far off
bool hands_over(StopReason r) {
  switch (r) {
    case StopReason::kCompleted:
    case StopReason::kSwingLimit:
    case StopReason::kDiverged:
    case StopReason::kInterrupted:
    case StopReason::kLoadTimeout:
    case StopReason::kBadLoad:
    case StopReason::kImuTimeout:
    case StopReason::kBadImu:
    case StopReason::kLoopOverrun:
      return true;
    default:
      return false;
  }
}

}  // namespace

int fly(const Scenario& input, const BridgeOptions& o, const std::filesystem::path& dir,
        FlyReport& report) {
  std::string host;
  int port = 0;
  bool tcp = false;
  parse_address(o.address, o.allow_remote, host, port, tcp);
  if (tcp && o.listen)
    throw io::ScenarioError(o.address + ": --listen takes udp:HOST:PORT (TCP: --connect)");
  if (o.flat_terrain && !is_loopback(host))
    throw io::ScenarioError(o.address +
                            ": --flat-terrain is for a simulated vehicle on this machine only (a "
                            "loopback address): a real vehicle gets its terrain from a ground "
                            "station");
  if (o.sitl_takeoff > 0.0 && !is_loopback(host))
    throw io::ScenarioError(o.address +
                            ": --sitl-takeoff is for a simulated vehicle on this machine only "
                            "(a loopback address); on a real vehicle the pilot takes off");
  Scenario s = input;
  if (o.sitl_takeoff > 0.0 && s.flight.autopilot == FlightParams::Autopilot::kPx4)
    throw io::ScenarioError("--sitl-takeoff: ArduPilot only (flight.autopilot = px4)");
  if (o.read_params && s.flight.autopilot == FlightParams::Autopilot::kPx4)
    throw io::ScenarioError("--read-params: ArduPilot's parameters (flight.autopilot = px4)");
  // the hover thrust flown unless the vehicle's replaces it: inside the autopilot's range
  if (const std::string problem =
          check_hover(s, s.attitude.hover_thrust, "controller.attitude.hover_thrust");
      !problem.empty())
    throw io::ScenarioError(problem);
  Config config = resolve(s);
  const double duration = o.duration > 0 ? o.duration : s.simulation.duration;
  config.steps = static_cast<std::size_t>(std::llround(duration / config.control_period));
  config.analysis.duration = duration;
  io::prepare_output_directory(dir);
  io::remove_owned(dir, {"log.csv", "summary.json", "fly.json", "scenario.yaml", "resolved.yaml"});
  catch_signals();
  Effective e = effective(s, o);
  if (o.sitl_takeoff > 0.0 && o.start_timeout < 0.0)
    e.start_timeout = std::max(e.start_timeout, 180.0);  // SITL arms about 40 s after start
  // the start phase's clock: the start timeout counts from here, the connection included
  const auto t_start = Clock::now();
  Socket udp;
  if (tcp) {
    const auto until = t_start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(e.start_timeout));
    if (!udp.connect_tcp(host, port, until)) {
      report.stop = g_stop ? StopReason::kInterrupted : StopReason::kRefusedNoHeartbeat;
      report.stop_reason = g_stop ? std::string("interrupted before the start")
                                  : "refused: nothing accepted a connection on " + o.address;
      report.stopped_at = std::chrono::duration<double>(Clock::now() - t_start).count();
      io::write_file(dir / "fly.json", nlohmann::json{{"stop_reason", report.stop_reason},
                                                      {"stopped_at_s", report.stopped_at},
                                                      {"link", "tcp"},
                                                      {"setpoints_sent", 0}}
                                               .dump(2) +
                                           "\n");
      return exit_code(report.stop);
    }
  } else if (!udp.open(host, port, o.listen)) {
    throw io::OutputError(o.address +
                          (o.listen ? ": cannot listen there" : ": cannot open a socket"));
  }
  if (o.listen) udp.has_peer = false;  // the autopilot's first datagram names it
  std::uint8_t seq = 0;
  mv::Parser parser;
  AutopilotLink link(udp, parser, seq, config, e, o.speedup, config.steps, o.payload_sysid,
                     o.flat_terrain);

  // refuse to start unless the vehicle is in the commanded mode, with state, at the start;
  // for PX4, stream hover set-points meanwhile (OFFBOARD needs them before the switch)
  mv::SetAttitudeTarget hold;
  {
    const Eigen::Quaterniond q = quaternion_zyx(0.0, 0.0, s.yaw);
    hold.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
              static_cast<float>(q.z())};
    hold.thrust = static_cast<float>(s.attitude.hover_thrust);
    hold.type_mask = 0x07;
  }
  nlohmann::json params_json = nlohmann::json::object(), takeoff_json, start_json, stop_json;
  std::size_t prestart_setpoints = 0;  // PX4: the hover set-points before OFFBOARD
  // fly.json, also for a refusal: why, when, and what the link rejected
  auto write_fly_json = [&] {
    nlohmann::json j;
    j["stop_reason"] = report.stop_reason;
    j["stopped_at_s"] = report.stopped_at;
    j["last_state_at_s"] = report.last_state_at;
    j["setpoints_sent"] = report.setpoints_sent;
    if (e.px4) j["hover_setpoints_before_start"] = prestart_setpoints;
    j["speedup"] = o.speedup;
    j["link"] = tcp ? "tcp" : "udp";
    if (tcp) j["tcp_frames_dropped"] = udp.dropped;
    // a refusal flew nothing: no run status to report
    j["run_status"] = report.started ? nlohmann::json(to_string(report.metrics.status))
                                     : nlohmann::json("not started");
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
      j["terrain"] = {{"flat_at_home_altitude_m", std::isfinite(link.terrain_height())
                                                      ? nlohmann::json(link.terrain_height())
                                                      : nlohmann::json()},
                      {"requests", link.terrain_requests()},
                      {"answered", link.terrain_answered()},
                      {"blocks_sent", link.terrain_blocks()}};
    if (o.read_params) j["vehicle_params"] = params_json;
    if (!takeoff_json.is_null()) j["takeoff"] = takeoff_json;
    if (!start_json.is_null()) j["start"] = start_json;
    if (!stop_json.is_null()) j["on_stop"] = stop_json;
    j["read_budget_hits"] = link.read_budget_hits();
    // samples that repeated the one before (same stamp), or that the vehicle's own stamps
    // showed older than the link timeout when read (a backlog), or stamped backwards
    j["repeated_samples"] = link.repeated_samples();
    j["late_samples"] = link.late_samples();
    if (!tcp) j["ignored_datagrams_from_other_addresses"] = udp.ignored;
    if (report.stop == StopReason::kLoopOverrun) j["late_by_s"] = link.late_by();
    j["loop_jitter_us"] = {{"mean", report.loop_jitter_mean_us},
                           {"p99", report.loop_jitter_p99_us},
                           {"max", report.loop_jitter_max_us}};
    j["loop_compute_us"] = {{"mean", report.loop_compute_mean_us},
                            {"max", report.loop_compute_max_us}};
    io::write_file(dir / "fly.json", j.dump(2) + "\n");
  };
  auto refuse = [&](StopReason why, const std::string& text) {
    report.stop = why;
    report.stop_reason = text;
    report.stopped_at = now_s(t_start, o.speedup) / o.speedup;  // the time waited [s]
    write_fly_json();
    return exit_code(why);
  };
  const bool need_imu = config.controller.estimator.source != LoadAngleSource::kEncoders;
  // --read-params, --sitl-takeoff: asked every 0.5 s until answered; the optional ones are
  // waited for 1 s (of the vehicle's time, the flight clock) after the required ones came
  auto asked = [&](const WantedParam& w) {
    return w.for_takeoff ? o.sitl_takeoff > 0.0 : o.read_params;
  };
  bool params_done = !o.read_params && !(o.sitl_takeoff > 0.0);
  auto missing_params = [&] {
    std::string text;
    double v = 0.0;
    for (const auto& w : kWantedParams)
      if (asked(w) && w.required && !link.param(w.name, v))
        text += (text.empty() ? "" : ", ") + std::string(w.name);
    if (o.sitl_takeoff > 0.0 && !link.param("SIM_SPEEDUP", v))
      text += " (SIM_SPEEDUP: only a SITL has it; --sitl-takeoff takes off no real vehicle)";
    return text;
  };
  double params_answered_at = -1.0;
  std::string params_problem;
  // --sitl-takeoff: mode, arm, take off, hold for 2 s within 0.3 m of the height, then
  // settle for kSettleTime s in the vehicle's own position hold (the load's swing from the
  // lift-off decays, and the hover throttle is measured: the mean of ATTITUDE_TARGET's thrust,
  // the vehicle's own throttle, over the settle; MOT_THST_HOVER, which ArduCopter learns with
  // a 10 s time constant, is read again at its end)
  constexpr double kSettleTime = 10.0;
  enum class Takeoff {
    kMode,
    kArm,
    kClimb,
    kSettle,
    kDone
  } phase = o.sitl_takeoff > 0.0 ? Takeoff::kMode : Takeoff::kDone;
  double ground_z = 0.0, steady_since = -1.0, last_ask = -1e9, settle_from = 0.0;
  bool rereading = false;
  // the freshness before arming, and the stream that failed it
  StopReason prearm = StopReason::kNone;
  const char* prearm_stream = nullptr;
  const char* start_stream = nullptr;
  // once the take-off is done (or there is none) the data must be fresh within
  // kHandOverWait [s] of the vehicle's time: they were before arming, and what stops them now
  // (a payload refused as off its cable, a stream gone) will not mend by waiting
  constexpr double kHandOverWait = 3.0;
  double takeoff_done_at = o.sitl_takeoff > 0.0 ? -1.0 : 0.0;
  for (int i = 0;; ++i) {
    if (i % 20 == 0) link.heartbeat();
    if (i % 100 == 0) link.request_streams(config.simulation.control_rate, need_imu);
    const double t = now_s(t_start, o.speedup);
    link.drain(t);
    if (!params_done && link.have_heartbeat()) {
      bool required = true, all = true;
      double v = 0.0;
      for (const auto& w : kWantedParams) {
        if (!asked(w)) continue;
        const bool got = link.param(w.name, v);
        if (!got && i % 100 == 0) link.request_param(w.name);
        all = all && got;
        if (w.required) required = required && got;
      }
      if (required && params_answered_at < 0.0) params_answered_at = t;
      if (required && (all || t - params_answered_at > 1.0)) {
        params_done = true;
        for (const auto& w : kWantedParams)
          if (asked(w) && link.param(w.name, v)) params_json[w.name] = v;
        // a SITL's speed-up is a finite, positive factor: anything else is no proof of one
        double speedup_param = 0.0;
        if (o.sitl_takeoff > 0.0 && link.param("SIM_SPEEDUP", speedup_param) &&
            !(speedup_param > 0.0 && speedup_param <= 1000.0))
          return refuse(StopReason::kRefusedParams,
                        "refused: SIM_SPEEDUP = " + std::to_string(speedup_param) +
                            " is no SITL's speed-up (--sitl-takeoff takes off no real vehicle)");
        if (o.read_params) {
          double hover = 0.0, options = 0.0, boost = 0.0;
          link.param("MOT_THST_HOVER", hover);
          link.param("GUID_OPTIONS", options);
          const bool have_boost =
              link.param("ATC_ANGLE_BOOST", boost) || link.param("ANGLE_BOOST", boost);
          if (!have_boost)
            return refuse(StopReason::kRefusedParams,
                          "refused: the vehicle did not report ATC_ANGLE_BOOST (ANGLE_BOOST "
                          "before 4.7), which must be 0");
          params_problem = check_params(s, hover, options, boost);
          if (!params_problem.empty())
            return refuse(StopReason::kRefusedParams, "refused: " + params_problem);
          s.attitude.hover_thrust = hover;
          hold.thrust = static_cast<float>(hover);
          params_json["hover_thrust_flown"] = hover;
        }
      }
    }
    // the take-off, once the vehicle's parameters allow the flight
    if (phase != Takeoff::kDone && params_done && link.have_heartbeat() &&
        link.times().state > -1e8) {
      const Measurement& m = link.measurement();
      const bool guided = commandable(e, link.mode());
      // the take-off's windows are the vehicle's time (the flight clock, t)
      const bool ask = t - last_ask >= 1.0;
      if (phase == Takeoff::kMode && link.armed()) {
        // armed already (not by slung): airborne or not, slung takes no part in its take-off
        takeoff_json = {{"skipped", "the vehicle was armed already"}};
        phase = Takeoff::kDone;
      } else if (phase == Takeoff::kMode && guided) {
        phase = Takeoff::kArm;
      } else if (phase == Takeoff::kMode && ask) {
        link.command(176, {1.0f, static_cast<float>(e.mode), 0, 0, 0, 0, 0});  // DO_SET_MODE
        last_ask = t;
      } else if (phase == Takeoff::kArm && link.armed()) {
        ground_z = m.p_N.z();
        phase = Takeoff::kClimb;
        last_ask = -1e9;
      } else if (phase == Takeoff::kArm && ask) {
        // armed only while every stream the flight needs is arriving at its rate (the load
        // angles as they arrive: a payload on the ground is refused as slack until lifted);
        // refused (and retried) by the vehicle until its EKF is ready to arm
        prearm = check_before_arming(t, link.have_heartbeat(), link.times(), link.counts(t),
                                     link.limits(), &prearm_stream);
        if (prearm == StopReason::kNone) {
          if (!guided) link.command(176, {1.0f, static_cast<float>(e.mode), 0, 0, 0, 0, 0});
          link.command(400, {1.0f, 0, 0, 0, 0, 0, 0});  // COMPONENT_ARM_DISARM
        }
        last_ask = t;
      } else if ((phase == Takeoff::kClimb || phase == Takeoff::kSettle) && !guided) {
        // the pilot took the vehicle during the take-off: it is theirs, nothing more is asked
        return refuse(
            StopReason::kRefusedMode,
            "refused: the vehicle left the guided mode during the take-off (custom mode " +
                std::to_string(link.mode()) + "): the pilot has it");
      } else if (phase == Takeoff::kClimb) {
        const double target = ground_z - o.sitl_takeoff;
        const bool climbing = m.p_N.z() < ground_z - 0.5;
        if (!link.armed()) {
          phase = Takeoff::kArm;  // it disarmed (no take-off in time): again
          link.forget_ack(22);
        } else if (!climbing && link.ack(22) != 0 && ask) {
          link.command(22, {0, 0, 0, 0, 0, 0, static_cast<float>(o.sitl_takeoff)});  // TAKEOFF
          last_ask = t;
        }
        const bool steady = std::abs(m.p_N.z() - target) < 0.3 && std::abs(m.v_N.z()) < 0.2;
        if (!steady) steady_since = -1.0;
        if (steady && steady_since < 0.0) steady_since = t;
        if (steady && t - steady_since >= 2.0) {
          phase = Takeoff::kSettle;
          settle_from = t;
          link.reset_throttle_echo();
          link.ask_throttle_echo(config.simulation.control_rate);
        }
      } else if (phase == Takeoff::kSettle && t - settle_from >= kSettleTime) {
        double learned = -1.0;
        if (!rereading) {
          link.forget_param("MOT_THST_HOVER");
          rereading = true;
          last_ask = -1e9;
        }
        if (t - last_ask >= 1.0) {
          link.request_param("MOT_THST_HOVER");
          last_ask = t;
        }
        const bool answered = link.param("MOT_THST_HOVER", learned);
        if (answered || t - settle_from > kSettleTime + 3.0) {
          takeoff_json = {{"ground_z_m", ground_z},
                          {"height_m", o.sitl_takeoff},
                          {"done_after_s", t / o.speedup},
                          {"settle_s", kSettleTime},
                          {"throttle_echoes", link.throttle_echoes()}};
          if (link.throttle_echoes() > 0)
            takeoff_json["hover_throttle_measured"] = link.throttle_echo();
          if (answered) takeoff_json["MOT_THST_HOVER_after"] = learned;
          // the hover thrust flown: the vehicle's own throttle measured in the settle, else
          // its learned MOT_THST_HOVER, else the one read before the take-off
          const double hover = link.throttle_echoes() >= 50 ? link.throttle_echo()
                               : answered                   ? learned
                                                            : s.attitude.hover_thrust;
          const std::string problem =
              check_hover(s, hover, "the hover throttle after the take-off");
          if (!problem.empty()) return refuse(StopReason::kRefusedTakeoff, "refused: " + problem);
          s.attitude.hover_thrust = hover;
          hold.thrust = static_cast<float>(hover);
          if (o.read_params) params_json["hover_thrust_flown"] = hover;
          takeoff_json["hover_thrust_flown"] = hover;
          phase = Takeoff::kDone;
          takeoff_done_at = t;
        }
      } else if (phase == Takeoff::kSettle && ask) {
        link.ask_throttle_echo(config.simulation.control_rate);
        last_ask = t;
      }
    }
    // set-points go to the vehicle whose heartbeat came first, once it is known
    hold.target_system = link.vehicle_sysid();
    hold.target_component = link.vehicle_compid();
    // (PX4's level hover set-points only while the vehicle's state is fresh: a vehicle in
    // OFFBOARD that slung cannot see is given nothing to follow, and its own offboard loss
    // takes over)
    const bool state_fresh = t - link.times().state <= e.link_timeout &&
                             t - link.times().attitude <= e.link_timeout &&
                             !link.times().state_rejected;
    if (e.px4 && i % 4 == 0 && link.have_heartbeat() && state_fresh) {
      send_msg(udp, hold, seq, kSysid, kCompid);
      ++prestart_setpoints;
    }
    start_stream = nullptr;
    StopReason why = check_start(t, link.have_heartbeat(), commandable(e, link.mode()),
                                 link.times(), link.counts(t), link.limits(), &start_stream);
    // in the mode but not armed (or the custom mode not in force): nothing to command
    if (why == StopReason::kNone && !link.flying_in_mode()) why = StopReason::kRefusedNotArmed;
    // the parameters come first (the take-off waits for them), then the take-off (which
    // sets the mode itself, and arms only on fresh data)
    const bool takeoff_pending = phase != Takeoff::kDone;
    if ((why == StopReason::kNone || (why == StopReason::kRefusedMode && takeoff_pending)) &&
        !params_done) {
      why = StopReason::kRefusedParams;
    } else if (takeoff_pending && phase <= Takeoff::kArm && prearm != StopReason::kNone) {
      why = prearm;
      start_stream = prearm_stream;
    } else if (takeoff_pending) {
      why = StopReason::kRefusedTakeoff;
    }
    if (why == StopReason::kNone) break;
    if (o.waiting) o.waiting(t / o.speedup, why);
    // the hand-over's own wait, after the take-off: fresh data within kHandOverWait
    const bool handover_late = !takeoff_pending && takeoff_done_at > 0.0 &&
                               t - takeoff_done_at > kHandOverWait * o.speedup;
    if (t > e.start_timeout * o.speedup || g_stop || handover_late) {
      if (g_stop) return refuse(StopReason::kInterrupted, "interrupted before the start");
      const char* phases[] = {"setting the mode", "arming", "climbing", "settling", ""};
      return refuse(
          why,
          why == StopReason::kRefusedNoHeartbeat ? "refused: no heartbeat from " + o.address
          : why == StopReason::kRefusedMode
              ? "refused: the vehicle is in custom mode " + std::to_string(link.mode()) +
                    (e.px4 ? ", not OFFBOARD" : ", not the guided mode " + std::to_string(e.mode))
          : why == StopReason::kRefusedParams
              ? "refused: the vehicle did not report " + missing_params()
          : why == StopReason::kRefusedTakeoff
              ? std::string("refused: the take-off did not complete (still ") +
                    phases[static_cast<int>(phase)] + ")"
          : why == StopReason::kRefusedStaleData
              ? std::string("refused: the ") + (start_stream ? start_stream : "data") +
                    " stopped arriving (latest older than the link timeout, or under " +
                    std::to_string(e.start_min_rate).substr(0, 5) +
                    " accepted a second, flight.start_min_rate)" +
                    (phase <= Takeoff::kArm && o.sitl_takeoff > 0.0 ? ": nothing armed"
                     : takeoff_done_at > 0.0 ? " at the hand-over after the take-off"
                                             : "")
              : std::string(to_string(why)) +
                    (start_stream ? std::string(" (") + start_stream + ")" : std::string()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // where the mission starts: the scenario's position, or (--start-here) the vehicle's, with
  // its heading
  const Vec3 here = link.measurement().p_N;
  if (o.start_here) {
    const Vec3 shift = here - s.initial.position_N;
    for (Vec3& w : s.route.waypoints) w += shift;
    s.initial.position_N = here;
    s.yaw = link.measurement().attitude_rpy.z();
    start_json = {{"position_m", {here.x(), here.y(), here.z()}},
                  {"moved_by_m", {shift.x(), shift.y(), shift.z()}},
                  {"yaw_deg", s.yaw * kRadToDeg}};
  }
  const double offset = (here - s.initial.position_N).norm();
  if (offset > o.start_tolerance)
    return refuse(StopReason::kRefusedFarFromStart,
                  "refused: the vehicle is " + std::to_string(offset) +
                      " m from simulation.initial.position (--start-here starts where it is)");
  // the flight's controller from the scenario as flown (the vehicle's hover thrust, the
  // moved mission); the link keeps the first resolution (rates, filters: unchanged)
  Config flown = resolve(s);
  flown.steps = config.steps;
  flown.analysis.duration = duration;

  // the flight: the same controller and loop as `slung run`; the log kept in memory and
  // written after the loop, so that nothing in the loop touches the disk
  FlightController controller(flown.controller);
  ClosedLoop loop(controller, link, flown.control_period, flown.steps);
  std::vector<StepRecord> records;
  records.reserve(flown.steps + 1);
  link.start(Clock::now(), now_s(t_start, o.speedup));
  report.started = true;
  report.metrics = run_loop(loop, flown.analysis, [&](const StepRecord& r) {
    records.push_back(r);
    if (o.progress) o.progress(r.t, r.waypoint_index, swing_angle(r.plant) * kRadToDeg);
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

  // the hand-over: a position hold where the vehicle is, while it is still in the mode with
  // fresh state; otherwise nothing (the pilot, or the autopilot's own timeout, has it). All
  // on the flight clock. ArduCopter applies a position target in GUIDED only, so the hold
  // cannot override a pilot's mode; PX4's hold is a mode change, sent only when a heartbeat
  // that came after the stop still reports OFFBOARD (within 1.5 s; else nothing)
  {
    const double stopped = link.flight_time();
    link.drain(stopped);
    if (e.px4 && o.hold_on_stop && hands_over(report.stop))
      while (link.heartbeat_time() <= stopped && link.flight_time() - stopped < 1.5 * o.speedup &&
             !udp.closed) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        link.drain(link.flight_time());
      }
    const double now = link.flight_time();
    // a hold is where the vehicle is only if its last state is that recent, and no state
    // sample was refused since (rejected, or late by the vehicle's stamps): a position even
    // half a second old is metres behind a vehicle in motion
    constexpr double kHoldAge = 0.25;  // [s] of the flight clock
    const double state_age = now - link.times().state;
    const bool fresh =
        !link.times().state_rejected && state_age <= std::min(e.link_timeout, kHoldAge);
    const bool in_mode = link.flying_in_mode() && (!e.px4 || link.heartbeat_time() > stopped);
    if (!o.hold_on_stop) {
      stop_json = {{"sent", "nothing"}, {"why", "--no-hold"}};
    } else if (!hands_over(report.stop) || !fresh || !in_mode || udp.closed) {
      stop_json = {{"sent", "nothing"},
                   {"why", !hands_over(report.stop) ? "the stop hands the vehicle to the pilot "
                                                      "or the autopilot's own failsafe"
                           : !in_mode ? "the vehicle left the commanded mode (or no heartbeat "
                                        "after the stop said it had not)"
                                      : "no fresh state (" + std::to_string(state_age) +
                                            " s old or refused; a hold needs 0.25 s or less)"}};
    } else {
      const Vec3 p = link.measurement().p_N;
      for (int k = 0; k < 3; ++k) {
        if (e.px4)  // AUTO.LOITER: main mode 4, sub mode 3 (custom mode enabled)
          link.command(176, {1.0f, 4.0f, 3.0f, 0, 0, 0, 0});
        else
          link.position_target(p);
        udp.flush();
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      stop_json = {{"sent", e.px4 ? "AUTO.LOITER (MAV_CMD_DO_SET_MODE)"
                                  : "position hold (SET_POSITION_TARGET_LOCAL_NED)"},
                   {"position_m", {p.x(), p.y(), p.z()}}};
    }
  }

  io::CsvLogWriter log(dir / "log.csv");
  for (const StepRecord& r : records) log.write(r);
  log.close();
  io::write_file(dir / "summary.json", io::summary_json(s, report.metrics));
  // the scenario as flown (the vehicle's hover thrust, the mission where it started), so
  // that `slung plot DIR` draws the flight as it draws a run
  io::write_file(dir / "scenario.yaml", io::scenario_to_yaml(s));
  io::write_file(dir / "resolved.yaml", io::resolved_to_yaml(flown));
  write_fly_json();
  // flown to its end, but its run status says it failed (unstable, swing_exceeded,
  // saturated, faulted): exit 5, as `slung run` does
  if (report.stop == StopReason::kCompleted && report.metrics.status != RunStatus::kCompleted)
    return kExitRunStatus;
  return exit_code(report.stop);
}

}  // namespace slung::flight
